"""The files and the table of ``cffdi calibrate``: calibration.csv, calibration.json, pit.png."""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path
from typing import Any

from cffdi.calibration import HYPOTHESES, KINDS, SEGMENTS, Calibration, Score
from cffdi.errors import CffdiError
from cffdi.pit import NOMINAL_COVERAGE, PIT_BINS

CSV_COLUMNS = [
    "segment",
    "hypothesis",
    "reference",
    "test",
    "kind",
    "steps",
    "coverage",
    "ks",
    "ks_pvalue",
    "mean_pit",
    "max_bin_deviation",
    "flags",
]
KIND_LABELS = {
    "draws": "the draws' empirical distribution (randomised PIT)",
    "predictive": "the draws + the tests' noise N(0, eps_r^2), the density the diagnosis uses",
}


def output_dir(out: Path) -> Path:
    """Create `out` (with its parents) if needed; a CffdiError if it is a file or unwritable."""
    if out.exists() and not out.is_dir():
        raise CffdiError(f"out {out} exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CffdiError(f"out {out} cannot be created: {exc.strerror or exc}") from exc
    if not os.access(out, os.W_OK | os.X_OK):
        raise CffdiError(f"out {out} is not writable")
    return out


def write_calibration(calibration: Calibration, out: Path) -> list[Path]:
    """Write calibration.csv, calibration.json and pit.png into `out` (created if needed)."""
    from cffdi.calibration_plot import plot_pit

    output_dir(out)
    csv_path, json_path = out / "calibration.csv", out / "calibration.json"
    with csv_path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(CSV_COLUMNS)
        for s in calibration.scores:
            values = {**_values(s), "flags": ";".join(s.flags)}
            writer.writerow([_cell(values[c]) for c in CSV_COLUMNS])
    json_path.write_text(json.dumps(_document(calibration), indent=2) + "\n")
    return [csv_path, json_path, plot_pit(calibration, out / "pit.png")]


def _cell(value: Any) -> str:
    # Empty cells where no number applies (a constant test has no coverage).
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return str(value)


def _values(s: Score) -> dict[str, Any]:
    return {
        "segment": s.segment,
        "hypothesis": s.hypothesis,
        "reference": s.reference,
        "test": s.test,
        "kind": s.kind,
        "steps": s.steps,
        "coverage": s.coverage,
        "ks": s.ks,
        "ks_pvalue": s.ks_pvalue,
        "mean_pit": s.mean_pit,
        "max_bin_deviation": s.max_bin_deviation,
    }


def _number(value: float) -> float | None:
    # JSON has no NaN: null where no number applies.
    return None if math.isnan(value) else value


def _document(calibration: Calibration) -> dict[str, Any]:
    scenario = calibration.scenario
    fault = scenario.fault
    has_fault = fault.kind != "none"
    return {
        "scenario": scenario.name,
        "mode": scenario.mode,
        "true_fault": fault.kind,
        "severity": fault.severity if has_fault else "none",
        "fault_onset_s": fault.onset_s if has_fault else None,
        "seeds": list(calibration.seeds),
        "samples": scenario.fdi.samples,
        "test_noise": list(scenario.fdi.test_noise),
        "unmodelled_noise": [_number(v) for v in calibration.unmodelled_noise],
        "nominal_coverage": NOMINAL_COVERAGE,
        "pit_bins": PIT_BINS,
        "kinds": KIND_LABELS,
        "segments": {
            name: {"steps": calibration.steps[name], "reference": calibration.references[name]}
            for name in SEGMENTS
        },
        "rows": [
            {
                **{k: _number(v) if isinstance(v, float) else v for k, v in _values(s).items()},
                "histogram": list(s.histogram),
                "flags": list(s.flags),
            }
            for s in calibration.scores
        ],
    }


def format_table(calibration: Calibration) -> str:
    """The reference hypothesis' scores, one line per segment x test x kind, with the coverage
    against every hypothesis beside them."""
    scenario = calibration.scenario
    seeds = calibration.seeds
    lines = [
        f"{scenario.name}: {len(seeds)} seed(s) {seeds[0]}..{seeds[-1]}, {scenario.fdi.samples} "
        f"draws per hypothesis and step, nominal coverage {NOMINAL_COVERAGE:.2f}",
        "  "
        + "; ".join(
            f"{name}: {calibration.steps[name]} steps against {calibration.references[name]}"
            if calibration.steps[name]
            else f"{name}: no steps"
            for name in SEGMENTS
        ),
        *(f"  {kind}: {label}" for kind, label in KIND_LABELS.items()),
        "  cover, ks, pit, bin: coverage, KS statistic, mean PIT and max |bin share - 0.1| "
        "against the segment's hypothesis",
        "  " + ", ".join(f"d{h}: coverage against {name}" for h, name in enumerate(HYPOTHESES)),
    ]
    others = "".join(f"{'d' + str(h):>6}" for h in range(len(HYPOTHESES)))
    lines.append(
        f"{'segment':<12}{'test':<5}{'kind':<11}{'steps':>6}{'cover':>7}{'ks':>7}{'pit':>7}"
        f"{'bin':>7} |{others} | flags"
    )
    by_key = {(s.segment, s.hypothesis, s.test, s.kind): s for s in calibration.scores}
    for s in calibration.scores:
        if not s.reference:
            continue
        others = "".join(
            _short(by_key[(s.segment, h, s.test, s.kind)].coverage, 6) for h in HYPOTHESES
        )
        lines.append(
            f"{s.segment:<12}{s.test:<5}{s.kind:<11}{s.steps:>6}{_short(s.coverage, 7)}"
            f"{_short(s.ks, 7)}{_short(s.mean_pit, 7)}{_short(s.max_bin_deviation, 7)} |"
            f"{others} | {','.join(s.flags)}"
        )
    noise = ", ".join(
        f"r{j + 1} {v:.2g}" for j, v in enumerate(calibration.unmodelled_noise) if not math.isnan(v)
    )
    if noise:
        lines.append(
            f"unmodelled noise (fault-free, beyond the delta0 draws): {noise}; "
            f"fdi.test_noise is {', '.join(f'{v:g}' for v in scenario.fdi.test_noise)}"
        )
    return "\n".join(lines)


def _short(value: float, width: int) -> str:
    text = "-" if math.isnan(value) else f"{value:.{2 if width < 7 else 3}f}"
    return f"{text:>{width}}"


__all__ = ["CSV_COLUMNS", "KINDS", "format_table", "output_dir", "write_calibration"]
