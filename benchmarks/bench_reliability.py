"""Cost of the counterfactual model's inner step for one sampled state: the detectable landmarks
at the state, the two frames of the window (FrameRecords with the landmarks projected at the
previous and the current estimate) and the paper's six reliability tests, normalised.

Measured on the default scenario's map (its ~400 landmarks) at its initial state, twice:
in C++ alone (the loop runs inside one call, _benchmark_reliability, with the GIL released)
and through the bindings (one Python call per stage, as a Python sampler would make them).
Prints the figures (medians over rounds); asserts nothing. The C++ target is 20 µs per state.

    python benchmarks/bench_reliability.py [--repeats N] [--rounds R]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from cffdi._core import (
    FaultScenario,
    FrameRecord,
    PinholeCamera,
    ReliabilityRegistry,
    _benchmark_reliability,
    detectable_landmarks,
)
from cffdi.scenario import load_scenario
from cffdi.simulation import Simulation, build_simulation

REPO = Path(__file__).resolve().parents[1]


def python_step(
    sim: Simulation, registry: ReliabilityRegistry, x_previous: np.ndarray, x: np.ndarray
) -> np.ndarray:
    """The same step as _benchmark_reliability's, one bound call per stage."""
    camera, landmarks = sim.camera, sim.landmark_map
    config = sim.pipeline_config.detection
    ids = detectable_landmarks(landmarks, camera, x, sim.sun_direction, config, FaultScenario())
    points = sim.landmarks.points[ids]
    frames = [
        FrameRecord(
            time_s=t,
            estimate=state,
            pixels=camera.project(PinholeCamera.to_camera_frame(points, state[0:3], state[6:10])),
            landmarks=ids,
        )
        for t, state in ((0.0, x_previous), (0.1, x))
    ]
    return registry.evaluate(frames, landmarks, camera)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=20000, help="steps per round")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--scenario", type=Path, default=REPO / "scenarios" / "default.toml")
    args = parser.parse_args()

    sim = build_simulation(load_scenario(args.scenario))
    registry = ReliabilityRegistry.paper(sim.reliability_config)
    x_previous = np.asarray(sim.initial_state, dtype=np.float64)
    x = x_previous
    for _ in range(sim.steps_per_frame):  # one frame later, coasting
        x = sim.dynamics.step(x, np.zeros(3), sim.dynamics_dt_s)
    config = sim.pipeline_config.detection

    cpp = [
        _benchmark_reliability(
            sim.landmark_map,
            sim.camera,
            x_previous,
            x,
            sim.sun_direction,
            config,
            registry,
            args.repeats,
        )
        for _ in range(args.rounds)
    ]
    python_repeats = max(1, args.repeats // 20)
    python_us = []
    for _ in range(args.rounds):
        t0 = time.perf_counter()
        for _ in range(python_repeats):
            r_python = python_step(sim, registry, x_previous, x)
        python_us.append(1e6 * (time.perf_counter() - t0) / python_repeats)

    def median(key: str) -> float:
        return statistics.median(run[key] for run in cpp)

    r_cpp = cpp[-1]["reliability"]
    print(
        f"scenario {args.scenario.name}: {sim.landmark_map.size} landmarks, "
        f"{cpp[-1]['detected']} detectable at the initial state"
    )
    print(f"C++ alone, per state ({args.repeats} x {args.rounds}):")
    print(f"  detectable_landmarks   {median('detectable_us'):8.2f} us")
    print(f"  two FrameRecords       {median('records_us'):8.2f} us")
    print(f"  registry.evaluate      {median('evaluate_us'):8.2f} us")
    print(f"  total                  {median('total_us'):8.2f} us   (target <= 20 us)")
    bound = statistics.median(python_us)
    print(f"through the bindings, per state ({python_repeats} x {args.rounds}):")
    print(f"  total                  {bound:8.2f} us   ({bound / median('total_us'):.0f} x C++)")
    print(f"r = {np.array2string(r_cpp, precision=4)}")
    print(f"same r both ways: {bool(np.allclose(r_cpp, r_python, rtol=1e-12, atol=1e-12))}")


if __name__ == "__main__":
    main()
