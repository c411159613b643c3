"""Every scenario file shipped in scenarios/ is valid, and the paper's cases say what they are."""

from __future__ import annotations

from pathlib import Path

import pytest

from cffdi.scenario import load_scenario, validate_file

SCENARIOS = sorted((Path(__file__).resolve().parents[2] / "scenarios").glob("*.toml"))
NESTED = sorted((Path(__file__).resolve().parents[2] / "scenarios").glob("*/*.toml"))


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_scenario_file_is_valid(path: Path) -> None:
    assert validate_file(path) == []
    assert load_scenario(path).name == path.stem or path.stem == "default"


@pytest.mark.parametrize("path", NESTED, ids=[f"{p.parent.name}/{p.stem}" for p in NESTED])
def test_nested_scenario_file_is_valid(path: Path) -> None:
    assert validate_file(path) == []
    assert load_scenario(path).name == path.stem


def test_the_papers_cases_are_all_there() -> None:
    names = {p.stem for p in SCENARIOS}
    for case in ("case1_dynamic_scene", "case2_sensor_damage", "case3_visually_deprived"):
        for severity in ("severe", "mild"):
            scenario = load_scenario(SCENARIOS[0].parent / f"{case}_{severity}.toml")
            assert f"{case}_{severity}" in names
            assert scenario.fault.severity == severity
            assert scenario.fault.onset_s == 1.5
            assert scenario.fdi.start_s == 1.0
    assert load_scenario(SCENARIOS[0].parent / "fault_free.toml").fault.kind == "none"
