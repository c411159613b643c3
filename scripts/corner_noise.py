"""The image front-end's localisation noise against the brightness window: per flight, the
offsets of PnP's inlier corners from their landmarks' true projections, grouped by the width of
the window the frame was seen through (the healthy one, or a fault's narrowed one), and the
slope k of sigma = pixel_noise_px + k (1 - width) that `perception.clipped_noise_px` takes.

    python scripts/corner_noise.py scenarios/fault_free_image.toml \
        scenarios/case3_visually_deprived_severe_image.toml --seeds 2 [--seed-start 0] \
        [--mild]

`--mild` also flies each fault scenario at the mild severity. The flights are the scenarios'
own (method none); an inlier further than 1.5 px from its landmark is a wrong association and is
left out.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

import cffdi.episode as episode
from cffdi._core import (
    FaultScenario,
    FrameResult,
    PerceptionPipeline,
    Rng,
    detect_corners,
    quat_to_dcm,
)
from cffdi.errors import CffdiError
from cffdi.scenario import load_scenario, with_overrides
from cffdi.simulation import Simulation, build_simulation
from cffdi.world.sensing import camera_image

WRONG_PX = 1.5


def inlier_offsets(
    sim: Simulation, x: NDArray[np.float64], result: FrameResult, pixels: NDArray[np.float64]
) -> NDArray[np.float64]:
    """The distance of each of the frame's PnP inliers from its landmark's true projection."""
    ids = np.asarray(result.landmarks)
    matched = np.flatnonzero(ids >= 0)
    inliers = matched[np.asarray(result.pose.inliers, dtype=int)]
    if inliers.size == 0:
        return np.empty(0)
    dcm = np.asarray(quat_to_dcm(x[6:10]))
    points = np.asarray(sim.landmark_map.points)[ids[inliers]]
    projected = np.asarray(sim.camera.project((points - x[0:3]) @ dcm.T))
    return np.linalg.norm(pixels[inliers] - projected, axis=1)


def measure(sim: Simulation, seeds: range, offsets: dict[float, list[float]]) -> None:
    """Fly the seeds and add every frame's inlier offsets under its window's width."""

    # The episode's perception step is where the truth and the image meet: observe it there,
    # with the pipeline's own detection, and change nothing of the flight.
    def observed(
        sim_: Simulation,
        pipeline: PerceptionPipeline,
        x: NDArray[np.float64],
        fault: FaultScenario,
        time_s: float,
        rng: Rng,
    ) -> tuple[FrameResult, float]:
        image = camera_image(sim_, x, fault, rng)
        pixels = np.asarray(detect_corners(image, sim_.pipeline_config.image))
        result = pipeline.process(pixels, time_s)
        width = round(fault.window.high - fault.window.low, 3)
        offsets[width].extend(inlier_offsets(sim_, x, result, pixels).tolist())
        return result, 0.0

    original = episode.perceive
    episode.perceive = observed
    try:
        for seed in tqdm(seeds, desc=sim.scenario.name, unit="flight", leave=False):
            episode.run_episode(sim, method="none", seed=seed, progress=False)
    finally:
        episode.perceive = original


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenarios", nargs="+", type=Path)
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--seed-start", type=int, default=0)
    parser.add_argument("--mild", action="store_true", help="also fly the faults at mild severity")
    args = parser.parse_args()
    offsets: dict[float, list[float]] = defaultdict(list)
    seeds = range(args.seed_start, args.seed_start + args.seeds)
    noise = None
    for path in args.scenarios:
        scenario = load_scenario(path)
        if scenario.mode != "image":
            raise CffdiError(f"{path}: corner offsets need an image scenario")
        variants = [scenario]
        if args.mild and scenario.fault.kind != "none":
            variants.append(with_overrides(scenario, {"fault.severity": "mild"}))
        for variant in variants:
            sim = build_simulation(variant)
            noise = sim.pipeline_config.detection.pixel_noise_px
            measure(sim, seeds, offsets)
    if noise is None:
        return
    print("window width | clipped share | inliers | sigma per axis (px)")
    clipped, sigma, count = [], [], []
    for width in sorted(offsets):
        d = np.asarray(offsets[width])
        d = d[d < WRONG_PX]
        if d.size < 20:
            continue
        s = float(np.sqrt(np.mean(d**2) / 2.0))
        print(f"{width:.3f} | {1.0 - width:.3f} | {d.size} | {s:.3f}")
        clipped.append(1.0 - width)
        sigma.append(s)
        count.append(d.size)
    c, s, n = map(np.asarray, (clipped, sigma, count))
    slope = float(np.sum(n * c * (s - noise)) / np.sum(n * c * c))
    print(f"clipped_noise_px (least squares, pixel_noise_px = {noise} px): {slope:.3f}")


if __name__ == "__main__":
    main()
