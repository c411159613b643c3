"""Fault detection and isolation inside the closed loop.

PF, the passive FDI of the paper: at every FDI step the counterfactual sampler (abduction: the
EKF belief at k-1; action: the applied torque and do(δ_j); prediction: N draws of r on the
geometric model) gives p(r | do(u), do(δ_j)) for δ_0..δ_M, a Gaussian fit each with the
tests' own noise eps_r added (so a test constant over the draws keeps a proper density); the
observed r' gives the
likelihood ratios against δ_0 and the Bayes weight update, both in C++ (fdi.h). The EI of the
applied control, EI_w(u) = Σ_i w_i (D_detect^i + D_isolate^i), is recorded at each step.

FB, the threshold baseline: the paper's rule on r6, r2, r1 of the observed r'.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cffdi._core import (
    GaussianModel,
    PassiveFdi,
    PassiveFdiConfig,
    Rng,
    information_metrics,
    mixture_of,
    threshold_baseline,
    weighted_ei,
)
from cffdi.distributions import FAULT_KINDS, make_sampler
from cffdi.simulation import Simulation

FDI_METHODS = ("passive", "threshold")
STEP_EVIDENCE_CAP = 8.0  # nats
KL_DRAWS = 200  # Monte Carlo draws of the KL against the ED mixture


def _diagonal_gaussian(samples: NDArray[np.float64]) -> GaussianModel:
    """Per-test mean and variance plus the unit noise floor (samples are in units of eps_r).

    The tests' correlations are left out on purpose: 30 draws in 6 dimensions estimate them
    poorly, and a wrongly narrow direction makes the likelihood overconfident.
    """
    mean = samples.mean(axis=0)
    variance = samples.var(axis=0, ddof=1) + 1.0
    return GaussianModel(mean, np.diag(variance))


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
        self.sampler = make_sampler(sim, 1.0, fdi.samples)
        self.passive = PassiveFdi(
            len(FAULT_KINDS) - 1, PassiveFdiConfig(tau=fdi.tau, weight_floor=fdi.weight_floor)
        )
        self.sun = sim.sun_direction

    def step(
        self,
        belief: NDArray[np.float64],
        covariance: NDArray[np.float64],
        torque: NDArray[np.float64],
        r: NDArray[np.float64],
    ) -> DiagnosisStep:
        """One FDI step: the belief at k-1, the torque applied since, the observed r' at k."""
        if self.method == "threshold":
            kind = threshold_baseline(r)
            isolated = int(kind)
            weights = np.zeros(len(FAULT_KINDS) - 1)
            if isolated:
                weights[isolated - 1] = 1.0
            return DiagnosisStep(isolated > 0, isolated, weights, np.nan, np.nan)
        samples = self.sampler.sample_all(
            belief, covariance, torque, list(FAULT_KINDS), self.sun, self.rng
        )
        models = [_diagonal_gaussian(s / self.noise) for s in samples]
        log_likelihoods = np.array([float(m.log_density(r / self.noise)) for m in models])
        # One frame may shift the odds between two hypotheses by at most e^STEP_EVIDENCE_CAP:
        # 30 draws pin a 6-D density down only roughly, and an uncapped step lets a single
        # frame outside every model's support overturn seconds of consistent evidence.
        log_likelihoods = np.maximum(log_likelihoods, log_likelihoods.max() - STEP_EVIDENCE_CAP)
        result = self.passive.step(log_likelihoods)
        if not result.declared:
            # The paper: the declaration triggers the isolation by weight updates, so the
            # weights start from uniform at the first declared step instead of carrying the
            # fault-free evidence that accumulated before it.
            self.passive.reset()
        metrics = information_metrics(models, mixture_of([models[0]]), KL_DRAWS, self.rng)
        weights = np.asarray(result.weights)
        return DiagnosisStep(
            detected=bool(result.declared),
            isolated=int(result.isolated),
            weights=weights,
            max_log_likelihood_ratio=float(result.max_log_likelihood_ratio),
            ei=float(weighted_ei(np.asarray(metrics.ei), weights)),
        )
