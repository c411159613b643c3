"""The counterfactual model of counterfactual.h written out in Python from the bound pieces:
the one reference the tests and benchmarks/bench_counterfactual.py check the C++ sampler
against, and time it against. Slow (about ten times the sampler) and not used by the
diagnosis."""

from __future__ import annotations

import copy
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from cffdi._core import (
    MIN_INLIER_FRACTION,
    SEVERE_SPIN_RATE,
    SLOWEST_SPIN_FRACTION,
    SPIN_LEARNED_PROBABILITY,
    SPIN_TIME_CONSTANT,
    UNCORRECTED_DRAWS,
    AssociationConfig,
    Detections,
    Ekf,
    FaultKind,
    FaultScenario,
    FrameRecord,
    PoseEstimate,
    PoseStatus,
    ReliabilityRegistry,
    Rng,
    UpdateStatus,
    associate,
    correct_with_pose,
    detect_geometric,
    dynamic_scene_torque,
    make_state,
    pose_covariance,
    pose_information,
    quat_exp,
    quat_multiply,
    quat_normalize,
    quat_to_dcm,
    sample_fault_scenario,
    state_plus,
)
from cffdi.simulation import Simulation

Array = NDArray[np.float64]


def sample_all_in_python(
    sim: Simulation,
    registry: ReliabilityRegistry,
    x: Array,
    covariance: Array,
    torque: Array,
    kinds: Sequence[FaultKind],
    samples: int,
    severity_prior: tuple[float, float],
    rng: Rng,
    np_rng: np.random.Generator,
    consecutive_rejections: int = 0,
    frames_since_correction: int = 0,
    error_covariance: Array | None = None,
) -> tuple[list[Array], list[NDArray[np.int_]]]:
    """counterfactual.h's model from the bound pieces: N belief draws shared by the hypotheses,
    the filter's prediction once, the mesh's answers once at the mean positions; per draw a
    stratified severity from the prior, a fault scenario, under δ1 the learned or building spin
    and the drift since the filter's last correction, two detections, their association through
    the filter's states, the EKF's update with a Cramér-Rao pose and the tests. Without association
    clutter, which the geometric benchmark flight does not have. Returns r and the gate's
    verdicts per hypothesis.
    """
    config = sim.pipeline_config
    dt, steps = sim.dynamics_dt_s, sim.steps_per_frame
    lmap, camera, sun = sim.landmark_map, sim.camera, sim.sun_direction
    mean = np.array(x, dtype=np.float64)
    mean[6:10] = quat_normalize(mean[6:10])
    sym = 0.5 * (covariance + covariance.T)
    # The draws spread by the estimate's error, the filter's gains and gate by its own P.
    root = _covariance_root(
        sym if error_covariance is None else 0.5 * (error_covariance + error_covariance.T)
    )
    ekf = Ekf(sim.dynamics, config.ekf)
    # The filter refuses a semi-definite P; the floor is far below any real uncertainty.
    ekf.initialize(mean, sym if _is_positive_definite(sym) else sym + 1e-12 * np.eye(12))
    for _ in range(steps):
        ekf.predict(torque, dt)
    prior, prior_p = np.array(ekf.state), np.array(ekf.covariance)

    beliefs = [state_plus(mean, root @ np_rng.standard_normal(12)) for _ in range(samples)]
    healthy_next = [_propagate(sim, b, torque, None) for b in beliefs]
    points, normals = np.asarray(lmap.points), np.asarray(lmap.normals)
    # δ1 turns the camera, not its path: these positions hold under every hypothesis.
    next_position = np.mean([s[0:3] for s in healthy_next], axis=0)
    seen = [
        sim.ray_caster.landmark_visibility(points, normals, p, sun)
        for p in (mean[0:3], next_position)
    ]
    low, high = severity_prior
    restart = consecutive_rejections + 1 >= config.recovery.max_rejections
    t1 = dt * steps
    uncorrected_without_pose = frames_since_correction > 0 and consecutive_rejections == 0
    out, verdicts = [], []
    for kind in kinds:
        r = np.empty((samples, registry.size))
        v = np.empty(samples, dtype=np.int_)
        for i in range(samples):
            # Stratified over the draws: draw i in the i-th of N slices of the prior.
            severity = (
                0.0
                if kind == FaultKind.none
                else low + (high - low) * (i + np_rng.uniform()) / samples
            )
            fault = sample_fault_scenario(kind, severity, camera, sim.healthy_window, rng)
            truth = (beliefs[i], healthy_next[i])
            probe: Detections | None = None  # frame k-1's detections, when already drawn
            if fault.kind == FaultKind.dynamic_scene and fault.severity > 0.0:
                spun = beliefs[i].copy()
                believed = spun[12]
                drive = copy.copy(fault)
                # The spins the fault can drive over the whole severity prior; a believed rate
                # beyond the slowest turns the way the spin does.
                slowest = SLOWEST_SPIN_FRACTION * low * SEVERE_SPIN_RATE
                if abs(believed) >= slowest:
                    drive.spin_rate_rad_s = float(np.copysign(drive.spin_rate_rad_s, believed))
                drivable = slowest <= abs(believed) <= high * SEVERE_SPIN_RATE
                learned = drivable and np_rng.uniform() < SPIN_LEARNED_PROBABILITY
                if learned and frames_since_correction > 0:
                    # A learned spin keeps the truth on the estimate: k-1 uncorrected
                    # contradicts k-1 detections that support a pose.
                    probe = detect_geometric(
                        lmap, camera, spun, sun, config.detection, fault, rng, seen[0]
                    )
                    learned = not _associate(sim, probe, mean)[1]
                    if not learned:
                        probe = None
                if learned:
                    drive.spin_rate_rad_s = believed
                else:
                    # From the last correction on, the disturbance drives the rate to the spin; a
                    # draw whose k-1 detections support a pose contradicts frames since without
                    # one (a rejection among them may have been its drifted pose's) and is drawn
                    # again.
                    spin = drive.spin_rate_rad_s
                    for _ in range(UNCORRECTED_DRAWS if uncorrected_without_pose else 1):
                        spun = _building_spin(
                            beliefs[i],
                            spin,
                            np_rng.uniform(),
                            t1 * frames_since_correction,
                            abs(believed) >= slowest,
                        )
                        if frames_since_correction == 0:
                            break
                        probe = detect_geometric(
                            lmap, camera, spun, sun, config.detection, fault, rng, seen[0]
                        )
                        if not _associate(sim, probe, mean)[1]:
                            break
                truth = (spun, _propagate(sim, spun, torque, drive))
            dets = [
                detect_geometric(lmap, camera, s, sun, config.detection, fault, rng, vis)
                if s is not truth[0] or probe is None
                else probe
                for s, vis in zip(truth, seen, strict=True)
            ]
            associated = [
                _associate(sim, d, predicted)
                for d, predicted in zip(dets, (mean, prior), strict=True)
            ]
            estimate, verdict = prior, UpdateStatus.skipped
            correct = [
                t if t >= 0 and t == a else -1
                for t, a in zip(dets[1].truth_landmark, associated[1][0], strict=True)
            ]
            pose = (
                _pnp_pose(sim, truth[1], correct, points, fault, np_rng)
                if associated[1][1]
                else None
            )
            if pose is not None:
                update = correct_with_pose(prior, prior_p, pose, config.ekf.gate_chi2)
                estimate, verdict = np.asarray(update.state), update.status
                if verdict == UpdateStatus.rejected and restart:
                    estimate = make_state(pose.position, prior[3:6], pose.attitude, prior[10:13])
            v[i] = int(verdict)
            frames = [
                FrameRecord(time_s=t, estimate=e, pixels=d.pixels, landmarks=a[0])
                for t, e, d, a in zip((0.0, t1), (mean, estimate), dets, associated, strict=True)
            ]
            r[i] = registry.evaluate(frames, lmap, camera)
        out.append(r)
        verdicts.append(v)
    return out, verdicts


def _building_spin(
    belief: Array, spin: float, fraction: float, uncorrected_s: float, learned_part: bool
) -> Array:
    """The truth at k-1 of a building spin: its rate `fraction` of the way from the belief's to
    ω_s at the last correction (a belief with a learned part of the spin) or at k-1 (a slower
    one, whose onset it leaves anywhere), turned about z_C by the rate it lagged since that
    correction."""
    spun = belief.copy()
    believed = spun[12]
    start = believed + fraction * (spin - believed)
    tau = SPIN_TIME_CONSTANT
    if learned_part:
        decay = np.exp(-uncorrected_s / tau)
        spun[12] = spin + (start - spin) * decay
        drift = (spin - believed) * uncorrected_s + (start - spin) * tau * (1.0 - decay)
    else:
        spun[12] = start
        since_onset = -tau * np.log1p(-fraction)
        corrected_until = max(0.0, since_onset - uncorrected_s)
        drift = (spin - believed) * (
            (since_onset - corrected_until)
            - tau * (np.exp(-corrected_until / tau) - np.exp(-since_onset / tau))
        )
    spun[6:10] = quat_multiply(quat_normalize(spun[6:10]), quat_exp([0.0, 0.0, drift]))
    return spun


def _associate(sim: Simulation, detections: Detections, predicted: Array) -> tuple[Array, bool]:
    """The pipeline's association through the predicted state: the normal gate, or the recovery
    gate when the normal one leaves PnP without a supported pose; and whether it is supported."""
    config = sim.pipeline_config
    truth = np.asarray(detections.truth_landmark)

    def supported(associated: Array) -> bool:
        matched = associated >= 0
        correct = int(np.count_nonzero(matched & (associated == truth)))
        share = MIN_INLIER_FRACTION * np.count_nonzero(matched)
        return correct >= config.pnp.min_inliers and correct >= share

    def at(gate_px: float) -> Array:
        return np.asarray(
            associate(
                detections.pixels,
                sim.landmark_map,
                sim.camera,
                predicted,
                config.detection,
                AssociationConfig(gate_px),
            )
        )

    normal = at(config.association.gate_px)
    if supported(normal):
        return normal, True
    wide = at(config.recovery.gate_px)
    if supported(wide):
        return wide, True
    return normal, False


def _pnp_pose(
    sim: Simulation,
    state: Array,
    detected: Sequence[int],
    points: Array,
    fault: FaultScenario,
    np_rng: np.random.Generator,
) -> PoseEstimate | None:
    """The pose PnP would return from the detected landmarks: the true pose with the Cramér-Rao
    error at the detector's noise through the fault's window, or None where PnP fails."""
    pnp = sim.pipeline_config.pnp
    ids = [j for j in detected if j >= 0]
    if len(ids) < pnp.min_inliers:
        return None
    attitude = quat_normalize(state[6:10])
    dcm = quat_to_dcm(attitude)
    camera_points = (points[ids] - state[0:3]) @ dcm.T
    info = pose_information(camera_points, dcm, sim.camera, pnp.pixel_sigma_px)
    cov = pose_covariance(info, camera_points)
    if cov is None or not _is_positive_definite(cov):
        return None
    window = fault.window
    noise = sim.pipeline_config.detection.localisation_noise_px(window.low, window.high)
    ratio = noise / pnp.pixel_sigma_px
    e = ratio * np.linalg.cholesky(cov) @ np_rng.standard_normal(6)
    return PoseEstimate(
        PoseStatus.ok, state[0:3] + e[:3], quat_multiply(attitude, quat_exp(e[3:])), cov
    )


def _propagate(sim: Simulation, x: Array, torque: Array, spin: FaultScenario | None) -> Array:
    dt = sim.dynamics_dt_s
    if spin is None:
        for _ in range(sim.steps_per_frame):
            x = sim.dynamics.step(x, torque, dt)
        return x
    # The disturbance cancels what the wheels actually deliver, saturated.
    u = sim.dynamics.saturate(torque)
    inertia = sim.dynamics.spacecraft.inertia_kg_m2
    for _ in range(sim.steps_per_frame):
        tau = dynamic_scene_torque(spin, x[10:13], u, inertia)
        x = sim.dynamics.step(x, u, dt, np.zeros(12), tau)
    return x


def _is_positive_definite(p: Array) -> bool:
    try:
        np.linalg.cholesky(p)
    except np.linalg.LinAlgError:
        return False
    return True


def _covariance_root(p: Array) -> Array:
    """L with L L^T = P: Cholesky, or the eigen-decomposition for a semi-definite P."""
    if _is_positive_definite(p):
        return np.linalg.cholesky(p)
    w, v = np.linalg.eigh(p)
    return v * np.sqrt(np.clip(w, 0.0, None))
