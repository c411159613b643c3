"""Passive FDI and the threshold baseline from Python."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from cffdi._core import (
    FaultKind,
    PassiveFdi,
    PassiveFdiConfig,
    ThresholdBaselineConfig,
    threshold_baseline,
)
from cffdi.errors import CffdiError


def test_config_defaults() -> None:
    c = PassiveFdiConfig()
    assert c.tau == pytest.approx(100.0)
    assert c.log_tau == pytest.approx(math.log(100.0))
    assert c.log_weight_floor == pytest.approx(math.log(1e-6))
    assert c.clear_after == 0
    assert c.cumulative
    with pytest.raises(CffdiError, match="tau"):
        PassiveFdiConfig(tau=0.0)
    with pytest.raises(CffdiError, match="tau"):
        PassiveFdiConfig(tau=-1.0)
    with pytest.raises(CffdiError, match="weight_floor"):
        PassiveFdiConfig(weight_floor=1.0)
    with pytest.raises(CffdiError, match="clear_after"):
        PassiveFdiConfig(clear_after=-2)


def test_weights_follow_bayes_rule() -> None:
    rng = np.random.default_rng(0)
    fdi = PassiveFdi(3)
    direct = np.full(3, 1.0 / 3.0)
    for _ in range(5):
        ll = rng.uniform(-3.0, 1.0, size=4)
        res = fdi.step(ll)
        direct = direct * np.exp(ll[1:])
        direct /= direct.sum()
        np.testing.assert_allclose(res.weights, direct, rtol=1e-12)
        np.testing.assert_allclose(res.log_likelihood_ratios, ll[1:] - ll[0], rtol=1e-14)
    np.testing.assert_allclose(fdi.weights, np.exp(fdi.log_weights), rtol=1e-15)
    assert fdi.steps == 5


def test_detection_isolation_and_recovery() -> None:
    fdi = PassiveFdi(3, PassiveFdiConfig(tau=100.0))
    res = fdi.step([0.0, math.log(50.0), 0.0, 0.0])
    assert not res.detected and res.isolated == 0 and res.best == 1
    res = fdi.step([0.0, 0.0, 0.0, math.log(200.0)])
    assert res.detected and res.declared and res.best == 3
    assert res.isolated == fdi.most_likely
    for _ in range(30):
        res = fdi.step([0.0, 0.0, -60.0, 20.0])
    assert res.isolated == 3
    assert res.weights.min() > 0.0
    res = fdi.step([0.0, 0.0, 40.0, -60.0])
    assert res.isolated == 2  # a floored weight recovers in one decisive step


def test_the_cumulative_test_adds_the_steps_since_the_likeliest_onset() -> None:
    modest = [0.0, -1.0, 3.0, -2.0]  # δ2 by 3 nats a step, below log 100 = 4.6
    cusum = PassiveFdi(3, PassiveFdiConfig(tau=100.0))
    one_step = PassiveFdi(3, PassiveFdiConfig(tau=100.0, cumulative=False))
    first = cusum.step(modest)
    assert not first.detected and first.detection_statistic == pytest.approx(3.0)
    second = cusum.step(modest)
    assert second.detected and second.isolated == 2
    assert second.detection_statistic == pytest.approx(6.0)
    np.testing.assert_allclose(cusum.cumulative_log_likelihood_ratios, [0.0, 6.0, 0.0])
    assert not any(one_step.step(modest).detected for _ in range(10))
    np.testing.assert_array_equal(one_step.cumulative_log_likelihood_ratios, 0.0)
    cusum.reset()
    np.testing.assert_array_equal(cusum.cumulative_log_likelihood_ratios, 0.0)
    restored = pickle.loads(pickle.dumps(PassiveFdiConfig(cumulative=False)))
    assert not restored.cumulative


def test_infinite_log_likelihoods() -> None:
    fdi = PassiveFdi(2)
    res = fdi.step([-math.inf, -1.0, -math.inf])
    assert res.detected
    assert res.max_log_likelihood_ratio == math.inf
    assert res.log_likelihood_ratios[1] == -math.inf
    assert np.isfinite(res.weights).all() and res.weights.min() > 0.0


def test_step_errors_name_the_argument() -> None:
    fdi = PassiveFdi(3)
    with pytest.raises(CffdiError, match="log_likelihoods"):
        fdi.step([0.0, 0.0, 0.0])
    with pytest.raises(CffdiError, match="log_likelihoods"):
        fdi.step([0.0, math.nan, 0.0, 0.0])
    with pytest.raises(CffdiError, match="log_likelihoods"):
        fdi.step([0.0, math.inf, 0.0, 0.0])
    with pytest.raises(CffdiError, match="fault_count"):
        PassiveFdi(0)
    with pytest.raises(CffdiError, match="weights"):
        fdi.set_weights([1.0, -1.0, 1.0])


@pytest.mark.parametrize(
    ("r", "expected"),
    [
        ([0, 0, 0, 0, 0, 0], FaultKind.none),
        ([0, 0, 0, 0, 0, 0.3], FaultKind.none),
        ([0, 0, 0, 0, 0, 0.31], FaultKind.dynamic_scene),
        ([0, 0.5, 0, 0, 0, 0], FaultKind.none),
        ([0, 0.51, 0, 0, 0, 0], FaultKind.sensor_damage),
        ([0.02, 0, 0, 0, 0, 0], FaultKind.none),
        ([0.021, 0, 0, 0, 0, 0], FaultKind.visually_deprived),
        ([1, 1, 1, 1, 1, 1], FaultKind.dynamic_scene),
        ([1, 1, 1, 1, 1, 0], FaultKind.sensor_damage),
    ],
)
def test_threshold_baseline(r: list[float], expected: FaultKind) -> None:
    assert threshold_baseline(np.asarray(r, dtype=float)) == expected


def test_threshold_baseline_errors_and_config() -> None:
    with pytest.raises(CffdiError, match="'r'"):
        threshold_baseline([0.0] * 6 + [np.nan])
    with pytest.raises(CffdiError, match="6"):
        threshold_baseline([0.0] * 5)
    strict = ThresholdBaselineConfig(r1=0.5)
    assert threshold_baseline([0.3, 0, 0, 0, 0, 0], strict) == FaultKind.none
