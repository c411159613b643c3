"""Cost of the counterfactual model (counterfactual.h) as the active FDI pays it, on the default
scenario at its initial state with a small belief covariance and torque. Medians over rounds.

- Per control candidate, at every tree node of the planner: sample_all over δ0..δ3 with 30
  draws each (the mesh's visibility, the EKF's update of the predicted pose), alone and with
  the EI against the ED (bench_information's helpers). Target: 1 ms.
- Fixed per FDI step: the ED, a Gaussian mixture (Remark 1) of δ0's draws at 5 admissible
  controls, and the mesh's visibility cast, measured as a sampler with the ray caster against
  one without (make_sampler(..., mesh=False)). Target: 5 ms. The sampler casts once per call,
  so the cast is paid by every candidate too, and shows in the per-candidate figure.
- The same computation written in Python from the bound pieces (detect_geometric with the
  mesh's answers, Ekf, pose_information / pose_covariance, correct_with_pose, the registry),
  timed in the same run, and the ratio. The Python version is also the model's check: its
  means of r per hypothesis at 200 draws are compared with the C++ sampler's, in standard
  errors, at the benchmark's belief and at a belief that already spins about the optical axis
  one rejected pose short of the pipeline's restart (the branches of the learned spin and of
  the filter's restart).

Asserts nothing.

    taskset -c 0 python benchmarks/bench_counterfactual.py [--repeats N] [--rounds R]
        [--samples S] [--check-samples M] [--scenario FILE]
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy import stats

import cffdi._core as core
from bench_information import KL_DRAWS, numpy_ei, per_call_us
from cffdi._core import (
    SEVERE_SPIN_RATE,
    CounterfactualSampler,
    FaultKind,
    ReliabilityRegistry,
    Rng,
    UpdateStatus,
)
from cffdi.reference_model import sample_all_in_python
from cffdi.sampler import FAULT_KINDS, make_sampler
from cffdi.scenario import load_scenario
from cffdi.simulation import Simulation, build_simulation

REPO = Path(__file__).resolve().parents[1]
ADMISSIBLE = 5  # admissible controls in the ED (Remark 1), as in bench_information.py
# Standard errors within which the Python and the C++ means count as one model; with 4 x 6
# compared means, 4 keeps a false alarm rarer than one run in a hundred.
AGREEMENT_SE = 4.0

Array = NDArray[np.float64]


def _facing_and_lit(sim: Simulation, position: Array) -> NDArray[np.bool_]:
    """The landmarks within the view angle from `position` and brighter than the healthy
    window's low end: roughly the candidate map the sampler casts for."""
    lmap, detection = sim.landmark_map, sim.pipeline_config.detection
    points, normals = np.asarray(lmap.points), np.asarray(lmap.normals)
    to_camera = position - points
    to_camera /= np.linalg.norm(to_camera, axis=1)[:, None]
    facing = np.sum(normals * to_camera, axis=1) >= np.cos(detection.max_view_angle_rad)
    sun = sim.sun_direction / np.linalg.norm(sim.sun_direction)
    brightness = detection.gain / 255.0 * np.asarray(lmap.albedo) * np.clip(normals @ sun, 0, None)
    return facing & (brightness >= sim.healthy_window.low)


def numpy_ed(healthy: list[Array]) -> list[object]:
    """The ED's components fitted with scipy, as numpy_ei fits them."""
    reg = core.DEFAULT_REGULARIZATION * np.eye(healthy[0].shape[1])
    return [
        stats.multivariate_normal(h.mean(axis=0), np.cov(h, rowvar=False) + reg) for h in healthy
    ]


def agreement(
    sampler: CounterfactualSampler,
    sim: Simulation,
    registry: ReliabilityRegistry,
    x: Array,
    covariance: Array,
    torque: Array,
    consecutive_rejections: int,
    seed: int,
) -> tuple[list[float], list[tuple[float, float]]]:
    """Per hypothesis, the largest |mean difference| of r over the tests in standard errors,
    and the share of accepted poses (C++, Python)."""
    samples = sampler.config.samples
    prior = (sampler.config.severity_low, sampler.config.severity_high)
    kinds = list(FAULT_KINDS)
    cpp = sampler.sample_all(
        x, covariance, torque, kinds, sim.sun_direction, Rng(seed), consecutive_rejections
    )
    cpp_verdicts = [np.asarray(v) for v in sampler.last_update_statuses]
    py, py_verdicts = sample_all_in_python(
        sim,
        registry,
        x,
        covariance,
        torque,
        kinds,
        samples,
        prior,
        Rng(seed + 1),
        np.random.default_rng(seed + 1),
        consecutive_rejections,
    )
    z = []
    for a, b in zip(cpp, py, strict=True):
        se = np.sqrt((a.var(axis=0, ddof=1) + b.var(axis=0, ddof=1)) / samples)
        diff = np.abs(a.mean(axis=0) - b.mean(axis=0))
        # A test constant under both (se = 0) agrees when the constants do.
        z.append(float(np.max(np.where(se > 0.0, diff / np.maximum(se, 1e-300), diff * 1e12))))
    accepted = int(UpdateStatus.accepted)
    shares = [
        (float(np.mean(a == accepted)), float(np.mean(b == accepted)))
        for a, b in zip(cpp_verdicts, py_verdicts, strict=True)
    ]
    return z, shares


def timed(fn: Callable[[], object], repeats: int, rounds: int) -> float:
    """Median ms per call."""
    return per_call_us(fn, repeats, rounds) / 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=50, help="calls per round (C++)")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--samples", type=int, default=30)
    parser.add_argument("--check-samples", type=int, default=200)
    parser.add_argument("--scenario", type=Path, default=REPO / "scenarios" / "default.toml")
    args = parser.parse_args()

    sim = build_simulation(load_scenario(args.scenario))
    # The library's own severity prior (CounterfactualConfig), so that every draw takes its
    # severity from a range rather than one value.
    default = core.CounterfactualConfig()
    prior = (default.severity_low, default.severity_high)
    sampler = make_sampler(sim, prior, args.samples)
    flat = make_sampler(sim, prior, args.samples, mesh=False)
    registry = sim.make_pipeline().registry
    x = np.asarray(sim.initial_state)
    # The filter's own uncertainty and the controller's torque at the default episode's first
    # FDI step, rounded: a wider belief (say 0.01 rad) saturates the flow tests under δ0.
    sigma = np.repeat([0.25, 1e-3, 3e-4, 1.3e-3], 3)
    covariance = np.diag(sigma**2)
    torque = np.array([4e-4, 0.0, -2e-4])
    kinds = list(FAULT_KINDS)
    sun = sim.sun_direction
    rng = Rng(1)
    np_rng = np.random.default_rng(1)
    py_repeats = max(1, args.repeats // 25)
    ed_config = core.InformationConfig(kl_draws=KL_DRAWS)
    controls = [torque * k for k in np.linspace(-1.0, 1.0, ADMISSIBLE)]

    def twin(kinds_: list[FaultKind], u: Array) -> list[Array]:
        return sample_all_in_python(
            sim, registry, x, covariance, u, kinds_, args.samples, prior, rng, np_rng
        )[0]

    # Fixed per FDI step: δ0's draws at each admissible control, fitted into the ED.
    def cpp_ed(s: CounterfactualSampler) -> object:
        healthy = [s.sample(x, covariance, u, FaultKind.none, sun, rng) for u in controls]
        return core.effect_distribution(healthy, ed_config)

    def py_ed() -> object:
        return numpy_ed([twin([FaultKind.none], u)[0] for u in controls])

    ed_ms = timed(lambda: cpp_ed(sampler), args.repeats, args.rounds)
    ed_flat_ms = timed(lambda: cpp_ed(flat), args.repeats, args.rounds)
    py_ed_ms = timed(py_ed, py_repeats, args.rounds)
    points, normals = np.asarray(sim.landmark_map.points), np.asarray(sim.landmark_map.normals)
    lit = _facing_and_lit(sim, x[0:3])
    cast_ms = [
        timed(
            lambda m=m: sim.ray_caster.landmark_visibility(points[m], normals[m], x[0:3], sun),
            args.repeats,
            args.rounds,
        )
        for m in (np.ones(len(points), dtype=bool), lit)
    ]

    # Per candidate: the draws, and the EI against the ED fitted above.
    healthy = [sampler.sample(x, covariance, u, FaultKind.none, sun, rng) for u in controls]
    ed = core.effect_distribution(healthy, ed_config)
    py_healthy = [twin([FaultKind.none], u)[0] for u in controls]

    def cpp_candidate() -> object:
        draws = sampler.sample_all(x, covariance, torque, kinds, sun, rng)
        return core.effective_information(draws, ed, ed_config, rng)

    def py_candidate() -> object:
        return numpy_ei(twin(kinds, torque), py_healthy, np_rng)

    all_ms = timed(
        lambda: sampler.sample_all(x, covariance, torque, kinds, sun, rng),
        args.repeats,
        args.rounds,
    )
    all_flat_ms = timed(
        lambda: flat.sample_all(x, covariance, torque, kinds, sun, rng), args.repeats, args.rounds
    )
    cand_ms = timed(cpp_candidate, args.repeats, args.rounds)
    py_all_ms = timed(lambda: twin(kinds, torque), py_repeats, args.rounds)
    py_cand_ms = timed(py_candidate, py_repeats, args.rounds)

    windows = len(kinds) * args.samples
    print(
        f"scenario {args.scenario.name}: {sim.landmark_map.size} landmarks, "
        f"{len(kinds)} hypotheses x {args.samples} draws = {windows} windows, severity prior "
        f"U({prior[0]:.2f}, {prior[1]:.2f}); medians of {args.rounds} rounds"
    )

    def row(label: str, cpp: float, py: float | None = None, note: str = "") -> None:
        twin_cells = f"{py:11.1f}  {py / cpp:5.0f} x" if py is not None else " " * 19
        print(f"  {label:<38}{cpp:8.3f}  {twin_cells}  {note}".rstrip())

    print(f"  {'':<38}{'C++ ms':>8}  {'Python ms':>11}  {'ratio':>7}")
    print("per control candidate")
    row(
        "sample_all, mesh + estimator", all_ms, py_all_ms, f"{all_ms / windows * 1e3:.1f} us/window"
    )
    row("sample_all + EI (target 1 ms)", cand_ms, py_cand_ms, "Python refits the ED per call")
    row("sample_all without the mesh", all_flat_ms)
    print(f"fixed per FDI step: the ED of δ0 at {ADMISSIBLE} controls")
    row("draws + mixture fit (target 5 ms)", ed_ms, py_ed_ms)
    row("draws + mixture fit without the mesh", ed_flat_ms)
    row(f"landmark_visibility, all {len(points)}", cast_ms[0], None, "Python: 2 per call")
    row(f"landmark_visibility, {lit.sum()} facing + lit", cast_ms[1], None, "C++: ~1.5 per call")

    check = make_sampler(sim, prior, args.check_samples)
    spinning = x.copy()
    spinning[12] = 0.6 * SEVERE_SPIN_RATE
    # One rejection short of the pipeline's restart, so that the next one restarts the filter.
    rejections = sim.pipeline_config.recovery.max_rejections - 1
    cases = [
        ("benchmark belief", x, 0),
        (
            f"spinning belief (ω_z {spinning[12]:.2f} rad/s), {rejections} rejection(s)",
            spinning,
            rejections,
        ),
    ]
    print(
        f"model check, C++ sampler vs Python version at {args.check_samples} draws: largest "
        f"|Δ mean r| over the tests, in standard errors (agree if <= {AGREEMENT_SE:.0f}); "
        "accepted poses C++/Python"
    )
    for label, state, count in cases:
        z, shares = agreement(check, sim, registry, state, covariance, torque, count, 11)
        verdict = "agree" if max(z) <= AGREEMENT_SE else "DISAGREE"
        cells = "  ".join(
            f"{core.fault_name(k)} {zk:4.1f} ({a:.2f}/{b:.2f})"
            for k, zk, (a, b) in zip(kinds, z, shares, strict=True)
        )
        print(f"  {label}: {verdict}\n    {cells}")


if __name__ == "__main__":
    main()
