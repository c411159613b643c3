"""Cost of the mesh's visibility in an FDI step: sample_all over δ0..δ3 with 30 draws each, with
the shape model's ray caster (occlusion from the belief's mean positions at k-1 and k, cast
shadows once, for the candidate landmarks) against its peer, the same sampler with the fast
approximation (facing implies visible), in the same run. Their difference is the net cost of
the mesh in a step: the rays, less the detection work on the features they hide. The rays
alone are bounded by the truth's per-frame cast of the whole map (two rays per landmark) times
1.5, as the sampler casts three rays per candidate and the candidates are a subset of the map
(target: 5 ms per step on one core). Also the scene build.

Measured on the scenario at orbit phases spread over a revolution with a small belief
covariance and torque, as bench_counterfactual.py. Prints medians over rounds; asserts nothing.
Embree traces in the calling thread; pin the process to one core to measure there:

    taskset -c 0 python benchmarks/bench_visibility.py [--repeats N] [--rounds R] [--phases P]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from bench_information import per_call_us
from cffdi._core import CounterfactualSampler, MeshRayCaster, Rng
from cffdi.sampler import FAULT_KINDS, make_sampler
from cffdi.scenario import load_scenario, with_overrides
from cffdi.simulation import build_simulation

REPO = Path(__file__).resolve().parents[1]


def step_ms(
    sampler: CounterfactualSampler,
    x: np.ndarray,
    covariance: np.ndarray,
    torque: np.ndarray,
    sun: np.ndarray,
    args: argparse.Namespace,
) -> float:
    """Median milliseconds of one FDI step's sample_all over δ0..δ3."""
    rng = Rng(1)
    hypotheses = list(FAULT_KINDS)
    return (
        per_call_us(
            lambda: sampler.sample_all(x, covariance, torque, hypotheses, sun, rng),
            args.repeats,
            args.rounds,
        )
        / 1e3
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=50, help="calls per round")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--samples", type=int, default=30)
    parser.add_argument("--phases", type=int, default=4, help="orbit phases to measure at")
    parser.add_argument("--scenario", type=Path, default=REPO / "scenarios" / "default.toml")
    args = parser.parse_args()

    scenario = load_scenario(args.scenario)
    sim = build_simulation(scenario)
    mesh = sim.shape.mesh
    start = time.perf_counter()
    MeshRayCaster(mesh.vertices, mesh.faces)
    build_ms = (time.perf_counter() - start) * 1e3
    print(
        f"scenario {args.scenario.name}: {len(mesh.faces)} faces, {sim.landmark_map.size} "
        f"landmarks, {len(FAULT_KINDS)} hypotheses x {args.samples} draws per FDI step"
    )
    print(f"scene build                {build_ms:8.2f} ms (once per simulation)")

    sigma = np.repeat([1.0, 0.01, 0.01, 0.005], 3)
    covariance = np.diag(sigma**2)
    torque = np.array([0.002, 0.0, -0.001])
    lm = sim.landmarks
    print(
        f"{'phase':>6} {'with mesh':>10} {'approx.':>10} {'difference':>11} {'ratio':>7} "
        f"{'truth frame':>12}   (ms)"
    )
    added, rays = [], []
    for phase in np.linspace(0.0, 360.0, args.phases, endpoint=False):
        view = build_simulation(
            with_overrides(scenario, {"orbit.phase_deg": float(phase)}), shape=sim.shape
        )
        x = np.asarray(view.initial_state)
        meshed = make_sampler(view, 1.0, args.samples)
        plain = make_sampler(view, 1.0, args.samples, mesh=False)
        timed = {
            name: step_ms(sampler, x, covariance, torque, view.sun_direction, args)
            for name, sampler in (("mesh", meshed), ("plain", plain))
        }
        truth_ms = (
            per_call_us(
                lambda v=view, p=x[0:3]: v.ray_caster.landmark_visibility(
                    lm.points, lm.normals, p, v.sun_direction
                ),
                args.repeats,
                args.rounds,
            )
            / 1e3
        )
        extra = timed["mesh"] - timed["plain"]
        added.append(extra)
        rays.append(1.5 * truth_ms)
        print(
            f"{phase:6.0f} {timed['mesh']:10.3f} {timed['plain']:10.3f} {extra:11.3f} "
            f"{timed['mesh'] / timed['plain']:7.2f} {truth_ms:12.3f}"
        )
    print(
        f"net cost of the mesh per FDI step: median {np.median(added):.3f} ms; its rays at most "
        f"{max(rays):.3f} ms (target 5 ms)"
    )


if __name__ == "__main__":
    main()
