"""Fault detection and isolation inside the closed loop.

PF, the passive FDI of the paper, is the C++ Diagnoser (diagnoser.h documents its step): the
counterfactual sampler's draws under every hypothesis, their densities in units of the tests'
noise, the EKF's verdict, the likelihood ratios against δ_0, the Bayes weights and the weighted
EI of the applied control. This module turns a scenario's fdi section into its DiagnoserConfig,
whose unset fields keep the library's defaults, and builds it on the scenario's sampler with the
hypothesis set of the SCM (scm.fault_hypotheses).

FB, the threshold baseline: the paper's rule on r6, r2, r1 of the observed r'.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cffdi._core import (
    DensityModel,
    Diagnoser,
    DiagnoserConfig,
    DiagnosisStep,
    FaultKind,
    Rng,
    threshold_baseline,
)
from cffdi.errors import CffdiError
from cffdi.sampler import diagnosis_sampler
from cffdi.scenario.perception import FdiConfig
from cffdi.scm import fault_hypotheses
from cffdi.simulation import Simulation

FDI_METHODS = ("passive", "threshold", "active", "random")
DENSITIES = {"gaussian": DensityModel.Gaussian, "kde": DensityModel.Kde}


def admissible_torques(magnitude_nm: float) -> NDArray[np.float64]:
    """The paper's admissible set {0, ±u x_C, ±u z_C} (5 x 3, N m); none (0 x 3) for u = 0."""
    if magnitude_nm == 0.0:
        return np.zeros((0, 3))
    u = float(magnitude_nm)
    return np.array([[0, 0, 0], [u, 0, 0], [-u, 0, 0], [0, 0, u], [0, 0, -u]], dtype=np.float64)


def diagnoser_config(fdi: FdiConfig) -> DiagnoserConfig:
    """The DiagnoserConfig of a scenario's fdi section; the keys it lacks keep their defaults."""
    config = DiagnoserConfig()
    config.tau = fdi.tau
    config.cumulative = fdi.cumulative
    config.count_likelihood = fdi.count_likelihood
    config.severity_posterior = fdi.severity_posterior
    config.weight_floor = fdi.weight_floor
    config.outlier_weight = fdi.outlier_weight
    config.test_noise = np.asarray(fdi.test_noise, dtype=np.float64)
    config.density = DENSITIES[fdi.density]
    config.admissible_torques = admissible_torques(fdi.admissible_torque_nm)
    return config


def make_diagnoser(sim: Simulation) -> Diagnoser:
    """The scenario's PF: its sampler, the SCM's hypotheses and its fdi section."""
    return Diagnoser(diagnosis_sampler(sim), fault_hypotheses(), diagnoser_config(sim.scenario.fdi))


class EpisodeDiagnoser:
    """The FDI method of one episode; call :meth:`step` once per FDI step."""

    def __init__(self, sim: Simulation, method: str, seed: int) -> None:
        if method not in FDI_METHODS:
            raise CffdiError(f"method must be one of {FDI_METHODS}, got {method!r}")
        self.method = method
        self.hypotheses = fault_hypotheses()
        self.rng = Rng(seed)
        self.sun = sim.sun_direction
        # The active methods weigh the evidence as PF does; only their torques differ.
        self.core = make_diagnoser(sim) if method != "threshold" else None

    def step(
        self,
        belief: NDArray[np.float64],
        covariance: NDArray[np.float64],
        torque: NDArray[np.float64],
        r: NDArray[np.float64],
        consecutive_rejections: int = 0,
        update_status: int | None = None,
        clutter_density_per_px2: float = 0.0,
        frames_since_correction: int = 0,
        error_covariance: NDArray[np.float64] | None = None,
    ) -> DiagnosisStep:
        """One FDI step: the belief at k-1, the torque applied since, the observed r' at k.

        `consecutive_rejections` is the pipeline's count of gate rejections in a row up to k-1,
        `update_status` its EKF's verdict on the pose at k (an UpdateStatus value; None leaves
        it out of the evidence), `clutter_density_per_px2` its unmatched detections per square
        pixel at k-1, `frames_since_correction` the frames in a row up to k-1 at which no pose
        corrected its filter, `error_covariance` the covariance of its estimate's error at k-1
        (None: `covariance`). `isolated` indexes :attr:`hypotheses`.
        """
        if self.core is None:
            kind = threshold_baseline(r)
            isolated = self.hypotheses.index(kind)
            weights = np.zeros(len(self.hypotheses) - 1)
            if isolated:
                weights[isolated - 1] = 1.0
            return DiagnosisStep(
                declared=isolated > 0,
                isolated=isolated,
                weights=weights,
                max_log_likelihood_ratio=np.nan,
                ei=np.nan,
            )
        return self.core.step(
            belief,
            covariance,
            torque,
            r,
            self.sun,
            self.rng,
            consecutive_rejections=consecutive_rejections,
            clutter_density_per_px2=clutter_density_per_px2,
            update_status=update_status,
            frames_since_correction=frames_since_correction,
            error_covariance=error_covariance,
        )

    def isolated_kind(self, step: DiagnosisStep) -> FaultKind:
        """The fault mode a step isolated (FaultKind.none for none)."""
        return self.hypotheses[step.isolated]
