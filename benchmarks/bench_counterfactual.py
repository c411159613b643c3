"""Cost of the counterfactual model for one control candidate: sample_all over the four
hypotheses δ0..δ3 with 30 draws each, as the planner calls it at every tree node (the target is
1 ms together with the EI), against the same sampling orchestrated from Python with numpy (the
loop distributions.py ran before the C++ sampler: one bound call per fault scenario, RK4 step,
detection and registry evaluation).

Measured on the default scenario at its initial state with the EKF's initial covariance and a
small torque. Prints the figures (medians over rounds); asserts nothing.

    python benchmarks/bench_counterfactual.py [--repeats N] [--rounds R] [--samples S]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from cffdi._core import (
    FaultKind,
    FrameRecord,
    ReliabilityRegistry,
    Rng,
    detect_geometric,
    dynamic_scene_torque,
    sample_fault_scenario,
    state_plus,
)
from cffdi.distributions import FAULT_KINDS, make_sampler
from cffdi.scenario import load_scenario
from cffdi.simulation import Simulation, build_simulation

REPO = Path(__file__).resolve().parents[1]


def python_sample_all(
    sim: Simulation,
    registry: ReliabilityRegistry,
    x: np.ndarray,
    covariance: np.ndarray,
    torque: np.ndarray,
    samples: int,
    rng: Rng,
    np_rng: np.random.Generator,
) -> list[np.ndarray]:
    """The same model in Python: belief draws shared by the hypotheses, then per draw a fault
    scenario, the spin and its disturbance under δ1, RK4 steps, two detections, the tests."""
    root = np.linalg.cholesky(covariance)
    dt, steps = sim.dynamics_dt_s, sim.steps_per_frame
    inertia = sim.dynamics.spacecraft.inertia_kg_m2
    u = sim.dynamics.saturate(torque)
    beliefs = [state_plus(x, root @ np_rng.standard_normal(12)) for _ in range(samples)]
    healthy_next = [_propagate(sim, x0, u) for x0 in beliefs]
    out = []
    for kind in FAULT_KINDS:
        r = np.empty((samples, registry.size))
        for i in range(samples):
            fault = sample_fault_scenario(kind, 1.0, sim.camera, sim.healthy_window, rng)
            x0, x1 = beliefs[i], healthy_next[i]
            if kind == FaultKind.dynamic_scene:
                x0 = x0.copy()
                x0[12] += fault.spin_rate_rad_s
                x1 = x0
                for _ in range(steps):
                    tau = dynamic_scene_torque(fault, x1[10:13], u, inertia)
                    x1 = sim.dynamics.step(x1, u, dt, np.zeros(12), tau)
            frames = []
            for t, state in ((0.0, x0), (dt * steps, x1)):
                det = detect_geometric(
                    sim.landmark_map,
                    sim.camera,
                    state,
                    sim.sun_direction,
                    sim.pipeline_config.detection,
                    fault,
                    rng,
                )
                frames.append(
                    FrameRecord(
                        time_s=t, estimate=state, pixels=det.pixels, landmarks=det.truth_landmark
                    )
                )
            r[i] = registry.evaluate(frames, sim.landmark_map, sim.camera)
        out.append(r)
    return out


def _propagate(sim: Simulation, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    for _step in range(sim.steps_per_frame):
        x = sim.dynamics.step(x, u, sim.dynamics_dt_s)
    return x


def median_ms(fn: Callable[[], object], repeats: int, rounds: int) -> float:
    times = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(repeats):
            fn()
        times.append((time.perf_counter() - t0) / repeats * 1e3)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=50, help="calls per round (C++)")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--samples", type=int, default=30)
    parser.add_argument("--scenario", type=Path, default=REPO / "scenarios" / "default.toml")
    args = parser.parse_args()

    sim = build_simulation(load_scenario(args.scenario))
    sampler = make_sampler(sim, 1.0, args.samples)
    registry = sim.make_pipeline().registry
    x = np.asarray(sim.initial_state)
    sigma = np.repeat([1.0, 0.01, 0.01, 0.005], 3)
    covariance = np.diag(sigma**2)
    torque = np.array([0.002, 0.0, -0.001])
    hypotheses = list(FAULT_KINDS)
    rng = Rng(1)
    np_rng = np.random.default_rng(1)

    cpp_ms = median_ms(
        lambda: sampler.sample_all(x, covariance, torque, hypotheses, sim.sun_direction, rng),
        args.repeats,
        args.rounds,
    )
    py_ms = median_ms(
        lambda: python_sample_all(sim, registry, x, covariance, torque, args.samples, rng, np_rng),
        max(1, args.repeats // 25),
        args.rounds,
    )
    draws = len(hypotheses) * args.samples
    print(
        f"scenario {args.scenario.name}: {sim.landmark_map.size} landmarks, "
        f"{len(hypotheses)} hypotheses x {args.samples} draws = {draws} windows"
    )
    print(
        f"C++ sample_all            {cpp_ms:8.3f} ms per control candidate "
        f"({cpp_ms / draws * 1e3:.1f} us per window; target with EI: 1 ms)"
    )
    print(f"Python + numpy loop       {py_ms:8.3f} ms per control candidate")
    print(f"speed-up                  {py_ms / cpp_ms:8.1f} x")


if __name__ == "__main__":
    main()
