"""Cost of one FDI step of the C++ Diagnoser (diagnoser.h) on a scenario: the hypotheses' draws
(sample_all over δ0..δ3, 30 draws each), the densities, the verdict and outlier evidence, the
passive FDI and the EI of the applied torque; per density model (the Gaussian with and without
the feature count's likelihood), with the ED at the applied
torque alone and over the paper's five admissible torques (fdi.admissible_torque_nm).

The inputs are those of a real episode: the beliefs, torques, r' and verdicts the FDI receives
at every step of the scenario flown without FDI, replayed in a loop. sample_all alone is timed
on the same inputs for reference. Prints medians over rounds; asserts nothing.

    python benchmarks/bench_diagnoser.py [--rounds R] [--scenario FILE] [--torque U]
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from bench_information import per_call_us
from cffdi._core import Diagnoser, Rng
from cffdi.diagnosis import make_diagnoser
from cffdi.episode import FdiStepInput, run_episode
from cffdi.sampler import FAULT_KINDS, diagnosis_sampler
from cffdi.scenario import load_scenario, with_overrides
from cffdi.simulation import build_simulation

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--scenario", type=Path, default=REPO / "scenarios" / "default.toml")
    parser.add_argument("--torque", type=float, default=0.004, help="admissible torque, N m")
    args = parser.parse_args()

    scenario = load_scenario(args.scenario)
    sim = build_simulation(scenario)
    inputs: list[FdiStepInput] = []
    episode = run_episode(sim, method="none", seed=0, progress=False, on_fdi_step=inputs.append)
    verdict = dict(zip(episode.column("t_s"), episode.column("update_status"), strict=True))
    steps = [(s, int(verdict[s.t])) for s in inputs]
    sun = sim.sun_direction
    print(
        f"scenario {args.scenario.name}: {sim.landmark_map.size} landmarks, "
        f"{len(FAULT_KINDS)} hypotheses x {scenario.fdi.samples} draws, {len(steps)} FDI steps"
        f" replayed (medians of {args.rounds} rounds)"
    )

    sampler = diagnosis_sampler(sim)
    rng = Rng(0)
    cursor = iter(())

    def next_step() -> tuple[FdiStepInput, int]:
        nonlocal cursor
        try:
            return next(cursor)
        except StopIteration:
            cursor = iter(steps)
            return next(cursor)

    def sample_all() -> object:
        s, _ = next_step()
        return sampler.sample_all(
            s.belief, s.covariance, s.torque, list(FAULT_KINDS), sun, rng, s.consecutive_rejections
        )

    ms = per_call_us(sample_all, len(steps), args.rounds) / 1e3
    print(f"{'sample_all alone':54s} {ms:7.3f} ms")

    variants = [("gaussian", True), ("gaussian", False), ("kde", False)]
    for (density, counted), torque in ((v, t) for v in variants for t in (0.0, args.torque)):
        overrides = {
            "fdi.density": density,
            "fdi.admissible_torque_nm": torque,
            "fdi.count_likelihood": counted,
        }
        diagnoser = make_diagnoser(
            dataclasses.replace(sim, scenario=with_overrides(scenario, overrides))
        )

        def step(diagnoser: Diagnoser = diagnoser) -> object:
            s, v = next_step()
            return diagnoser.step(
                s.belief,
                s.covariance,
                s.torque,
                s.r,
                sun,
                rng,
                s.consecutive_rejections,
                update_status=v,
            )

        ms = per_call_us(step, len(steps), args.rounds) / 1e3
        ed = "ED at the applied torque" if torque == 0.0 else f"ED of 5 torques of {torque:g}"
        model = f"{density}{' count' if counted else ''}"
        print(f"Diagnoser.step {model:14s} {ed:24s} {ms:7.3f} ms")


if __name__ == "__main__":
    main()
