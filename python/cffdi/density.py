"""Density fitting off the hot path: KDE bandwidths by cross-validation, mixtures by EM.

The C++ core (``cffdi._core``, headers ``cpp/include/cffdi/density.h`` and ``information.h``)
evaluates the densities and the information metrics; this module only chooses their parameters
with scikit-learn:

- :func:`select_bandwidth_factor` picks the factor ``h`` of a Gaussian KDE whose kernel
  covariance is ``h**2 * Sigma`` (``Sigma`` the data covariance), i.e. the factor that
  :func:`cffdi._core.fit_kde` takes, by likelihood cross-validation.
- :func:`fit_gaussian_mixture` fits a Gaussian mixture by EM and returns it as a
  :class:`cffdi._core.GaussianMixture`, e.g. a data-driven ED instead of Remark 1's equal
  weights.

scikit-learn is imported when these functions are called, so that importing ``cffdi`` does not
need it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from cffdi._core import (
    DEFAULT_REGULARIZATION,
    GaussianMixture,
    GaussianModel,
    KernelDensity,
    fit_kde,
    scott_factor,
)
from cffdi.errors import CffdiError

__all__ = [
    "default_bandwidth_grid",
    "fit_gaussian_mixture",
    "fit_kde_cross_validated",
    "select_bandwidth_factor",
]


def _samples(samples: npt.ArrayLike, name: str = "samples") -> np.ndarray:
    x = np.asarray(samples, dtype=float)
    if x.ndim != 2 or x.shape[0] < 2 or x.shape[1] < 1:
        raise CffdiError(f"argument '{name}': expected shape (N, D) with N >= 2, got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise CffdiError(f"argument '{name}': contains NaN or infinity")
    return x


def _whiten(x: np.ndarray, regularization: float) -> np.ndarray:
    """Samples in coordinates where their (regularised, ddof = 1) covariance is the identity.

    An isotropic kernel of width h there is the kernel h**2 * Sigma in the original
    coordinates, so scikit-learn's scalar bandwidth is exactly the C++ KDE's factor.
    """
    cov = np.atleast_2d(np.cov(x, rowvar=False, ddof=1))
    cov = cov + regularization * np.eye(x.shape[1])
    try:
        chol = np.linalg.cholesky(cov)
    except np.linalg.LinAlgError as e:
        raise CffdiError(
            "samples: the covariance is singular; a test is constant over the draws, use "
            "regularization > 0"
        ) from e
    return np.linalg.solve(chol, (x - x.mean(axis=0)).T).T


def default_bandwidth_grid(count: int, dimension: int, points: int = 25) -> np.ndarray:
    """Factors from a tenth of to three times Scott's factor, log-spaced."""
    scott = scott_factor(count, dimension)
    return np.geomspace(0.1 * scott, 3.0 * scott, points)


def select_bandwidth_factor(
    samples: npt.ArrayLike,
    factors: Sequence[float] | npt.ArrayLike | None = None,
    *,
    folds: int = 5,
    regularization: float = DEFAULT_REGULARIZATION,
    seed: int = 0,
) -> float:
    """Bandwidth factor h of the C++ KDE that maximises the held-out log-likelihood.

    Parameters
    ----------
    samples : (N, D) array_like
        Draws of r, N >= folds.
    factors : sequence of float, optional
        Candidate factors (> 0); by default :func:`default_bandwidth_grid`.
    folds : int
        K of the shuffled K-fold cross-validation.
    regularization : float
        Added to the data covariance's diagonal, as in :func:`cffdi._core.fit_kde`.
    seed : int
        Seed of the fold shuffle.

    Returns
    -------
    float
        The factor; pass it as ``fit_kde(samples, h, regularization)``.
    """
    from sklearn.model_selection import GridSearchCV, KFold
    from sklearn.neighbors import KernelDensity as SkKernelDensity

    x = _samples(samples)
    if folds < 2 or folds > x.shape[0]:
        raise CffdiError(f"argument 'folds': must be in 2..{x.shape[0]}, got {folds}")
    grid = (
        default_bandwidth_grid(x.shape[0], x.shape[1])
        if factors is None
        else np.asarray(factors, dtype=float).ravel()
    )
    if grid.size == 0 or not np.all(np.isfinite(grid)) or np.any(grid <= 0.0):
        raise CffdiError("argument 'factors': expected a non-empty sequence of finite values > 0")
    search = GridSearchCV(
        SkKernelDensity(kernel="gaussian"),
        {"bandwidth": grid},
        cv=KFold(n_splits=folds, shuffle=True, random_state=seed),
    )
    search.fit(_whiten(x, regularization))
    return float(search.best_params_["bandwidth"])


def fit_kde_cross_validated(
    samples: npt.ArrayLike,
    factors: Sequence[float] | npt.ArrayLike | None = None,
    *,
    folds: int = 5,
    regularization: float = DEFAULT_REGULARIZATION,
    seed: int = 0,
) -> KernelDensity:
    """The C++ KDE with the factor of :func:`select_bandwidth_factor`."""
    h = select_bandwidth_factor(
        samples, factors, folds=folds, regularization=regularization, seed=seed
    )
    return fit_kde(_samples(samples), h, regularization)


def fit_gaussian_mixture(
    samples: npt.ArrayLike,
    components: int,
    *,
    regularization: float = DEFAULT_REGULARIZATION,
    seed: int = 0,
    restarts: int = 1,
) -> GaussianMixture:
    """A Gaussian mixture by EM (scikit-learn), as the C++ :class:`GaussianMixture`.

    Parameters
    ----------
    samples : (N, D) array_like
        Draws of r, N >= components.
    components : int
        Number of mixture components K.
    regularization : float
        Added to every component covariance's diagonal (scikit-learn's ``reg_covar``).
    seed : int
        Seed of the k-means initialisation.
    restarts : int
        EM runs from different initialisations; the best likelihood is kept.

    Returns
    -------
    GaussianMixture
        Full-covariance components, weights renormalised to sum to 1.
    """
    from sklearn.mixture import GaussianMixture as SkGaussianMixture

    x = _samples(samples)
    if components < 1 or components > x.shape[0]:
        raise CffdiError(f"argument 'components': must be in 1..{x.shape[0]}, got {components}")
    if not (np.isfinite(regularization) and regularization > 0.0):
        raise CffdiError(f"argument 'regularization': must be > 0, got {regularization}")
    em = SkGaussianMixture(
        n_components=components,
        covariance_type="full",
        reg_covar=regularization,
        n_init=restarts,
        random_state=seed,
    )
    em.fit(x)
    weights = np.asarray(em.weights_, dtype=float)
    weights = weights / weights.sum()
    models = [
        GaussianModel(mean, 0.5 * (cov + cov.T))
        for mean, cov in zip(em.means_, em.covariances_, strict=True)
    ]
    return GaussianMixture(weights, models)
