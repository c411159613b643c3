"""The asteroid's shape model: a watertight triangle mesh plus a bulk density.

Everything downstream (gravity for the truth dynamics, landmarks, rendering) needs the same
body, centred on its centre of mass, in metres. Two ways in:

- :func:`generate_apophis_like` builds a synthetic stand-in for 99942 Apophis that needs no
  download: an elongated, bilobed body (radar shows two unequal lobes joined by a neck) with
  craters and boulders, so that images have relief and shadows to detect features on;
- :func:`load_shape` reads a published shape model (OBJ/PLY/STL) as published, repairs what
  publishing does to a mesh (:mod:`cffdi.world.mesh_repair`) and says what it repaired.

:mod:`cffdi.world.bodies` builds other kinds of body from the same pieces.

Frame: the asteroid frame A has its origin at the centre of mass and axes fixed to the body;
generated bodies are also aligned with their principal axes, long axis = x.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import NDArray

from cffdi.errors import ShapeModelError
from cffdi.world.mesh_repair import ShapeRepair, read_mesh, repair_mesh
from cffdi.world.relief import RadiusFunction, ellipsoid_exit, hills, radial_relief

logger = logging.getLogger(__name__)

#: Newton's constant of gravitation, CODATA 2018, m^3 kg^-1 s^-2.
GRAVITATIONAL_CONSTANT: float = 6.67430e-11

#: Apophis is an Sq-type asteroid whose spectrum matches LL ordinary chondrites; published
#: estimates of its bulk density (from the LL-chondrite analogue with a modest macro-porosity,
#: e.g. Binzel et al. 2009, Brozovic et al. 2018) are around 2.6 g/cm^3.
DEFAULT_BULK_DENSITY_KG_M3: float = 2600.0

_SUPPORTED_SUFFIXES = (".obj", ".ply", ".stl")

#: The extent a loaded body may have once scaled, in metres from the file's origin: from a
#: boulder to well beyond any small body. Outside, a scale is wrong by orders of magnitude, and
#: far outside the volume and the moments of inertia (the fifth power of the size) leave double
#: precision.
MIN_BODY_REACH_M: float = 1e-3
MAX_BODY_REACH_M: float = 1e8


@dataclass(frozen=True, eq=False)
class ShapeModel:
    """A watertight body in the asteroid frame (metres, origin at the centre of mass).

    Equality is identity (``eq=False``): comparing two meshes vertex by vertex is rarely what a
    caller means and a mutable mesh cannot be hashed safely. ``repair`` says what
    :func:`load_shape` changed in the file's mesh; it is None for a generated body.
    """

    mesh: trimesh.Trimesh
    bulk_density_kg_m3: float
    name: str
    repair: ShapeRepair | None = None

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
        extents = np.ptp(self.mesh.vertices @ principal_axes(self.mesh).T, axis=0)
        return float(extents.max())

    @property
    def bounding_radius_m(self) -> float:
        """Largest vertex distance from the origin: the sphere the renderer clips rays to."""
        return float(np.linalg.norm(self.mesh.vertices, axis=1).max())


def principal_axes(mesh: trimesh.Trimesh) -> NDArray[np.float64]:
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


def recentre(mesh: trimesh.Trimesh) -> None:
    """Translate ``mesh`` so that its centre of mass (uniform density) is the origin."""
    mesh.apply_translation(-np.asarray(mesh.center_mass, dtype=np.float64))


def align_to_principal_axes(mesh: trimesh.Trimesh) -> None:
    """Move the centre of mass to the origin and turn the principal axes onto x, y, z."""
    recentre(mesh)
    mesh.vertices = mesh.vertices @ principal_axes(mesh).T


def check_generator_arguments(
    seed: object, subdivisions: object, craters: object, boulders: object, **lengths: object
) -> None:
    """The checks every body generator makes on its common arguments, naming the bad one."""
    for name, value in (("seed", seed), ("subdivisions", subdivisions)):
        if not isinstance(value, int | np.integer) or isinstance(value, bool):
            raise ShapeModelError(f"{name} must be an int, got {value!r}")
    if not 1 <= int(subdivisions) <= 8:  # type: ignore[call-overload]
        raise ShapeModelError(f"subdivisions must be in [1, 8], got {subdivisions}")
    for name, count in (("craters", craters), ("boulders", boulders)):
        if not isinstance(count, int | np.integer) or isinstance(count, bool) or count < 0:
            raise ShapeModelError(f"{name} must be a non-negative int, got {count!r}")
    for name, length in lengths.items():
        if (
            isinstance(length, bool)
            or not isinstance(length, int | float | np.floating | np.integer)
            or not (math.isfinite(length) and length > 0)
        ):
            raise ShapeModelError(f"{name} must be finite and positive, got {length!r}")


def unit_icosphere(subdivisions: int) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Unit vertex directions and faces (outward winding) of an icosphere of 20 * 4^n faces."""
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    dirs = np.asarray(sphere.vertices, dtype=np.float64)
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    return dirs, np.asarray(sphere.faces, dtype=np.int64)


def shape_model(mesh: trimesh.Trimesh, bulk_density_kg_m3: object, name: str) -> ShapeModel:
    """A generated body's ShapeModel, with the density checked as every generator does."""
    return ShapeModel(mesh=mesh, bulk_density_kg_m3=_density(bulk_density_kg_m3), name=name)


def _base_radius(
    dirs: NDArray[np.float64], rng: np.random.Generator
) -> tuple[NDArray[np.float64], RadiusFunction]:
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
    modulation = hills(rng)

    def radius(u: NDArray[np.float64]) -> NDArray[np.float64]:
        r1 = ellipsoid_exit(u, big_c, big_s)
        r2 = ellipsoid_exit(u, small_c, small_s)
        k = 12.0  # p-norm: large enough for a waist, small enough for a smooth neck
        r = (r1**k + r2**k) ** (1.0 / k)
        return r * modulation(u)

    return radius(dirs), radius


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
    check_generator_arguments(
        seed,
        subdivisions,
        craters,
        boulders,
        equivalent_diameter_m=equivalent_diameter_m,
        long_axis_m=long_axis_m,
    )
    ratio = long_axis_m / equivalent_diameter_m
    if not 1.05 <= ratio <= 3.0:
        raise ShapeModelError(
            "long_axis_m / equivalent_diameter_m must be in [1.05, 3] for an elongated body, "
            f"got {ratio:.3f}"
        )

    rng = np.random.default_rng(seed)
    dirs, faces = unit_icosphere(subdivisions)
    radius, radius_at = _base_radius(dirs, rng)
    relief = radial_relief(dirs, radius_at, rng, craters, boulders)
    radius = np.maximum(radius + relief, 0.2 * radius)
    mesh = trimesh.Trimesh(vertices=dirs * radius[:, None], faces=faces, process=False)
    align_to_principal_axes(mesh)

    volume0 = float(mesh.volume)
    length0 = float(np.ptp(mesh.vertices[:, 0]))
    volume = math.pi / 6.0 * equivalent_diameter_m**3
    uniform = math.sqrt((volume / volume0) / (long_axis_m / length0))
    stretch = (long_axis_m / length0) / uniform
    mesh.vertices = mesh.vertices * (uniform * np.array([stretch, 1.0, 1.0]))
    recentre(mesh)  # a linear map keeps the centre of mass at 0; this removes rounding only
    return shape_model(mesh, bulk_density_kg_m3, f"apophis-like(seed={seed})")


def load_shape(
    path: str | Path,
    *,
    scale: float = 1.0,
    bulk_density_kg_m3: float = DEFAULT_BULK_DENSITY_KG_M3,
) -> ShapeModel:
    """Read an OBJ, PLY or STL shape model and return it in metres, centred on its centre of mass.

    ``scale`` multiplies the file's coordinates into metres (radar models are usually in km:
    ``scale=1000``). A file holding several meshes is concatenated. The file is read as
    published and repaired (:func:`cffdi.world.mesh_repair.repair_mesh`): coincident vertices
    merged, collapsed and repeated faces dropped, small holes filled, the winding made
    consistent and outward; ``ShapeModel.repair`` says what was done, and one INFO line is
    logged. Raises :class:`ShapeModelError` naming the path if the file is missing, of another
    format, unreadable, has no faces, or cannot be repaired into a closed body (with what is
    wrong: open or non-manifold edges, or no enclosed volume).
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
    density = _density(bulk_density_kg_m3)
    try:
        mesh, repair = repair_mesh(read_mesh(p))
    except ShapeModelError as exc:
        message = str(exc)
        raise ShapeModelError(
            message if message.startswith(f"{p}:") else f"{p}: {message}"
        ) from None
    logger.info("shape model %s: %s", p, repair.summary())
    mesh.apply_scale(float(scale))
    reach = float(np.abs(mesh.vertices).max())
    if not MIN_BODY_REACH_M <= reach <= MAX_BODY_REACH_M:
        raise ShapeModelError(
            f"{p}: at scale {scale:g} its vertices reach {reach:.3g} m from the file's origin:"
            f" not a body between {MIN_BODY_REACH_M:g} m and {MAX_BODY_REACH_M:g} m (is the"
            " scale right?)"
        )
    recentre(mesh)
    return ShapeModel(mesh=mesh, bulk_density_kg_m3=density, name=p.stem, repair=repair)
