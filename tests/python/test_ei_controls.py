"""The EI of the admissible controls: the set, a control that separates the hypotheses, the
figure."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cffdi.ei_controls import CASES, FAULTS, belief_at, controls, fault_ei, main, plot
from cffdi.scenario import load_scenario
from cffdi.simulation import Simulation, build_simulation


def test_the_admissible_set_is_the_papers() -> None:
    u = controls(0.01)
    assert list(u) == ["0", "+x", "-x", "+z", "-z"]
    np.testing.assert_array_equal(u["-z"], [0.0, 0.0, -0.01])
    assert all(v[1] == 0.0 for v in u.values())  # y is kept for pointing


def test_fault_ei_is_finite_positive_and_deterministic(default_simulation: Simulation) -> None:
    step = belief_at(default_simulation, 1.0)
    a = fault_ei(default_simulation, step, controls(0.01)["+x"], 3, seed=2)
    b = fault_ei(default_simulation, step, controls(0.01)["+x"], 3, seed=2)
    assert a.shape == (len(FAULTS),)
    assert np.isfinite(a).all() and (a > 0).all()
    np.testing.assert_array_equal(a, b)


def test_a_torque_about_the_optical_axis_separates_a_mild_dynamic_scene(
    repo_root: Path, default_simulation: Simulation
) -> None:
    # Mild Case 1, 0.3 s after onset, at the scenario's default FDI configuration: the spin's
    # disturbance cancels the wheels about z, so a torque there turns the camera under every
    # hypothesis but δ1. One frame of +u z_C raises EI(u | δ1) over the null control's. Paired
    # over seeds (the Diagnoser's common random numbers) the difference is measured at about
    # seven standard errors; asserted at three, and on all but one seed of twelve.
    scenario = load_scenario(repo_root / "scenarios" / "case1_dynamic_scene_mild.toml")
    sim = build_simulation(scenario, shape=default_simulation.shape)
    step = belief_at(sim, scenario.fault.onset_s + 0.3)
    u = controls(0.01)
    delta1 = FAULTS.index("dynamic_scene")
    gain = np.array(
        [
            fault_ei(sim, step, u["+z"], 1, seed)[delta1]
            - fault_ei(sim, step, u["0"], 1, seed)[delta1]
            for seed in range(12)
        ]
    )
    standard_error = gain.std(ddof=1) / np.sqrt(gain.size)
    assert gain.mean() > 3.0 * standard_error, (gain.mean(), standard_error)
    assert np.sum(gain > 0.0) >= 11, gain


def test_figure(tmp_path: Path) -> None:
    per_fault = {f"ei_{f}": 100.0 * (j + 1) for j, f in enumerate(FAULTS)}
    spread = {f"ei_{f}_sd": 3.0 for f in FAULTS}
    rows = [
        {"case": c, "control": n, "frames": k, "ei_w": 100.0 + k, "ei_w_sd": 3.0}
        | per_fault
        | spread
        for c in CASES
        for n in controls(0.01)
        for k in (1, 5)
    ]
    assert plot(rows, tmp_path / "ei.png").stat().st_size > 10_000


def test_bad_arguments_are_usage_errors(tmp_path: Path) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["--out", str(tmp_path), "--frames", "0"])
    assert exit_info.value.code == 2
