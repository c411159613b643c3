"""Probability integral transforms (PIT) of observations under sampled predictions, and how far a
set of them is from uniform: the numbers that ``cffdi calibrate`` reports.

A calibrated prediction gives PIT values uniform on [0, 1], and its central 90 % interval holds
the observation 90 % of the time, which is a PIT in [0.05, 0.95]. Two predictive distributions
are scored from the same N draws of one test:

- ``draws``, the draws' empirical distribution. The PIT is the observation's randomised rank
  among the draws, (n_below + U (n_equal + 1)) / (N + 1) with U ~ U(0, 1): the randomised PIT
  F(r-) + U (F(r) - F(r-)) of the empirical distribution of the draws with the observation
  counted in. Counting it makes the PIT exactly uniform when the observation and the draws are
  exchangeable; the rank among the N draws alone takes N + 1 values, of which only N - 3 fall
  inside [0.05, 0.95] at N = 30, a coverage of 0.87 for a perfect model. The randomisation
  spreads an atom (a test exactly 0 in every draw and in the observation) uniformly.
- ``predictive``, the draws convolved with the test's noise N(0, eps^2), the density that the
  diagnosis scores r with: PIT = mean over draws of Phi((r - draw) / eps).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import ndtr
from scipy.stats import kstest

from cffdi.errors import CffdiError

NOMINAL_COVERAGE = 0.90
PIT_BINS = 10


def _matrix(name: str, value: ArrayLike) -> NDArray[np.float64]:
    array = np.asarray(value, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] < 1:
        raise CffdiError(f"{name} must be a (steps, draws) array, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise CffdiError(f"{name} must be finite (no NaN or inf)")
    return array


def _vector(name: str, value: ArrayLike, steps: int) -> NDArray[np.float64]:
    array = np.asarray(value, dtype=np.float64)
    if array.shape != (steps,):
        raise CffdiError(f"{name} must have shape ({steps},), one per step, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise CffdiError(f"{name} must be finite (no NaN or inf)")
    return array


def draws_pit(draws: ArrayLike, observed: ArrayLike, u: ArrayLike) -> NDArray[np.float64]:
    """Randomised PIT of each observation under the empirical distribution of its draws.

    Parameters
    ----------
    draws : (S, N) array_like
        N draws of the prediction at each of S steps.
    observed : (S,) array_like
        The observation at each step.
    u : (S,) array_like
        One U(0, 1) draw per step, from the caller's seeded generator.

    Returns
    -------
    (S,) ndarray
        (n_below + u (n_equal + 1)) / (N + 1), uniform on [0, 1] when observation and draws are
        exchangeable, atoms included.
    """
    d = _matrix("draws", draws)
    r = _vector("observed", observed, d.shape[0])
    uniform = _vector("u", u, d.shape[0])
    if np.any((uniform < 0.0) | (uniform > 1.0)):
        raise CffdiError("u must lie in [0, 1]")
    below = np.sum(d < r[:, np.newaxis], axis=1)
    equal = np.sum(d == r[:, np.newaxis], axis=1)
    return (below + uniform * (equal + 1)) / (d.shape[1] + 1)


def predictive_pit(draws: ArrayLike, observed: ArrayLike, noise: float) -> NDArray[np.float64]:
    """PIT of each observation under its draws convolved with N(0, noise^2).

    Parameters
    ----------
    draws : (S, N) array_like
    observed : (S,) array_like
    noise : float
        The test's noise eps_r (> 0).

    Returns
    -------
    (S,) ndarray
        mean over the draws of Phi((observed - draw) / noise).
    """
    d = _matrix("draws", draws)
    r = _vector("observed", observed, d.shape[0])
    if not (np.isfinite(noise) and noise > 0.0):
        raise CffdiError(f"noise must be finite and > 0, got {noise}")
    return np.asarray(np.mean(ndtr((r[:, np.newaxis] - d) / noise), axis=1))


def coverage(pit: ArrayLike, level: float = NOMINAL_COVERAGE) -> float:
    """Share of PIT values inside the central `level` interval, [(1 - level)/2, (1 + level)/2]."""
    values = np.asarray(pit, dtype=np.float64)
    if values.ndim != 1 or values.size == 0:
        raise CffdiError(f"pit must be a non-empty 1-D array, got shape {values.shape}")
    if not 0.0 < level < 1.0:
        raise CffdiError(f"level must lie in (0, 1), got {level}")
    tail = (1.0 - level) / 2.0
    return float(np.mean((values >= tail) & (values <= 1.0 - tail)))


@dataclass(frozen=True)
class Uniformity:
    """How far a set of PIT values is from U(0, 1)."""

    ks: float  # Kolmogorov-Smirnov statistic against U(0, 1)
    ks_pvalue: float  # as if the steps were independent, which consecutive frames are not
    mean: float  # 0.5 when calibrated; below, the observations fall below the prediction
    histogram: tuple[float, ...]  # share of the PIT values per bin
    max_bin_deviation: float  # max |share - 1/bins|


def uniformity(pit: ArrayLike, bins: int = PIT_BINS) -> Uniformity:
    """The KS statistic against U(0, 1), the mean and the histogram of PIT values."""
    values = np.asarray(pit, dtype=np.float64)
    if values.ndim != 1 or values.size == 0:
        raise CffdiError(f"pit must be a non-empty 1-D array, got shape {values.shape}")
    if np.any(~np.isfinite(values)) or np.any((values < 0.0) | (values > 1.0)):
        raise CffdiError("pit values must lie in [0, 1]")
    if bins < 1:
        raise CffdiError(f"bins must be at least 1, got {bins}")
    test = kstest(values, "uniform")
    counts, _ = np.histogram(values, bins=bins, range=(0.0, 1.0))
    shares = counts / values.size
    return Uniformity(
        ks=float(test.statistic),
        ks_pvalue=float(test.pvalue),
        mean=float(np.mean(values)),
        histogram=tuple(float(s) for s in shares),
        max_bin_deviation=float(np.max(np.abs(shares - 1.0 / bins))),
    )
