"""How much of a frame's evidence between two hypotheses is the luck of the draws: each FDI step
of a time span scored again by fresh Diagnosers at several generator seeds, with the mean and
the standard deviation of the log-likelihood ratio ℓ_a - ℓ_b, apart for the frames without an
associated feature (r1 = 1) and the others.

    python scripts/likelihood_spread.py scenarios/bodies/pitted_case1_dynamic_scene_severe.toml \
        --seed 1104 --set fault.onset_s=2.1 --from 3.0 --to 5.4 [--pair 1 3] [--rngs 16]

The flight is the scenario's own (method none: a passive diagnosis does not change it). Each
fresh Diagnoser takes its severities from the prior, as at a flight's first step, and weighs
what the episode's diagnosis receives at that step (the belief, the torque, the pipeline's
history and the EKF's verdict on the frame's pose).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from cffdi._core import Rng
from cffdi.diagnosis import make_diagnoser
from cffdi.episode import FdiStepInput, run_episode
from cffdi.scenario import load_scenario, parse_overrides, with_overrides
from cffdi.simulation import build_simulation


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("scenario", type=Path)
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--set", dest="overrides", action="extend", nargs="+", default=[])
    parser.add_argument("--from", dest="start", type=float, required=True, help="s")
    parser.add_argument("--to", dest="stop", type=float, required=True, help="s")
    parser.add_argument("--pair", type=int, nargs=2, default=[1, 3], help="hypotheses a b")
    parser.add_argument("--rngs", type=int, default=16, help="generator seeds per step")
    args = parser.parse_args()

    scenario = load_scenario(args.scenario)
    scenario = with_overrides(scenario, parse_overrides(args.overrides))
    sim = build_simulation(scenario)
    inputs: list[FdiStepInput] = []
    flight = run_episode(
        sim, method="none", seed=args.seed, progress=False, on_fdi_step=inputs.append
    )
    times = flight.column("t_s")
    verdicts = flight.column("update_status")
    a, b = args.pair
    spreads: dict[bool, list[float]] = {True: [], False: []}
    for step in inputs:
        if not args.start - 1e-9 <= step.t <= args.stop + 1e-9:
            continue
        verdict = int(verdicts[int(np.argmin(np.abs(times - step.t)))])
        ratios = []
        for k in range(args.rngs):
            result = make_diagnoser(sim).step(
                step.belief,
                step.covariance,
                step.torque,
                step.r,
                sim.sun_direction,
                Rng(100 + k),
                step.consecutive_rejections,
                step.clutter_density_per_px2,
                verdict,
                step.frames_since_correction,
                step.error_covariance,
            )
            ell = np.asarray(result.log_likelihoods)
            ratios.append(ell[a] - ell[b])
        empty = bool(step.r[0] == 1.0)
        spread = float(np.std(ratios, ddof=1))
        spreads[empty].append(spread)
        print(
            f"{step.t:5.2f} s  l{a} - l{b}: mean {np.mean(ratios):6.1f}  sd {spread:5.1f}"
            f"  r {np.round(step.r, 3)}"
        )
    for empty, label in ((True, "without a feature"), (False, "with features")):
        if spreads[empty]:
            print(
                f"frames {label}: {len(spreads[empty])}, median sd {np.median(spreads[empty]):.1f}"
            )


if __name__ == "__main__":
    main()
