"""Acceptance of the perception pipeline in closed loop: accuracy in image mode, agreement of
the two truth modes, and the signatures of the three faults in the reliability tests."""

from __future__ import annotations

import numpy as np
import pytest

from cffdi.episode import EpisodeResult, run_episode
from cffdi.scenario import Scenario
from cffdi.simulation import Simulation, build_simulation

SEEDS = (0, 1, 2)


def _run(base: Scenario, shape_sim: Simulation, overrides: dict, seed: int) -> EpisodeResult:
    sim = build_simulation(base.with_overrides(overrides), shape=shape_sim.shape)
    return run_episode(sim, seed=seed, progress=False)


@pytest.fixture(scope="module")
def image_run(default_scenario: Scenario, default_simulation: Simulation) -> EpisodeResult:
    return _run(default_scenario, default_simulation, {"mode": "image"}, seed=0)


@pytest.fixture(scope="module")
def geometric_run(default_scenario: Scenario, default_simulation: Simulation) -> EpisodeResult:
    return _run(default_scenario, default_simulation, {}, seed=0)


def test_image_mode_fault_free_navigation_is_accurate(image_run: EpisodeResult) -> None:
    s = image_run.summary
    assert s["frames"] == 101
    assert s["pnp_success_rate"] >= 0.95
    assert s["position_error_rms_m"] < 0.01 * s["mean_range_m"]
    assert s["attitude_error_rms_deg"] < 0.2


def test_geometric_mode_fault_free_navigation_is_accurate(geometric_run: EpisodeResult) -> None:
    s = geometric_run.summary
    assert s["pnp_success_rate"] >= 0.99
    assert s["position_error_rms_m"] < 0.005 * s["mean_range_m"]
    assert s["attitude_error_rms_deg"] < 0.1


# Agreement of the two truth modes on the fault-free means of r. The modes share the camera,
# the map and the pipeline; they differ in how features come about (projected keypoints with
# 0.5 px noise against OpenCV corners on rendered marks with sensor noise), so the
# feature count differs by the detector's recall and the motion tests by the estimate's
# noise. Tolerances, in units of r: r1 0.1, the stationary test 0.1, the motion tests 0.05.
AGREEMENT = (0.10, 0.10, 0.05, 0.05, 0.05, 0.05)


def test_geometric_and_image_modes_agree_on_healthy_tests(
    geometric_run: EpisodeResult, image_run: EpisodeResult
) -> None:
    geo = np.nanmean(geometric_run.reliability(), axis=0)
    img = np.nanmean(image_run.reliability(), axis=0)
    for j, tolerance in enumerate(AGREEMENT):
        assert abs(geo[j] - img[j]) < tolerance, (j + 1, geo, img)


def _fault_effects(base: Scenario, shape_sim: Simulation, kind: str) -> list[tuple]:
    """Per seed: (difference of the mean r, Cohen's d) between the faulty and the fault-free
    episode over the frames with the fault on; the same seed gives both the same noise."""
    effects = []
    overrides = {"simulation.duration_s": 4.0, "fault.onset_s": 1.5}
    for seed in SEEDS:
        f = _run(base, shape_sim, {**overrides, "fault.kind": kind}, seed)
        h = _run(base, shape_sim, overrides, seed)
        on = f.column("fault_active") > 0.5
        rf, rh = f.reliability()[on], h.reliability()[on]
        diff = np.nanmean(rf, axis=0) - np.nanmean(rh, axis=0)
        pooled = np.sqrt(0.5 * (np.nanvar(rf, axis=0) + np.nanvar(rh, axis=0)))
        effects.append((diff, diff / np.maximum(pooled, 1e-9)))
    return effects


# Minimum effect on every seed: the mean rises by at least 0.03 in r and by 1.5 pooled standard
# deviations (Cohen's d). r is a tanh of the statistic, so a large change of a statistic far
# from its scale can be a small change of r: r1 under delta_1 moves by about 0.04.
MIN_DIFFERENCE = 0.03
MIN_COHEN_D = 1.5
UNMOVED = 0.05


@pytest.mark.parametrize(
    ("kind", "raised", "unmoved"),
    [
        ("dynamic_scene", (1, 3, 5, 6), ()),
        ("sensor_damage", (2,), ()),
        ("visually_deprived", (1,), (3, 5)),
    ],
)
def test_each_severe_fault_moves_the_tests_the_paper_says(
    default_scenario: Scenario,
    default_simulation: Simulation,
    kind: str,
    raised: tuple[int, ...],
    unmoved: tuple[int, ...],
) -> None:
    for diff, cohen in _fault_effects(default_scenario, default_simulation, kind):
        for j in raised:
            assert diff[j - 1] > MIN_DIFFERENCE, (kind, f"r{j}", diff)
            assert cohen[j - 1] > MIN_COHEN_D, (kind, f"r{j}", cohen)
        for j in unmoved:
            assert abs(diff[j - 1]) < UNMOVED, (kind, f"r{j}", diff)


def test_image_mode_at_128_px_reports_no_pose_it_cannot_support(
    default_scenario: Scenario, default_simulation: Simulation
) -> None:
    # At 128 x 128 px RANSAC's consensus was 6-10 of 20-40 associations, on poses 150-320 m off
    # that the status called ok and the filter, after two rejections, restarted at.
    overrides = {
        "mode": "image",
        "camera.width": 128,
        "camera.height": 128,
        "simulation.duration_s": 2.0,
    }
    run = _run(default_scenario, default_simulation, overrides, seed=0)
    ok = run.column("pose_status") == 0
    inliers, associated = run.column("inliers"), run.column("associated")
    assert (inliers[ok] >= 0.4 * associated[ok]).all()
    assert run.summary["pnp_success_rate"] < 0.5
    assert run.summary["position_error_rms_m"] < 0.01 * run.summary["mean_range_m"]
