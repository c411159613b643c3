"""Active FDI in the closed loop (cffdi.active): when AF and AB perturb the nominal controller,
that their evidence is PF's, and the files of the comparison and the campaign."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from cffdi.campaign import run_campaign
from cffdi.comparison import run_comparison
from cffdi.episode import EpisodeResult, run_episode
from cffdi.errors import ScenarioError
from cffdi.scenario import load_scenario, scenario_from_dict, with_overrides
from cffdi.simulation import build_simulation

PERTURBATION = [f"perturbation_{a}_nm" for a in "xyz"]


def _episode(repo_root, default_simulation, name: str, method: str, seed: int, **overrides):
    scenario = with_overrides(load_scenario(repo_root / "scenarios" / f"{name}.toml"), overrides)
    sim = build_simulation(scenario, shape=default_simulation.shape)
    return sim, run_episode(sim, method=method, seed=seed, progress=False)


def _probing(result: EpisodeResult, confidence: float, rule: str) -> np.ndarray:
    """The steps after which the rule perturbs: those whose fault is not isolated with
    confidence, and under "declared" only those with a declaration."""
    weights = result.rows[:, [result.columns.index(f"w{j}") for j in (1, 2, 3)]]
    steps = ~np.isnan(weights).any(axis=1)
    declared = result.column("fdi_detected") > 0.5
    sure = declared & (np.max(np.nan_to_num(weights), axis=1) >= confidence)
    return steps & ~sure & (declared if rule == "declared" else True)


@pytest.mark.parametrize("rule", ["always", "declared"])
@pytest.mark.parametrize("method", ["active", "random"])
def test_an_active_method_perturbs_only_while_no_fault_is_isolated_with_confidence(
    repo_root, default_simulation, method, rule
) -> None:
    sim, result = _episode(
        repo_root,
        default_simulation,
        "case3_visually_deprived_severe",
        method,
        3,
        **{"simulation.duration_s": 3.5, "active.simulations": 8, "active.probe": rule},
    )
    perturbed = np.any(result.rows[:, [result.columns.index(c) for c in PERTURBATION]] != 0, axis=1)
    probing = _probing(result, sim.scenario.active.confidence, rule)
    assert not np.any(perturbed & ~probing)
    assert np.any(probing), "this dark scene is declared and unsure for a step"
    if rule == "always":
        onset = result.column("t_s") < sim.scenario.fault.onset_s - 1e-9
        assert np.any(perturbed & onset), "the default rule probes a healthy scene too"
    # The perturbations are the admissible set's: about the camera's x and z, never y.
    assert np.all(result.column("perturbation_y_nm") == 0.0)
    limit = np.asarray(sim.dynamics.spacecraft.max_torque_nm)
    assert np.all(np.abs(result.column("perturbation_x_nm")) <= limit[0] + 1e-12)
    assert result.summary["step_time_ms"]["planning"] > 0.0
    assert result.summary["tracking_error_max"] >= result.summary["tracking_error_rms"]


def test_without_a_declaration_active_fdi_flies_and_weighs_as_pf(
    repo_root, default_simulation
) -> None:
    # Fault-free and probing only once a fault is declared: nothing is, so AF never perturbs and
    # its Diagnoser sees PF's frames.
    overrides = {"simulation.duration_s": 3.0, "active.probe": "declared"}
    _, passive = _episode(repo_root, default_simulation, "fault_free", "passive", 3, **overrides)
    _, active = _episode(repo_root, default_simulation, "fault_free", "active", 3, **overrides)
    assert active.summary["detected_at_s"] is None
    assert np.all(active.rows[:, [active.columns.index(c) for c in PERTURBATION]] == 0.0)
    for column in ("isolated", "max_log_likelihood_ratio", "w1", "ei", "est_p_x_m"):
        np.testing.assert_array_equal(active.column(column), passive.column(column))


def test_the_active_section_refuses_what_cannot_plan(repo_root) -> None:
    base = load_scenario(repo_root / "scenarios" / "default.toml").to_dict()
    for key, value in [
        ("depth", 0),
        ("simulations", 0),
        ("widening", 0.0),
        ("widening", 1.5),
        ("tracking_weight", -1.0),
        ("confidence", 0.0),
        ("hold_frames", 0),
    ]:
        data = {**base, "active": {**base["active"], key: value}}
        with pytest.raises(ScenarioError, match=f"active.{key}"):
            scenario_from_dict(data)


def test_the_comparison_writes_its_figure_and_traces(tmp_path) -> None:
    files = run_comparison(
        tmp_path,
        cases=[2],
        severities=["severe"],
        methods=["passive", "threshold"],
        workers=1,
    )
    assert [f.name for f in files] == ["comparison.png", "comparison.csv"]
    with (tmp_path / "comparison.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert {r["method"] for r in rows} == {"passive", "threshold"}
    # PF isolates the severe sensor damage (δ2) by the end of the flight.
    last = [r for r in rows if r["method"] == "passive"][-1]
    assert float(last["isolated"]) == 2.0


def test_a_campaign_writes_its_confusion_matrices(repo_root, tmp_path) -> None:
    scenarios = [
        repo_root / "scenarios" / f"{name}.toml"
        for name in ("case2_sensor_damage_severe", "fault_free")
    ]
    result = run_campaign(scenarios, ["passive"], [0], tmp_path, workers=1, progress=False)
    assert tmp_path / "confusion.csv" in result.files
    assert tmp_path / "confusion.png" in result.files
    with (tmp_path / "confusion.csv").open() as f:
        rows = list(csv.DictReader(f))
    counts = {(r["true_fault"], r["isolated_fault"]): int(r["episodes"]) for r in rows}
    assert sum(counts.values()) == 2
    assert counts[("sensor_damage", "sensor_damage")] == 1
    assert counts[("none", "none")] == 1
    table = {t.scenario: t for t in result.table}
    assert table["case2_sensor_damage_severe"].correct_at_end == 1.0
    assert table["fault_free"].correct_at_end == 1.0
