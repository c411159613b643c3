"""The evidence that `fdi.tau` must separate: PF's per-step log likelihood ratio
max_j log p(r' | δ_j) / p(r' | δ_0) along each flight, the largest before any fault (healthy
steps) and the largest within 0.4 s of onset (faulty steps), per scenario.

A threshold log tau between the two sets' extremes declares every fault within 0.4 s and no
healthy step. The ratios do not depend on tau (the weights, not the ratios, restart while
nothing is declared), so one pass over the flights measures every candidate threshold.

    python scripts/detection_margins.py scenarios/fault_free.toml scenarios/case*_severe.toml \
        --seeds 30 [--seed-start 0]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from tqdm import tqdm

from cffdi.episode import run_episode
from cffdi.scenario import load_scenario
from cffdi.simulation import build_simulation

WINDOW_S = 0.4


def margins(scenario: Path, seeds: range) -> tuple[list[float], list[float]]:
    """Per flight: the largest healthy step's ratio, and the largest faulty one within 0.4 s of
    onset (none for a fault-free flight)."""
    sim = build_simulation(load_scenario(scenario))
    healthy, faulty = [], []
    for seed in tqdm(seeds, desc=scenario.stem, unit="flight", leave=False):
        result = run_episode(sim, method="passive", seed=seed, progress=False)
        t = result.column("t_s")
        ratio = result.column("max_log_likelihood_ratio")
        active = result.column("fault_active") > 0
        stepped = ~np.isnan(ratio)
        before = stepped & ~active
        if before.any():
            healthy.append(float(ratio[before].max()))
        if active.any():
            onset = t[np.argmax(active)]
            soon = stepped & active & (t <= onset + WINDOW_S + 1e-9)
            faulty.append(float(ratio[soon].max()) if soon.any() else -np.inf)
    return healthy, faulty


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenarios", type=Path, nargs="+")
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--seed-start", type=int, default=0)
    args = parser.parse_args()
    seeds = range(args.seed_start, args.seed_start + args.seeds)
    print(f"{'scenario':<44}{'healthy: q50':>13}{'max':>8}{'faulty in 0.4 s: min':>22}{'q10':>8}")
    worst_healthy, least_faulty = -np.inf, np.inf
    for scenario in args.scenarios:
        healthy, faulty = margins(scenario, seeds)
        cells = f"{np.median(healthy):13.1f}{max(healthy):8.1f}" if healthy else " " * 21
        if faulty:
            cells += f"{min(faulty):22.1f}{np.quantile(faulty, 0.1):8.1f}"
            least_faulty = min(least_faulty, min(faulty))
        if healthy:
            worst_healthy = max(worst_healthy, max(healthy))
        print(f"{scenario.stem:<44}{cells}")
    print(
        f"largest healthy step {worst_healthy:.1f} nats, smallest faulty step within "
        f"{WINDOW_S} s {least_faulty:.1f} nats"
    )


if __name__ == "__main__":
    main()
