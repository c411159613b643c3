"""Surface relief shared by the generated bodies: hills, craters and boulders.

Every generator in :mod:`cffdi.world.shape` and :mod:`cffdi.world.bodies` draws its features
from the same populations and carves them with the same profiles, so the bodies differ in their
global shape and not in how their surfaces look up close. Distances handed to the profiles are
normalised by the feature's radius (0 at its centre, 1 at its edge).

Two ways to measure that distance: along the surface of a star-shaped body (great-circle angle
times the local radius, :func:`radial_relief`), or as the chord between points of any surface
(:func:`surface_relief`), which is what a body with a neck needs because it is not star-shaped.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]
RadiusFunction = Callable[[NDArray[np.float64]], NDArray[np.float64]]


def ellipsoid_exit(dirs: Vector, centre: Vector, semi: Vector) -> Vector:
    """Distance from the origin (inside the ellipsoid) to its surface along unit ``dirs``."""
    d = dirs / semi
    c = centre / semi
    a = np.einsum("ij,ij->i", d, d)
    b = -2.0 * (d @ c)
    cc = float(c @ c) - 1.0
    return (-b + np.sqrt(b * b - 4.0 * a * cc)) / (2.0 * a)


def cap_distance(dirs: Vector, centre: Vector) -> Vector:
    """Great-circle angle between unit directions and one unit direction."""
    return np.arccos(np.clip(dirs @ centre, -1.0, 1.0))


def random_directions(rng: np.random.Generator, n: int) -> Vector:
    """``n`` unit vectors drawn uniformly on the sphere."""
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def power_law(rng: np.random.Generator, n: int, lo: float, hi: float, slope: float) -> Vector:
    """Sizes with a cumulative power law N(>D) ~ D^-slope between lo and hi (inverse CDF)."""
    x = rng.uniform(size=n)
    a, b = lo**-slope, hi**-slope
    return (a - x * (a - b)) ** (-1.0 / slope)


def hills(rng: np.random.Generator, n: int = 14) -> RadiusFunction:
    """Broad low hills and swales: a multiplicative modulation of a radius by direction.

    Amplitudes within 5% and widths of 0.25-0.7 rad keep the body's outline and only break
    the symmetry of the ellipsoids it is built from.
    """
    centres = random_directions(rng, n)
    amp = rng.uniform(-0.05, 0.05, size=n)
    width = rng.uniform(0.25, 0.7, size=n)

    def modulation(u: Vector) -> Vector:
        m = np.ones(len(u))
        for centre, a, w in zip(centres, amp, width, strict=True):
            m += a * np.exp(-((cap_distance(u, centre) / w) ** 2))
        return m

    return modulation


def crater_population(rng: np.random.Generator, n: int) -> tuple[Vector, Vector, Vector]:
    """Radii (6-45 m, the slope of small-body crater counts), depths and rim heights (m)."""
    radius = power_law(rng, n, 6.0, 45.0, 1.8)
    depth = radius * rng.uniform(0.18, 0.3, size=n)
    rim = radius * rng.uniform(0.03, 0.07, size=n)
    return radius, depth, rim


def boulder_population(rng: np.random.Generator, n: int) -> tuple[Vector, Vector]:
    """Radii (5-14 m) and heights (m) of rounded boulders."""
    radius = power_law(rng, n, 5.0, 14.0, 2.0)
    height = radius * rng.uniform(0.4, 0.8, size=n)
    return radius, height


def add_crater(relief: Vector, d: Vector, depth: float, rim: float) -> None:
    """Parabolic bowl inside d < 1 and a raised Gaussian rim about d = 1, in place."""
    inside = d < 1.0
    relief[inside] -= depth * (1.0 - d[inside] ** 2)
    relief += rim * np.exp(-(((d - 1.0) / 0.22) ** 2))


def add_boulder(relief: Vector, d2: Vector, height: float) -> None:
    """A dome of the given height over d^2 < 1 (``d2`` is the squared distance), in place."""
    inside = d2 < 1.0
    relief[inside] += height * (1.0 - d2[inside]) ** 1.5


def radial_relief(
    dirs: Vector, radius_at: RadiusFunction, rng: np.random.Generator, craters: int, boulders: int
) -> Vector:
    """Radial displacement (m) of a star-shaped body's vertices at unit ``dirs``.

    Feature centres are uniform in direction; a feature's extent is its radius over the body's
    radius at its centre, so features keep their size in metres on any lobe.
    """
    relief = np.zeros(len(dirs))
    crater_dirs = random_directions(rng, craters)
    crater_r, crater_depth, crater_rim = crater_population(rng, craters)
    crater_base = radius_at(crater_dirs)
    for c, rc, depth, rim, rbase in zip(
        crater_dirs, crater_r, crater_depth, crater_rim, crater_base, strict=True
    ):
        add_crater(relief, cap_distance(dirs, c) * rbase / rc, depth, rim)

    boulder_dirs = random_directions(rng, boulders)
    boulder_r, boulder_h = boulder_population(rng, boulders)
    boulder_base = radius_at(boulder_dirs)
    for c, rb, height, rbase in zip(boulder_dirs, boulder_r, boulder_h, boulder_base, strict=True):
        add_boulder(relief, (cap_distance(dirs, c) * rbase / rb) ** 2, height)
    return relief


def surface_relief(points: Vector, rng: np.random.Generator, craters: int, boulders: int) -> Vector:
    """Displacement (m) along the outward normal of a surface's vertices ``points``.

    Feature centres are vertices drawn uniformly, which is uniform over the area when the
    vertices are (the generators here place them so); distances are chords, which for
    features much smaller than the body differ from arc lengths by well under a percent.
    """
    relief = np.zeros(len(points))
    crater_at = points[rng.integers(0, len(points), size=craters)]
    crater_r, crater_depth, crater_rim = crater_population(rng, craters)
    for c, rc, depth, rim in zip(crater_at, crater_r, crater_depth, crater_rim, strict=True):
        add_crater(relief, np.linalg.norm(points - c, axis=1) / rc, depth, rim)

    boulder_at = points[rng.integers(0, len(points), size=boulders)]
    boulder_r, boulder_h = boulder_population(rng, boulders)
    for c, rb, height in zip(boulder_at, boulder_r, boulder_h, strict=True):
        add_boulder(relief, np.sum((points - c) ** 2, axis=1) / rb**2, height)
    return relief
