"""Strongly non-convex test bodies, built from a seed like the Apophis-like default.

The diagnosis predicts which landmarks the camera sees; on a nearly convex body that is
little more than a facing test. These bodies make self-occlusion and cast shadows the rule:

- :func:`generate_contact_binary`: two unequal lobes joined by a narrow neck, so that seen
  along the long axis one lobe hides the other and, lit from an end, shadows it;
- :func:`generate_pitted_body`: an ellipsoid dug with a few large pits, deep with steep walls,
  whose floors lie in the walls' shadow under oblique light.

Both carry the default body's craters, boulders and hills (:mod:`cffdi.world.relief`), are
centred on their centre of mass, aligned with their principal axes (long axis = x) and scaled
to the requested long axis. :func:`write_obj` writes a body as a small OBJ whose bytes depend
only on the mesh (scenarios/shapes/make_bodies.py regenerates the shipped files).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import NDArray

from cffdi.errors import ShapeModelError
from cffdi.world.relief import (
    Vector,
    cap_distance,
    ellipsoid_exit,
    hills,
    radial_relief,
    random_directions,
    surface_relief,
)
from cffdi.world.shape import (
    DEFAULT_BULK_DENSITY_KG_M3,
    ShapeModel,
    align_to_principal_axes,
    check_generator_arguments,
    recentre,
    shape_model,
    unit_icosphere,
)

#: Exponent of the p-norm that joins lobes and neck: low enough for a fillet at the neck's
#: ends (a plain max would leave a crease), high enough that the neck stays narrow.
_BLEND = 6.0

#: Samples of the profile along the axis for the area-uniform placement of the vertices.
_PROFILE_SAMPLES = 4001


def _scale_to_long_axis(mesh: trimesh.Trimesh, long_axis_m: float) -> None:
    align_to_principal_axes(mesh)
    mesh.vertices = mesh.vertices * (long_axis_m / float(np.ptp(mesh.vertices[:, 0])))
    recentre(mesh)  # a uniform scale keeps the centre of mass at 0; this removes rounding only


def _lobe_radius(
    x: Vector, theta: Vector, centre: float, semi: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Distance from the x axis to an x-aligned ellipsoid's surface, at (x, angle theta)."""
    along = np.sqrt(np.clip(1.0 - ((x - centre) / semi[0]) ** 2, 0.0, None))
    across = 1.0 / np.sqrt((np.cos(theta) / semi[1]) ** 2 + (np.sin(theta) / semi[2]) ** 2)
    return along * across


def generate_contact_binary(
    seed: int = 0,
    subdivisions: int = 5,
    long_axis_m: float = 450.0,
    craters: int = 40,
    boulders: int = 80,
    bulk_density_kg_m3: float = DEFAULT_BULK_DENSITY_KG_M3,
) -> ShapeModel:
    """Two unequal lobes (volume ratio about 3) joined by a neck a third of the small lobe wide.

    The body is a surface about the x axis: at each x its cross-section is star-shaped about
    the axis, the p-norm of the two lobes' ellipses and the neck's circle, so any neck, however
    narrow, stays free of self-intersections. An icosphere's vertex at height t along x goes to
    the x where the body's area below is the sphere's below t (Archimedes: a sphere's area is
    uniform in t), at its own angle about the axis, so the vertices are spread evenly over the
    area and the lobes are not starved of facets. Hills on each lobe (blended across the neck
    with the same weights) and craters and boulders (displaced along the normals) follow.

    ``subdivisions=5`` gives 20,480 faces, facets of about 5 m on a 450 m body.
    """
    check_generator_arguments(seed, subdivisions, craters, boulders, long_axis_m=long_axis_m)
    rng = np.random.default_rng(seed)
    jitter = rng.uniform(0.92, 1.08, size=6)
    big = np.array([125.0, 118.0, 104.0]) * jitter[:3]
    small = np.array([88.0, 82.0, 74.0]) * jitter[3:]
    gap = rng.uniform(10.0, 25.0)
    neck = rng.uniform(0.3, 0.36) * small[1]
    big_x = -(big[0] + gap / 2.0)
    small_x = small[0] + gap / 2.0
    big_hills, small_hills = hills(rng), hills(rng)

    def components(x: Vector, theta: Vector) -> tuple[Vector, Vector, Vector]:
        r_big = _lobe_radius(x, theta, big_x, big)
        r_small = _lobe_radius(x, theta, small_x, small)
        half = (small_x - big_x) / 2.0
        r_neck = neck * np.sqrt(np.clip(1.0 - ((x - (big_x + half)) / half) ** 2, 0.0, None))
        return r_big, r_small, r_neck

    def radius(x: Vector, theta: Vector) -> Vector:
        parts = components(x, theta)
        return sum(r**_BLEND for r in parts) ** (1.0 / _BLEND)

    dirs, faces = unit_icosphere(subdivisions)
    x = _area_uniform_heights(dirs[:, 0], big_x - big[0], small_x + small[0], radius)
    theta = np.arctan2(dirs[:, 2], dirs[:, 1])
    parts = components(x, theta)
    weights = [r**_BLEND for r in parts]
    rho = sum(weights) ** (1.0 / _BLEND)
    points = np.column_stack([x, rho * np.cos(theta), rho * np.sin(theta)])

    def lobe_dirs(centre: float) -> Vector:
        v = points - np.array([centre, 0.0, 0.0])
        return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-12)

    modulation = (
        weights[0] * big_hills(lobe_dirs(big_x))
        + weights[1] * small_hills(lobe_dirs(small_x))
        + weights[2]
    ) / np.maximum(sum(weights), 1e-300)
    points[:, 1:] *= modulation[:, None]

    base = trimesh.Trimesh(vertices=points, faces=faces, process=False)
    normals = np.asarray(base.vertex_normals, dtype=np.float64)
    relief = surface_relief(points, rng, craters, boulders)
    mesh = trimesh.Trimesh(vertices=points + relief[:, None] * normals, faces=faces, process=False)
    _scale_to_long_axis(mesh, long_axis_m)
    return shape_model(mesh, bulk_density_kg_m3, f"contact-binary(seed={seed})")


def _area_uniform_heights(
    t: Vector, x_min: float, x_max: float, radius: Callable[[Vector, Vector], Vector]
) -> NDArray[np.float64]:
    """x for each sphere height t in [-1, 1] such that area fractions below them agree.

    The area of a body about the x axis between x and x + dx is the perimeter times the slant,
    about 2 pi sqrt(r^2 + (r r')^2) dx with r the mean radius over the angle; r r' is taken as
    half the slope of r^2, which stays finite at the tips where r' does not.
    """
    grid = np.linspace(x_min, x_max, _PROFILE_SAMPLES)
    angles = np.linspace(-math.pi, math.pi, 64, endpoint=False)
    xx, aa = np.meshgrid(grid, angles, indexing="ij")
    mean_r = radius(xx.ravel(), aa.ravel()).reshape(xx.shape).mean(axis=1)
    slope = 0.5 * np.gradient(mean_r**2, grid)
    density = np.sqrt(mean_r**2 + slope**2)
    cumulative = np.concatenate(
        [[0.0], np.cumsum(0.5 * (density[1:] + density[:-1]) * np.diff(grid))]
    )
    return np.interp(0.5 * (np.clip(t, -1.0, 1.0) + 1.0), cumulative / cumulative[-1], grid)


def add_pit(relief: Vector, d: Vector, depth: float, rim: float) -> None:
    """A pit in place: a flat floor and steep walls (1 - d^4 inside d < 1) and a low rim."""
    inside = d < 1.0
    relief[inside] -= depth * (1.0 - d[inside] ** 4)
    relief += rim * np.exp(-(((d - 1.0) / 0.12) ** 2))


def _spread_directions(rng: np.random.Generator, n: int, separation_rad: float) -> Vector:
    """``n`` random unit vectors at least ``separation_rad`` apart (greedy, in draw order)."""
    kept: list[Vector] = []
    for candidate in random_directions(rng, 50 * n):
        if all(float(cap_distance(candidate[None, :], k)[0]) >= separation_rad for k in kept):
            kept.append(candidate)
            if len(kept) == n:
                return np.array(kept)
    raise ShapeModelError(f"pits={n} do not fit {math.degrees(separation_rad):.0f} deg apart")


def generate_pitted_body(
    seed: int = 0,
    subdivisions: int = 5,
    long_axis_m: float = 450.0,
    pits: int = 6,
    craters: int = 40,
    boulders: int = 80,
    bulk_density_kg_m3: float = DEFAULT_BULK_DENSITY_KG_M3,
) -> ShapeModel:
    """A rounded body (axes about 450:400:355) with ``pits`` deep, steep-walled pits.

    Pits are 60-95 m in radius and 45-70% of that deep, at least 50 degrees apart so that
    they stay distinct; depths and walls make their floors shadowed under light more than
    about 35 degrees from the local vertical. The body is star-shaped about its centre (every
    vertex moves along its own direction), so it stays free of self-intersections.
    """
    check_generator_arguments(seed, subdivisions, craters, boulders, long_axis_m=long_axis_m)
    if not isinstance(pits, int | np.integer) or isinstance(pits, bool) or not 0 <= pits <= 12:
        raise ShapeModelError(f"pits must be an int in [0, 12], got {pits!r}")
    rng = np.random.default_rng(seed)
    semi = np.array([225.0, 200.0, 178.0]) * rng.uniform(0.95, 1.05, size=3)
    modulation = hills(rng)

    def radius_at(u: Vector) -> Vector:
        return ellipsoid_exit(u, np.zeros(3), semi) * modulation(u)

    dirs, faces = unit_icosphere(subdivisions)
    radius = radius_at(dirs)
    relief = np.zeros(len(dirs))
    pit_dirs = _spread_directions(rng, pits, math.radians(50.0))
    pit_r = rng.uniform(60.0, 95.0, size=pits)
    pit_depth = pit_r * rng.uniform(0.45, 0.7, size=pits)
    pit_rim = pit_r * rng.uniform(0.02, 0.05, size=pits)
    for c, rp, depth, rim, rbase in zip(
        pit_dirs, pit_r, pit_depth, pit_rim, radius_at(pit_dirs), strict=True
    ):
        add_pit(relief, cap_distance(dirs, c) * rbase / rp, depth, rim)
    relief += radial_relief(dirs, radius_at, rng, craters, boulders)
    radius = np.maximum(radius + relief, 0.2 * radius)
    mesh = trimesh.Trimesh(vertices=dirs * radius[:, None], faces=faces, process=False)
    _scale_to_long_axis(mesh, long_axis_m)
    return shape_model(mesh, bulk_density_kg_m3, f"pitted(seed={seed})")


def obj_text(shape: ShapeModel, header: list[str]) -> str:
    """``shape`` as OBJ text: ``header`` as comments, vertices in metres to 0.1 mm, 1-based
    faces, LF line ends; no timestamp or library version, so equal meshes give equal text."""
    lines = [f"# {line}".rstrip() for line in header]
    lines += [f"v {x:.4f} {y:.4f} {z:.4f}" for x, y, z in np.asarray(shape.mesh.vertices)]
    lines += [f"f {a} {b} {c}" for a, b, c in np.asarray(shape.mesh.faces) + 1]
    return "\n".join(lines) + "\n"


def write_obj(shape: ShapeModel, path: str | Path, header: list[str]) -> None:
    """Write :func:`obj_text` to ``path`` (ASCII, LF on every platform)."""
    Path(path).write_bytes(obj_text(shape, header).encode("ascii"))


__all__ = [
    "add_pit",
    "generate_contact_binary",
    "generate_pitted_body",
    "obj_text",
    "write_obj",
]
