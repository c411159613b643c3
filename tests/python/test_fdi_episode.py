"""FDI in the closed loop: the summary keys of DESIGN.md, no false alarm in 10 s without a
fault, and the severe faults isolated correctly, within the paper's 0.4 s of onset on all but
at most one of ten seeds each."""

from __future__ import annotations

import pytest

from cffdi.episode import run_episode
from cffdi.scenario import load_scenario, with_overrides
from cffdi.simulation import Simulation, build_simulation

FDI_KEYS = {"detected_at_s", "isolated_at_s", "isolated_fault", "final_weights", "mean_ei"}
SEEDS = range(10)


def _summary(
    repo_root, default_simulation: Simulation, name: str, method: str, seed: int, **overrides
):
    scenario = with_overrides(load_scenario(repo_root / "scenarios" / f"{name}.toml"), overrides)
    sim = build_simulation(scenario, shape=default_simulation.shape)
    return run_episode(sim, method=method, seed=seed, progress=False).summary


@pytest.mark.parametrize("method", ["passive", "threshold"])
def test_no_false_alarm_without_a_fault(repo_root, default_simulation, method) -> None:
    for seed in SEEDS:
        s = _summary(repo_root, default_simulation, "fault_free", method, seed)
        assert FDI_KEYS <= set(s)
        assert s["duration_s"] == pytest.approx(10.0)
        assert s["detected_at_s"] is None, f"seed {seed}"
        assert s["isolated_fault"] == "none"
        assert s["isolated_at_s"] == pytest.approx(1.0)  # right from the first FDI step


@pytest.mark.parametrize(
    ("name", "method"),
    [
        ("case1_dynamic_scene_severe", "passive"),
        ("case2_sensor_damage_severe", "passive"),
        ("case3_visually_deprived_severe", "passive"),
        ("case1_dynamic_scene_severe", "threshold"),
        ("case2_sensor_damage_severe", "threshold"),
        ("case3_visually_deprived_severe", "threshold"),
    ],
)
def test_severe_faults_isolated_within_the_papers_time(
    repo_root, default_simulation, name, method
) -> None:
    late = []
    for seed in SEEDS:
        s = _summary(repo_root, default_simulation, name, method, seed)
        assert s["isolated_fault"] == s["true_fault"], f"seed {seed}"
        assert s["isolated_at_s"] is not None, f"seed {seed}"
        assert s["detected_at_s"] >= s["fault_onset_s"] - 1e-9, f"seed {seed}"
        if s["isolated_at_s"] - s["fault_onset_s"] > 0.4 + 1e-9:
            late.append(seed)
        weights = s["final_weights"]
        assert abs(sum(weights.values()) - 1.0) < 1e-9
    # The acceptance's rate (19 of 20): the diagnosis does not know the severity, and a severe
    # fault at the edge of its severity prior is isolated late now and then.
    assert len(late) <= 1, f"isolated later than 0.4 s after onset: seeds {late}"


def test_passive_fdi_records_the_ei_of_the_applied_control(repo_root, default_simulation) -> None:
    s = _summary(repo_root, default_simulation, "case2_sensor_damage_severe", "passive", 0)
    assert s["mean_ei"] > 0.0
    assert s["step_time_ms"]["fdi"] > 0.0
    assert max(s["final_weights"], key=s["final_weights"].get) == "sensor_damage"


@pytest.mark.parametrize(
    "name",
    ["case1_dynamic_scene_severe", "case2_sensor_damage_severe", "case3_visually_deprived_severe"],
)
def test_kernel_densities_isolate_the_severe_faults_too(
    repo_root, default_simulation, name
) -> None:
    for seed in range(3):
        s = _summary(repo_root, default_simulation, name, "passive", seed, **{"fdi.density": "kde"})
        assert s["isolated_fault"] == s["true_fault"], f"seed {seed}"
        assert s["isolated_at_s"] - s["fault_onset_s"] <= 0.4 + 1e-9, f"seed {seed}"
        assert s["mean_ei"] > 0.0


def test_episode_plot_shows_the_diagnosis(repo_root, default_simulation, tmp_path) -> None:
    import matplotlib.image

    from cffdi.plots import plot_episode

    scenario = load_scenario(repo_root / "scenarios" / "case3_visually_deprived_severe.toml")
    sim = build_simulation(scenario, shape=default_simulation.shape)
    passive = run_episode(sim, method="passive", seed=0, progress=False)
    without = run_episode(sim, method="none", seed=0, progress=False)
    tall = matplotlib.image.imread(plot_episode(passive, tmp_path / "passive.png"))
    short = matplotlib.image.imread(plot_episode(without, tmp_path / "none.png"))
    # One more panel, for the weights and the isolated fault.
    assert tall.shape[0] > 1.2 * short.shape[0]
