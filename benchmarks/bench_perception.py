"""Per-frame cost of the perception pipeline at the default resolution, image mode: corner
detection, then association, PnP RANSAC, Ceres refinement, EKF update and the reliability
tests. Frames are rendered first (the renderer is the world, not the pipeline), then the
pipeline runs on them as the closed loop would. Prints medians; asserts nothing.

    python benchmarks/bench_perception.py [--frames N]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import cffdi
from cffdi.scenario import load_scenario
from cffdi.simulation import build_simulation
from cffdi.world.sensing import camera_image


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=40)
    args = parser.parse_args()
    sim = build_simulation(
        load_scenario("scenarios/default.toml").with_overrides({"mode": "image"})
    )
    rng = cffdi.Rng(0)
    healthy = cffdi.sample_fault_scenario(
        cffdi.FaultKind.none, 0.0, sim.camera, sim.healthy_window, rng
    )
    x = sim.initial_state.copy()
    states, images = [], []
    for _ in range(args.frames):
        states.append(x.copy())
        images.append(camera_image(sim, x, healthy, rng))
        for _ in range(sim.steps_per_frame):
            x = sim.dynamics.step(x, sim.controller.torque(x), sim.dynamics_dt_s)

    detect, frame = [], []
    pipeline = sim.make_pipeline()
    pipeline.initialize(states[0], np.eye(12) * 1e-6)
    config = sim.pipeline_config.image
    for image in images:
        t0 = time.perf_counter()
        cffdi.detect_corners(image, config)
        t1 = time.perf_counter()
        pipeline.process_image(image, 0.0)
        t2 = time.perf_counter()
        for _ in range(sim.steps_per_frame):
            pipeline.predict(np.zeros(3), sim.dynamics_dt_s)
        detect.append(1e3 * (t1 - t0))
        frame.append(1e3 * (t2 - t1))
    w, h = sim.camera.width, sim.camera.height
    print(f"cores: {os.cpu_count()}  frames: {args.frames}  image: {w} x {h}")
    print(f"corner detection alone          {np.median(detect):7.2f} ms (median)")
    print(
        f"whole frame (detect ... tests)  {np.median(frame):7.2f} ms (median), "
        f"95th percentile {np.percentile(frame, 95):.2f} ms, target 15 ms"
    )
    print(f"back-end share (frame - detect) {np.median(frame) - np.median(detect):7.2f} ms")


if __name__ == "__main__":
    main()
