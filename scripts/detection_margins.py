"""The evidence that `fdi.tau` must separate, and what the two detection rules make of it.

Per scenario, PF's per-step log likelihood ratio max_j log p(r' | δ_j) / p(r' | δ_0) along each
flight: the largest before any fault (healthy steps) and the largest within 0.4 s of onset
(faulty steps); the ratios depend neither on the rule nor on tau. Then, each seed flown under
both rules, the flights isolated within 0.4 s of onset (a fault case) or raising an alarm
(fault-free): the cumulative test (`fdi.cumulative`, Page's CUSUM) and the paper's test of one
step.

    python scripts/detection_margins.py scenarios/fault_free.toml scenarios/case*_severe.toml \
        --seeds 30 [--seed-start 0] [--set fault.onset_s=2.7 fault.severity=custom ...]
"""

from __future__ import annotations

import argparse
import functools
import os
from dataclasses import dataclass, field
from multiprocessing import Pool
from pathlib import Path

import numpy as np
from tqdm import tqdm

from cffdi.campaign import episode_row
from cffdi.episode import run_episode
from cffdi.scenario import Scenario, load_scenario, parse_overrides, with_overrides
from cffdi.simulation import Simulation, build_simulation

WINDOW_S = 0.4
Job = tuple[Path, int, dict[str, object]]


@dataclass
class Flights:
    healthy: list[float] = field(default_factory=list)  # per flight, its largest healthy ratio
    faulty: list[float] = field(default_factory=list)  # its largest within 0.4 s of onset
    # Per rule and flight: isolated within 0.4 s (a fault case) or no alarm (fault-free).
    cumulative: list[bool] = field(default_factory=list)
    one_step: list[bool] = field(default_factory=list)


@functools.cache
def _simulation(scenario: Scenario) -> Simulation:
    return build_simulation(scenario)


def fly(job: Job) -> tuple[float | None, float | None, bool, bool]:
    """One seed under both rules."""
    scenario, seed, overrides = job
    ok = []
    for cumulative in (True, False):
        loaded = with_overrides(
            load_scenario(scenario), {**overrides, "fdi.cumulative": cumulative}
        )
        result = run_episode(_simulation(loaded), method="passive", seed=seed, progress=False)
        ok.append(episode_row(result.summary)["within_0_4_s"] == "True")
    t = result.column("t_s")
    ratio = result.column("max_log_likelihood_ratio")
    active = result.column("fault_active") > 0
    stepped = ~np.isnan(ratio)
    before = stepped & ~active
    healthy = float(ratio[before].max()) if before.any() else None
    faulty = None
    if active.any():
        soon = stepped & active & (t <= t[np.argmax(active)] + WINDOW_S + 1e-9)
        faulty = float(ratio[soon].max()) if soon.any() else -np.inf
    return healthy, faulty, ok[0], ok[1]


def fly_all(scenario: Path, seeds: range, overrides: dict[str, object], pool: Pool) -> Flights:
    out = Flights()
    jobs = [(scenario, seed, overrides) for seed in seeds]
    flights = tqdm(pool.imap(fly, jobs), total=len(jobs), desc=scenario.stem, leave=False)
    for healthy, faulty, cumulative, one_step in flights:
        if healthy is not None:
            out.healthy.append(healthy)
        if faulty is not None:
            out.faulty.append(faulty)
        out.cumulative.append(cumulative)
        out.one_step.append(one_step)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenarios", type=Path, nargs="+")
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--seed-start", type=int, default=0)
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    seeds = range(args.seed_start, args.seed_start + args.seeds)
    overrides = parse_overrides(args.set)
    with Pool(args.workers) as pool:
        tables = [fly_all(s, seeds, overrides, pool) for s in args.scenarios]
    print(
        f"{'scenario':<48}{'healthy: q50':>13}{'max':>7}{'faulty in 0.4 s: min':>21}"
        f"{'q10':>7}{'cumulative':>12}{'one step':>10}"
    )
    worst_healthy, least_faulty = -np.inf, np.inf
    for scenario, f in zip(args.scenarios, tables, strict=True):
        cells = f"{np.median(f.healthy):13.1f}{max(f.healthy):7.1f}" if f.healthy else " " * 20
        cells += f"{min(f.faulty):21.1f}{np.quantile(f.faulty, 0.1):7.1f}" if f.faulty else " " * 28
        if f.faulty:
            least_faulty = min(least_faulty, min(f.faulty))
        if f.healthy:
            worst_healthy = max(worst_healthy, max(f.healthy))

        # A fault case counts its isolations within 0.4 s, a fault-free one its alarms.
        def count(ok: list[bool], fault: bool = bool(f.faulty)) -> str:
            return f"{sum(ok) if fault else len(ok) - sum(ok)}/{len(ok)}"

        print(f"{scenario.stem:<48}{cells}{count(f.cumulative):>12}{count(f.one_step):>10}")
    print(
        f"largest healthy step {worst_healthy:.1f} nats, smallest faulty step within "
        f"{WINDOW_S} s {least_faulty:.1f} nats; the last two columns count isolations within "
        f"{WINDOW_S} s (fault cases) or alarms (fault-free)"
    )


if __name__ == "__main__":
    main()
