"""Cost of the counterfactual model for one control candidate, as the planner pays it at every
tree node: sample_all over the four hypotheses δ0..δ3 with 30 draws each, alone and together
with the EI against an ED of 5 admissible controls (the target is 1 ms for both together);
against the same computation orchestrated from Python with numpy and scipy (one bound call per
fault scenario, RK4 step, detection and registry evaluation; bench_information's numpy EI).

Measured on the default scenario at its initial state with a small belief covariance and
torque. Prints the figures (medians over rounds) and the ratios; asserts nothing.

    python benchmarks/bench_counterfactual.py [--repeats N] [--rounds R] [--samples S]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import cffdi._core as core
from bench_information import KL_DRAWS, numpy_ei, per_call_us
from cffdi._core import (
    FaultKind,
    FaultScenario,
    FrameRecord,
    ReliabilityRegistry,
    Rng,
    detect_geometric,
    dynamic_scene_torque,
    sample_fault_scenario,
    state_difference,
    state_plus,
)
from cffdi.distributions import FAULT_KINDS, make_sampler
from cffdi.scenario import load_scenario
from cffdi.simulation import Simulation, build_simulation

REPO = Path(__file__).resolve().parents[1]
ADMISSIBLE = 5  # admissible controls in the ED (Remark 1), as in bench_information.py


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
    scenario; under δ1 the spin built up to h ω_s, its disturbance, and estimates a fraction g
    of the way from the fault-free prediction to the spinning truth (g = 0 for a frame the
    EKF's gate rejected); two detections, the tests.
    """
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
            truth = estimates = (beliefs[i], healthy_next[i])
            if kind == FaultKind.dynamic_scene:
                built, gate, lag = np_rng.uniform(0.0, 1.0, 3)
                lag = 0.0 if gate < core.GATE_REJECTION_PROBABILITY else lag
                x0 = beliefs[i].copy()
                x0[12] += built * fault.spin_rate_rad_s
                drive = FaultScenario()
                drive.kind, drive.severity = kind, fault.severity
                drive.spin_rate_rad_s = beliefs[i][12] + fault.spin_rate_rad_s
                x1 = x0
                for _ in range(steps):
                    tau = dynamic_scene_torque(drive, x1[10:13], u, inertia)
                    x1 = sim.dynamics.step(x1, u, dt, np.zeros(12), tau)
                truth = (x0, x1)
                estimates = tuple(
                    state_plus(free, lag * state_difference(spun, free))
                    for spun, free in zip(truth, (beliefs[i], healthy_next[i]), strict=True)
                )
            frames = []
            for t, state, estimate in zip((0.0, dt * steps), truth, estimates, strict=True):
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
                        time_s=t, estimate=estimate, pixels=det.pixels, landmarks=det.truth_landmark
                    )
                )
            r[i] = registry.evaluate(frames, sim.landmark_map, sim.camera)
        out.append(r)
    return out


def _propagate(sim: Simulation, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    for _step in range(sim.steps_per_frame):
        x = sim.dynamics.step(x, u, sim.dynamics_dt_s)
    return x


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

    cpp_ms = (
        per_call_us(
            lambda: sampler.sample_all(x, covariance, torque, hypotheses, sim.sun_direction, rng),
            args.repeats,
            args.rounds,
        )
        / 1e3
    )
    py_ms = (
        per_call_us(
            lambda: python_sample_all(
                sim, registry, x, covariance, torque, args.samples, rng, np_rng
            ),
            max(1, args.repeats // 25),
            args.rounds,
        )
        / 1e3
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

    # What the planner pays per candidate: the draws and their EI against an ED of the
    # fault-free draws at ADMISSIBLE controls, fitted once per planning step.
    controls = [torque * k for k in np.linspace(-1.0, 1.0, ADMISSIBLE)]
    healthy = [
        sampler.sample(x, covariance, u, FaultKind.none, sim.sun_direction, rng) for u in controls
    ]
    config = core.InformationConfig(kl_draws=KL_DRAWS)
    ed = core.effect_distribution(healthy, config)

    def cpp_candidate() -> object:
        draws = sampler.sample_all(x, covariance, torque, hypotheses, sim.sun_direction, rng)
        return core.effective_information(draws, ed, config, rng)

    def numpy_candidate() -> object:
        draws = python_sample_all(sim, registry, x, covariance, torque, args.samples, rng, np_rng)
        return numpy_ei(draws, healthy, np_rng)

    cpp_total = per_call_us(cpp_candidate, args.repeats, args.rounds) / 1e3
    py_total = per_call_us(numpy_candidate, max(1, args.repeats // 25), args.rounds) / 1e3
    print(
        f"C++ sample_all + EI       {cpp_total:8.3f} ms per control candidate "
        f"(ED of {ADMISSIBLE} controls, {KL_DRAWS} KL draws; target 1 ms)"
    )
    print(f"Python + numpy + scipy    {py_total:8.3f} ms per control candidate")
    print(f"speed-up                  {py_total / cpp_total:8.1f} x")


if __name__ == "__main__":
    main()
