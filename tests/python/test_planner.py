"""The MCTS planner (planner.h) and the Diagnoser's EI scoring from Python: the bound API, its
messages on bad input, the tree, determinism, and a perturbation that tells a mild dynamic
scene apart better than the null one."""

from __future__ import annotations

import pickle
import threading
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from cffdi._core import (
    ControlScore,
    Diagnoser,
    FaultKind,
    MctsPlanner,
    Plan,
    PlannerConfig,
    Rng,
    SpacecraftParams,
    admissible_perturbations,
    state_difference,
)
from cffdi.diagnosis import make_diagnoser
from cffdi.ei_controls import belief_at
from cffdi.episode import FdiStepInput
from cffdi.errors import CffdiError
from cffdi.sampler import diagnosis_sampler
from cffdi.scenario import load_scenario
from cffdi.simulation import Simulation, build_simulation

Array = NDArray[np.float64]
FAST = {"depth": 2, "simulations": 6, "hold_frames": 2}


@pytest.fixture(scope="module")
def step(default_simulation: Simulation) -> FdiStepInput:
    return belief_at(default_simulation, 1.0)


@pytest.fixture()
def diagnoser(default_simulation: Simulation) -> Diagnoser:
    return make_diagnoser(default_simulation)


def _plan(
    sim: Simulation, diagnoser: Diagnoser, step: FdiStepInput, **config: object
) -> tuple[MctsPlanner, Plan]:
    planner = MctsPlanner(PlannerConfig(**config), sim.controller)  # type: ignore[arg-type]
    plan = planner.plan(diagnoser, step.belief, step.covariance, sim.sun_direction)
    return planner, plan


# ---- configuration ---------------------------------------------------------------------------


def test_the_default_perturbations_are_the_papers_set() -> None:
    config = PlannerConfig()
    u = np.asarray(config.perturbations)
    assert u.shape == (9, 3) and u.dtype == np.float64
    limit = np.asarray(SpacecraftParams().max_torque_nm)
    np.testing.assert_array_equal(u, admissible_perturbations(limit, 2))
    np.testing.assert_array_equal(u[0], 0.0)
    assert (u[:, 1] == 0.0).all()  # y is kept for pointing
    assert np.isclose(np.abs(u[:, 0]).max(), limit[0]) and np.isclose(u[:, 0], limit[0] / 2).any()
    assert admissible_perturbations(limit, 1).shape == (5, 3)
    with pytest.raises(CffdiError, match="levels"):
        admissible_perturbations(limit, 0)
    with pytest.raises(CffdiError, match="max_torque_nm"):
        admissible_perturbations(np.zeros(2))


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("depth", 0),
        ("simulations", 0),
        ("time_budget_ms", -1.0),
        ("exploration", -0.5),
        ("discount", 0.0),
        ("discount", 1.2),
        ("widening", 0.0),
        ("widening", 1.5),
        ("tracking_weight", -1.0),
        ("tracking_tolerance", float("nan")),
        ("hold_frames", 0),
    ],
)
def test_bad_config_fields_are_named(field: str, value: object) -> None:
    with pytest.raises(CffdiError, match=field):
        PlannerConfig(**{field: value})  # type: ignore[arg-type]
    config = PlannerConfig()
    before = getattr(config, field)
    with pytest.raises(CffdiError, match=field):
        setattr(config, field, value)
    assert getattr(config, field) == before  # a refused value changes nothing


def test_perturbations_are_checked_for_shape_and_emptiness() -> None:
    with pytest.raises(CffdiError, match="perturbations"):
        PlannerConfig(perturbations=np.zeros((0, 3)))
    with pytest.raises(CffdiError, match="perturbations"):
        PlannerConfig(perturbations=np.zeros((4, 2)))
    with pytest.raises(CffdiError, match="perturbations"):
        PlannerConfig(perturbations=[["a", "b", "c"]])
    config = PlannerConfig(perturbations=[[0.0, 0.0, 0.0], [0.001, 0.0, 0.0]])
    assert np.asarray(config.perturbations).shape == (2, 3)


@pytest.mark.parametrize("seed", [-1, 2**64, 1.5, True, "0"])
def test_bad_seeds_are_named(seed: object) -> None:
    with pytest.raises(CffdiError, match="seed"):
        PlannerConfig(seed=seed)  # type: ignore[arg-type]
    config = PlannerConfig()
    with pytest.raises(CffdiError, match="seed"):
        config.seed = seed  # type: ignore[assignment]
    assert config.seed == 0
    assert PlannerConfig(seed=2**64 - 1).seed == 2**64 - 1


def test_config_pickles_and_reprs() -> None:
    config = PlannerConfig(depth=3, simulations=40, seed=7, tracking_weight=5.0)
    back = pickle.loads(pickle.dumps(config))
    assert (back.depth, back.simulations, back.seed, back.tracking_weight) == (3, 40, 7, 5.0)
    np.testing.assert_array_equal(back.perturbations, config.perturbations)
    assert "depth=3" in repr(config)


# ---- the EI kernel ---------------------------------------------------------------------------


def test_score_control_shapes_and_errors(
    default_simulation: Simulation, diagnoser: Diagnoser, step: FdiStepInput
) -> None:
    sun = default_simulation.sun_direction
    score = diagnoser.score_control(step.belief, step.covariance, np.zeros(3), sun, Rng(1))
    assert isinstance(score, ControlScore)
    fault_ei = np.asarray(score.fault_ei)
    assert fault_ei.shape == (3,) and fault_ei.dtype == np.float64 and (fault_ei > 0).all()
    assert score.ei == pytest.approx(fault_ei.mean())  # uniform weights before a declaration
    # Scoring leaves the weights alone.
    np.testing.assert_array_equal(diagnoser.passive.weights, np.full(3, 1.0 / 3.0))
    again = diagnoser.score_control(
        step.belief, step.covariance, np.zeros(3), sun, Rng(1), weights=[0.0, 1.0, 0.0]
    )
    assert again.ei == pytest.approx(fault_ei[1])
    for kwargs, name in [
        ({"x_estimate": np.zeros(12)}, "x_estimate"),
        ({"covariance": np.eye(11)}, "covariance"),
        ({"torque": np.zeros((3, 1))}, "torque"),
        ({"torque": np.array([0.0, np.nan, 0.0])}, "torque"),
        ({"sun_direction": "sun"}, "sun_direction"),
        ({"weights": [0.5, 0.5]}, "weights"),
        ({"weights": [0.5, 0.5, 0.5]}, "weights"),
    ]:
        args = {
            "x_estimate": step.belief,
            "covariance": step.covariance,
            "torque": np.zeros(3),
            "sun_direction": sun,
            "rng": Rng(0),
        } | kwargs
        with pytest.raises(CffdiError, match=name):
            diagnoser.score_control(**args)  # type: ignore[arg-type]


def test_a_hypothesis_set_without_delta0_is_refused(default_simulation: Simulation) -> None:
    with pytest.raises(CffdiError, match="delta_0"):
        Diagnoser(
            diagnosis_sampler(default_simulation),
            [FaultKind.dynamic_scene, FaultKind.sensor_damage],
        )


# ---- plans -----------------------------------------------------------------------------------


def test_a_plan_and_its_tree(
    default_simulation: Simulation, diagnoser: Diagnoser, step: FdiStepInput
) -> None:
    planner, plan = _plan(default_simulation, diagnoser, step, **FAST)
    assert isinstance(plan, Plan)
    assert plan.simulations == 6 and not plan.timed_out and plan.elapsed_ms > 0.0
    u = np.asarray(planner.config.perturbations)
    np.testing.assert_array_equal(plan.perturbation, u[plan.best])
    controller, dynamics = default_simulation.controller, default_simulation.dynamics
    np.testing.assert_allclose(
        plan.torque, dynamics.saturate(controller.torque(step.belief) + u[plan.best]), atol=1e-15
    )
    tree = planner.tree()
    assert len(tree) == plan.nodes == planner.node_count <= planner.capacity == 7
    root = tree[0]
    assert root.parent == -1 and root.depth == 0 and root.visits == 6
    assert sum(tree[c].visits for c in root.children) == root.visits
    best = max((tree[c] for c in root.children), key=lambda n: n.q)
    assert best.perturbation == plan.best and best.q == plan.value
    for i, node in enumerate(tree[1:], start=1):
        assert tree[node.parent].children.count(i) == 1
        assert node.depth == tree[node.parent].depth + 1
        assert node.evaluated and np.isfinite(node.reward) and node.ei > 0.0
        assert node.reward == pytest.approx(node.ei - planner.config.tracking_weight * node.penalty)
        x = np.asarray(node.estimate)
        deviation = np.linalg.norm(state_difference(x, controller.reference(x)))
        tolerance = planner.config.tracking_tolerance
        assert node.penalty == pytest.approx(max(0.0, deviation - tolerance), abs=1e-12)
        assert np.asarray(node.covariance).shape == (12, 12)
    # Every edge is scored once: a node's edge and its rollout's, except a prior-control child
    # below the root, which takes its parent's rollout.
    prior = int(np.flatnonzero(~u.any(axis=1))[0])
    own = [n for n in tree[1:] if not (n.perturbation == prior and n.parent != 0)]
    depth = planner.config.depth
    assert plan.edges == sum(n.evaluated for n in own) + sum(
        depth - n.depth for n in own if n.expanded
    )
    assert planner.node(0).visits == 6
    with pytest.raises(CffdiError, match="index"):
        planner.node(len(tree))
    assert planner.plans == 1


def test_plans_are_deterministic_from_the_seed(
    default_simulation: Simulation, diagnoser: Diagnoser, step: FdiStepInput
) -> None:
    def tree(seed: int) -> list[tuple[int, int, int, float]]:
        planner, _ = _plan(default_simulation, diagnoser, step, seed=seed, **FAST)
        return [(n.parent, n.perturbation, n.visits, n.q) for n in planner.tree()]

    assert tree(3) == tree(3)
    assert tree(3) != tree(4)
    # The plan counter moves the draws; reset() repeats a new planner's plans.
    planner = MctsPlanner(PlannerConfig(seed=3, **FAST), default_simulation.controller)
    args = (diagnoser, step.belief, step.covariance, default_simulation.sun_direction)
    first = planner.plan(*args).value
    second = planner.plan(*args).value
    planner.reset()
    assert planner.plan(*args).value == first != second


def test_plan_arguments_are_checked(
    default_simulation: Simulation, diagnoser: Diagnoser, step: FdiStepInput
) -> None:
    planner = MctsPlanner(PlannerConfig(**FAST), default_simulation.controller)
    sun = default_simulation.sun_direction
    for args, name in [
        ((step.belief[:12], step.covariance, sun), "x_estimate"),
        ((step.belief, step.covariance[:6], sun), "covariance"),
        ((step.belief, step.covariance.astype(complex), sun), "covariance"),
        ((step.belief, step.covariance, np.zeros(4)), "sun_direction"),
    ]:
        with pytest.raises(CffdiError, match=name):
            planner.plan(diagnoser, *args)
    with pytest.raises(CffdiError, match="weights"):
        planner.plan(diagnoser, step.belief, step.covariance, sun, weights=[1.0])
    with pytest.raises(CffdiError, match="weights"):
        planner.plan(diagnoser, step.belief, step.covariance, sun, weights=[0.7, 0.7, 0.0])
    with pytest.raises(TypeError):
        planner.plan("diagnoser", step.belief, step.covariance, sun)  # type: ignore[arg-type]
    assert planner.node_count == 0 and planner.plans == 0  # nothing was searched


def test_a_wall_clock_budget_stops_the_search(
    default_simulation: Simulation, diagnoser: Diagnoser, step: FdiStepInput
) -> None:
    _, plan = _plan(
        default_simulation, diagnoser, step, depth=3, simulations=10_000, time_budget_ms=30.0
    )
    assert plan.timed_out and 1 <= plan.simulations < 10_000


def test_a_plan_releases_the_gil(
    default_simulation: Simulation, diagnoser: Diagnoser, step: FdiStepInput
) -> None:
    planner = MctsPlanner(PlannerConfig(depth=3, simulations=40), default_simulation.controller)
    args = (diagnoser, step.belief, step.covariance, default_simulation.sun_direction)
    worker = threading.Thread(target=planner.plan, args=args)
    worker.start()
    spins = 0
    while worker.is_alive():
        spins += 1
    worker.join()
    assert planner.plans == 1
    assert spins > 1000  # the main thread ran while the plan did


# ---- behaviour -------------------------------------------------------------------------------


def _held_ei(
    sim: Simulation,
    diagnoser: Diagnoser,
    step: FdiStepInput,
    u: Array,
    hold: int,
    seed: int,
    weights: Array,
) -> float:
    """EI_w of perturbation u held for `hold` frames, as the planner scores an edge."""
    x, p = step.belief, step.covariance
    for _ in range(hold - 1):
        torque = sim.dynamics.saturate(sim.controller.torque(x) + u)
        x, p = diagnoser.sampler.predict_belief(x, p, torque[None, :])
    torque = sim.dynamics.saturate(sim.controller.torque(x) + u)
    return diagnoser.score_control(
        x, p, torque, sim.sun_direction, Rng(seed), step.consecutive_rejections, weights=weights
    ).ei


def test_the_plan_keeps_clear_of_the_perturbations_that_cost_information(
    repo_root: Path, default_simulation: Simulation
) -> None:
    # Mild Case 1, 0.3 s after onset, with δ1 and δ3 equally likely (what a declaration that has
    # not yet isolated leaves). Held five frames and paired over seeds other than the plan's,
    # a torque about x costs about a third of EI_w (-3.5e3 to -4.1e3 nats of 1e4, standard
    # errors 0.5e3 to 0.7e3): it turns the camera under every hypothesis and blurs the features
    # δ1's spin would blur. About z no perturbation differs from the null one by more than about
    # two standard errors. The plan's u* must not lose to the null perturbation by more than
    # three standard errors, and must beat the worst of the set by more than three.
    scenario = load_scenario(repo_root / "scenarios" / "case1_dynamic_scene_mild.toml")
    sim = build_simulation(scenario, shape=default_simulation.shape)
    step = belief_at(sim, scenario.fault.onset_s + 0.3)
    diagnoser = make_diagnoser(sim)
    weights = np.array([0.5, 0.0, 0.5])
    planner = MctsPlanner(PlannerConfig(), sim.controller)
    plan = planner.plan(
        diagnoser,
        step.belief,
        step.covariance,
        sim.sun_direction,
        step.consecutive_rejections,
        weights=weights,
    )
    hold = planner.config.hold_frames
    u = np.asarray(planner.config.perturbations)

    def gains(v: Array) -> Array:
        return np.array(
            [
                _held_ei(sim, diagnoser, step, np.asarray(v), hold, seed, weights)
                - _held_ei(sim, diagnoser, step, np.zeros(3), hold, seed, weights)
                for seed in range(100, 108)
            ]
        )

    def standard_error(g: Array) -> float:
        return float(g.std(ddof=1) / np.sqrt(g.size))

    chosen = gains(plan.perturbation)
    assert chosen.mean() > -3.0 * max(standard_error(chosen), 1e-9), chosen
    worst = min((gains(v) for v in u), key=lambda g: float(g.mean()))
    margin = chosen - worst
    assert margin.mean() > 3.0 * standard_error(margin), (chosen, worst)
