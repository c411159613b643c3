"""Fault detection and isolation inside the closed loop.

PF, the passive FDI of the paper: at every FDI step the counterfactual sampler (abduction: the
EKF belief at k-1; action: the applied torque and do(δ_j); prediction: N draws of r on the
geometric model) gives p(r | do(u), do(δ_j)) for δ_0..δ_M, a Gaussian fit each (regularised,
so a test constant over the draws keeps a proper density); the observed r' gives the
likelihood ratios against δ_0 and the Bayes weight update, both in C++ (fdi.h). The EI of the
applied control, EI_w(u) = Σ_i w_i (D_detect^i + D_isolate^i), is recorded at each step.

FB, the threshold baseline: the paper's rule on r6, r2, r1 of the observed r'.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cffdi._core import (
    FaultKind,
    PassiveFdi,
    PassiveFdiConfig,
    Rng,
    fit_gaussian,
    information_metrics,
    mixture_of,
    threshold_baseline,
    weighted_ei,
)
from cffdi.distributions import FAULT_KINDS, make_sampler
from cffdi.simulation import Simulation

FDI_METHODS = ("passive", "threshold")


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
        self.regularization = fdi.regularization
        self.kl_draws = 200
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
        models = [fit_gaussian(s, self.regularization) for s in samples]
        log_likelihoods = np.array([float(m.log_density(r)) for m in models])
        result = self.passive.step(log_likelihoods)
        if not result.declared:
            # The paper: the declaration triggers the isolation by weight updates, so the
            # weights start from uniform at the first declared step instead of carrying the
            # fault-free evidence that accumulated before it.
            self.passive.reset()
        metrics = information_metrics(models, mixture_of([models[0]]), self.kl_draws, self.rng)
        weights = np.asarray(result.weights)
        return DiagnosisStep(
            detected=bool(result.declared),
            isolated=int(result.isolated),
            weights=weights,
            max_log_likelihood_ratio=float(result.max_log_likelihood_ratio),
            ei=float(weighted_ei(np.asarray(metrics.ei), weights)),
        )


def fault_index(kind: FaultKind) -> int:
    """δ_j's index j."""
    return int(kind)
