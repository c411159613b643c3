"""Closed-loop episodes and the ``cffdi`` command line."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from cffdi import CffdiError
from cffdi.cli import main
from cffdi.episode import COLUMNS, run_episode
from cffdi.outputs import read_timeseries, write_outputs
from cffdi.scenario import Scenario
from cffdi.scenario.load import with_overrides
from cffdi.simulation import Simulation, build_simulation

SUMMARY_KEYS = {
    "scenario",
    "method",
    "seed",
    "mode",
    "true_fault",
    "severity",
    "fault_onset_s",
    "pnp_success_rate",
    "position_error_rms_m",
    "attitude_error_rms_deg",
    "tracking_error_rms",
    "step_time_ms",
}


def test_fault_free_episode_keeps_the_camera_on_the_centre(default_simulation: Simulation) -> None:
    result = run_episode(default_simulation, seed=0, progress=False)
    assert result.rows.shape == (default_simulation.frame_count, len(COLUMNS))
    assert result.rows.shape[0] == 101  # 10 s at 10 Hz, both ends
    np.testing.assert_allclose(np.diff(result.column("t_s")), 0.1, atol=1e-12)
    # Process noise of 1e-5 rad/s per 20 ms step against a 0.8 rad/s loop: hundredths of a degree.
    assert result.summary["pointing_error_max_deg"] < 0.05
    q = result.rows[:, [COLUMNS.index(f"q_{a}") for a in "wxyz"]]
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    assert SUMMARY_KEYS <= set(result.summary)
    assert result.summary["true_fault"] == "none"


def test_a_seed_gives_the_same_numbers(default_simulation: Simulation) -> None:
    a = run_episode(default_simulation, seed=3, progress=False)
    b = run_episode(default_simulation, seed=3, progress=False)
    c = run_episode(default_simulation, seed=4, progress=False)
    np.testing.assert_array_equal(np.nan_to_num(a.rows), np.nan_to_num(b.rows))
    assert not np.array_equal(np.nan_to_num(a.rows), np.nan_to_num(c.rows))


def test_initial_pointing_error_is_removed_by_the_controller(
    default_scenario: Scenario, default_simulation: Simulation
) -> None:
    scenario = default_scenario.with_overrides({"spacecraft.initial_pointing_error_deg": 10.0})
    sim = build_simulation(scenario, shape=default_simulation.shape)
    pointing = run_episode(sim, seed=0, progress=False).column("pointing_error_deg")
    assert pointing[0] == pytest.approx(10.0, rel=1e-9)
    assert pointing[-1] < 0.1
    assert np.all(pointing[:-1] >= 0.0)


def test_outputs_round_trip(tmp_path: Path, default_simulation: Simulation) -> None:
    result = run_episode(default_simulation, seed=1, progress=False)
    files = write_outputs(result, tmp_path / "out")
    assert [f.name for f in files] == ["summary.json", "timeseries.csv"]
    columns, rows = read_timeseries(tmp_path / "out" / "timeseries.csv")
    assert columns == COLUMNS
    np.testing.assert_array_equal(np.isnan(rows), np.isnan(result.rows))
    np.testing.assert_array_equal(np.nan_to_num(rows), np.nan_to_num(result.rows))
    assert json.loads((tmp_path / "out" / "summary.json").read_text()) == result.summary


def test_unknown_method_and_bad_seed_are_errors(default_simulation: Simulation) -> None:
    with pytest.raises(CffdiError, match="method"):
        run_episode(default_simulation, method="oracle")
    with pytest.raises(CffdiError, match="seed"):
        run_episode(default_simulation, seed=-1)


SMALL = """
name = "small"
[simulation]
duration_s = 1.0
[world]
subdivisions = 4
landmarks = 50
[camera]
width = 128
height = 128
"""


def test_cli_run_writes_summary_series_and_plots(tmp_path: Path, capsys) -> None:
    scenario = tmp_path / "small.toml"
    scenario.write_text(SMALL)
    assert main(["run", str(scenario), "--seed", "2", "--out", str(tmp_path / "run")]) == 0
    out = tmp_path / "run"
    for name in ("summary.json", "timeseries.csv", "view.png", "episode.png"):
        assert (out / name).stat().st_size > 0, name
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "small" and summary["seed"] == 2 and summary["frames"] == 11
    assert "pointing error rms" in capsys.readouterr().out


def test_cli_validate_names_every_bad_key(tmp_path: Path, capsys) -> None:
    good = tmp_path / "good.toml"
    good.write_text(SMALL)
    bad = tmp_path / "bad.toml"
    bad.write_text('mode = "video"\n[camera]\nwidht = 3\nfov_deg = 500.0\n')
    assert main(["validate", str(good)]) == 0
    assert main(["validate", str(good), str(bad)]) == 1
    err = capsys.readouterr().err
    for key in ("mode", "camera.widht", "camera.fov_deg"):
        assert key in err
    assert "did you mean 'camera.width'" in err


def test_cli_run_reports_a_bad_scenario_without_a_traceback(tmp_path: Path, capsys) -> None:
    assert main(["run", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o")]) == 1
    assert "missing.toml" in capsys.readouterr().err
    assert (
        main(
            [
                "run",
                str(tmp_path / "missing.toml"),
                "--method",
                "oracle",
                "--out",
                str(tmp_path / "o"),
            ]
        )
        == 2
    )


def test_cli_distributions_draws_both_views(tmp_path: Path, capsys) -> None:
    scenario = tmp_path / "small.toml"
    scenario.write_text(SMALL)
    out = tmp_path / "fig3.png"
    assert main(["distributions", str(scenario), "--out", str(out), "--samples", "20"]) == 0
    assert out.stat().st_size > 0
    text = capsys.readouterr().out
    for fault in ("none", "dynamic_scene", "sensor_damage", "visually_deprived"):
        assert text.count(f"{fault}: mean r") == 2
    assert main(["distributions", str(scenario), "--out", str(out), "--samples", "1"]) == 2


def test_a_mismatched_truth_spins_about_a_tilted_axis(default_simulation: Simulation) -> None:
    # The scenario's mismatch section reaches the truth only: the hypotheses keep the optical
    # axis, the truth's disturbance turns the body about an axis 30 degrees off it.
    scenario = with_overrides(
        default_simulation.scenario,
        {
            "fault.kind": "dynamic_scene",
            "fault.onset_s": 0.5,
            "simulation.duration_s": 2.0,
            "mismatch.spin_axis_tilt_deg": 30.0,
        },
    )
    sim = replace(default_simulation, scenario=scenario)
    assert sim.fault_variant.spin_axis_tilt_rad == pytest.approx(np.radians(30.0))
    result = run_episode(sim, seed=1, progress=False)
    rate = result.rows[-1, [result.columns.index(f"omega_{a}_rad_s") for a in "xyz"]]
    tilt = np.degrees(np.arccos(abs(rate[2]) / np.linalg.norm(rate)))
    assert np.linalg.norm(rate) > 0.1
    assert 20.0 < tilt < 40.0
