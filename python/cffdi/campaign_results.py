"""The files of a campaign: ``results.csv``, one row per finished episode, appended as each
finishes and read back on a rerun, and ``table.csv``, its summary per scenario and method.
"""

from __future__ import annotations

import contextlib
import csv
import statistics
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cffdi.errors import CffdiError

COLUMNS = [
    *("scenario", "method", "seed", "mode", "true_fault", "severity", "fault_onset_s"),
    *("detected_at_s", "isolated_at_s", "isolated_fault", "within_0_4_s", "false_alarm"),
    *("pnp_success_rate", "position_error_rms_m", "attitude_error_rms_deg"),
    *("tracking_error_rms", "mean_ei", "fdi_ms"),
]
# Wall-clock medians: the only cells that differ between two runs of the same episode.
TIMING_COLUMNS = ("fdi_ms",)
TABLE_COLUMNS = [
    *("scenario", "method", "episodes", "within_0_4_s", "false_alarms"),
    "median_isolation_delay_s",
]

Row = dict[str, str]
EpisodeKey = tuple[str, str, int]


@dataclass(frozen=True)
class TableRow:
    """The campaign's outcome for one scenario and method."""

    scenario: str
    method: str
    episodes: int
    within_0_4_s: float  # fraction; for a fault-free scenario, of episodes without an alarm
    false_alarms: int
    median_isolation_delay_s: float | None  # None without a fault or without an isolation


def cell(value: Any) -> str:
    """A value as a CSV cell: empty for None, True/False, floats exactly (they round-trip)."""
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _number(text: str) -> float | None:
    return float(text) if text else None


def read_results(path: Path) -> list[Row]:
    """The rows of a results.csv (none if it does not exist yet).

    Raises CffdiError if the file has other columns: it is not this table, so it is left as is.
    """
    if not path.exists() or path.stat().st_size == 0:
        return []
    with path.open(newline="") as f:
        reader = csv.reader(f)
        header = next(reader, [])
        if header != COLUMNS:
            raise CffdiError(
                f"{path} has the columns {header}, not a campaign's {COLUMNS}; it is left "
                "untouched: move it away or choose another output directory"
            )
        # A row cut short by a kill mid-write is not a finished episode.
        return [
            dict(zip(COLUMNS, cells, strict=True)) for cells in reader if len(cells) == len(COLUMNS)
        ]


def row_key(row: Row, path: Path) -> EpisodeKey:
    """(scenario, method, seed) of a row read from `path`."""
    try:
        return (row["scenario"], row["method"], int(row["seed"]))
    except ValueError:
        raise CffdiError(f"{path}: bad seed {row['seed']!r} in the row {row}") from None


@contextlib.contextmanager
def appender(path: Path) -> Iterator[Callable[[Row], None]]:
    """A function that appends one row and flushes it, so that a kill loses no finished row."""
    _drop_unfinished_line(path)
    with path.open("a", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS, lineterminator="\n")
        if f.tell() == 0:
            writer.writeheader()
            f.flush()

        def append(row: Row) -> None:
            writer.writerow(row)
            f.flush()

        yield append


def _drop_unfinished_line(path: Path) -> None:
    # A kill mid-write can leave a line without its newline; appending to it would merge two
    # rows into one bad row.
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with path.open("r+b") as f:
            f.truncate(data.rfind(b"\n") + 1)


def summarise(
    rows: Sequence[Row], scenarios: Sequence[str], methods: Sequence[str]
) -> list[TableRow]:
    """One table row per scenario and method, in the order given."""
    table = []
    for scenario in scenarios:
        for method in methods:
            group = [r for r in rows if r["scenario"] == scenario and r["method"] == method]
            delays = [
                isolated - onset
                for r in group
                if (isolated := _number(r["isolated_at_s"])) is not None
                and (onset := _number(r["fault_onset_s"])) is not None
            ]
            count = len(group)
            table.append(
                TableRow(
                    scenario=scenario,
                    method=method,
                    episodes=count,
                    within_0_4_s=sum(r["within_0_4_s"] == "True" for r in group) / max(count, 1),
                    false_alarms=sum(r["false_alarm"] == "True" for r in group),
                    median_isolation_delay_s=statistics.median(delays) if delays else None,
                )
            )
    return table


def write_table(table: Sequence[TableRow], path: Path) -> Path:
    """Write table.csv (TABLE_COLUMNS)."""
    with path.open("w", newline="") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(TABLE_COLUMNS)
        writer.writerows([[cell(getattr(t, c)) for c in TABLE_COLUMNS] for t in table])
    return path


def format_table(table: Sequence[TableRow]) -> str:
    """The table as aligned text, for a terminal."""
    header = ["scenario", "method", "episodes", "within 0.4 s", "false alarms", "median delay [s]"]
    lines = [
        [
            t.scenario,
            t.method,
            str(t.episodes),
            f"{t.within_0_4_s:.2f}",
            str(t.false_alarms),
            "-" if t.median_isolation_delay_s is None else f"{t.median_isolation_delay_s:.2f}",
        ]
        for t in table
    ]
    widths = [max(len(row[i]) for row in [header, *lines]) for i in range(len(header))]

    def line(cells: list[str]) -> str:
        # Names flush left, numbers flush right.
        padded = [
            text.ljust(width) if i < 2 else text.rjust(width)
            for i, (text, width) in enumerate(zip(cells, widths, strict=True))
        ]
        return "  ".join(padded).rstrip()

    return "\n".join(line(cells) for cells in [header, *lines])
