"""The files of an episode: summary.json and timeseries.csv (DESIGN.md's contract)."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from cffdi.episode import EpisodeResult


def _cell(value: float) -> str:
    # Empty cells for "not yet defined" (the reliability tests before the window fills).
    return "" if math.isnan(value) else repr(float(value))


def write_rows(rows: Sequence[Mapping[str, object]], path: Path) -> Path:
    """A CSV of one row per mapping, the first one's keys as the header."""
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return path


def write_outputs(result: EpisodeResult, out_dir: Path) -> list[Path]:
    """Write summary.json and timeseries.csv into `out_dir` (created if needed)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    summary_path = out_dir / "summary.json"
    series_path = out_dir / "timeseries.csv"
    summary_path.write_text(json.dumps(result.summary, indent=2) + "\n")
    with series_path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(result.columns)
        writer.writerows([[_cell(v) for v in row] for row in result.rows])
    return [summary_path, series_path]


def read_timeseries(path: Path) -> tuple[list[str], NDArray[np.float64]]:
    """Read a timeseries.csv written by :func:`write_outputs` (empty cells become NaN)."""
    with path.open(newline="") as f:
        reader = csv.reader(f)
        columns = next(reader)
        rows = [[float(v) if v else math.nan for v in row] for row in reader]
    return columns, np.array(rows, dtype=np.float64).reshape(-1, len(columns))
