"""A campaign survives what happens to real ones: Ctrl-C, SIGKILL to its process or its group
at random moments, a results.csv cut anywhere in its last row; and refuses a results.csv that
is not its own (bytes that are not UTF-8, a tampered cell, the same episode twice) by line."""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

import pytest

from cffdi.campaign_results import COLUMNS, read_results
from cffdi.errors import CffdiError

REPO = Path(__file__).resolve().parents[2]


def _script():
    path = REPO / "scripts" / "campaign_interruptions.py"
    spec = importlib.util.spec_from_file_location("campaign_interruptions", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads process groups in /proc")
def test_kills_and_cuts_lose_and_repeat_no_episode(tmp_path, capsys) -> None:
    # One kill of each kind at a seeded random moment, then a rerun; every cut of the last row.
    argv = ["--rounds", "1", "--kills", "1", "--seeds", "3", "--max-delay", "4"]
    status = _script().main([*argv, "--work", str(tmp_path)])
    out, err = capsys.readouterr()
    assert status == 0, err
    assert re.search(r"3 kills and \d+ cut offsets over 6 episodes: 0 problems", out), out


ROW = {
    **dict.fromkeys(COLUMNS, "0.5"),
    **{"scenario": "s", "method": "passive", "seed": "0", "mode": "geometric"},
    **{"true_fault": "sensor_damage", "severity": "severe", "isolated_fault": "sensor_damage"},
    **{"within_0_4_s": "True", "false_alarm": "False", "detected_at_s": "", "mean_ei": ""},
}


def _write(path: Path, *rows: dict[str, str], tail: bytes = b"") -> Path:
    lines = [",".join(COLUMNS), *(",".join(row[c] for c in COLUMNS) for row in rows)]
    path.write_bytes(("\n".join(lines) + "\n").encode() + tail)
    return path


def test_a_header_cut_short_is_an_empty_table(tmp_path) -> None:
    path = tmp_path / "results.csv"
    for end in range(len(",".join(COLUMNS))):
        path.write_text(",".join(COLUMNS)[:end])
        assert read_results(path) == []


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        ({"within_0_4_s": "maybe"}, "line 3: within_0_4_s = 'maybe': expected one of True, False"),
        (
            {"position_error_rms_m": "far"},
            "line 3: position_error_rms_m = 'far': expected a number",
        ),
        ({"seed": "-1"}, "line 3: seed = '-1': expected an integer >= 0"),
        ({"mode": "rendered"}, "line 3: mode = 'rendered': expected one of geometric, image"),
        ({"true_fault": "gremlins"}, "line 3: true_fault = 'gremlins': expected one of none,"),
        ({}, "line 3: episode ('s', 'passive', 0) again (first on line 2)"),
    ],
)
def test_a_tampered_row_is_named_and_the_file_kept(tmp_path, change, expected) -> None:
    path = _write(tmp_path / "results.csv", ROW, {**ROW, "seed": "0", **change})
    before = path.read_bytes()
    with pytest.raises(CffdiError, match=re.escape(f"{path}, {expected}")):
        read_results(path)
    assert path.read_bytes() == before


def test_bytes_that_are_not_utf8_and_short_rows_are_named(tmp_path) -> None:
    path = _write(tmp_path / "results.csv", ROW, tail=b"s,\xff\xfe,1\n")
    with pytest.raises(CffdiError, match=r"line 3: not UTF-8 text \(bad byte at offset \d+\)"):
        read_results(path)
    _write(path, ROW, tail=b"s,passive,1\n")
    with pytest.raises(CffdiError, match=f"line 3: 3 cells, not the {len(COLUMNS)} columns"):
        read_results(path)
    # Without its newline the same bytes are a row a kill cut short: not finished, not an error.
    _write(path, ROW, tail=b"s,passive,1")
    assert read_results(path) == [ROW]
