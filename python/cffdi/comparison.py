"""The paper's Fig. 4: the isolated fault mode and the EI over time under PF, FB, AF and AB, one
severe and one mild row per case.

    python -m cffdi.comparison --out out/fig4 [--seed 0] [--cases 1 2 3]
        [--severities severe mild] [--methods passive threshold active random] [--workers 2]

flies each of ``scenarios/case<N>_*_<severity>.toml`` once per method with one seed (all
methods see the same truth: the seed fixes the process noise, the fault's draws and the
detector's), on a local process pool, and writes ``OUT/comparison.png`` and
``OUT/comparison.csv`` (one row per method, case, severity and FDI step: t, isolated fault,
EI, the weights and the perturbation applied). The threshold baseline has no EI; its EI row is
empty.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import NDArray

from cffdi.errors import CffdiError
from cffdi.outputs import write_rows

REPO = Path(__file__).resolve().parents[2]
CASES = {1: "case1_dynamic_scene", 2: "case2_sensor_damage", 3: "case3_visually_deprived"}
METHOD_LABELS = {"passive": "PF", "threshold": "FB", "active": "AF", "random": "AB"}
METHOD_COLOURS = {
    "active": "tab:blue",
    "passive": "tab:orange",
    "threshold": "tab:green",
    "random": "tab:red",
}
MODES = ("none", "dynamic_scene", "sensor_damage", "visually_deprived")
TRACE_COLUMNS = [
    "t_s",
    "isolated",
    "ei",
    "w1",
    "w2",
    "w3",
    "perturbation_x_nm",
    "perturbation_z_nm",
]


@dataclass(frozen=True)
class Trace:
    """One episode's FDI steps: what the figure draws."""

    case: int
    severity: str
    method: str
    onset_s: float
    rows: NDArray[np.float64]  # FDI steps x TRACE_COLUMNS

    def column(self, name: str) -> NDArray[np.float64]:
        return self.rows[:, TRACE_COLUMNS.index(name)]


def scenario_path(case: int, severity: str) -> Path:
    return REPO / "scenarios" / f"{CASES[case]}_{severity}.toml"


def fly(case: int, severity: str, method: str, seed: int) -> Trace:
    """One episode of a case under a method, reduced to its FDI steps."""
    from cffdi.episode import run_episode
    from cffdi.scenario import load_scenario
    from cffdi.simulation import build_simulation

    scenario = load_scenario(scenario_path(case, severity))
    result = run_episode(build_simulation(scenario), method=method, seed=seed, progress=False)
    steps = ~np.isnan(result.column("isolated"))
    rows = np.column_stack([result.column(c)[steps] for c in TRACE_COLUMNS])
    return Trace(case, severity, method, scenario.fault.onset_s, rows)


def plot_comparison(traces: Sequence[Trace], path: Path) -> Path:
    """Per case a column; per severity two rows: the isolated mode, then the EI (log scale)."""
    cases = sorted({t.case for t in traces})
    severities = [s for s in ("severe", "mild") if any(t.severity == s for t in traces)]
    fig, axes = plt.subplots(
        2 * len(severities),
        len(cases),
        figsize=(4.2 * len(cases), 2.3 * 2 * len(severities)),
        dpi=110,
        squeeze=False,
        sharex=True,
    )
    for j, case in enumerate(cases):
        for i, severity in enumerate(severities):
            mode_ax, ei_ax = axes[2 * i, j], axes[2 * i + 1, j]
            group = [t for t in traces if t.case == case and t.severity == severity]
            for n, trace in enumerate(group):
                label = METHOD_LABELS.get(trace.method, trace.method)
                colour = METHOD_COLOURS.get(trace.method)
                t = trace.column("t_s")
                # Methods drawn side by side a little apart, so that equal modes stay visible.
                offset = (n - (len(group) - 1) / 2) * 0.06
                mode_ax.step(
                    t,
                    trace.column("isolated") + offset,
                    where="post",
                    color=colour,
                    label=label,
                    lw=1.4,
                )
                ei = trace.column("ei")
                if np.any(np.isfinite(ei) & (ei > 0)):
                    ei_ax.plot(t, np.where(ei > 0, ei, np.nan), color=colour, label=label, lw=1.2)
            onset = group[0].onset_s if group else None
            for ax in (mode_ax, ei_ax):
                if onset is not None:
                    ax.axvline(onset, color="0.5", ls=":", lw=1)
                ax.grid(alpha=0.3)
            mode_ax.set_yticks(range(len(MODES)), ["δ0", "δ1", "δ2", "δ3"])
            mode_ax.set_ylim(-0.4, len(MODES) - 0.6)
            mode_ax.set_title(f"Case {case}, {severity}", fontsize=10)
            ei_ax.set_yscale("log")
            if j == 0:
                mode_ax.set_ylabel("isolated mode")
                ei_ax.set_ylabel("EI_w [nats]")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fig.savefig(path)
    plt.close(fig)
    return path


def write_traces(traces: Sequence[Trace], path: Path) -> Path:
    rows = [
        {
            "method": trace.method,
            "case": trace.case,
            "severity": trace.severity,
            **dict(zip(TRACE_COLUMNS, values, strict=True)),
        }
        for trace in traces
        for values in trace.rows.tolist()
    ]
    return write_rows(rows, path)


def run_comparison(
    out: Path,
    *,
    seed: int = 0,
    cases: Sequence[int] = (1, 2, 3),
    severities: Sequence[str] = ("severe", "mild"),
    methods: Sequence[str] = ("passive", "threshold", "active", "random"),
    workers: int = 2,
) -> list[Path]:
    """Fly every (case, severity, method) with `seed` and write the figure and its CSV."""
    from cffdi.episode import METHODS

    unknown = [m for m in methods if m not in METHODS or m == "none"]
    if unknown:
        raise CffdiError(f"--methods: {unknown} are not FDI methods ({', '.join(METHODS[1:])})")
    bad_cases = [c for c in cases if c not in CASES]
    if bad_cases:
        raise CffdiError(f"--cases: {bad_cases} are not cases 1, 2, 3")
    bad = [s for s in severities if s not in ("severe", "mild")]
    if bad:
        raise CffdiError(f"--severities: {bad} are not severe or mild")
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(c, s, m, seed) for c in cases for s in severities for m in methods]
    with ProcessPoolExecutor(max_workers=max(1, workers)) as pool:
        traces = list(pool.map(fly, *zip(*jobs, strict=True)))
    return [
        plot_comparison(traces, out / "comparison.png"),
        write_traces(traces, out / "comparison.csv"),
    ]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m cffdi.comparison", description=__doc__)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cases", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--severities", nargs="+", default=["severe", "mild"])
    parser.add_argument(
        "--methods", nargs="+", default=["passive", "threshold", "active", "random"]
    )
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    try:
        files = run_comparison(
            args.out,
            seed=args.seed,
            cases=args.cases,
            severities=args.severities,
            methods=args.methods,
            workers=args.workers,
        )
    except CffdiError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for f in files:
        print(f"wrote {f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
