"""The files of a campaign: ``results.csv``, one row per finished episode, appended as each
finishes and read back on a rerun, and ``table.csv``, its summary per scenario and method.
"""

from __future__ import annotations

import contextlib
import csv
import io
import statistics
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cffdi.errors import CffdiError
from cffdi.scenario.perception import FAULT_NAMES

COLUMNS = [
    *("scenario", "method", "seed", "mode", "true_fault", "severity", "fault_onset_s"),
    *("detected_at_s", "isolated_at_s", "isolated_fault", "within_0_4_s", "false_alarm"),
    *("pnp_success_rate", "position_error_rms_m", "attitude_error_rms_deg"),
    *("tracking_error_rms", "tracking_error_max", "mean_ei", "fdi_ms", "planning_ms"),
]
# Wall-clock medians: the only cells that differ between two runs of the same episode.
TIMING_COLUMNS = ("fdi_ms", "planning_ms")
TABLE_COLUMNS = [
    *("scenario", "method", "episodes", "correct_at_end", "within_0_4_s", "false_alarms"),
    *("median_isolation_delay_s", "mean_ei"),
]

Row = dict[str, str]
EpisodeKey = tuple[str, str, int]


@dataclass(frozen=True)
class TableRow:
    """The campaign's outcome for one scenario and method."""

    scenario: str
    method: str
    episodes: int
    correct_at_end: float  # fraction whose last isolated fault is the true one (none included)
    within_0_4_s: float  # fraction; for a fault-free scenario, of episodes without an alarm
    false_alarms: int
    median_isolation_delay_s: float | None  # None without a fault or without an isolation
    mean_ei: float | None  # over the episodes' mean EI; None for a method without one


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
    """The finished rows of a results.csv (none if it does not exist yet).

    A last line without its newline is a row a kill cut short, not a finished episode, and is
    left out (the appender drops it). Anything else that is not this table's (other columns,
    bytes that are not UTF-8, a row of the wrong length, a cell that is not its column's, the
    same episode twice) raises a CffdiError naming the line, and the file is left as is.
    """
    if not path.exists():
        return []
    data = path.read_bytes()
    finished = data[: data.rfind(b"\n") + 1]
    if not finished:
        # Empty, or a header cut short before its newline.
        if _HEADER.startswith(data):
            return []
        finished = data + b"\n"  # not a cut header: its columns are reported below
    try:
        text = finished.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = finished.count(b"\n", 0, exc.start) + 1
        raise _bad(path, line, f"not UTF-8 text (bad byte at offset {exc.start})") from None
    reader = csv.reader(io.StringIO(text, newline=""))
    header = next(reader, [])
    if header != COLUMNS:
        raise CffdiError(
            f"{path} has the columns {header}, not a campaign's {COLUMNS}; it is left "
            "untouched: move it away or choose another output directory"
        )
    rows: list[Row] = []
    lines: dict[EpisodeKey, int] = {}
    for cells in reader:
        line = reader.line_num
        if len(cells) != len(COLUMNS):
            raise _bad(path, line, f"{len(cells)} cells, not the {len(COLUMNS)} columns")
        row = dict(zip(COLUMNS, cells, strict=True))
        for column, cell_text in row.items():
            problem = _CELL_RULES[column](cell_text)
            if problem is not None:
                raise _bad(path, line, f"{column} = {cell_text!r}: {problem}")
        key = row_key(row, path)
        if key in lines:
            raise _bad(path, line, f"episode {key} again (first on line {lines[key]})")
        lines[key] = line
        rows.append(row)
    return rows


def _bad(path: Path, line: int, problem: str) -> CffdiError:
    return CffdiError(
        f"{path}, line {line}: {problem}; the file is left untouched: correct or delete the "
        "line (a rerun flies a deleted episode again), or choose another output directory"
    )


def _choice(*allowed: str) -> Callable[[str], str | None]:
    def check(text: str) -> str | None:
        return None if text in allowed else f"expected one of {', '.join(allowed)}"

    return check


def _float(text: str, *, optional: bool = False) -> str | None:
    if optional and text == "":
        return None
    try:
        float(text)
    except ValueError:
        return "expected a number" + (" or an empty cell" if optional else "")
    return None


def _seed(text: str) -> str | None:
    return None if text.isdigit() and text.isascii() else "expected an integer >= 0"


def _name(text: str) -> str | None:
    return None if text else "expected a name"


_FAULTS = _choice(*FAULT_NAMES)
_CELL_RULES: dict[str, Callable[[str], str | None]] = {
    "scenario": _name,
    "method": _name,
    "seed": _seed,
    "mode": _choice("geometric", "image"),
    "true_fault": _FAULTS,
    "severity": _choice("none", "mild", "severe", "custom"),
    "fault_onset_s": lambda t: _float(t, optional=True),
    "detected_at_s": lambda t: _float(t, optional=True),
    "isolated_at_s": lambda t: _float(t, optional=True),
    "isolated_fault": _FAULTS,
    "within_0_4_s": _choice("True", "False"),
    "false_alarm": _choice("True", "False"),
    "pnp_success_rate": _float,
    "position_error_rms_m": _float,
    "attitude_error_rms_deg": _float,
    "tracking_error_rms": _float,
    "tracking_error_max": _float,
    "mean_ei": lambda t: _float(t, optional=True),
    "fdi_ms": _float,
    "planning_ms": _float,
}
_HEADER = (",".join(COLUMNS) + "\n").encode()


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


def write_results(path: Path, first: Sequence[Row]) -> None:
    """Rewrite `path` with the rows `first` (a campaign's episodes, in plan order) ahead of the
    rows of other campaigns that it holds, in their order, so that a campaign's results.csv is
    the same whatever order its workers finished in. The new file replaces the old one whole,
    so a kill leaves one or the other."""
    ahead = {row_key(row, path) for row in first}
    rest = [row for row in read_results(path) if row_key(row, path) not in ahead]
    partial = path.with_name(path.name + ".partial")
    with partial.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows([*first, *rest])
    partial.replace(path)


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
            eis = [ei for r in group if (ei := _number(r["mean_ei"])) is not None]
            table.append(
                TableRow(
                    scenario=scenario,
                    method=method,
                    episodes=count,
                    correct_at_end=sum(r["isolated_fault"] == r["true_fault"] for r in group)
                    / max(count, 1),
                    within_0_4_s=sum(r["within_0_4_s"] == "True" for r in group) / max(count, 1),
                    false_alarms=sum(r["false_alarm"] == "True" for r in group),
                    median_isolation_delay_s=statistics.median(delays) if delays else None,
                    mean_ei=statistics.fmean(eis) if eis else None,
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
    header = [
        *("scenario", "method", "episodes", "correct at end", "within 0.4 s", "false alarms"),
        *("median delay [s]", "mean EI"),
    ]
    lines = [
        [
            t.scenario,
            t.method,
            str(t.episodes),
            f"{t.correct_at_end:.2f}",
            f"{t.within_0_4_s:.2f}",
            str(t.false_alarms),
            "-" if t.median_isolation_delay_s is None else f"{t.median_isolation_delay_s:.2f}",
            "-" if t.mean_ei is None else f"{t.mean_ei:.4g}",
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
