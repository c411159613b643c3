"""--set on the commands that fly one scenario: the overrides apply and name the scenario in the
outputs, as in a campaign, and a malformed or unknown key is refused before anything flies."""

from __future__ import annotations

import json
from pathlib import Path

from cffdi.cli import main

REPO = Path(__file__).resolve().parents[2]
FAULT_FREE = REPO / "scenarios" / "fault_free.toml"
SHORT = ["--set", "simulation.duration_s=2.0", "--set", "fdi.start_s=1.0"]


def test_run_applies_and_names_its_overrides(tmp_path, capsys) -> None:
    out = tmp_path / "run"
    assert main(["run", str(FAULT_FREE), "--out", str(out), "--no-plots", *SHORT]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "fault_free[simulation.duration_s=2.0,fdi.start_s=1.0]"
    assert summary["duration_s"] == 2.0
    capsys.readouterr()
    assert main(["run", str(FAULT_FREE), "--out", str(out), "--set", "fdi.tau"]) == 2
    assert "an override is KEY=VALUE" in capsys.readouterr().err
    assert main(["run", str(FAULT_FREE), "--out", str(out), "--set", "fdi.taux=3"]) == 1
    assert "did you mean 'fdi.tau'" in capsys.readouterr().err


def test_calibrate_applies_and_names_its_overrides(tmp_path, capsys) -> None:
    out = tmp_path / "cal"
    argv = ["calibrate", str(FAULT_FREE), "--seeds", "1", "--out", str(out), "--no-progress"]
    assert main([*argv, *SHORT]) == 0
    report = json.loads((out / "calibration.json").read_text())
    assert report["scenario"] == "fault_free[simulation.duration_s=2.0,fdi.start_s=1.0]"
    capsys.readouterr()
    assert main([*argv, "--set", "=3"]) == 2
    assert "an override is KEY=VALUE" in capsys.readouterr().err
