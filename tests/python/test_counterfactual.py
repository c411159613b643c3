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
    FaultScenario,
    FrameRecord,
    PoseEstimate,
    PoseStatus,
    ReliabilityRegistry,
    ReliabilityTest,
    Rng,
    UpdateStatus,
    correct_with_pose,
    detect_geometric,
    dynamic_scene_torque,
    pose_covariance,
    pose_information,
    quat_exp,
    quat_multiply,
    quat_to_dcm,
    sample_fault_scenario,
)
from cffdi.distributions import fault_distributions, sample_reliability
from cffdi.errors import CffdiError
from cffdi.sampler import FAULT_KINDS, make_sampler
from cffdi.simulation import Simulation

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


def _python_model(
    sim: Simulation, kind: FaultKind, severity: float, samples: int, seed: int
) -> np.ndarray:
    """The counterfactual model of counterfactual.h written out in Python from the bound pieces,
    at a point belief without torque: the fault scenario, under δ1 the spin built up a fraction
    h ~ U(0, 1) of the way to ω_s (a healthy belief's rate is no spin the fault drives, so the
    filter cannot have learned it), detections with the mesh's visibility, and the estimate at k
    from the EKF's prediction corrected with a pose of the Cramér-Rao noise of the detected
    landmarks through the filter's gate."""
    rng = Rng(seed)
    normal = np.random.default_rng(seed)
    registry = sim.make_pipeline().registry
    config = sim.pipeline_config
    inertia = sim.dynamics.spacecraft.inertia_kg_m2
    x0 = np.array(sim.initial_state)
    dt, steps = sim.dynamics_dt_s, sim.steps_per_frame

    def propagate(x: np.ndarray, fault: FaultScenario | None) -> np.ndarray:
        for _ in range(steps):
            tau = (
                np.zeros(3)
                if fault is None
                else dynamic_scene_torque(fault, x[10:13], ZERO_U, inertia)
            )
            x = sim.dynamics.step(x, ZERO_U, dt, np.zeros(12), tau)
        return x

    ekf = Ekf(sim.dynamics, config.ekf)
    ekf.initialize(x0, np.eye(12) * 1e-12)
    for _ in range(steps):
        ekf.predict(ZERO_U, dt)
    prior, prior_p = np.array(ekf.state), np.array(ekf.covariance)
    x1 = propagate(x0, None)
    seen = [
        sim.ray_caster.landmark_visibility(
            sim.landmark_map.points, sim.landmark_map.normals, x[0:3], sim.sun_direction
        )
        for x in (x0, x1)
    ]
    out = np.empty((samples, registry.size))
    for i in range(samples):
        fault = sample_fault_scenario(kind, severity, sim.camera, sim.healthy_window, rng)
        truth = (x0, x1)
        if kind == FaultKind.dynamic_scene:
            a = x0.copy()
            a[12] += normal.uniform() * (fault.spin_rate_rad_s - a[12])
            truth = (a, propagate(a, fault))
        dets = [
            detect_geometric(
                sim.landmark_map, sim.camera, x, sim.sun_direction, config.detection, fault, rng, v
            )
            for x, v in zip(truth, seen, strict=True)
        ]
        estimate = prior
        b = truth[1]
        ids = [j for j in dets[1].truth_landmark if j >= 0]
        dcm = quat_to_dcm(b[6:10])
        pc = (np.asarray(sim.landmark_map.points)[ids] - b[0:3]) @ dcm.T
        covariance = None
        if len(ids) >= config.pnp.min_inliers:
            info = pose_information(pc, dcm, sim.camera, config.pnp.pixel_sigma_px)
            covariance = pose_covariance(info, pc)
        if covariance is not None:
            ratio = config.detection.pixel_noise_px / config.pnp.pixel_sigma_px
            e = ratio * np.linalg.cholesky(covariance) @ normal.standard_normal(6)
            pose = PoseEstimate(
                PoseStatus.ok, b[0:3] + e[:3], quat_multiply(b[6:10], quat_exp(e[3:])), covariance
            )
            estimate = correct_with_pose(prior, prior_p, pose, config.ekf.gate_chi2).state
        frames = [
            FrameRecord(time_s=t, estimate=e, pixels=d.pixels, landmarks=d.truth_landmark)
            for t, e, d in zip((0.0, 0.1), (x0, estimate), dets, strict=True)
        ]
        out[i] = registry.evaluate(frames, sim.landmark_map, sim.camera)
    return out


@pytest.mark.parametrize("kind", FAULT_KINDS)
def test_distributions_follow_the_model_written_in_python(
    default_simulation: Simulation, kind: FaultKind
) -> None:
    sim = default_simulation
    new = sample_reliability(sim, sim.initial_state, kind, MILD_SEVERITY, 60, 4)
    reference = _python_model(sim, kind, MILD_SEVERITY, 60, 4)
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
