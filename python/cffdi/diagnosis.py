"""Fault detection and isolation inside the closed loop.

PF, the passive FDI of the paper: at every FDI step the counterfactual sampler (abduction: the
EKF belief at k-1; action: the applied torque and do(δ_j); prediction: N draws of r on the
geometric model) gives p(r | do(u), do(δ_j)) for δ_0..δ_M, fitted in units of each test's noise
eps_r with that noise added (so a test constant over the draws keeps a proper density): per-test
Gaussians, or kernel densities whose kernels are Scott's bandwidth plus the noise. Every density
is mixed with a small uniform outlier component over [0, 1]^D, so a frame that no hypothesis
explains carries little evidence between them. The EKF's verdict on the frame's pose (accepted,
rejected, skipped) is evidence too, weighed by its share among each hypothesis' draws. The
observed r' and verdict give the likelihood ratios
against δ_0 and the Bayes weight update, both in C++ (fdi.h). The EI of the applied control,
EI_w(u) = Σ_i w_i (D_detect^i + D_isolate^i), is recorded at each step on the same densities.

FB, the threshold baseline: the paper's rule on r6, r2, r1 of the observed r'.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cffdi._core import (
    DensityModel,
    GaussianModel,
    InformationConfig,
    InformationMetrics,
    PassiveFdi,
    PassiveFdiConfig,
    Rng,
    effect_distribution,
    fit_kde,
    information_metrics,
    mixture_of,
    scott_factor,
    threshold_baseline,
    weighted_ei,
)
from cffdi.distributions import FAULT_KINDS, diagnosis_sampler
from cffdi.simulation import Simulation

FDI_METHODS = ("passive", "threshold")
KL_DRAWS = 200  # Monte Carlo draws of the KL against the ED mixture


def _diagonal_gaussian(samples: NDArray[np.float64]) -> GaussianModel:
    """Per-test mean and variance plus the unit noise floor (samples are in units of eps_r).

    The tests' correlations are left out on purpose: 30 draws in 6 dimensions estimate them
    poorly, and a wrongly narrow direction makes the likelihood overconfident.
    """
    mean = samples.mean(axis=0)
    spread = samples.var(axis=0, ddof=1) if len(samples) > 1 else np.zeros_like(mean)
    return GaussianModel(mean, np.diag(spread + 1.0))


def verdict_log_likelihoods(
    predicted: list[NDArray[np.int32]], observed: int
) -> NDArray[np.float64]:
    """log P(verdict | δ_j) per hypothesis: the share of the draws whose pose the EKF gave the
    observed verdict, with add-one smoothing over the three verdicts so that a verdict no draw
    reached is unlikely, not impossible.
    """
    return np.array(
        [
            np.log((np.count_nonzero(np.asarray(v) == observed) + 1.0) / (len(v) + 3.0))
            for v in predicted
        ]
    )


@dataclass
class DiagnosisStep:
    """What the FDI concluded at one step."""

    detected: bool
    isolated: int  # 0 = no fault isolated, 1..M = δ_j
    weights: NDArray[np.float64]  # over δ_1..δ_M
    max_log_likelihood_ratio: float
    ei: float  # EI_w of the applied control (NaN for the threshold baseline)


class Diagnoser:
    """The FDI method of one episode; call :meth:`step` once per FDI step."""

    def __init__(self, sim: Simulation, method: str, seed: int) -> None:
        if method not in FDI_METHODS:
            raise ValueError(f"method must be one of {FDI_METHODS}, got {method!r}")
        fdi = sim.scenario.fdi
        self.method = method
        # Densities are fitted in units of each test's noise eps_r, where adding the identity
        # to the covariance adds diag(eps_r^2) in units of r.
        self.noise = np.asarray(fdi.test_noise, dtype=np.float64)
        self.rng = Rng(seed)
        self.sampler = diagnosis_sampler(sim)
        self.passive = PassiveFdi(
            len(FAULT_KINDS) - 1, PassiveFdiConfig(tau=fdi.tau, weight_floor=fdi.weight_floor)
        )
        self.sun = sim.sun_direction
        self.density = fdi.density
        # The outlier component is uniform over [0, 1]^D in units of r, so its density in units
        # of the noise is the product of the noise scales.
        self.log_inlier = float(np.log1p(-fdi.outlier_weight))
        self.log_outlier = float(np.log(fdi.outlier_weight) + np.sum(np.log(self.noise)))
        # Kernels h^2 Sigma + I (Scott's h; I the unit noise in these units), through the
        # regularization 1/h^2 that fit_kde adds to Sigma before scaling by h^2.
        self.bandwidth = scott_factor(fdi.samples, len(self.noise))
        self.kde_config = InformationConfig(
            model=DensityModel.Kde, kl_draws=KL_DRAWS, regularization=1.0 / self.bandwidth**2
        )

    def step(
        self,
        belief: NDArray[np.float64],
        covariance: NDArray[np.float64],
        torque: NDArray[np.float64],
        r: NDArray[np.float64],
        consecutive_rejections: int = 0,
        update_status: int | None = None,
    ) -> DiagnosisStep:
        """One FDI step: the belief at k-1, the torque applied since, the observed r' at k.

        `consecutive_rejections` is the pipeline's count of gate rejections in a row up to k-1,
        `update_status` its EKF's verdict on the pose at k (an UpdateStatus value; None leaves
        it out of the evidence).
        """
        if self.method == "threshold":
            kind = threshold_baseline(r)
            isolated = int(kind)
            weights = np.zeros(len(FAULT_KINDS) - 1)
            if isolated:
                weights[isolated - 1] = 1.0
            return DiagnosisStep(isolated > 0, isolated, weights, np.nan, np.nan)
        samples = self.sampler.sample_all(
            belief,
            covariance,
            torque,
            list(FAULT_KINDS),
            self.sun,
            self.rng,
            consecutive_rejections=consecutive_rejections,
        )
        scaled = [s / self.noise for s in samples]
        observed = r / self.noise
        if self.density == "kde":
            log_likelihoods, metrics = self._kde(scaled, observed)
        else:
            models = [_diagonal_gaussian(s) for s in scaled]
            log_likelihoods = np.array([float(m.log_density(observed)) for m in models])
            metrics = information_metrics(models, mixture_of([models[0]]), KL_DRAWS, self.rng)
        if update_status is not None:
            log_likelihoods = log_likelihoods + verdict_log_likelihoods(
                self.sampler.last_update_statuses, update_status
            )
        log_likelihoods = np.logaddexp(self.log_inlier + log_likelihoods, self.log_outlier)
        result = self.passive.step(log_likelihoods)
        if not result.declared:
            # The paper: the declaration triggers the isolation by weight updates, so the
            # weights start from uniform at the first declared step instead of carrying the
            # fault-free evidence that accumulated before it.
            self.passive.reset()
        weights = np.asarray(result.weights)
        return DiagnosisStep(
            detected=bool(result.declared),
            isolated=int(result.isolated),
            weights=weights,
            max_log_likelihood_ratio=float(result.max_log_likelihood_ratio),
            ei=float(weighted_ei(np.asarray(metrics.ei), weights)),
        )

    def _kde(
        self, scaled: list[NDArray[np.float64]], observed: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], InformationMetrics]:
        """Log-likelihoods and information metrics under the kernel densities."""
        config = self.kde_config
        kdes = [fit_kde(s, self.bandwidth, config.regularization) for s in scaled]
        point = observed[np.newaxis, :]
        log_likelihoods = np.array([float(k.log_density(point)[0]) for k in kdes])
        metrics = information_metrics(
            scaled, effect_distribution([scaled[0]], config), config, self.rng
        )
        return log_likelihoods, metrics
