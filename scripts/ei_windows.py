"""Where a flight's mean EI comes from: the FDI steps while the active rule probes (no fault
declared with a weight at ``active.confidence``) and the steps after, when every method flies the
nominal controller, per method over the same seeds, with the pointing error after isolation and
each method's difference from a reference method paired by seed.

    python scripts/ei_windows.py scenarios/case2_sensor_damage_mild.toml --seeds 50 \
        --seed-start 100 [--methods active random passive] [--reference active]

A step's EI is that of the torque applied over the frame before it, so the probing window is
the steps that follow a step at which the rule probed. "after" is every other FDI step from the
first at which the rule stopped; a flight whose rule never stops has none.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from tqdm import tqdm

from cffdi.active import probing_rule
from cffdi.episode import run_episode
from cffdi.scenario import load_scenario
from cffdi.simulation import build_simulation

FIGURES = ("mean_ei", "probing_ei", "after_ei", "after_pointing_deg", "after_features")


def flight(job: tuple[Path, str, int]) -> tuple[str, int, dict[str, float]]:
    path, method, seed = job
    scenario = load_scenario(path)
    result = run_episode(build_simulation(scenario), method=method, seed=seed, progress=False)
    ei = result.column("ei")
    steps = np.flatnonzero(~np.isnan(ei))
    weights = result.rows[:, [result.columns.index(f"w{j}") for j in (1, 2, 3)]]
    declared = result.column("fdi_detected") > 0.5
    active = scenario.active
    probes = probing_rule(weights.max(axis=1), declared, active.confidence, active.probe)
    probed = np.array([k for k in steps[1:] if probes[k - 1]], dtype=int)
    stopped = steps[~probes[steps]]
    after = steps[steps > stopped[0]] if stopped.size else steps[:0]
    after = np.setdiff1d(after, probed)

    def mean(column: str, rows: np.ndarray) -> float:
        return float(np.nanmean(result.column(column)[rows])) if rows.size else float("nan")

    return (
        method,
        seed,
        {
            "mean_ei": float(np.nanmean(ei)),
            "probing_ei": mean("ei", probed),
            "after_ei": mean("ei", after),
            "after_pointing_deg": mean("pointing_error_deg", after),
            "after_features": mean("s1", after),
        },
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("scenario", type=Path)
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--seed-start", type=int, default=100)
    parser.add_argument("--methods", nargs="+", default=["active", "random", "passive"])
    parser.add_argument("--reference", default="active")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    if args.reference not in args.methods:
        parser.error(f"--reference {args.reference!r} is not among --methods {args.methods}")

    seeds = range(args.seed_start, args.seed_start + args.seeds)
    jobs = [(args.scenario, m, s) for s in seeds for m in args.methods]
    figures: dict[str, dict[int, dict[str, float]]] = {m: {} for m in args.methods}
    with ProcessPoolExecutor(args.workers) as pool:
        for method, seed, values in tqdm(pool.map(flight, jobs), total=len(jobs), unit="flight"):
            figures[method][seed] = values

    print(f"{args.scenario.name}, seeds {seeds.start}-{seeds.stop - 1}, means over the flights")
    print(f"{'method':10s}" + "".join(f"{f:>20s}" for f in FIGURES))
    for method in args.methods:
        row = [np.nanmean([figures[method][s][f] for s in seeds]) for f in FIGURES]
        print(f"{method:10s}" + "".join(f"{v:20.6g}" for v in row))
    reference = figures[args.reference]
    for method in args.methods:
        if method == args.reference:
            continue
        print(f"{args.reference} - {method}, paired by seed (standard error; flights above):")
        deltas = {}
        for f in FIGURES:
            d = np.array([reference[s][f] - figures[method][s][f] for s in seeds])
            d = d[~np.isnan(d)]
            deltas[f] = d
            if d.size > 1:
                se = d.std(ddof=1) / np.sqrt(d.size)
                print(f"  {f:20s} {d.mean():12.6g} ({se:.3g}; {(d > 0).sum()} of {d.size})")
        ei, pointing = deltas["after_ei"], deltas["after_pointing_deg"]
        if ei.size > 2 and ei.size == pointing.size:
            r = np.corrcoef(ei, pointing)[0, 1]
            print(f"  correlation of the after_ei and after_pointing_deg differences: {r:.2f}")


if __name__ == "__main__":
    main()
