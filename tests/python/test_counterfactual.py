"""The counterfactual sampler from Python, and distributions.py on top of it."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from cffdi._core import (
    MILD_SEVERITY,
    CounterfactualConfig,
    CounterfactualSampler,
    Ekf,
    FaultKind,
    ReliabilityRegistry,
    ReliabilityTest,
    Rng,
    UpdateStatus,
)
from cffdi.distributions import fault_distributions, sample_reliability
from cffdi.errors import CffdiError
from cffdi.reference_model import sample_all_in_python
from cffdi.sampler import FAULT_KINDS, make_sampler
from cffdi.scenario import Scenario, with_overrides
from cffdi.simulation import Simulation, build_simulation

ZERO_P = np.zeros((12, 12))
ZERO_U = np.zeros(3)


@pytest.fixture(scope="module")
def sampler(default_simulation: Simulation) -> CounterfactualSampler:
    return make_sampler(default_simulation, 1.0, 30)


def test_config_defaults_and_checks() -> None:
    c = CounterfactualConfig()
    assert (c.samples, c.steps_per_frame, c.dt) == (30, 5, 0.02)
    assert (c.severity_low, c.severity_high) == (MILD_SEVERITY, 1.0)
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
    # 1000 draws, so that the shares and quartiles below are the model's, not the Monte Carlo
    # noise's.
    sampler = make_sampler(sim, 1.0, 1000)
    draws = sampler.sample_all(
        sim.initial_state, ZERO_P, ZERO_U, list(FAULT_KINDS), sim.sun_direction, Rng(8)
    )
    h, d1, d2, d3 = (d.mean(axis=0) for d in draws)
    assert (h < 0.05).all()
    # At a point belief the filter expects no spin: its gate rejects δ1's poses (the estimate
    # stays the prediction and the motion tests healthy) and accepts δ0's; at the pipeline's
    # second rejection in a row it restarts at the pose, and the inter-frame test shows the
    # spin. The blur takes δ1's features either way.
    verdicts = sampler.last_update_statuses
    assert np.mean(np.asarray(verdicts[0]) == int(UpdateStatus.accepted)) > 0.95
    assert np.mean(np.asarray(verdicts[1]) == int(UpdateStatus.rejected)) > 0.8
    assert abs(d1[5] - h[5]) < 0.05
    restarted = sampler.sample_all(
        sim.initial_state,
        ZERO_P,
        ZERO_U,
        list(FAULT_KINDS),
        sim.sun_direction,
        Rng(8),
        consecutive_rejections=sim.pipeline_config.recovery.max_rejections - 1,
    )
    assert np.quantile(restarted[1], 0.75, axis=0)[5] > h[5] + 0.3
    assert d1[0] > h[0] + 0.05
    assert d2[1] > h[1] + 0.5
    # δ3: fewer features, the motion tests left healthy (the estimate moves only with the
    # pose's noise from fewer landmarks).
    assert d3[0] > h[0] + 0.05
    assert d3[2] == pytest.approx(h[2], abs=0.01)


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


def test_given_severities_are_the_draws_and_bad_ones_are_named(
    default_simulation: Simulation,
) -> None:
    sim = default_simulation
    sampler = make_sampler(sim, (0.35, 1.0), 30)
    x, sun = sim.initial_state, sim.sun_direction
    kinds = list(FAULT_KINDS)
    severe = np.ones(30)
    given = [np.empty(0), np.empty(0), np.empty(0), severe]
    sampler.sample_all(x, ZERO_P, ZERO_U, kinds, sun, Rng(4), severities=given)
    taken = sampler.last_severities
    np.testing.assert_array_equal(taken[3], severe)
    np.testing.assert_array_equal(taken[0], np.zeros(30))
    # The others take the prior's stratified severities, one per slice of [0.35, 1].
    slices = np.floor((np.asarray(taken[1]) - 0.35) / (0.65 / 30)).astype(int)
    np.testing.assert_array_equal(np.clip(slices, 0, 29), np.arange(30))
    for bad, message in [
        ([severe] * 3, "severities"),
        ([np.empty(0)] * 3 + [severe[:5]], "severities\\[3\\]"),
        ([np.empty(0)] * 3 + [2.0 * severe], "severities\\[3\\]"),
        ([severe] + [np.empty(0)] * 3, "severities\\[0\\]"),
        ("severe", "severities"),
    ]:
        with pytest.raises(CffdiError, match=message):
            sampler.sample_all(x, ZERO_P, ZERO_U, kinds, sun, Rng(4), severities=bad)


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


@pytest.mark.parametrize("kind", FAULT_KINDS)
def test_distributions_follow_the_model_written_in_python(
    default_simulation: Simulation, kind: FaultKind
) -> None:
    sim = default_simulation
    new = sample_reliability(sim, sim.initial_state, kind, MILD_SEVERITY, 60, 4)
    # cffdi.reference_model at a point belief without torque and a prior of one severity.
    draws, _ = sample_all_in_python(
        sim,
        sim.make_pipeline().registry,
        sim.initial_state,
        np.zeros((12, 12)),
        ZERO_U,
        [kind],
        60,
        (MILD_SEVERITY, MILD_SEVERITY),
        Rng(4),
        np.random.default_rng(4),
    )
    reference = draws[0]
    assert new.shape == reference.shape == (60, 6)
    # The same model, other random numbers: the means agree to a few standard errors.
    se = np.sqrt((new.var(axis=0) + reference.var(axis=0)) / 60.0)
    assert (np.abs(new.mean(axis=0) - reference.mean(axis=0)) <= 5.0 * se + 0.01).all()


def test_fault_distributions_keys(default_simulation: Simulation) -> None:
    sim = default_simulation
    d = fault_distributions(sim, sim.initial_state, 1.0, 5, 0)
    assert list(d) == ["none", "dynamic_scene", "sensor_damage", "visually_deprived"]
    assert all(v.shape == (5, 6) for v in d.values())


def test_predict_belief_is_the_filters_prediction_frame_by_frame(
    sampler: CounterfactualSampler, default_simulation: Simulation
) -> None:
    sim = default_simulation
    p0 = np.diag(np.repeat([0.25, 1e-3, 3e-4, 1.3e-3], 3) ** 2)
    torques = np.array([[0.01, 0.0, 0.0], [0.0, 0.0, -0.005], [0.0, 0.0, 0.0]])
    x, p = sampler.predict_belief(sim.initial_state, p0, torques)
    ekf = Ekf(sim.dynamics, sim.pipeline_config.ekf)
    ekf.initialize(sim.initial_state, p0)
    for u in torques:
        for _ in range(sim.steps_per_frame):
            ekf.predict(u, sim.dynamics_dt_s)
    np.testing.assert_allclose(x, ekf.state, rtol=0, atol=1e-12)
    np.testing.assert_allclose(p, ekf.covariance, rtol=1e-12, atol=1e-18)
    # No torque, no frame: the belief itself.
    x0, p_0 = sampler.predict_belief(sim.initial_state, p0, np.zeros((0, 3)))
    np.testing.assert_allclose(x0, sim.initial_state, atol=1e-15)
    np.testing.assert_allclose(p_0, p0, atol=1e-18)
    with pytest.raises(CffdiError, match="torques"):
        sampler.predict_belief(sim.initial_state, p0, np.zeros((2, 2)))


@pytest.mark.parametrize("believed", [-0.2, 0.0])
def test_the_drift_since_the_last_correction_follows_the_model_written_in_python(
    default_simulation: Simulation, believed: float
) -> None:
    # A filter that has gone six frames without a pose: under δ1 the truth has turned away from
    # its estimate (counterfactual.h), in both writings of the model, from a believed spin and
    # from a belief that never learned one.
    sim = default_simulation
    x = sim.initial_state.copy()
    x[12] = believed
    p = np.diag(np.r_[np.zeros(9), np.full(3, 1e-8)])
    prior = (MILD_SEVERITY, 1.0)
    new = make_sampler(sim, prior, 80).sample(
        x, p, ZERO_U, FaultKind.dynamic_scene, sim.sun_direction, Rng(4), frames_since_correction=6
    )
    draws, _ = sample_all_in_python(
        sim,
        sim.make_pipeline().registry,
        x,
        p,
        ZERO_U,
        [FaultKind.dynamic_scene],
        80,
        prior,
        Rng(4),
        np.random.default_rng(4),
        frames_since_correction=6,
    )
    reference = draws[0]
    se = np.sqrt((new.var(axis=0) + reference.var(axis=0)) / 80.0)
    assert (np.abs(new.mean(axis=0) - reference.mean(axis=0)) <= 5.0 * se + 0.01).all()


def test_after_a_restart_the_truth_spreads_by_the_estimates_error_in_both_writings(
    default_simulation: Simulation,
) -> None:
    # Right after a restart the filter's rate sigma is the reset's 0.3 rad/s, which turns a truth
    # drawn from it by degrees a frame and out of the association's gate; the pipeline's error
    # covariance keeps the rate as certain as it was, and the features stay associated.
    sim = default_simulation
    sigma = sim.pipeline_config.recovery.reset_rate_sigma
    reset = np.diag(np.r_[np.full(9, 1e-10), np.full(3, sigma**2)])
    error = np.diag(np.r_[np.full(9, 1e-10), np.full(3, 1e-8)])
    prior = (MILD_SEVERITY, 1.0)
    n = 80
    sampler = make_sampler(sim, prior, n)
    kind = FaultKind.none
    inflated = sampler.sample(sim.initial_state, reset, ZERO_U, kind, sim.sun_direction, Rng(4))
    honest = sampler.sample(
        sim.initial_state, reset, ZERO_U, kind, sim.sun_direction, Rng(4), error_covariance=error
    )
    assert honest[:, 0].mean() < inflated[:, 0].mean() - 0.2
    draws, _ = sample_all_in_python(
        sim,
        sim.make_pipeline().registry,
        sim.initial_state,
        reset,
        ZERO_U,
        [kind],
        n,
        prior,
        Rng(4),
        np.random.default_rng(4),
        error_covariance=error,
    )
    reference = draws[0]
    se = np.sqrt((honest.var(axis=0) + reference.var(axis=0)) / n)
    assert (np.abs(honest.mean(axis=0) - reference.mean(axis=0)) <= 5.0 * se + 0.01).all()
    with pytest.raises(CffdiError, match="error_covariance"):
        sampler.sample(
            sim.initial_state,
            reset,
            ZERO_U,
            kind,
            sim.sun_direction,
            Rng(4),
            error_covariance=np.zeros((3, 3)),
        )


def test_a_clipping_window_spreads_the_pose_in_both_writings_of_the_model(
    default_scenario: Scenario,
) -> None:
    # Under severe δ3 the window clips about three quarters of the brightness range, and the
    # detector's localisation noise (detection.localisation_noise_px) reaches the PnP pose: at
    # 1 px of clipped noise the pose misses the prediction by several of the pose covariance's
    # sigmas (pnp.pixel_sigma_px is 0.2 px) and the filter's gate rejects it, in C++ and in
    # Python alike.
    clipped = build_simulation(
        with_overrides(default_scenario, {"perception.clipped_noise_px": 1.0})
    )
    plain = build_simulation(default_scenario)
    kind = FaultKind.visually_deprived
    prior = (1.0, 1.0)
    n = 200
    rejected = {}
    for name, sim in (("plain", plain), ("clipped", clipped)):
        sampler = make_sampler(sim, prior, n)
        sampler.sample(sim.initial_state, ZERO_P, ZERO_U, kind, sim.sun_direction, Rng(5))
        verdicts = np.asarray(sampler.last_update_statuses[0])
        rejected[name] = float(np.mean(verdicts == int(UpdateStatus.rejected)))
    assert rejected["plain"] <= 0.05
    assert rejected["clipped"] >= 0.75
    _, verdicts = sample_all_in_python(
        clipped,
        clipped.make_pipeline().registry,
        clipped.initial_state,
        ZERO_P,
        ZERO_U,
        [kind],
        n,
        prior,
        Rng(6),
        np.random.default_rng(6),
    )
    reference = float(np.mean(np.asarray(verdicts[0]) == int(UpdateStatus.rejected)))
    p = 0.5 * (reference + rejected["clipped"])
    assert abs(reference - rejected["clipped"]) <= 5.0 * np.sqrt(2.0 * p * (1.0 - p) / n) + 0.01
