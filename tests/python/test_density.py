"""Density models and information metrics of cffdi._core against scipy and closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate, stats

import cffdi._core as core
from cffdi.density import (
    fit_gaussian_mixture,
    fit_kde_cross_validated,
    select_bandwidth_factor,
)
from cffdi.errors import CffdiError


def random_spd(rng: np.random.Generator, d: int) -> np.ndarray:
    a = rng.normal(size=(d, d))
    return a @ a.T + 0.3 * np.eye(d)


def kl_closed_form(m0: np.ndarray, s0: np.ndarray, m1: np.ndarray, s1: np.ndarray) -> float:
    d = m0.size
    inv1 = np.linalg.inv(s1)
    diff = m1 - m0
    return 0.5 * (
        np.trace(inv1 @ s0)
        + diff @ inv1 @ diff
        - d
        + np.linalg.slogdet(s1)[1]
        - np.linalg.slogdet(s0)[1]
    )


def rel_close(a: np.ndarray | float, b: np.ndarray | float, rtol: float = 1e-6) -> bool:
    return bool(np.allclose(a, b, rtol=rtol, atol=0.0))


@pytest.mark.parametrize("case", range(5))
def test_gaussian_log_density_matches_scipy(case: int) -> None:
    rng = np.random.default_rng(case)
    d = int(rng.integers(1, 7))
    x = rng.multivariate_normal(rng.normal(size=d), random_spd(rng, d), size=40)
    g = core.fit_gaussian(x, regularization=0.0)
    np.testing.assert_allclose(g.mean, x.mean(axis=0), rtol=1e-12)
    np.testing.assert_allclose(g.covariance, np.atleast_2d(np.cov(x.T, ddof=1)), rtol=1e-10)
    points = rng.normal(size=(17, d)) * 2.0
    expected = stats.multivariate_normal(g.mean, g.covariance).logpdf(points)
    assert rel_close(g.log_density(points), expected)
    assert rel_close(g.log_density(points[3]), expected[3])


@pytest.mark.parametrize("case", range(5))
def test_kl_gaussian_matches_closed_form(case: int) -> None:
    rng = np.random.default_rng(100 + case)
    d = int(rng.integers(1, 7))
    m0, m1 = rng.normal(size=d), rng.normal(size=d)
    s0, s1 = random_spd(rng, d), random_spd(rng, d)
    got = core.kl_gaussian(core.GaussianModel(m0, s0), core.GaussianModel(m1, s1))
    assert rel_close(got, kl_closed_form(m0, s0, m1, s1))


@pytest.mark.parametrize("case", range(5))
def test_kde_matches_scipy_gaussian_kde(case: int) -> None:
    rng = np.random.default_rng(200 + case)
    d = int(rng.integers(1, 7))
    n = int(rng.integers(10, 300))
    x = rng.multivariate_normal(rng.normal(size=d), random_spd(rng, d), size=n)
    points = x[:5] + rng.normal(size=(5, d))
    points = np.vstack([points, rng.normal(size=(12, d)) * 3.0])
    for rule, method in (
        (core.BandwidthRule.Scott, "scott"),
        (core.BandwidthRule.Silverman, "silverman"),
    ):
        ours = core.fit_kde(x, rule, regularization=0.0)
        ref = stats.gaussian_kde(x.T, bw_method=method)
        assert ours.bandwidth_factor == pytest.approx(ref.factor, rel=1e-12)
        np.testing.assert_allclose(ours.covariance, ref.covariance, rtol=1e-10)
        assert rel_close(ours.log_density(points), ref.logpdf(points.T))
    given = core.fit_kde(x, 0.37, regularization=0.0)
    assert rel_close(given.log_density(points), stats.gaussian_kde(x.T, 0.37).logpdf(points.T))


def test_kde_leave_one_out_matches_direct_sum() -> None:
    rng = np.random.default_rng(7)
    x = rng.normal(size=(60, 3))
    k = core.fit_kde(x, regularization=0.0)
    kernel = stats.multivariate_normal(np.zeros(3), k.covariance)
    diffs = x[:, None, :] - x[None, :, :]
    dens = kernel.pdf(diffs.reshape(-1, 3)).reshape(60, 60)
    np.fill_diagonal(dens, 0.0)
    expected = np.log(dens.sum(axis=1) / 59.0)
    assert rel_close(k.log_density_leave_one_out(), expected)


def test_kde_kl_converges_to_closed_form() -> None:
    mp, sp = np.array([0.0, 0.0]), np.array([[1.0, 0.3], [0.3, 0.8]])
    mq, sq = np.array([1.0, -0.5]), np.array([[1.5, -0.2], [-0.2, 1.0]])
    exact = kl_closed_form(mp, sp, mq, sq)
    errors = []
    for n, reps in ((100, 10), (1000, 4), (10000, 1)):
        estimates = []
        for r in range(reps):
            rng = np.random.default_rng(1000 * n + r)
            p = core.fit_kde(rng.multivariate_normal(mp, sp, size=n))
            q = core.fit_kde(rng.multivariate_normal(mq, sq, size=n))
            estimates.append(core.kl(p, q))
        errors.append(abs(np.mean(estimates) - exact))
    assert errors[2] < errors[0]
    assert errors[2] < 0.06 * exact


def test_monte_carlo_kl_against_mixture_matches_quadrature() -> None:
    p = core.GaussianModel([0.5], [[0.6]])
    ed = core.mixture_of([core.GaussianModel([0.0], [[0.25]]), core.GaussianModel([2.0], [[0.4]])])

    def integrand(x: float) -> float:
        lp = p.log_density([x])
        return float(np.exp(lp) * (lp - ed.log_density([x])))

    quad = integrate.quad(integrand, -10.0, 12.0, limit=200)[0]
    got = core.kl(p, ed, 50000, core.Rng(3))
    assert got == pytest.approx(quad, abs=0.02)
    assert core.detectability(p, ed, 50000, core.Rng(3)) == got


def test_information_metrics_closed_form_single_control() -> None:
    """Three 2-D Gaussian hypotheses, one admissible control: ED = p(r | delta_0)."""
    rng = np.random.default_rng(11)
    draws = [
        rng.multivariate_normal(m, random_spd(rng, 2), size=50)
        for m in ([0.0, 0.0], [1.0, 0.5], [-0.5, 1.5])
    ]
    config = core.InformationConfig(regularization=0.0)
    got = core.information_metrics(draws, None, config, core.Rng(0))
    fits = [(x.mean(axis=0), np.cov(x.T, ddof=1)) for x in draws]
    detect = [kl_closed_form(*fits[i], *fits[0]) for i in (1, 2)]
    isolate = [kl_closed_form(*fits[1], *fits[2]), kl_closed_form(*fits[2], *fits[1])]
    assert rel_close(got.detect, detect)
    assert rel_close(got.isolate, isolate)
    assert rel_close(got.ei, np.add(detect, isolate))
    ed = core.effect_distribution([draws[0]], config)
    ei = core.effective_information(draws, ed, config, core.Rng(0))
    assert rel_close(ei, got.ei)
    w = np.array([0.25, 0.75])
    assert core.weighted_ei(ei, w) == pytest.approx(float(w @ ei), rel=1e-12)
    models = [core.fit_gaussian(x, 0.0) for x in draws]
    assert core.isolability(1, models) == pytest.approx(isolate[0], rel=1e-9)
    model_level = core.information_metrics(models, ed.mixture, 10, core.Rng(0))
    assert rel_close(model_level.ei, got.ei)


def test_information_metrics_six_tests_with_constant_column() -> None:
    rng = np.random.default_rng(5)
    hyps = [rng.uniform(0.0, 1.0, size=(30, 6)) for _ in range(4)]
    for h in hyps:
        h[:, 1] = 0.0  # r2 never fires without sensor damage
    healthy = [hyps[0], rng.uniform(0.0, 1.0, size=(30, 6))]
    for model in (core.DensityModel.Gaussian, core.DensityModel.Kde):
        config = core.InformationConfig(model=model)
        ed = core.effect_distribution(healthy, config)
        m = core.information_metrics(hyps, ed, config, core.Rng(1))
        assert m.ei.shape == (3,)
        assert np.all(np.isfinite(m.detect)) and np.all(np.isfinite(m.isolate))
    with pytest.raises(CffdiError, match="singular"):
        core.fit_gaussian(hyps[0], regularization=0.0)


def test_same_seed_same_numbers() -> None:
    rng = np.random.default_rng(2)
    hyps = [rng.normal(size=(30, 6)) + k for k in range(4)]
    config = core.InformationConfig()
    ed = core.effect_distribution([hyps[0], hyps[0] + 0.3], config)
    a = core.effective_information(hyps, ed, config, core.Rng(9))
    b = core.effective_information(hyps, ed, config, core.Rng(9))
    np.testing.assert_array_equal(a, b)


def test_errors_name_the_argument() -> None:
    rng = np.random.default_rng(0)
    x = rng.normal(size=(10, 3))
    config = core.InformationConfig()
    with pytest.raises(CffdiError, match="samples"):
        core.fit_gaussian(x[:1])
    with pytest.raises(CffdiError, match="samples"):
        core.fit_gaussian(np.where(x > 1.0, np.nan, x))
    with pytest.raises(CffdiError, match="points"):
        core.fit_gaussian(x).log_density(np.zeros((2, 4)))
    with pytest.raises(CffdiError, match="empty"):
        core.information_metrics([], None, config, core.Rng(0))
    with pytest.raises(CffdiError, match="delta_0"):
        core.information_metrics([x], None, config, core.Rng(0))
    with pytest.raises(CffdiError, match=r"hypotheses\[1\]"):
        core.information_metrics([x, x[:, :2]], None, config, core.Rng(0))
    with pytest.raises(CffdiError, match="weights"):
        core.weighted_ei([1.0, 2.0], [0.5, 0.6])
    with pytest.raises(CffdiError, match="weights"):
        core.weighted_ei([1.0, 2.0], [1.5, -0.5])
    with pytest.raises(CffdiError, match="weights"):
        core.GaussianMixture([0.2, 0.2], [core.fit_gaussian(x), core.fit_gaussian(x)])
    with pytest.raises(CffdiError, match="covariance"):
        core.GaussianModel([0.0, 0.0], [[1.0, 2.0], [2.0, 1.0]])
    with pytest.raises(CffdiError, match="kl_draws"):
        core.information_metrics([x, x], None, core.InformationConfig(kl_draws=0), core.Rng(0))


def test_cross_validated_bandwidth_is_usable_by_the_core() -> None:
    rng = np.random.default_rng(4)
    x = rng.multivariate_normal([0.0, 1.0], [[1.0, 0.5], [0.5, 2.0]], size=300)
    h = select_bandwidth_factor(x)
    assert 0.05 < h < 2.0
    kde = fit_kde_cross_validated(x)
    assert kde.bandwidth_factor == h
    held_out = rng.multivariate_normal([0.0, 1.0], [[1.0, 0.5], [0.5, 2.0]], size=500)
    tiny = core.fit_kde(x, 0.02 * h)
    assert kde.log_density(held_out).mean() > tiny.log_density(held_out).mean()
    with pytest.raises(CffdiError, match="factors"):
        select_bandwidth_factor(x, [0.1, -1.0])


def test_em_mixture_converts_to_core() -> None:
    from sklearn.mixture import GaussianMixture as SkGaussianMixture

    rng = np.random.default_rng(8)
    x = np.vstack([rng.normal([0, 0], 0.3, size=(200, 2)), rng.normal([3, 1], 0.5, size=(100, 2))])
    mix = fit_gaussian_mixture(x, 2, seed=1)
    ref = SkGaussianMixture(2, covariance_type="full", reg_covar=1e-6, random_state=1).fit(x)
    assert sorted(mix.weights) == pytest.approx(sorted(ref.weights_), abs=1e-9)
    assert rel_close(mix.log_density(x[:20]), ref.score_samples(x[:20]))
