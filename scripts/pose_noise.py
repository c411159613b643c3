"""How the PnP pose's error reaches the filter, in either truth mode: per scenario, the lag-1
correlation of the pose's error against the truth, and the mean square of the pose's innovation
against the filter's prediction, both whitened by the pose's own covariance (per degree of
freedom: position, attitude, all six).

    python scripts/pose_noise.py scenarios/fault_free_image.toml scenarios/fault_free.toml \
        [--seeds 4] [--seed-start 0]

The flights are the scenarios' own (method none), from the FDI's start on, and only frames with
a pose count. The persistence is pooled over the six whitened components and the consecutive
frames that both have a pose, about zero (a flight's bias is persistence too). White pixel noise
gives a persistence near 0 and an innovation of 1 plus the prediction's share; a persistent error
that the filter has absorbed gives a persistence near 1 and a smaller innovation.
"""

from __future__ import annotations

import argparse
from itertools import pairwise
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

import cffdi.episode as episode
from cffdi._core import (
    FaultScenario,
    FrameResult,
    PerceptionPipeline,
    PoseStatus,
    Rng,
    quat_conjugate,
    quat_log,
    quat_multiply,
)
from cffdi.scenario import load_scenario
from cffdi.simulation import Simulation, build_simulation

Array = NDArray[np.float64]


def pose_difference(pose_state: Array, result: FrameResult) -> Array:
    """[dp, dtheta] of the frame's pose against a state (body-frame rotation vector)."""
    attitude = quat_multiply(quat_conjugate(pose_state[6:10]), np.asarray(result.pose.attitude))
    return np.r_[np.asarray(result.pose.position) - pose_state[0:3], np.asarray(quat_log(attitude))]


def whitened(difference: Array, covariance: Array) -> Array:
    return np.asarray(np.linalg.solve(np.linalg.cholesky(covariance), difference))


def measure(sim: Simulation, seeds: range) -> tuple[list[list[Array | None]], list[Array]]:
    """Per flight, each frame's whitened pose error (None without a pose), and every frame's
    whitened innovation mean squares (position, attitude, all six)."""
    errors: list[list[Array | None]] = []
    innovations: list[Array] = []
    flight: list[Array | None] = []
    original = episode.perceive

    def observed(
        sim_: Simulation,
        pipeline: PerceptionPipeline,
        x: Array,
        fault: FaultScenario,
        time_s: float,
        rng: Rng,
    ) -> tuple[FrameResult, float]:
        result, ms = original(sim_, pipeline, x, fault, time_s, rng)
        if time_s < sim_.scenario.fdi.start_s or result.pose.status != PoseStatus.ok:
            flight.append(None)
            return result, ms
        covariance = np.asarray(result.pose.covariance)
        flight.append(whitened(pose_difference(x, result), covariance))
        nu = pose_difference(np.asarray(result.prior), result)
        position = whitened(nu[:3], covariance[:3, :3])
        attitude = whitened(nu[3:], covariance[3:, 3:])
        joint = whitened(nu, covariance)
        squares = [position @ position / 3, attitude @ attitude / 3, joint @ joint / 6]
        innovations.append(np.array(squares))
        return result, ms

    episode.perceive = observed
    try:
        for seed in tqdm(seeds, desc=sim.scenario.name, unit="flight", leave=False):
            flight = []
            episode.run_episode(sim, method="none", seed=seed, progress=False)
            errors.append(flight)
    finally:
        episode.perceive = original
    return errors, innovations


def persistence(errors: list[list[Array | None]]) -> tuple[float, int]:
    """The pooled lag-1 correlation of the whitened pose errors, and the pairs it rests on."""
    pairs = [
        (a, b) for flight in errors for a, b in pairwise(flight) if a is not None and b is not None
    ]
    if not pairs:
        return float("nan"), 0
    first, second = (np.stack(side) for side in zip(*pairs, strict=True))
    rho = np.sum(first * second) / np.sqrt(np.sum(first**2) * np.sum(second**2))
    return float(rho), len(pairs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenarios", nargs="+", type=Path)
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--seed-start", type=int, default=0)
    args = parser.parse_args()
    seeds = range(args.seed_start, args.seed_start + args.seeds)
    print("scenario | mode | frames | persistence | innovation per dof: position, attitude, all")
    for path in args.scenarios:
        sim = build_simulation(load_scenario(path))
        errors, innovations = measure(sim, seeds)
        rho, _ = persistence(errors)
        mean = np.mean(innovations, axis=0) if innovations else np.full(3, np.nan)
        print(
            f"{sim.scenario.name} | {sim.scenario.mode} | {len(innovations)} | {rho:.2f} | "
            f"{mean[0]:.2f}, {mean[1]:.2f}, {mean[2]:.2f}"
        )


if __name__ == "__main__":
    main()
