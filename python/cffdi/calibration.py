"""How well the counterfactual model p(r | do(u), do(δ_j)) fits the pipeline it models.

Each seed flies the scenario's closed loop without FDI (a passive diagnosis does not change the
trajectory) and, at every FDI step, draws the model's predictions of r under every hypothesis
from exactly what the Diagnoser receives there: the EKF belief of the previous frame, the mean
torque of the frame and the sampler the Diagnoser uses. The observed r' is then scored against
them per test with the PIT (:mod:`cffdi.pit`): on the fault-free steps (no fault, or before
onset) against δ0, after onset against the true fault's own hypothesis, and against every
hypothesis as well, for both the draws and the predictive density with the tests' noise.
"""

from __future__ import annotations

import functools
import math
import multiprocessing
import os
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from cffdi._core import CounterfactualSampler, Rng, fault_name
from cffdi.episode import TESTS, FdiStepInput, run_episode
from cffdi.errors import CffdiError
from cffdi.pit import NOMINAL_COVERAGE, PIT_BINS, coverage, draws_pit, predictive_pit, uniformity
from cffdi.sampler import FAULT_KINDS, diagnosis_sampler
from cffdi.scenario import Scenario
from cffdi.simulation import Simulation, build_simulation

SEGMENTS = ("fault_free", "after_onset")
KINDS = ("draws", "predictive")
HYPOTHESES = tuple(fault_name(kind) for kind in FAULT_KINDS)
# Its own stream, so the predictions never share a draw with the episode they score.
STREAM = 0xCA1
OTHER = -1  # a step after a fault has ended: neither fault-free nor under the fault
TIME_TOLERANCE_S = 1e-9


def prediction_sampler(sim: Simulation) -> CounterfactualSampler:
    """The sampler that the Diagnoser predicts with."""
    return diagnosis_sampler(sim)


def predict(
    sampler: CounterfactualSampler, sim: Simulation, step: FdiStepInput, rng: Rng
) -> NDArray[np.float64]:
    """(hypotheses, N, tests) draws of r at one FDI step, sampled as the Diagnoser samples them."""
    samples = sampler.sample_all(
        step.belief,
        step.covariance,
        step.torque,
        list(FAULT_KINDS),
        sim.sun_direction,
        rng,
        consecutive_rejections=step.consecutive_rejections,
        clutter_density_per_px2=step.clutter_density_per_px2,
        frames_since_correction=step.frames_since_correction,
        error_covariance=step.error_covariance,
    )
    return np.stack([np.asarray(s, dtype=np.float64) for s in samples])


@dataclass(frozen=True)
class SeedPredictions:
    """One seed's FDI steps: their segment, the observed r' and the model's draws."""

    seed: int
    t: NDArray[np.float64]  # (S,)
    segment: NDArray[np.int64]  # (S,) index into SEGMENTS, or OTHER
    observed: NDArray[np.float64]  # (S, D)
    draws: NDArray[np.float64]  # (S, hypotheses, N, D)


def _streams(seed: int) -> NDArray[np.uint64]:
    """Seeds of the predictions' Rng and of the PIT's uniforms, derived from the episode seed."""
    return np.random.SeedSequence(seed, spawn_key=(STREAM,)).generate_state(2, dtype=np.uint64)


def _segment(sim: Simulation, step: FdiStepInput) -> int:
    fault = sim.scenario.fault
    if step.fault_active:
        return SEGMENTS.index("after_onset")
    if fault.kind == "none" or step.t < fault.onset_s - TIME_TOLERANCE_S:
        return SEGMENTS.index("fault_free")
    return OTHER


def predict_episode(sim: Simulation, seed: int) -> SeedPredictions:
    """Fly one seed of the scenario and draw the model's predictions at each FDI step."""
    sampler = prediction_sampler(sim)
    rng = Rng(int(_streams(seed)[0]))
    steps: list[tuple[float, int, NDArray[np.float64], NDArray[np.float64]]] = []

    def record(step: FdiStepInput) -> None:
        steps.append((step.t, _segment(sim, step), step.r, predict(sampler, sim, step, rng)))

    run_episode(sim, method="none", seed=seed, progress=False, on_fdi_step=record)
    if not steps:
        raise CffdiError(
            f"scenario {sim.scenario.name!r} has no FDI step: fdi.start_s "
            f"({sim.scenario.fdi.start_s} s) is not before the end of the episode"
        )
    t, segment, observed, draws = zip(*steps, strict=True)
    return SeedPredictions(
        seed=seed,
        t=np.array(t),
        segment=np.array(segment, dtype=np.int64),
        observed=np.stack(observed),
        draws=np.stack(draws),
    )


@dataclass(frozen=True)
class Score:
    """The fit of one hypothesis' predictions of one test over one segment's steps."""

    segment: str
    hypothesis: str
    reference: bool  # δ0 on the fault-free steps, the true fault's hypothesis after onset
    test: str
    kind: str  # "draws" or "predictive"
    steps: int
    coverage: float  # NaN when constant
    ks: float
    ks_pvalue: float
    mean_pit: float
    max_bin_deviation: float
    histogram: tuple[float, ...]
    flags: tuple[str, ...]


@dataclass(frozen=True)
class Calibration:
    """The scores of a scenario over its seeds."""

    scenario: Scenario
    seeds: tuple[int, ...]
    steps: dict[str, int]  # per segment
    references: dict[str, str]  # per segment, the hypothesis it is scored against first
    scores: list[Score]
    # Per test, the misfit of the observed r beyond the reference draws' own spread, on the
    # fault-free steps: sqrt(max(0, mean (r - mean of the draws)^2 - mean variance of the
    # draws)); what a test noise eps_r should stand for (unmodelled_noise).
    unmodelled_noise: tuple[float, ...] = ()


def unmodelled_noise(predictions: Sequence[SeedPredictions]) -> tuple[float, ...]:
    """The measured noise the model leaves out, per test, from the fault-free steps against δ0
    (NaN without such steps): the residuals' mean square less the draws' mean variance. The
    mean square, not the variance: a bias of the model is misfit the density has to carry too."""
    residuals, variances = [], []
    for p in predictions:
        steps = p.segment == 0
        draws = p.draws[steps, 0]  # (steps, N, D) under δ0
        residuals.append(p.observed[steps] - draws.mean(axis=1))
        variances.append(draws.var(axis=1, ddof=1))
    residual = np.concatenate(residuals)
    if residual.shape[0] < 2:
        return tuple(math.nan for _ in range(predictions[0].observed.shape[1]))
    excess = np.mean(residual**2, axis=0) - np.concatenate(variances).mean(axis=0)
    return tuple(float(v) for v in np.sqrt(np.clip(excess, 0.0, None)))


def calibrate(
    scenario: Scenario,
    seeds: Sequence[int],
    *,
    workers: int = 1,
    progress: bool | None = None,
    simulation: Simulation | None = None,
) -> Calibration:
    """Fly `seeds` of `scenario` and score the model's predictions against the observed r'.

    `workers` > 1 flies the seeds on a local process pool; the numbers are the same for any
    worker count. `simulation`, if given, is the built `scenario` used in this process.
    `progress=None` shows a bar on a terminal only.
    """
    seeds = tuple(int(s) for s in dict.fromkeys(seeds))
    if not seeds:
        raise CffdiError("seeds is empty; give at least one seed")
    if any(s < 0 for s in seeds):
        raise CffdiError(f"seeds must be >= 0, got {[s for s in seeds if s < 0]}")
    if workers < 1:
        raise CffdiError(f"workers must be at least 1, got {workers}")
    if simulation is not None and simulation.scenario != scenario:
        raise CffdiError("simulation must be built from scenario")
    disable = None if progress is None else not progress
    by_seed: dict[int, SeedPredictions] = {}
    with tqdm(total=len(seeds), desc="calibrate", unit="episode", disable=disable) as bar:
        if workers == 1:
            sim = simulation or _simulation(scenario)
            for seed in seeds:
                by_seed[seed] = predict_episode(sim, seed)
                bar.update()
        else:
            for predictions in _pool(scenario, seeds, workers):
                by_seed[predictions.seed] = predictions
                bar.update()
    predictions = [by_seed[s] for s in seeds]
    noise = np.asarray(scenario.fdi.test_noise, dtype=np.float64)
    truth = _true_hypothesis(scenario)
    scores = score(predictions, noise, truth)
    steps = {
        name: int(sum(np.sum(p.segment == i) for p in predictions))
        for i, name in enumerate(SEGMENTS)
    }
    references = {"fault_free": HYPOTHESES[0], "after_onset": HYPOTHESES[truth]}
    return Calibration(scenario, seeds, steps, references, scores, unmodelled_noise(predictions))


def _true_hypothesis(scenario: Scenario) -> int:
    return HYPOTHESES.index(scenario.fault.kind)  # "none" is δ0


@functools.cache
def _simulation(scenario: Scenario) -> Simulation:
    # Building the body and its map costs more than a geometric episode: once per process.
    return build_simulation(scenario)


def _predict_seed(scenario: Scenario, seed: int) -> SeedPredictions:
    return predict_episode(_simulation(scenario), seed)


def _pool(scenario: Scenario, seeds: Sequence[int], workers: int) -> Iterator[SeedPredictions]:
    # spawn, not fork, as the campaign does: a forked child would inherit tqdm's thread.
    with ProcessPoolExecutor(
        max_workers=min(workers, len(seeds), os.cpu_count() or 1),
        mp_context=multiprocessing.get_context("spawn"),
    ) as pool:
        futures = [pool.submit(_predict_seed, scenario, seed) for seed in seeds]
        for future in as_completed(futures):
            yield future.result()


def score(
    predictions: Sequence[SeedPredictions], noise: NDArray[np.float64], truth: int
) -> list[Score]:
    """Score every segment x hypothesis x test x kind over the seeds' steps.

    `noise` is eps_r per test, `truth` the index of the true fault's hypothesis (0 without a
    fault). The randomised PIT's uniforms come from each seed's own generator, drawn for all its
    steps at once, so a seed's numbers do not depend on the other seeds.
    """
    if not predictions:
        raise CffdiError("predictions is empty")
    tests = predictions[0].observed.shape[1]
    if noise.shape != (tests,):
        raise CffdiError(f"noise must have one eps_r per test, shape ({tests},), got {noise.shape}")
    pits = {kind: [] for kind in KINDS}
    for p in predictions:
        steps, hypotheses, _, _ = p.draws.shape
        u = np.random.default_rng(int(_streams(p.seed)[1])).random((steps, hypotheses, tests))
        for kind in KINDS:
            pit = np.empty((steps, hypotheses, tests))
            for h in range(hypotheses):
                for j in range(tests):
                    d, r = p.draws[:, h, :, j], p.observed[:, j]
                    pit[:, h, j] = (
                        draws_pit(d, r, u[:, h, j])
                        if kind == "draws"
                        else predictive_pit(d, r, float(noise[j]))
                    )
            pits[kind].append(pit)
    segment = np.concatenate([p.segment for p in predictions])
    observed = np.concatenate([p.observed for p in predictions])
    draws = np.concatenate([p.draws for p in predictions])
    all_pits = {kind: np.concatenate(v) for kind, v in pits.items()}
    scores = []
    for s, name in enumerate(SEGMENTS):
        mask = segment == s
        if not np.any(mask):
            continue
        reference = 0 if name == "fault_free" else truth
        for h in range(draws.shape[1]):
            for j in range(tests):
                values = np.concatenate([draws[mask, h, :, j].ravel(), observed[mask, j]])
                constant = bool(np.all(values == values[0]))
                for kind in KINDS:
                    scores.append(
                        _score(
                            (name, HYPOTHESES[h], h == reference, _test_name(j), kind),
                            all_pits[kind][mask, h, j],
                            constant,
                        )
                    )
    return scores


def _test_name(j: int) -> str:
    return TESTS[j] if j < len(TESTS) else f"r{j + 1}"


def _score(key: tuple[str, str, bool, str, str], pit: NDArray[np.float64], constant: bool) -> Score:
    if constant:
        nan = math.nan
        return Score(*key, pit.size, nan, nan, nan, nan, nan, (), ("constant",))
    fit = uniformity(pit, PIT_BINS)
    covered = coverage(pit, NOMINAL_COVERAGE)
    return Score(
        *key,
        steps=pit.size,
        coverage=covered,
        ks=fit.ks,
        ks_pvalue=fit.ks_pvalue,
        mean_pit=fit.mean,
        max_bin_deviation=fit.max_bin_deviation,
        histogram=fit.histogram,
        flags=_flags(covered, fit.mean, pit.size),
    )


def _flags(covered: float, mean_pit: float, steps: int) -> tuple[str, ...]:
    """What a reader should look at: a coverage or mean PIT off by more than chance explains.

    The tolerances are three binomial (coverage) or uniform (mean) standard errors with at
    least 0.05, as if the steps were independent; consecutive frames are not, so small
    deviations are not flagged.
    """
    flags = []
    p = NOMINAL_COVERAGE
    tolerance = max(0.05, 3.0 * math.sqrt(p * (1.0 - p) / steps))
    if covered < p - tolerance:
        flags.append("narrow")  # r falls outside the interval too often
    elif covered > p + tolerance:
        flags.append("wide")
    tolerance = max(0.05, 3.0 * math.sqrt(1.0 / 12.0 / steps))
    if mean_pit < 0.5 - tolerance:
        flags.append("predicts_high")  # r falls below the prediction
    elif mean_pit > 0.5 + tolerance:
        flags.append("predicts_low")
    return tuple(flags)
