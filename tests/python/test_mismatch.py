"""The mismatch sweep: its scenario variants, table and figure (the flights are campaign's)."""

from __future__ import annotations

from pathlib import Path

import pytest

from cffdi.mismatch import KNOBS, main, plot, write_scenarios
from cffdi.outputs import write_rows
from cffdi.scenario import load_scenario


def test_one_valid_scenario_per_knob_value_with_its_mismatch(tmp_path: Path) -> None:
    made = write_scenarios(tmp_path)
    assert len(made) == sum(len(k.values) for k in KNOBS)
    for name, (knob, value) in made.items():
        scenario = load_scenario(tmp_path / f"{name}.toml")
        assert scenario.name == name
        assert getattr(scenario.mismatch, knob.key) == value
        assert scenario.fault.kind != "none"


def test_table_and_figure(tmp_path: Path) -> None:
    rows = [
        {
            "knob": k.key,
            "value": v,
            "case": k.case,
            "flights": 3,
            "within_0_4_s": 1.0 - i / 4,
            "correct_at_end": 1.0,
        }
        for k in KNOBS
        for i, v in enumerate(k.values)
    ]
    assert write_rows(rows, tmp_path / "m.csv").read_text().startswith("knob,value,case")
    assert plot(rows, tmp_path / "m.png").stat().st_size > 10_000


def test_bad_seed_count_is_a_usage_error(tmp_path: Path) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["--out", str(tmp_path), "--seeds", "0"])
    assert exit_info.value.code == 2
