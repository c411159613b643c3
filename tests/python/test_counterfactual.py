"""The counterfactual sampler from Python, and distributions.py on top of it."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from cffdi._core import (
    GATE_REJECTION_PROBABILITY,
    MILD_SEVERITY,
    CounterfactualConfig,
    CounterfactualSampler,
    FaultKind,
    FaultScenario,
    FrameRecord,
    ReliabilityRegistry,
    ReliabilityTest,
    Rng,
    detect_geometric,
    dynamic_scene_torque,
    sample_fault_scenario,
    state_difference,
    state_plus,
)
from cffdi.distributions import FAULT_KINDS, fault_distributions, make_sampler, sample_reliability
from cffdi.errors import CffdiError
from cffdi.simulation import Simulation

ZERO_P = np.zeros((12, 12))
ZERO_U = np.zeros(3)


@pytest.fixture(scope="module")
def sampler(default_simulation: Simulation) -> CounterfactualSampler:
    return make_sampler(default_simulation, 1.0, 30)


def test_config_defaults_and_checks() -> None:
    c = CounterfactualConfig()
    assert (c.samples, c.steps_per_frame, c.dt) == (30, 5, 0.02)
    assert (c.severity_low, c.severity_high, c.estimator) == (MILD_SEVERITY, 1.0, False)
    with pytest.raises(CffdiError, match="samples"):
        CounterfactualConfig(samples=0)
    with pytest.raises(CffdiError, match="dt"):
        CounterfactualConfig(dt=-1.0)
    with pytest.raises(CffdiError, match="severity"):
        CounterfactualConfig(severity_high=2.0)
    with pytest.raises(CffdiError, match="empty"):
        CounterfactualConfig(severity_low=0.9, severity_high=0.5)
    with pytest.raises(CffdiError, match="no fault"):
        CounterfactualConfig(severity_low=0.0, severity_high=0.0)
    with pytest.raises(CffdiError, match="empty"):
        c.severity_low = 1.5
    assert c.severity_low == MILD_SEVERITY  # a refused value changes nothing
    with pytest.raises(CffdiError, match="steps_per_frame"):
        c.steps_per_frame = 0


def test_sample_shapes_and_determinism(
    sampler: CounterfactualSampler, default_simulation: Simulation
) -> None:
    sim = default_simulation
    x = sim.initial_state
    a = sampler.sample(x, ZERO_P, ZERO_U, FaultKind.sensor_damage, sim.sun_direction, Rng(3))
    b = sampler.sample(x, ZERO_P, ZERO_U, FaultKind.sensor_damage, sim.sun_direction, Rng(3))
    assert a.shape == (30, 6)
    assert a.dtype == np.float64
    assert np.isfinite(a).all()
    np.testing.assert_array_equal(a, b)
    draws = sampler.sample_all(x, ZERO_P, ZERO_U, list(FAULT_KINDS), sim.sun_direction, Rng(3))
    assert len(draws) == 4
    assert all(d.shape == (30, 6) for d in draws)
    assert sampler.frame_dt == pytest.approx(sim.steps_per_frame * sim.dynamics_dt_s)
    assert sampler.config.samples == 30


def test_faults_move_their_tests(default_simulation: Simulation) -> None:
    sim = default_simulation
    # 1000 draws: δ1's upper quartiles from 30 draws move by more than the margins below from
    # one seed to the next (r6's fails on a third of the seeds), so the claims are about the
    # model only with many draws.
    sampler = make_sampler(sim, 1.0, 1000)
    draws = sampler.sample_all(
        sim.initial_state, ZERO_P, ZERO_U, list(FAULT_KINDS), sim.sun_direction, Rng(8)
    )
    h, d1, d2, d3 = (d.mean(axis=0) for d in draws)
    assert (h < 0.05).all()
    # Half of δ1's draws model a frame whose pose the EKF's gate rejected, so their estimate
    # shows no spin: the motion tests rise in the upper quartile, the feature count in all.
    upper = np.quantile(draws[1], 0.75, axis=0)
    assert upper[2] > h[2] + 0.5 and upper[4] > h[4] + 0.1 and upper[5] > h[5] + 0.3
    assert d1[0] > h[0] + 0.05
    assert d2[1] > h[1] + 0.5
    assert d3[0] > h[0] + 0.05
    assert d3[2] == pytest.approx(h[2], abs=1e-9)


def test_bad_arguments_name_themselves(
    sampler: CounterfactualSampler, default_simulation: Simulation
) -> None:
    sim = default_simulation
    x = sim.initial_state
    sun = sim.sun_direction
    with pytest.raises(CffdiError, match="x_prev_estimate"):
        sampler.sample(x[:12], ZERO_P, ZERO_U, FaultKind.none, sun, Rng(0))
    with pytest.raises(CffdiError, match="covariance"):
        sampler.sample(x, np.zeros((6, 6)), ZERO_U, FaultKind.none, sun, Rng(0))
    with pytest.raises(CffdiError, match="covariance"):
        sampler.sample(x, -np.eye(12), ZERO_U, FaultKind.none, sun, Rng(0))
    with pytest.raises(CffdiError, match="torque"):
        sampler.sample(x, ZERO_P, [np.nan, 0.0, 0.0], FaultKind.none, sun, Rng(0))
    with pytest.raises(CffdiError, match="sun_direction"):
        sampler.sample(x, ZERO_P, ZERO_U, FaultKind.none, [1.0, 0.0], Rng(0))
    with pytest.raises(CffdiError, match="hypotheses"):
        sampler.sample_all(x, ZERO_P, ZERO_U, [], sun, Rng(0))
    with pytest.raises(CffdiError, match="hypotheses"):
        sampler.sample_all(x, ZERO_P, ZERO_U, [FaultKind.none, 2], sun, Rng(0))
    with pytest.raises(CffdiError, match="window"):
        CounterfactualSampler(
            sim.landmark_map,
            sim.camera,
            sim.dynamics,
            sim.pipeline_config,
            ReliabilityRegistry(3),
            sim.healthy_window,
        )


class _Constant(ReliabilityTest):
    def name(self) -> str:
        return "constant"

    def statistic(self, window: object, context: object) -> float:
        return 1.0


def test_python_test_in_the_registry_runs_with_the_gil_released(
    default_simulation: Simulation,
) -> None:
    sim = default_simulation
    registry = ReliabilityRegistry.paper(sim.reliability_config)
    registry.add(_Constant(), 2.0)
    s = CounterfactualSampler(
        sim.landmark_map,
        sim.camera,
        sim.dynamics,
        sim.pipeline_config,
        registry,
        sim.healthy_window,
        CounterfactualConfig(samples=4),
    )
    out: list[np.ndarray] = []
    t = threading.Thread(
        target=lambda: out.append(
            s.sample(sim.initial_state, ZERO_P, ZERO_U, FaultKind.none, sim.sun_direction, Rng(1))
        )
    )
    t.start()
    t.join()
    assert out[0].shape == (4, 7)
    np.testing.assert_allclose(out[0][:, 6], np.tanh(0.5))


def _old_python_loop(
    sim: Simulation, kind: FaultKind, severity: float, samples: int, seed: int
) -> np.ndarray:
    """The numpy-orchestrated loop distributions.py used before the C++ sampler, with the δ1
    model of counterfactual.h: the spin built up to a fraction h ~ U(0, 1) of ω_s at k-1 and
    driven towards ω_s over the frame, the estimates a fraction g of the way from the
    fault-free prediction to the spinning truth (g = 0 for a frame the EKF's gate rejected,
    else U(0, 1))."""
    rng = Rng(seed)
    built, lags, gate = np.random.default_rng(seed).uniform(0.0, 1.0, (3, samples))
    lags[gate < GATE_REJECTION_PROBABILITY] = 0.0
    registry = sim.make_pipeline().registry
    inertia = sim.dynamics.spacecraft.inertia_kg_m2
    no_noise = np.zeros(12)

    def propagate(x: np.ndarray, fault: FaultScenario | None) -> np.ndarray:
        for _ in range(sim.steps_per_frame):
            tau = (
                np.zeros(3)
                if fault is None
                else dynamic_scene_torque(fault, x[10:13], ZERO_U, inertia)
            )
            x = sim.dynamics.step(x, ZERO_U, sim.dynamics_dt_s, no_noise, tau)
        return x

    out = np.empty((samples, registry.size))
    healthy = (np.array(sim.initial_state), propagate(np.array(sim.initial_state), None))
    for i in range(samples):
        fault = sample_fault_scenario(kind, severity, sim.camera, sim.healthy_window, rng)
        truth, seen = healthy, healthy
        if kind == FaultKind.dynamic_scene:
            x0 = healthy[0].copy()
            x0[12] += built[i] * fault.spin_rate_rad_s
            drive = FaultScenario()
            drive.kind, drive.severity = kind, fault.severity
            drive.spin_rate_rad_s = healthy[0][12] + fault.spin_rate_rad_s
            truth = (x0, propagate(x0, drive))
            seen = tuple(
                state_plus(h, lags[i] * state_difference(x, h))
                for x, h in zip(truth, healthy, strict=True)
            )
        frames = []
        for t, x, e in zip((0.0, 0.1), truth, seen, strict=True):
            det = detect_geometric(
                sim.landmark_map,
                sim.camera,
                x,
                sim.sun_direction,
                sim.pipeline_config.detection,
                fault,
                rng,
            )
            frames.append(
                FrameRecord(time_s=t, estimate=e, pixels=det.pixels, landmarks=det.truth_landmark)
            )
        out[i] = registry.evaluate(frames, sim.landmark_map, sim.camera)
    return out


@pytest.mark.parametrize("kind", FAULT_KINDS)
def test_distributions_use_the_sampler_with_the_old_shape(
    default_simulation: Simulation, kind: FaultKind
) -> None:
    sim = default_simulation
    new = sample_reliability(sim, sim.initial_state, kind, MILD_SEVERITY, 40, 4)
    old = _old_python_loop(sim, kind, MILD_SEVERITY, 40, 4)
    assert new.shape == old.shape == (40, 6)
    # The same model, other random numbers: the means agree to a few standard errors, and the
    # tests that depend on the state alone agree exactly for the faults without a spin.
    se = np.sqrt((new.var(axis=0) + old.var(axis=0)) / 40.0)
    assert (np.abs(new.mean(axis=0) - old.mean(axis=0)) <= 5.0 * se + 0.02).all()
    if kind != FaultKind.dynamic_scene:
        np.testing.assert_allclose(new[:, [2, 5]], old[:, [2, 5]], atol=1e-12)


def test_fault_distributions_keys(default_simulation: Simulation) -> None:
    sim = default_simulation
    d = fault_distributions(sim, sim.initial_state, 1.0, 5, 0)
    assert list(d) == ["none", "dynamic_scene", "sensor_damage", "visually_deprived"]
    assert all(v.shape == (5, 6) for v in d.values())
