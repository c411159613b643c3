"""Active FDI in the closed loop: the perturbation of the nominal attitude controller that AF
(the MCTS planner over EI, planner.h) or AB (a random admissible perturbation) adds over the
next frame.

When a method acts. By default (``active.probe = "always"``) it probes from the FDI's start,
as the paper's planner chooses every frame's control, until a fault is declared and a
hypothesis weight has reached ``active.confidence``: the fault then counts as isolated, what to
do about it is the recovery's business, and pointing comes first again. Should the evidence
turn and the weight fall below the confidence, probing resumes. With ``"declared"`` it probes
only while a fault is declared and not yet isolated so, and a healthy flight is never
disturbed (its declarations, and false alarms, are then PF's).

Both active methods weigh the evidence with the same C++ Diagnoser as PF; they differ from it,
and from each other, only in the torque they apply. The planner sees the Diagnoser's weights
after the step's update and the pipeline's belief at the frame just observed.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cffdi._core import (
    Diagnoser,
    DiagnosisStep,
    MctsPlanner,
    PlannerConfig,
    admissible_perturbations,
)
from cffdi.errors import CffdiError
from cffdi.scenario.active import ActiveConfig
from cffdi.simulation import Simulation

ACTIVE_METHODS = ("active", "random")


def planner_config(
    active: ActiveConfig, max_torque_nm: NDArray[np.float64], seed: int
) -> PlannerConfig:
    """The PlannerConfig of a scenario's active section and the wheels' limit."""
    config = PlannerConfig()
    config.depth = active.depth
    config.simulations = active.simulations
    config.time_budget_ms = active.time_budget_ms
    config.exploration = active.exploration
    config.discount = active.discount
    config.widening = active.widening
    config.tracking_weight = active.tracking_weight
    config.tracking_tolerance = active.tracking_tolerance
    config.hold_frames = active.hold_frames
    config.perturbations = admissible_perturbations(
        np.asarray(max_torque_nm, dtype=np.float64), active.perturbation_levels
    )
    config.seed = seed
    config.validate()
    return config


def probing_rule(
    top_weight: float | NDArray[np.float64],
    declared: bool | NDArray[np.bool_],
    confidence: float,
    when: str,
) -> NDArray[np.bool_]:
    """Whether an active method perturbs after a step (the module's rule), from the step's
    largest fault weight and its declaration; element-wise over arrays of steps."""
    confident = np.logical_and(np.asarray(top_weight) >= confidence, declared)
    return np.logical_and(~confident, np.logical_or(declared, when == "always"))


@dataclass
class Perturbation:
    """What an active method chose at one FDI step."""

    torque: NDArray[np.float64]  # added to the nominal torque over the next frame (N m)
    planning_ms: float  # wall time of the choice (0 when the nominal controller flies alone)
    probing: bool


class ActiveControl:
    """The perturbation of one episode's active method; call :meth:`choose` after each step."""

    def __init__(self, sim: Simulation, method: str, seed: int) -> None:
        if method not in ACTIVE_METHODS:
            raise CffdiError(f"method must be one of {ACTIVE_METHODS}, got {method!r}")
        self.sun = sim.sun_direction
        active = sim.scenario.active
        self.confidence = active.confidence
        self.when = active.probe
        self.config = planner_config(active, sim.dynamics.spacecraft.max_torque_nm, seed)
        self.perturbations = np.asarray(self.config.perturbations)
        self.planner = MctsPlanner(self.config, sim.controller) if method == "active" else None
        self.rng = np.random.default_rng(seed)

    def probing(self, step: DiagnosisStep) -> bool:
        """Whether the method perturbs after this step (see the module's rule)."""
        top = float(np.max(step.weights))
        return bool(probing_rule(top, bool(step.declared), self.confidence, self.when))

    def choose(
        self,
        diagnoser: Diagnoser,
        step: DiagnosisStep,
        estimate: NDArray[np.float64],
        covariance: NDArray[np.float64],
        consecutive_rejections: int = 0,
        clutter_density_per_px2: float = 0.0,
        frames_since_correction: int = 0,
        error_covariance: NDArray[np.float64] | None = None,
    ) -> Perturbation:
        """The perturbation over the next frame, from the belief at the frame just observed."""
        if not self.probing(step):
            return Perturbation(np.zeros(3), 0.0, False)
        t0 = time.perf_counter()
        if self.planner is None:
            torque = self.perturbations[self.rng.integers(len(self.perturbations))].copy()
        else:
            plan = self.planner.plan(
                diagnoser,
                estimate,
                covariance,
                self.sun,
                consecutive_rejections=consecutive_rejections,
                clutter_density_per_px2=clutter_density_per_px2,
                frames_since_correction=frames_since_correction,
                error_covariance=error_covariance,
            )
            torque = np.asarray(plan.perturbation, dtype=np.float64)
        return Perturbation(torque, 1e3 * (time.perf_counter() - t0), True)
