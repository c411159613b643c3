"""The C++ Diagnoser (diagnoser.h) from Python: its steps against a numpy computation from the
same draws, the scenario's defaults against the library's, the admissible torques of the ED,
and the messages of bad input."""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy import stats
from scipy.special import logsumexp

from cffdi._core import (
    DensityModel,
    Diagnoser,
    DiagnoserConfig,
    DiagnosisStep,
    FaultKind,
    Rng,
    UpdateStatus,
)
from cffdi.diagnosis import EpisodeDiagnoser, admissible_torques, diagnoser_config, make_diagnoser
from cffdi.episode import FdiStepInput, run_episode
from cffdi.errors import CffdiError
from cffdi.sampler import FAULT_KINDS, diagnosis_sampler
from cffdi.scenario import ScenarioError, load_scenario, with_overrides
from cffdi.scenario.perception import FdiConfig
from cffdi.simulation import Simulation, build_simulation

Array = NDArray[np.float64]


def _gaussian_log_density(scaled: Array, point: Array) -> float:
    """The posterior predictive of per-test Gaussians fitted to N draws, in units of the noise:
    Student t with N - 1 degrees of freedom, scale^2 (1 + 1/N) var(ddof=1) + 1."""
    n = scaled.shape[0]
    scale = np.sqrt((1.0 + 1.0 / n) * scaled.var(axis=0, ddof=1) + 1.0)
    return float(np.sum(stats.t(df=n - 1, loc=scaled.mean(axis=0), scale=scale).logpdf(point)))


def _kde_log_density(scaled: Array, point: Array) -> float:
    """Kernels h^2 Sigma + I around every draw, h Scott's factor."""
    n, d = scaled.shape
    h = n ** (-1.0 / (d + 4))
    kernel = h**2 * np.cov(scaled, rowvar=False) + np.eye(d)
    terms = stats.multivariate_normal(np.zeros(d), kernel).logpdf(point - scaled)
    return float(logsumexp(terms) - np.log(n))


def _count_log_density(
    column: Array, counts: list, rows: Array, observed: float, eps: float, c: float
) -> float:
    """r1 by the draws' counts with their blur losses left random (diagnoser.h, "the count"):
    each draw's Poisson-binomial losses, or its own count, under a kernel of the unit noise plus
    Scott's factor times the draws' means' spread, mixed with the Student t fitted to the draws
    as one pseudo-draw against len(rows)."""
    values, masses, means = [], [], []
    for i in rows:
        lost, odds = counts[i]
        own = column[i]
        if len(odds) == 0:
            v, p = np.array([own]), np.ones(1)
        else:
            pmf = np.ones(1)
            for q in odds:
                pmf = np.convolve(pmf, [1.0 - q, q])
            full = round(c * np.arctanh(1.0 - own * eps)) + lost
            m = np.arange(len(pmf))
            keep = (m <= full) & (pmf > 0.0)
            v, p = (1.0 - np.tanh((full - m[keep]) / c)) / eps, pmf[keep]
        values.append(v)
        masses.append(p)
        means.append(np.sum(p * v) / np.sum(p))
    n = len(rows)
    spread = np.var(means, ddof=1) if n >= 2 else 0.0
    scale = np.sqrt(1.0 + n ** (-2.0 / 5.0) * spread)
    v, p = np.concatenate(values), np.concatenate(masses)
    log_mix = logsumexp(np.log(p) + stats.norm.logpdf(observed, v, scale)) - np.log(n)
    smooth = _gaussian_log_density(column[rows, None], np.array([observed]))
    return float(np.logaddexp(np.log(n) + log_mix, smooth) - np.log(n + 1.0))


def _kl_diagonal(p: tuple[Array, Array], q: tuple[Array, Array]) -> float:
    (mp, vp), (mq, vq) = p, q
    return float(0.5 * np.sum(vp / vq + (mq - mp) ** 2 / vq - 1.0 + np.log(vq / vp)))


class _Reference:
    """The FDI step as numpy computes it from the sampler's draws (diagnoser.h, fdi.h)."""

    def __init__(self, config: DiagnoserConfig, faults: int) -> None:
        self.config = config
        self.noise = np.asarray(config.test_noise)
        self.log_w = np.full(faults, -np.log(faults))
        self.sums = np.zeros(faults)  # Page's CUSUM of each log ratio, over undeclared steps too
        self.declared = False

    def log_likelihoods(
        self,
        draws: list[Array],
        verdicts: list[Array],
        counts: list,
        coincidences: list[Array],
        r: Array,
        verdict: int,
    ):
        scaled = [d / self.noise for d in draws]
        gaussian = self.config.density == DensityModel.Gaussian
        counted = gaussian and self.config.count_likelihood

        def density(d: Array, tests: Array, count_draws: list) -> float:
            """The tests `tests` (a mask) of draws d, r1 by its count when it is weighed so."""
            fit = _gaussian_log_density if gaussian else _kde_log_density
            if not (counted and tests[0]):
                return fit(d[:, tests] / self.noise[tests], r[tests] / self.noise[tests])
            rest = tests.copy()
            rest[0] = False
            scaled_r1 = d[:, 0] / self.noise[0]
            total = _count_log_density(
                scaled_r1, count_draws, np.arange(len(d)), r[0] / self.noise[0], self.noise[0], 15.0
            )
            if rest.any():
                total += fit(d[:, rest] / self.noise[rest], r[rest] / self.noise[rest])
            return total

        # The frame's outcome (each test at 0, at 1 or inside, and the verdict) by its count,
        # then the tests inside under the draws of that outcome (all draws if only one); an
        # outcome no draw has: every test's density over all draws, and the verdict's count,
        # but a frame without a feature (r1 = 1) leaves out its sharpness and flow at 0.
        ends = np.where(r == 0.0, 0, np.where(r == 1.0, 2, 1))
        inside = ends == 1
        scored = np.ones(len(r), dtype=bool)
        if ends[0] == 2:
            scored[[3, 4]] = ends[[3, 4]] != 0

        def outcome(d: Array, v: Array, c: list) -> float:
            same = np.all(np.where(d == 0.0, 0, np.where(d == 1.0, 2, 1)) == ends, axis=1)
            same &= v == verdict
            if not same.any():
                return density(d, scored, c) + np.log((np.sum(v == verdict) + 1.0) / (len(v) + 3.0))
            rows = np.flatnonzero(same) if same.sum() >= 2 else np.arange(len(d))
            return np.log((same.sum() + 1.0) / (len(d) + 2.0)) + (
                density(d[rows], inside, [c[i] for i in rows]) if inside.any() else 0.0
            )

        ell = []
        for d, v, c, chances in zip(draws, verdicts, counts, coincidences, strict=True):
            v = np.asarray(v).ravel()
            ell.append(outcome(d, v, c))
            expected = float(np.mean(chances))
            if expected > 0.0:
                # The stationary-pixels test (r2 = tanh(s2 / 5)) with one coincidence more.
                shifted = d.copy()
                below = shifted[:, 1] < 1.0
                s2 = np.round(5.0 * np.arctanh(shifted[below, 1]))
                shifted[below, 1] = np.tanh((s2 + 1.0) / 5.0)
                ell[-1] = np.logaddexp(
                    -expected + ell[-1], np.log(-np.expm1(-expected)) + outcome(shifted, v, c)
                )
        eps = self.config.outlier_weight
        log_outlier = np.log(eps) + np.sum(np.log(self.noise))
        return np.logaddexp(np.log1p(-eps) + np.array(ell), log_outlier), scaled

    def step(self, ell: Array) -> tuple[bool, int, Array]:
        ratios = ell[1:] - ell[0]
        self.sums = np.maximum(0.0, self.sums + ratios) if self.config.cumulative else self.sums
        statistic = self.sums.max() if self.config.cumulative else ratios.max()
        self.declared = self.declared or bool(statistic > np.log(self.config.tau))
        log_w = self.log_w + ell[1:]
        log_w = np.maximum(log_w - logsumexp(log_w), np.log(self.config.weight_floor))
        log_w -= logsumexp(log_w)
        weights = np.exp(log_w)
        isolated = int(np.argmax(weights)) + 1 if self.declared else 0
        self.log_w = log_w if self.declared else np.full_like(log_w, -np.log(len(log_w)))
        return self.declared, isolated, weights


def _episode_inputs(
    repo_root, default_simulation: Simulation
) -> tuple[Simulation, list[tuple[FdiStepInput, int]]]:
    """What the FDI receives at every step of a short severe sensor-damage episode, with the
    pipeline's verdict on each step's pose."""
    scenario = with_overrides(
        load_scenario(repo_root / "scenarios" / "case2_sensor_damage_severe.toml"),
        {"simulation.duration_s": 2.2},
    )
    sim = build_simulation(scenario, shape=default_simulation.shape)
    inputs: list[FdiStepInput] = []
    result = run_episode(sim, method="none", seed=1, progress=False, on_fdi_step=inputs.append)
    verdict = dict(zip(result.column("t_s"), result.column("update_status"), strict=True))
    return sim, [(step, int(verdict[step.t])) for step in inputs]


@pytest.mark.parametrize("density", ["gaussian", "kde"])
def test_steps_equal_a_numpy_computation_from_the_same_draws(
    repo_root, default_simulation, density
) -> None:
    sim, inputs = _episode_inputs(repo_root, default_simulation)
    sim = dataclasses.replace(sim, scenario=with_overrides(sim.scenario, {"fdi.density": density}))
    diagnoser = make_diagnoser(sim)
    sampler = diagnosis_sampler(sim)
    reference = _Reference(diagnoser.config, len(FAULT_KINDS) - 1)
    rng = Rng(7)
    declared_steps = 0
    learnt = 0
    for step, verdict in inputs:
        copy = rng.copy()
        # The faults whose severity posterior the step's draws take theirs from: one uniform
        # per draw each, before sample_all.
        posterior = [len(p) > 0 for p in diagnoser.severity_posterior]
        for _ in range(sum(posterior) * sampler.config.samples):
            copy.uniform()
        learnt += any(posterior)
        got = diagnoser.step(
            step.belief,
            step.covariance,
            step.torque,
            step.r,
            sim.sun_direction,
            rng,
            step.consecutive_rejections,
            update_status=verdict,
        )
        draws = sampler.sample_all(
            step.belief,
            step.covariance,
            step.torque,
            list(FAULT_KINDS),
            sim.sun_direction,
            copy,
            step.consecutive_rejections,
            severities=[
                np.asarray(drawn) if taken else np.empty(0)
                for drawn, taken in zip(diagnoser.sampler.last_severities, posterior, strict=True)
            ],
        )
        ell, scaled = reference.log_likelihoods(
            draws,
            sampler.last_update_statuses,
            sampler.last_feature_counts,
            sampler.last_coincidence_chances,
            step.r,
            verdict,
        )
        declared, isolated, weights = reference.step(ell)
        np.testing.assert_allclose(got.log_likelihoods, ell, rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(got.weights, weights, rtol=1e-9, atol=1e-15)
        assert got.declared == declared and got.isolated == isolated
        np.testing.assert_allclose(
            diagnoser.passive.cumulative_log_likelihood_ratios, reference.sums, rtol=1e-9
        )
        assert copy == rng  # the EI of a one-component ED draws nothing
        if density == "gaussian":
            fits = [(s.mean(axis=0), s.var(axis=0, ddof=1) + 1.0) for s in scaled]
            ei = [
                _kl_diagonal(fits[i], fits[0])
                + sum(_kl_diagonal(fits[i], fits[j]) for j in range(1, 4) if j != i)
                for i in range(1, 4)
            ]
            assert got.ei == pytest.approx(float(np.dot(weights, ei)), rel=1e-10)
        declared_steps += declared
    assert 0 < declared_steps < len(inputs)  # the steps before the onset and after it
    assert learnt > 0  # steps whose draws took their severities from a posterior
    assert FAULT_KINDS[isolated] == FaultKind.sensor_damage


def test_the_cumulative_sums_carry_through_the_steps_that_declare_nothing(
    repo_root, default_simulation
) -> None:
    # A threshold no flight reaches: every step restarts the weights, none the sums.
    sim, inputs = _episode_inputs(repo_root, default_simulation)
    sim = dataclasses.replace(sim, scenario=with_overrides(sim.scenario, {"fdi.tau": 1e300}))
    diagnoser = make_diagnoser(sim)
    rng = Rng(3)
    sums = np.zeros(len(FAULT_KINDS) - 1)
    for step, verdict in inputs:
        got = diagnoser.step(
            step.belief,
            step.covariance,
            step.torque,
            step.r,
            sim.sun_direction,
            rng,
            step.consecutive_rejections,
            update_status=verdict,
        )
        sums = np.maximum(0.0, sums + got.log_likelihoods[1:] - got.log_likelihoods[0])
        assert not got.declared
    np.testing.assert_allclose(diagnoser.passive.cumulative_log_likelihood_ratios, sums, rtol=1e-9)
    np.testing.assert_allclose(diagnoser.passive.weights, 1.0 / 3.0, rtol=1e-15)
    # The sensor damage's frames since onset, by tens of nats each.
    assert sums[FAULT_KINDS.index(FaultKind.sensor_damage) - 1] > 100.0


def test_the_scenario_defaults_are_the_librarys() -> None:
    library = DiagnoserConfig()
    scenario = FdiConfig()
    assert scenario.tau == library.tau
    assert scenario.cumulative == library.cumulative
    assert scenario.weight_floor == library.weight_floor
    assert scenario.outlier_weight == library.outlier_weight
    assert scenario.test_noise == tuple(library.test_noise)
    assert scenario.density == library.density.name.lower()
    assert admissible_torques(scenario.admissible_torque_nm).shape == (0, 3)
    assert library.admissible_torques.shape == (0, 3)
    ours = diagnoser_config(scenario)
    for name in ("tau", "cumulative", "weight_floor", "outlier_weight", "density", "kl_draws"):
        assert getattr(ours, name) == getattr(library, name), name
    assert ours.weigh_update_status == library.weigh_update_status
    np.testing.assert_array_equal(ours.test_noise, library.test_noise)
    np.testing.assert_array_equal(ours.admissible_torques, library.admissible_torques)


def test_admissible_torques_make_the_papers_mixture(default_simulation) -> None:
    set_ = admissible_torques(0.004)
    assert set_.shape == (5, 3)
    np.testing.assert_array_equal(set_[:, 1], 0.0)  # never about the camera's y axis
    assert {tuple(t) for t in set_} == {
        (0.0, 0.0, 0.0),
        (0.004, 0.0, 0.0),
        (-0.004, 0.0, 0.0),
        (0.0, 0.0, 0.004),
        (0.0, 0.0, -0.004),
    }
    sim = dataclasses.replace(
        default_simulation,
        scenario=with_overrides(default_simulation.scenario, {"fdi.admissible_torque_nm": 0.004}),
    )
    fdi = EpisodeDiagnoser(sim, "passive", 0)
    assert fdi.core is not None
    x = sim.initial_state
    p = np.diag(np.repeat([0.3, 3e-3, 1e-3, 1e-4], 3) ** 2)
    step = fdi.step(x, p, np.zeros(3), np.full(6, 0.1), 0, int(UpdateStatus.accepted))
    ed = fdi.core.effect_distribution
    assert len(ed.mixture.components) == 5
    np.testing.assert_allclose(ed.mixture.weights, 0.2)
    assert np.isfinite(step.ei) and step.ei > 0.0


def test_an_admissible_torque_beyond_the_wheels_is_refused(default_scenario) -> None:
    with pytest.raises(ScenarioError, match=r"fdi\.admissible_torque_nm"):
        with_overrides(default_scenario, {"fdi.admissible_torque_nm": 0.5})


def test_the_threshold_baseline_steps_like_the_diagnoser(default_simulation) -> None:
    fdi = EpisodeDiagnoser(default_simulation, "threshold", 0)
    step = fdi.step(np.zeros(13), np.zeros((12, 12)), np.zeros(3), np.array([0, 0.9, 0, 0, 0, 0]))
    assert isinstance(step, DiagnosisStep)
    assert step.declared and fdi.isolated_kind(step) == FaultKind.sensor_damage
    np.testing.assert_array_equal(step.weights, [0.0, 1.0, 0.0])
    assert np.isnan(step.ei)


def test_config_pickles_and_refuses_bad_values() -> None:
    config = DiagnoserConfig(
        tau=50.0, density=DensityModel.Kde, admissible_torques=np.eye(3), cumulative=False
    )
    back = pickle.loads(pickle.dumps(config))
    assert back.tau == 50.0 and back.density == DensityModel.Kde and not back.cumulative
    np.testing.assert_array_equal(back.admissible_torques, np.eye(3))
    with pytest.raises(CffdiError, match="tau must be finite and > 1"):
        DiagnoserConfig(tau=1.0)
    with pytest.raises(CffdiError, match="weight_floor"):
        config.weight_floor = 0.0
    with pytest.raises(CffdiError, match=r"argument 'test_noise': contains NaN"):
        config.test_noise = [0.1, np.nan]
    with pytest.raises(CffdiError, match=r"test_noise\[1\] must be finite and > 0"):
        config.test_noise = [0.1, 0.0]
    with pytest.raises(CffdiError, match=r"argument 'admissible_torques': expected shape \(N, 3\)"):
        config.admissible_torques = np.zeros((2, 2))
    with pytest.raises(CffdiError, match="kl_draws"):
        config.kl_draws = 0
    assert config.tau == 50.0 and config.weight_floor == DiagnoserConfig().weight_floor
    with pytest.raises(CffdiError, match="not a pickled DiagnoserConfig"):
        DiagnoserConfig.__new__(DiagnoserConfig).__setstate__((1.0,))
    state = list(config.__getstate__())
    state[0] = 0.5
    with pytest.raises(CffdiError, match="tau"):
        DiagnoserConfig.__new__(DiagnoserConfig).__setstate__(tuple(state))


def test_bad_hypotheses_and_steps_are_named(default_simulation) -> None:
    sampler = diagnosis_sampler(default_simulation)
    none, damage = FaultKind.none, FaultKind.sensor_damage
    with pytest.raises(CffdiError, match="first must be delta_0"):
        Diagnoser(sampler, [damage, none])
    with pytest.raises(CffdiError, match="already hypotheses"):
        Diagnoser(sampler, [none, damage, damage])
    with pytest.raises(CffdiError, match="at least one fault"):
        Diagnoser(sampler, [none])
    with pytest.raises(CffdiError, match="argument 'hypotheses': item 1 is not a FaultKind"):
        Diagnoser(sampler, [none, 2])
    with pytest.raises(CffdiError, match="argument 'hypotheses': must not be empty"):
        Diagnoser(sampler, [])
    with pytest.raises(CffdiError, match="test_noise has 2 values, the sampler has 6 tests"):
        Diagnoser(sampler, [none, damage], DiagnoserConfig(test_noise=[0.1, 0.1]))
    d = Diagnoser(sampler, [none, damage])
    assert d.fault_count == 1 and d.hypotheses == [none, damage]
    x, p, u, sun = default_simulation.initial_state, np.zeros((12, 12)), np.zeros(3), np.ones(3)
    with pytest.raises(CffdiError, match=r"argument 'r': expected shape \(N,\)"):
        d.step(x, p, u, np.zeros((2, 6)), sun, Rng(0))
    with pytest.raises(CffdiError, match="observed: expected 6 tests, got 5"):
        d.step(x, p, u, np.zeros(5), sun, Rng(0))
    with pytest.raises(CffdiError, match="argument 'update_status'"):
        d.step(x, p, u, np.zeros(6), sun, Rng(0), update_status=5)
    with pytest.raises(CffdiError, match="argument 'x_prev_estimate'"):
        d.step(x[:12], p, u, np.zeros(6), sun, Rng(0))
    step = d.step(x, p, u, np.zeros(6), sun, Rng(0), update_status=UpdateStatus.skipped)
    assert step.weights.shape == (1,) and step.log_likelihoods.shape == (2,)
