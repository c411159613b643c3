"""Pose estimation on frames of the default scenario: time per frame of estimate_pose (RANSAC +
Ceres) and of the EKF's predict + update, and the pose accuracy of estimate_pose against its peer
estimate_pose_opencv_only (OpenCV's solvePnP alone), with 0, 10 and 30 % gross outliers. Prints
the figures and the ratios; asserts nothing.

Frames: the default body and its 400 landmarks, a nadir view from the Sun-terminator orbit at
1 km at phases spread around the orbit; a landmark is seen when it faces the camera, is lit, is
neither occluded nor in a cast shadow (ray casting on the mesh) and projects onto the image; its
pixel gets 0.5 px of Gaussian noise, and the outliers are uniform pixels over the image.

    python benchmarks/bench_pnp.py [--frames N] [--seed S]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from cffdi._core import (
    Ekf,
    PinholeCamera,
    PoseEstimate,
    estimate_pose,
    estimate_pose_opencv_only,
    quat_angle_between,
    quat_exp,
    quat_multiply,
)
from cffdi.scenario import load_scenario
from cffdi.simulation import Simulation, build_simulation
from cffdi.world.orbit import initial_state, sun_terminator_orbit

Array = NDArray[np.float64]
REPO = Path(__file__).resolve().parents[1]
PIXEL_NOISE_PX = 0.5
OUTLIER_FRACTIONS = (0.0, 0.1, 0.3)


@dataclass(frozen=True)
class Frame:
    """One camera frame: the truth pose and the correspondences (landmark points, pixels)."""

    position: Array
    attitude: Array
    points: Array
    pixels: Array


def visible(sim: Simulation, position: Array, attitude: Array) -> NDArray[np.bool_]:
    """Landmarks the camera at (position, attitude) sees: facing, lit, unoccluded, in view."""
    lm = sim.landmarks
    mesh = sim.ray_caster.landmark_visibility(lm.points, lm.normals, position, sim.sun_direction)
    occluded, shadowed = mesh.occluded, mesh.shadowed
    facing = np.einsum("ij,ij->i", lm.normals, position - lm.points) > 0.0
    lit = lm.normals @ sim.sun_direction > 0.0
    in_view = sim.camera.in_fov(PinholeCamera.to_camera_frame(lm.points, position, attitude))
    return facing & lit & ~occluded & ~shadowed & in_view


def make_frame(
    sim: Simulation, position: Array, attitude: Array, outliers: float, rng: np.random.Generator
) -> Frame:
    seen = visible(sim, position, attitude)
    points = sim.landmarks.points[seen]
    pc = PinholeCamera.to_camera_frame(points, position, attitude)
    pixels = sim.camera.project(pc) + rng.normal(0.0, PIXEL_NOISE_PX, (len(points), 2))
    bad = rng.permutation(len(points))[: round(outliers * len(points))]
    size = np.array([sim.camera.width, sim.camera.height], dtype=np.float64)
    pixels[bad] = rng.uniform(-0.5, size - 0.5, (len(bad), 2))
    return Frame(position, attitude, points, pixels)


def orbit_views(sim: Simulation, count: int, rng: np.random.Generator) -> list[tuple[Array, Array]]:
    """Nadir views at `count` phases around the orbit, each tilted by up to 2 degrees."""
    sc = sim.scenario
    srp = float(np.linalg.norm(sim.dynamics.solar_radiation_acceleration()))
    views = []
    for phase in np.linspace(0.0, 2.0 * np.pi, count, endpoint=False):
        orbit = sun_terminator_orbit(
            sim.dynamics.environment.gm_m3_s2,
            sc.orbit.radius_m,
            sim.sun_direction,
            float(phase),
            retrograde=sc.orbit.retrograde,
            srp_acceleration_m_s2=srp,
        )
        x = initial_state(orbit, sim.controller)
        tilt = quat_exp(rng.uniform(-1.0, 1.0, 3) * np.radians(2.0) / np.sqrt(3.0))
        views.append((x[0:3], quat_multiply(x[6:10], tilt)))
    return views


def errors(est: PoseEstimate, frame: Frame) -> tuple[float, float]:
    if not est.ok:
        return float("nan"), float("nan")
    return (
        float(np.linalg.norm(est.position - frame.position)),
        float(np.degrees(quat_angle_between(est.attitude, frame.attitude))),
    )


def summary(values: list[float]) -> tuple[float, float]:
    """Median and 95th percentile; a failed estimate counts as an infinite error."""
    a = np.nan_to_num(np.asarray(values), nan=np.inf)
    return float(np.median(a)), float(np.percentile(a, 95))


def bench_pose(sim: Simulation, frames: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    views = orbit_views(sim, frames, rng)
    config = sim.pipeline_config.pnp
    print(f"estimate_pose, {frames} frames per row, {PIXEL_NOISE_PX} px noise, config {config}")
    header = (
        f"{'outliers':>8} {'N':>5} {'ms/frame':>9} {'ms (cv)':>8} | {'dp med':>8} {'dp p95':>8}"
        f" {'dq med':>8} {'dq p95':>8} | {'cv dp med':>9} {'cv dp p95':>9} {'cv dq med':>9}"
        f" {'cv dq p95':>9} | {'ratio dp':>8} {'ratio dq':>8} {'ok %':>5}"
    )
    print(header)
    print("  (dp in m, dq in deg; ratio = peer median / ours)")
    for fraction in OUTLIER_FRACTIONS:
        made = [make_frame(sim, p, q, fraction, rng) for p, q in views]
        times, cv_times = [], []
        dp, dq, cdp, cdq = [], [], [], []
        ok = 0
        for f in made:
            t0 = time.perf_counter()
            est = estimate_pose(f.points, f.pixels, sim.camera, config)
            t1 = time.perf_counter()
            peer = estimate_pose_opencv_only(f.points, f.pixels, sim.camera)
            t2 = time.perf_counter()
            times.append(t1 - t0)
            cv_times.append(t2 - t1)
            ok += int(est.ok)
            e, c = errors(est, f), errors(peer, f)
            dp.append(e[0])
            dq.append(e[1])
            cdp.append(c[0])
            cdq.append(c[1])
        n = int(np.median([len(f.points) for f in made]))
        (dpm, dp95), (dqm, dq95) = summary(dp), summary(dq)
        (cdpm, cdp95), (cdqm, cdq95) = summary(cdp), summary(cdq)
        print(
            f"{fraction:>8.0%} {n:>5d} {1e3 * np.median(times):>9.3f}"
            f" {1e3 * np.median(cv_times):>8.3f}"
            f" | {dpm:>8.3f} {dp95:>8.3f} {dqm:>8.4f} {dq95:>8.4f} | {cdpm:>9.3f} {cdp95:>9.3f}"
            f" {cdqm:>9.4f} {cdq95:>9.4f} | {cdpm / dpm:>8.1f} {cdqm / dqm:>8.1f}"
            f" {100.0 * ok / len(made):>5.0f}"
        )


def bench_ekf(sim: Simulation, frames: int, seed: int) -> None:
    """The EKF along the closed-loop truth trajectory of the default scenario's first seconds."""
    rng = np.random.default_rng(seed + 1)
    dt = sim.dynamics_dt_s
    config = sim.pipeline_config
    ekf = Ekf(sim.dynamics, config.ekf)
    x = sim.initial_state.copy()
    p0 = np.diag(np.repeat([5.0, 0.01, 0.01, 0.001], 3) ** 2)
    ekf.initialize(x, p0)
    predict_t, update_t, pose_t, errs = [], [], [], []
    for _ in range(frames):
        t_predict = 0.0
        for _ in range(sim.steps_per_frame):
            u = sim.controller.torque(x)
            x = sim.dynamics.step(x, u, dt)
            t0 = time.perf_counter()
            ekf.predict(u, dt)
            t_predict += time.perf_counter() - t0
        f = make_frame(sim, x[0:3], x[6:10], 0.1, rng)
        t0 = time.perf_counter()
        est = estimate_pose(f.points, f.pixels, sim.camera, config.pnp, ekf.state)
        t1 = time.perf_counter()
        ekf.update_pose(est)
        t2 = time.perf_counter()
        predict_t.append(t_predict)
        pose_t.append(t1 - t0)
        update_t.append(t2 - t1)
        errs.append(float(np.linalg.norm(ekf.state[0:3] - x[0:3])))
    per_frame = np.asarray(predict_t) + np.asarray(update_t)
    print(
        f"\nEKF over {frames} frames ({sim.steps_per_frame} predicts of {dt} s + 1 update each,"
        f" 10 % outliers):"
    )
    print(
        f"  predict x{sim.steps_per_frame} + update:"
        f" median {1e3 * np.median(per_frame):.3f} ms/frame"
        f" (predict {1e6 * np.median(predict_t) / sim.steps_per_frame:.1f} us/call,"
        f" update {1e6 * np.median(update_t):.1f} us/call, through the bindings)"
    )
    print(
        f"  estimate_pose with the EKF prior: median {1e3 * np.median(pose_t):.3f} ms/frame;"
        f" whole back-end {1e3 * np.median(per_frame + np.asarray(pose_t)):.3f} ms/frame"
    )
    late = np.asarray(errs[len(errs) // 2 :])
    print(
        f"  EKF position error over the second half: median {np.median(late):.3f} m,"
        f" p95 {np.percentile(late, 95):.3f} m"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=200, help="frames per outlier fraction")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    sim = build_simulation(load_scenario(REPO / "scenarios" / "default.toml"))
    print(f"default scenario: {len(sim.landmarks)} landmarks, camera {sim.camera}")
    bench_pose(sim, args.frames, args.seed)
    bench_ekf(sim, args.frames, args.seed)


if __name__ == "__main__":
    main()
