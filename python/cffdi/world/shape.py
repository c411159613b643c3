"""The asteroid's shape model: a watertight triangle mesh plus a bulk density.

Everything downstream (gravity for the truth dynamics, landmarks, rendering) needs the same
body, centred on its centre of mass, in metres. Two ways in:

- :func:`generate_apophis_like` builds a synthetic stand-in for 99942 Apophis that needs no
  download: an elongated, bilobed body (radar shows two unequal lobes joined by a neck) with
  craters and boulders, so that images have relief and shadows to detect features on;
- :func:`load_shape` reads a published shape model (OBJ/PLY/STL) and checks it is usable.

Frame: the asteroid frame A has its origin at the centre of mass and axes fixed to the body;
generated bodies are also aligned with their principal axes, long axis = x.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import NDArray

from cffdi.errors import ShapeModelError

#: Newton's constant of gravitation, CODATA 2018, m^3 kg^-1 s^-2.
GRAVITATIONAL_CONSTANT: float = 6.67430e-11

#: Apophis is an Sq-type asteroid whose spectrum matches LL ordinary chondrites; published
#: estimates of its bulk density (from the LL-chondrite analogue with a modest macro-porosity,
#: e.g. Binzel et al. 2009, Brozovic et al. 2018) are around 2.6 g/cm^3.
DEFAULT_BULK_DENSITY_KG_M3: float = 2600.0

_SUPPORTED_SUFFIXES = (".obj", ".ply", ".stl")


@dataclass(frozen=True, eq=False)
class ShapeModel:
    """A watertight body in the asteroid frame (metres, origin at the centre of mass).

    Equality is identity (``eq=False``): comparing two meshes vertex by vertex is rarely what a
    caller means and a mutable mesh cannot be hashed safely.
    """

    mesh: trimesh.Trimesh
    bulk_density_kg_m3: float
    name: str

    def __post_init__(self) -> None:
        if not isinstance(self.mesh, trimesh.Trimesh):
            raise ShapeModelError(f"mesh must be a trimesh.Trimesh, got {type(self.mesh)!r}")
        if len(self.mesh.faces) == 0:
            raise ShapeModelError(f"mesh of shape model {self.name!r} has no faces")
        density = self.bulk_density_kg_m3
        if not (isinstance(density, int | float) and math.isfinite(density) and density > 0):
            raise ShapeModelError(
                f"bulk_density_kg_m3 must be a finite positive number, got {density!r}"
            )

    @property
    def volume_m3(self) -> float:
        """Enclosed volume (trimesh caches it until the mesh changes)."""
        return float(self.mesh.volume)

    @property
    def mass_kg(self) -> float:
        """Mass for a homogeneous body of the bulk density."""
        return self.bulk_density_kg_m3 * self.volume_m3

    @property
    def gm_m3_s2(self) -> float:
        """Gravitational parameter G*M, what the dynamics actually integrate with."""
        return GRAVITATIONAL_CONSTANT * self.mass_kg

    @property
    def equivalent_diameter_m(self) -> float:
        """Diameter of the sphere of the same volume, the size radar papers quote."""
        return float((6.0 * self.volume_m3 / math.pi) ** (1.0 / 3.0))

    @property
    def long_axis_m(self) -> float:
        """Largest extent of the vertices along the principal axes of inertia."""
        extents = np.ptp(self.mesh.vertices @ _principal_axes(self.mesh).T, axis=0)
        return float(extents.max())

    @property
    def bounding_radius_m(self) -> float:
        """Largest vertex distance from the origin: the sphere the renderer clips rays to."""
        return float(np.linalg.norm(self.mesh.vertices, axis=1).max())


def _principal_axes(mesh: trimesh.Trimesh) -> NDArray[np.float64]:
    """Rows are the principal axes, ascending moment (x = long axis), right-handed.

    The sign of the first two axes is fixed by the third moment of the vertex coordinates so
    that the same mesh always gives the same frame (eigenvectors have no sign of their own).
    """
    _, vectors = np.linalg.eigh(np.asarray(mesh.moment_inertia, dtype=np.float64))
    axes = vectors.T.copy()
    centred = mesh.vertices - mesh.center_mass
    for i in range(2):
        if np.sum((centred @ axes[i]) ** 3) < 0.0:
            axes[i] = -axes[i]
    axes[2] = np.cross(axes[0], axes[1])
    return axes


def _density(value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise ShapeModelError(f"bulk_density_kg_m3 must be a number, got {value!r}")
    return float(value)


def _recentre(mesh: trimesh.Trimesh) -> None:
    mesh.apply_translation(-np.asarray(mesh.center_mass, dtype=np.float64))


def _ellipsoid_exit(
    dirs: NDArray[np.float64], centre: NDArray[np.float64], semi: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Distance from the origin (inside the ellipsoid) to its surface along unit ``dirs``."""
    d = dirs / semi
    c = centre / semi
    a = np.einsum("ij,ij->i", d, d)
    b = -2.0 * (d @ c)
    cc = float(c @ c) - 1.0
    return (-b + np.sqrt(b * b - 4.0 * a * cc)) / (2.0 * a)


def _cap_distance(dirs: NDArray[np.float64], centre: NDArray[np.float64]) -> NDArray[np.float64]:
    """Great-circle angle between unit directions and one unit direction."""
    return np.arccos(np.clip(dirs @ centre, -1.0, 1.0))


def _random_directions(rng: np.random.Generator, n: int) -> NDArray[np.float64]:
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _base_radius(
    dirs: NDArray[np.float64], rng: np.random.Generator
) -> tuple[NDArray[np.float64], Callable[[NDArray[np.float64]], NDArray[np.float64]]]:
    """Radial function of two unequal ellipsoidal lobes joined by a smooth neck.

    Both lobes contain the origin, so their union is star-shaped and its radius is the max of
    the lobes' radii; a p-norm instead of the max rounds the crease into a neck. Returns the
    radii at ``dirs`` and a callable giving the radius at any other directions.
    """
    jitter = rng.uniform(0.95, 1.05, size=6)
    big_c = np.array([-75.0, rng.uniform(-8, 8), rng.uniform(-8, 8)])
    big_s = np.array([156.0, 164.0, 147.0]) * jitter[:3]
    small_c = np.array([100.0, rng.uniform(-10, 10), rng.uniform(-10, 10)])
    small_s = np.array([120.0, 125.0, 114.0]) * jitter[3:]
    hills = _random_directions(rng, 14)
    hill_amp = rng.uniform(-0.05, 0.05, size=14)
    hill_width = rng.uniform(0.25, 0.7, size=14)

    def radius(u: NDArray[np.float64]) -> NDArray[np.float64]:
        r1 = _ellipsoid_exit(u, big_c, big_s)
        r2 = _ellipsoid_exit(u, small_c, small_s)
        k = 12.0  # p-norm: large enough for a waist, small enough for a smooth neck
        r = (r1**k + r2**k) ** (1.0 / k)
        modulation = np.ones_like(r)
        for centre, amp, width in zip(hills, hill_amp, hill_width, strict=True):
            modulation += amp * np.exp(-((_cap_distance(u, centre) / width) ** 2))
        return r * modulation

    return radius(dirs), radius


def _power_law(rng: np.random.Generator, n: int, lo: float, hi: float, slope: float) -> NDArray:
    """Sizes with a cumulative power law N(>D) ~ D^-slope between lo and hi (inverse CDF)."""
    x = rng.uniform(size=n)
    a, b = lo**-slope, hi**-slope
    return (a - x * (a - b)) ** (-1.0 / slope)


def generate_apophis_like(
    seed: int = 0,
    subdivisions: int = 6,
    equivalent_diameter_m: float = 340.0,
    long_axis_m: float = 450.0,
    craters: int = 60,
    boulders: int = 150,
    bulk_density_kg_m3: float = DEFAULT_BULK_DENSITY_KG_M3,
) -> ShapeModel:
    """A synthetic Apophis-like body, the same for the same arguments.

    The surface is an icosphere whose vertices are moved along their own direction, so the
    mesh stays watertight, star-shaped about the generation centre and free of
    self-intersections (every face keeps a positive signed volume). Relief: two lobes and a
    neck, broad hills, craters (parabolic bowl with a raised Gaussian rim) and boulders
    (rounded domes), all drawn from ``numpy.random.default_rng(seed)``. The result is
    re-centred on its centre of mass, aligned with its principal axes (long axis = x) and
    stretched along x and scaled so that the volume-equivalent diameter and the long axis
    match the request (to rounding: both are set exactly by two scale factors). The lobes are
    built at about the default size (340 m, 450 m), so for it both factors stay within 5% of 1
    and crater and boulder sizes hold in metres; other sizes scale the relief with the body.

    ``subdivisions=6`` gives 81,920 faces, facets of about 4 m: fine enough for 1 m pixels at
    1 km to show boulder shadows, small enough to build in well under a second.
    """
    for name, value in (("seed", seed), ("subdivisions", subdivisions)):
        if not isinstance(value, int | np.integer) or isinstance(value, bool):
            raise ShapeModelError(f"{name} must be an int, got {value!r}")
    if not 1 <= subdivisions <= 8:
        raise ShapeModelError(f"subdivisions must be in [1, 8], got {subdivisions}")
    for name, count in (("craters", craters), ("boulders", boulders)):
        if not isinstance(count, int | np.integer) or isinstance(count, bool) or count < 0:
            raise ShapeModelError(f"{name} must be a non-negative int, got {count!r}")
    for name, length in (
        ("equivalent_diameter_m", equivalent_diameter_m),
        ("long_axis_m", long_axis_m),
    ):
        if not (math.isfinite(length) and length > 0):
            raise ShapeModelError(f"{name} must be finite and positive, got {length!r}")
    ratio = long_axis_m / equivalent_diameter_m
    if not 1.05 <= ratio <= 3.0:
        raise ShapeModelError(
            "long_axis_m / equivalent_diameter_m must be in [1.05, 3] for an elongated body, "
            f"got {ratio:.3f}"
        )

    rng = np.random.default_rng(seed)
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    dirs = np.asarray(sphere.vertices, dtype=np.float64)
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    radius, radius_at = _base_radius(dirs, rng)
    relief = np.zeros_like(radius)

    crater_dirs = _random_directions(rng, craters)
    crater_r = _power_law(rng, craters, 6.0, 45.0, 1.8)
    crater_depth = crater_r * rng.uniform(0.18, 0.3, size=craters)
    crater_rim = crater_r * rng.uniform(0.03, 0.07, size=craters)
    crater_base = radius_at(crater_dirs)
    for c, rc, depth, rim, rbase in zip(
        crater_dirs, crater_r, crater_depth, crater_rim, crater_base, strict=True
    ):
        d = _cap_distance(dirs, c) * rbase / rc
        inside = d < 1.0
        relief[inside] -= depth * (1.0 - d[inside] ** 2)
        relief += rim * np.exp(-(((d - 1.0) / 0.22) ** 2))

    boulder_dirs = _random_directions(rng, boulders)
    boulder_r = _power_law(rng, boulders, 5.0, 14.0, 2.0)
    boulder_h = boulder_r * rng.uniform(0.4, 0.8, size=boulders)
    boulder_base = radius_at(boulder_dirs)
    for c, rb, height, rbase in zip(boulder_dirs, boulder_r, boulder_h, boulder_base, strict=True):
        d2 = (_cap_distance(dirs, c) * rbase / rb) ** 2
        inside = d2 < 1.0
        relief[inside] += height * (1.0 - d2[inside]) ** 1.5

    radius = np.maximum(radius + relief, 0.2 * radius)
    mesh = trimesh.Trimesh(vertices=dirs * radius[:, None], faces=sphere.faces, process=False)
    _recentre(mesh)
    mesh.vertices = mesh.vertices @ _principal_axes(mesh).T

    volume0 = float(mesh.volume)
    length0 = float(np.ptp(mesh.vertices[:, 0]))
    volume = math.pi / 6.0 * equivalent_diameter_m**3
    uniform = math.sqrt((volume / volume0) / (long_axis_m / length0))
    stretch = (long_axis_m / length0) / uniform
    mesh.vertices = mesh.vertices * (uniform * np.array([stretch, 1.0, 1.0]))
    _recentre(mesh)  # a linear map keeps the centre of mass at 0; this removes rounding only
    return ShapeModel(
        mesh=mesh,
        bulk_density_kg_m3=_density(bulk_density_kg_m3),
        name=f"apophis-like(seed={seed})",
    )


def _open_edge_count(mesh: trimesh.Trimesh) -> tuple[int, int]:
    """Edges used by one face only (holes) and by more than two (non-manifold)."""
    _, counts = np.unique(mesh.edges_sorted, axis=0, return_counts=True)
    return int(np.count_nonzero(counts == 1)), int(np.count_nonzero(counts > 2))


def load_shape(
    path: str | Path,
    *,
    scale: float = 1.0,
    bulk_density_kg_m3: float = DEFAULT_BULK_DENSITY_KG_M3,
) -> ShapeModel:
    """Read an OBJ, PLY or STL shape model and return it in metres, centred on its centre of mass.

    ``scale`` multiplies the file's coordinates into metres (radar models are usually in km:
    ``scale=1000``). A file holding several meshes is concatenated. Duplicate vertices are
    merged (STL stores none shared), and an inside-out mesh is flipped so its volume is
    positive. Raises :class:`ShapeModelError` naming the path if the file is missing or
    unreadable, of another format, has no faces, or is not watertight (with the count of open
    and non-manifold edges, which is what a user needs to judge whether to repair it).
    """
    p = Path(path)
    if not (isinstance(scale, int | float) and math.isfinite(scale) and scale > 0):
        raise ShapeModelError(f"scale must be a finite positive number, got {scale!r}")
    if p.suffix.lower() not in _SUPPORTED_SUFFIXES:
        raise ShapeModelError(
            f"{p}: unsupported extension {p.suffix!r}, expected one of {_SUPPORTED_SUFFIXES}"
        )
    if not p.is_file():
        raise ShapeModelError(f"{p}: no such file")
    try:
        loaded = trimesh.load(str(p), file_type=p.suffix.lower()[1:], process=True)
    except Exception as exc:  # trimesh raises many kinds for a bad file; name the path
        raise ShapeModelError(f"{p}: unreadable shape model ({exc})") from exc
    if isinstance(loaded, trimesh.Scene):
        parts = [g for g in loaded.dump() if isinstance(g, trimesh.Trimesh)]
        if not parts:
            raise ShapeModelError(f"{p}: file has no faces")
        mesh = trimesh.util.concatenate(parts) if len(parts) > 1 else parts[0]
    elif isinstance(loaded, trimesh.Trimesh):
        mesh = loaded
    else:
        raise ShapeModelError(f"{p}: file has no faces (read a {type(loaded).__name__})")
    if len(mesh.faces) == 0:
        raise ShapeModelError(f"{p}: file has no faces")
    mesh.merge_vertices()
    if not mesh.is_watertight:
        holes, non_manifold = _open_edge_count(mesh)
        raise ShapeModelError(
            f"{p}: mesh is not watertight ({holes} open edges, {non_manifold} non-manifold "
            "edges); repair it before use"
        )
    if not mesh.is_winding_consistent:
        trimesh.repair.fix_winding(mesh)
    if mesh.volume < 0:
        mesh.invert()
    mesh.apply_scale(float(scale))
    _recentre(mesh)
    return ShapeModel(mesh=mesh, bulk_density_kg_m3=_density(bulk_density_kg_m3), name=p.stem)
