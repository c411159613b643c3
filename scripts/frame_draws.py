"""What each hypothesis' counterfactual draws say about one frame of a flight: the share of
draws that show the frame's associated feature count and the pipeline's verdict on its pose,
the share with at most that many features, and the count histogram, under the scenario's
severity prior and under any other given.

    python scripts/frame_draws.py scenarios/case3_visually_deprived_severe.toml --seed 139 \
        --time 3.0 [--samples 300] [--severity-prior 1 1]

The flight is the scenario's own (method none: a passive diagnosis does not change it); the
draws come from the diagnosis's sampler at what the FDI step of that frame receives (the belief
of the frame before, the mean torque, the pipeline's history), from one generator (--rng).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from cffdi._core import Rng
from cffdi.calibration import predict
from cffdi.episode import FdiStepInput, run_episode
from cffdi.sampler import FAULT_KINDS, diagnosis_sampler
from cffdi.scenario import load_scenario, with_overrides
from cffdi.simulation import build_simulation


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("scenario", type=Path)
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--time", type=float, required=True, help="the frame's time, s")
    parser.add_argument("--samples", type=int, default=300, help="draws per hypothesis")
    parser.add_argument(
        "--severity-prior", type=float, nargs=2, default=None, help="another prior [low, high]"
    )
    parser.add_argument("--rng", type=int, default=100)
    args = parser.parse_args()

    scenario = load_scenario(args.scenario)
    sim = build_simulation(scenario)
    inputs: list[FdiStepInput] = []
    flight = run_episode(
        sim, method="none", seed=args.seed, progress=False, on_fdi_step=inputs.append
    )
    steps = [s for s in inputs if abs(s.t - args.time) < 1e-6]
    if not steps:
        raise SystemExit(f"no FDI step at {args.time} s")
    step = steps[0]
    frame = int(np.argmin(np.abs(flight.column("t_s") - args.time)))
    observed = int(flight.column("associated")[frame])
    verdict = int(flight.column("update_status")[frame])
    print(
        f"{args.scenario.name} seed {args.seed} at {args.time} s: {observed} associated "
        f"features, verdict {verdict} (0 accepted, 1 rejected, 2 skipped)"
    )

    priors = [list(scenario.fdi.severity_prior)]
    if args.severity_prior is not None:
        priors.append(args.severity_prior)
    for prior in priors:
        overrides = {"fdi.samples": args.samples, "fdi.severity_prior": prior}
        sampler = diagnosis_sampler(
            build_simulation(with_overrides(scenario, overrides), shape=sim.shape)
        )
        draws = predict(sampler, sim, step, Rng(args.rng))
        scale = sampler.registry.scales[0]
        print(f"severity prior {prior}, {args.samples} draws per hypothesis:")
        for kind, d, verdicts in zip(FAULT_KINDS, draws, sampler.last_update_statuses, strict=True):
            count = np.round(scale * np.arctanh(np.clip(1.0 - d[:, 0], 0.0, 1.0 - 1e-15)))
            same = np.mean((count == observed) & (np.asarray(verdicts) == verdict))
            fewer = np.mean(count <= observed)
            histogram = np.bincount(count.astype(int))
            print(
                f"  {kind.name:18s} the frame's outcome {same:6.3f}, <= {observed} features "
                f"{fewer:6.3f}; counts from {int(count.min())}: {histogram[int(count.min()) :]}"
            )


if __name__ == "__main__":
    main()
