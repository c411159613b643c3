"""The scenario's active section: the MCTS planner of active FDI (planner.h documents the search
and the reward) and the rule of when an active method perturbs (cffdi.active)."""

from __future__ import annotations

from typing import Literal

from cffdi.scenario.core_defaults import PLANNER
from cffdi.scenario.schema import config_section, setting


@config_section
class ActiveConfig:
    """Active FDI (methods active and random): the perturbations of the nominal attitude
    controller, when they act, and the planner's budget and reward."""

    confidence: float = setting(
        0.99,
        "An active method perturbs while no declared fault has a hypothesis weight that has"
        " reached this; the nominal controller flies alone once one has (and, with"
        ' probe = "declared", before any declaration).',
        gt=0.0,
        le=1.0,
    )
    probe: Literal["declared", "always"] = setting(
        "always",
        "When an active method perturbs (until a declared fault's weight reaches the"
        " confidence): from the FDI's start, as the paper's planner does, or only once a fault"
        " is declared, so that a healthy flight is never disturbed.",
        choices=("declared", "always"),
    )
    perturbation_levels: int = setting(
        2,
        "The admissible perturbations: 0 and ±(l / levels) of the wheels' limit about the"
        " camera's x and z axes, l = 1..levels (y is kept for pointing).",
        ge=1,
        le=16,
        limit="each level adds four controls to every node's widening.",
    )
    depth: int = setting(
        PLANNER.depth,
        "Tree levels k below the root.",
        ge=1,
        le=8,
        limit="a level multiplies a plan's cost by the branching.",
    )
    simulations: int = setting(
        PLANNER.simulations,
        "Simulations per plan (the node pool's size).",
        ge=1,
        le=4096,
        limit="a simulation costs up to a counterfactual step per level, about 1.5 ms each.",
    )
    time_budget_ms: float = setting(
        PLANNER.time_budget_ms,
        "Wall-clock budget per plan, after which no new simulation starts; 0: none (a plan is"
        " then deterministic from the seed).",
        unit="ms",
        ge=0.0,
    )
    exploration: float = setting(
        PLANNER.exploration, "UCB constant c, on Q normalised to [0, 1].", ge=0.0
    )
    discount: float = setting(PLANNER.discount, "Discount γ per tree level.", gt=0.0, le=1.0)
    widening: float = setting(
        PLANNER.widening,
        "Progressive widening α: a node gets a new child while it has fewer than ceil(N^α).",
        gt=0.0,
        le=1.0,
    )
    tracking_weight: float = setting(
        PLANNER.tracking_weight,
        "λ of the reward EI_w - λ max(0, |x ⊖ x_d| - ε), nats per unit of tracking error.",
        ge=0.0,
    )
    tracking_tolerance: float = setting(
        PLANNER.tracking_tolerance,
        "ε, the tracking error (attitude in rad and rate in rad/s, one norm) that costs nothing.",
        ge=0.0,
    )
    hold_frames: int = setting(
        PLANNER.hold_frames,
        "Frames a tree edge holds its perturbation: one frame of the largest torque moves the"
        " EI by less than its noise, a rate built up over frames does not.",
        ge=1,
        le=50,
        limit="a held frame costs one EKF prediction per simulation and level.",
    )
