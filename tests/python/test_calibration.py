"""Calibration of the counterfactual model: the PIT and coverage against scipy on synthetic
data, the per-FDI-step hook of the episode, and ``cffdi calibrate`` end to end."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import kstest, norm, percentileofscore

from cffdi.calibration import (
    HYPOTHESES,
    SEGMENTS,
    SeedPredictions,
    calibrate,
    prediction_sampler,
    score,
    unmodelled_noise,
)
from cffdi.calibration_report import CSV_COLUMNS
from cffdi.cli import main
from cffdi.diagnosis import make_diagnoser
from cffdi.episode import run_episode
from cffdi.errors import CffdiError
from cffdi.pit import coverage, draws_pit, predictive_pit, uniformity
from cffdi.scenario import load_scenario, with_overrides
from cffdi.simulation import build_simulation

STEPS, DRAWS = 4000, 30  # the Diagnoser's 30 draws: coverage must be nominal at that N


def _same_law(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    return rng.normal(size=(STEPS, DRAWS)), rng.normal(size=STEPS)


def test_predictive_pit_is_the_mean_normal_cdf_over_the_draws() -> None:
    rng = np.random.default_rng(1)
    draws, observed = rng.normal(size=(50, 7)), rng.normal(size=50)
    expected = norm.cdf((observed[:, None] - draws) / 0.3).mean(axis=1)
    np.testing.assert_allclose(predictive_pit(draws, observed, 0.3), expected, rtol=1e-12)


def test_draws_pit_lies_between_scipys_strict_and_weak_percentiles() -> None:
    rng = np.random.default_rng(2)
    draws = rng.integers(0, 4, size=(40, DRAWS)).astype(float)  # many ties
    observed = rng.integers(0, 4, size=40).astype(float)
    low = draws_pit(draws, observed, np.zeros(40))
    high = draws_pit(draws, observed, np.ones(40))
    for s in range(40):
        strict = percentileofscore(draws[s], observed[s], kind="strict") / 100 * DRAWS
        weak = percentileofscore(draws[s], observed[s], kind="weak") / 100 * DRAWS
        # The observation counts itself among the N + 1 values.
        assert low[s] == pytest.approx(strict / (DRAWS + 1))
        assert high[s] == pytest.approx((weak + 1) / (DRAWS + 1))


def test_draws_from_the_observations_law_give_nominal_coverage_and_uniform_pit() -> None:
    rng = np.random.default_rng(3)
    draws, observed = _same_law(rng)
    eps = 0.2
    # The predictive adds the noise to each draw, so the observation carries it too. Unlike the
    # rank, it does not count the observation among the draws: only many draws make it exact.
    many = rng.normal(size=(STEPS, 10 * DRAWS))
    pits = {
        "draws": draws_pit(draws, observed, rng.random(STEPS)),
        "predictive": predictive_pit(many, observed + eps * rng.normal(size=STEPS), eps),
    }
    for kind, pit in pits.items():
        assert coverage(pit) == pytest.approx(0.90, abs=0.02), kind
        fit = uniformity(pit)
        assert fit.ks == pytest.approx(kstest(pit, "uniform").statistic)
        assert fit.ks < 0.03, kind
        assert fit.mean == pytest.approx(0.5, abs=0.02), kind
        assert fit.max_bin_deviation < 0.02, kind
        assert sum(fit.histogram) == pytest.approx(1.0)


def test_shifted_observations_fall_outside_the_interval() -> None:
    rng = np.random.default_rng(4)
    draws, observed = _same_law(rng)
    for pit in (
        draws_pit(draws, observed + 2.0, rng.random(STEPS)),
        predictive_pit(draws, observed + 2.0, 0.1),
    ):
        assert coverage(pit) < 0.55
        assert uniformity(pit).mean > 0.8
        assert uniformity(pit).ks > 0.4


def test_an_atom_shared_by_draws_and_observations_gives_a_uniform_randomised_pit() -> None:
    rng = np.random.default_rng(5)

    def atom_law(size: tuple[int, ...] | int) -> np.ndarray:
        # Exactly 0 half the time (r2 without stationary pixels), else uniform on (0, 1).
        return np.where(rng.random(size) < 0.5, 0.0, rng.random(size))

    draws, observed = atom_law((STEPS, DRAWS)), atom_law(STEPS)
    pit = draws_pit(draws, observed, rng.random(STEPS))
    assert coverage(pit) == pytest.approx(0.90, abs=0.02)
    assert uniformity(pit).ks < 0.03
    # Without the randomisation the atom piles the PIT into one end.
    assert uniformity(draws_pit(draws, observed, np.ones(STEPS))).ks > 0.2


def test_bad_pit_input_names_the_argument() -> None:
    draws = np.zeros((3, 5))
    with pytest.raises(CffdiError, match="observed"):
        draws_pit(draws, np.zeros(4), np.zeros(3))
    with pytest.raises(CffdiError, match="u must"):
        draws_pit(draws, np.zeros(3), np.full(3, 2.0))
    with pytest.raises(CffdiError, match="draws"):
        predictive_pit(np.full((3, 5), np.nan), np.zeros(3), 0.1)
    with pytest.raises(CffdiError, match="noise"):
        predictive_pit(draws, np.zeros(3), 0.0)
    with pytest.raises(CffdiError, match="pit"):
        coverage(np.array([]))


def test_scores_flag_constant_and_shifted_tests() -> None:
    rng = np.random.default_rng(6)
    steps, tests = 400, 6
    draws = rng.normal(0.5, 0.1, size=(steps, len(HYPOTHESES), DRAWS, tests))
    observed = rng.normal(0.5, 0.1, size=(steps, tests))
    draws[..., 1], observed[:, 1] = 0.0, 0.0  # exactly constant
    observed[:, 2] += 0.5  # far above every prediction
    segment = np.zeros(steps, dtype=np.int64)
    predictions = [SeedPredictions(0, np.arange(steps) * 0.1, segment, observed, draws)]
    scores = {
        (s.hypothesis, s.test, s.kind): s for s in score(predictions, np.full(tests, 0.01), 0)
    }
    assert len(scores) == len(HYPOTHESES) * tests * 2
    for kind in ("draws", "predictive"):
        calibrated = scores[("none", "r1", kind)]
        assert calibrated.reference and calibrated.flags == ()
        assert calibrated.coverage == pytest.approx(0.9, abs=0.05)
        constant = scores[("none", "r2", kind)]
        assert constant.flags == ("constant",) and np.isnan(constant.coverage)
        assert scores[("none", "r3", kind)].flags == ("narrow", "predicts_low")
    assert not scores[("dynamic_scene", "r1", "draws")].reference


@pytest.fixture(scope="module")
def short_scenario_file(repo_root: Path, tmp_path_factory) -> Path:
    """Case 2, severe, cut to 2.5 s: 5 fault-free FDI steps and 11 after onset per seed."""
    text = (repo_root / "scenarios" / "case2_sensor_damage_severe.toml").read_text()
    assert "duration_s = 6.0" in text
    path = tmp_path_factory.mktemp("scenario") / "short.toml"
    path.write_text(
        text.replace("duration_s = 6.0", "duration_s = 2.5").replace(
            'name = "case2_sensor_damage_severe"', 'name = "calibration_short"'
        )
    )
    return path


def test_prediction_sampler_is_the_diagnosers(default_simulation) -> None:
    ours = prediction_sampler(default_simulation).config
    theirs = make_diagnoser(default_simulation).sampler.config
    for field in ("samples", "steps_per_frame", "dt", "severity_low", "severity_high"):
        assert getattr(ours, field) == getattr(theirs, field), field


def test_the_hook_sees_every_fdi_step_and_changes_nothing(
    short_scenario_file: Path, default_simulation
) -> None:
    sim = build_simulation(load_scenario(short_scenario_file), shape=default_simulation.shape)
    calls = []
    passive = run_episode(sim, method="passive", seed=3, progress=False, on_fdi_step=calls.append)
    fdi_times = passive.column("t_s")[~np.isnan(passive.column("isolated"))]
    np.testing.assert_allclose([c.t for c in calls], fdi_times)
    r = passive.reliability()[~np.isnan(passive.column("isolated"))]
    np.testing.assert_array_equal(np.stack([c.r for c in calls]), r)
    assert [c.fault_active for c in calls] == [sim.fault_active(c.t) for c in calls]
    assert calls[0].belief.shape == (13,) and calls[0].covariance.shape == (12, 12)
    plain = run_episode(sim, method="none", seed=3, progress=False)
    hooked = run_episode(sim, method="none", seed=3, progress=False, on_fdi_step=lambda _: None)
    np.testing.assert_array_equal(plain.rows, hooked.rows)


def test_calibrate_writes_its_files(short_scenario_file: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "cal"
    args = ["calibrate", str(short_scenario_file), "--seeds", "2", "--no-progress"]
    assert main([*args, "--out", str(out)]) == 0
    assert "after_onset" in capsys.readouterr().out
    with (out / "calibration.csv").open(newline="") as f:
        reader = csv.DictReader(f)
        assert reader.fieldnames == CSV_COLUMNS
        rows = list(reader)
    assert len(rows) == len(SEGMENTS) * len(HYPOTHESES) * 6 * 2
    assert {r["kind"] for r in rows} == {"draws", "predictive"}
    for row in rows:
        assert row["steps"] == ("10" if row["segment"] == "fault_free" else "22")
        if row["flags"] == "constant":
            assert row["coverage"] == ""
            continue
        for column in ("coverage", "ks", "ks_pvalue", "mean_pit", "max_bin_deviation"):
            assert 0.0 <= float(row[column]) <= 1.0, column
    references = {(r["segment"], r["hypothesis"]) for r in rows if r["reference"] == "True"}
    assert references == {("fault_free", "none"), ("after_onset", "sensor_damage")}
    document = json.loads((out / "calibration.json").read_text())
    assert document["scenario"] == "calibration_short"
    assert document["seeds"] == [0, 1]
    assert document["segments"]["after_onset"] == {"steps": 22, "reference": "sensor_damage"}
    assert len(document["rows"]) == len(rows)
    assert (out / "pit.png").stat().st_size > 10_000

    # The same seeds give the same numbers on a pool of two processes.
    pooled = tmp_path / "pooled"
    assert main([*args, "--out", str(pooled), "--workers", "2"]) == 0
    assert (pooled / "calibration.csv").read_text() == (out / "calibration.csv").read_text()


def test_calibrate_rejects_bad_input(short_scenario_file: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "cal"
    assert main(["calibrate", str(short_scenario_file), "--seeds", "0", "--out", str(out)]) == 2
    assert "--seeds must be at least 1" in capsys.readouterr().err
    a_file = tmp_path / "file"
    a_file.write_text("")
    assert main(["calibrate", str(short_scenario_file), "--out", str(a_file)]) == 2
    assert "--out" in capsys.readouterr().err
    missing = tmp_path / "missing.toml"
    assert main(["calibrate", str(missing), "--seeds", "1", "--out", str(out)]) == 1
    with pytest.raises(CffdiError, match="seeds"):
        calibrate(load_scenario(short_scenario_file), [])


def test_a_scenario_without_fdi_steps_is_an_error(short_scenario_file) -> None:
    scenario = with_overrides(load_scenario(short_scenario_file), {"fdi.start_s": 5.0})
    with pytest.raises(CffdiError, match="no FDI step"):
        calibrate(scenario, [0])


def test_unmodelled_noise_recovers_the_noise_and_bias_the_draws_leave_out() -> None:
    rng = np.random.default_rng(3)
    steps, draws_per_step, tests = 4000, 30, 3
    centre = rng.uniform(0.2, 0.8, (steps, 1, tests))
    draws = centre + rng.normal(0.0, 0.02, (steps, draws_per_step, tests))
    extra = np.array([0.0, 0.03, 0.0])
    bias = np.array([0.0, 0.0, 0.025])
    observed = (
        centre[:, 0]
        + bias
        + rng.normal(0.0, 0.02, (steps, tests))
        + rng.normal(0.0, extra, (steps, tests))
    )
    hypotheses = np.stack([draws] * 4, axis=1)
    segment = np.zeros(steps, dtype=np.int64)
    p = SeedPredictions(0, np.arange(steps) * 0.1, segment, observed, hypotheses)
    noise = unmodelled_noise([p])
    assert noise[0] < 0.006
    assert noise[1] == pytest.approx(0.03, rel=0.15)
    # A model that is off by a constant misfits as much as one that is noisy.
    assert noise[2] == pytest.approx(0.025, rel=0.15)
