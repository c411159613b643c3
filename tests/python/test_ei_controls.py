"""The EI of the admissible controls: the set, one measured point, the figure."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cffdi.ei_controls import CASES, FAULTS, belief_at, controls, fault_ei, main, plot
from cffdi.simulation import Simulation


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


def test_figure(tmp_path: Path) -> None:
    rows = [
        {"case": c, "control": n, "frames": k, "ei_w": 100.0 + k, "ei_w_sd": 3.0}
        for c in CASES
        for n in controls(0.01)
        for k in (1, 5)
    ]
    assert plot(rows, tmp_path / "ei.png").stat().st_size > 10_000


def test_bad_arguments_are_usage_errors(tmp_path: Path) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["--out", str(tmp_path), "--frames", "0"])
    assert exit_info.value.code == 2
