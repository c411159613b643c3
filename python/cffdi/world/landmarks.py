"""Map landmarks: known surface points that the front-end associates its detections with.

The paper's geometric perception model (eq. detectfeature) projects a set of known keypoints
through the pinhole camera; in image mode the same points carry a visible mark on the
rendered surface (see :mod:`cffdi.world.albedo`) so that a corner detector fires at each
landmark's projection. Both modes therefore share one :class:`Landmarks`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from cffdi.errors import CffdiError
from cffdi.world.shape import ShapeModel

#: Range of the landmarks' mark albedo (the bright ring, see :mod:`cffdi.world.albedo`). A
#: little brighter than the mean surface (0.3) so the mark stands out, but low enough that the
#: default renderer gain does not saturate it except near normal incidence.
LANDMARK_ALBEDO_RANGE: tuple[float, float] = (0.42, 0.5)

#: How many candidates are drawn per requested landmark when a minimum separation is asked
#: for; greedy rejection then keeps the first candidate of every neighbourhood.
_CANDIDATES_PER_LANDMARK = 30


@dataclass(frozen=True, eq=False)
class Landmarks:
    """Surface landmarks in the asteroid frame.

    ``points`` (N, 3) float64 metres on the surface; ``normals`` (N, 3) unit outward face
    normals at the points (the facet's own, the normal the renderer shades with); ``albedo``
    (N,) the albedo of the landmark's mark (its bright ring), which sets the feature's
    contrast, so the geometric model can tell when a landmark is too dark or too bright to be
    detected.
    """

    points: NDArray[np.float64]
    normals: NDArray[np.float64]
    albedo: NDArray[np.float64]

    def __post_init__(self) -> None:
        n = len(self.points)
        for name, arr, shape in (
            ("points", self.points, (n, 3)),
            ("normals", self.normals, (n, 3)),
            ("albedo", self.albedo, (n,)),
        ):
            if not isinstance(arr, np.ndarray) or arr.shape != shape:
                got = getattr(arr, "shape", type(arr).__name__)
                raise CffdiError(f"Landmarks.{name} must be an array of shape {shape}, got {got}")
            if not np.all(np.isfinite(arr)):
                raise CffdiError(f"Landmarks.{name} must be finite")

    def __len__(self) -> int:
        return len(self.points)


def _sample_faces(
    shape: ShapeModel, count: int, rng: np.random.Generator
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Area-uniform points: faces by area (inverse CDF), then uniform barycentric coordinates."""
    mesh = shape.mesh
    cumulative = np.cumsum(mesh.area_faces)
    faces = np.searchsorted(cumulative, rng.uniform(0.0, cumulative[-1], size=count), side="right")
    faces = np.minimum(faces, len(cumulative) - 1)
    r1 = np.sqrt(rng.uniform(size=count))
    r2 = rng.uniform(size=count)
    tri = mesh.triangles[faces]
    points = (
        (1.0 - r1)[:, None] * tri[:, 0]
        + (r1 * (1.0 - r2))[:, None] * tri[:, 1]
        + (r1 * r2)[:, None] * tri[:, 2]
    )
    return points, faces


def sample_landmarks(
    shape: ShapeModel,
    count: int = 400,
    seed: int = 0,
    min_separation_m: float | None = None,
) -> Landmarks:
    """Draw ``count`` landmarks uniformly by surface area, the same for the same seed.

    With ``min_separation_m`` no two landmarks are closer than that (straight-line distance):
    many candidates are drawn and kept greedily in draw order unless one already kept is too
    close, a Poisson-disk-like rejection that keeps the draw area-uniform while preventing
    crowding (crowded marks would merge into one blob in the image). Raises
    :class:`CffdiError` if the separation is too large to fit ``count`` landmarks.
    """
    if not isinstance(count, int | np.integer) or isinstance(count, bool) or count <= 0:
        raise CffdiError(f"count must be a positive int, got {count!r}")
    if min_separation_m is not None and not (
        math.isfinite(min_separation_m) and min_separation_m > 0
    ):
        raise CffdiError(
            f"min_separation_m must be None or finite and positive, got {min_separation_m!r}"
        )
    rng = np.random.default_rng(seed)
    if min_separation_m is None:
        points, faces = _sample_faces(shape, count, rng)
    else:
        candidates, cand_faces = _sample_faces(shape, count * _CANDIDATES_PER_LANDMARK, rng)
        tree = cKDTree(candidates)
        rejected = np.zeros(len(candidates), dtype=bool)
        kept: list[int] = []
        for i in range(len(candidates)):
            if rejected[i]:
                continue
            kept.append(i)
            if len(kept) == count:
                break
            # Only kept candidates query their neighbourhood: at most `count` queries.
            rejected[tree.query_ball_point(candidates[i], r=min_separation_m)] = True
        if len(kept) < count:
            area = float(shape.mesh.area)
            limit = math.sqrt(area / (count * math.pi)) * 2.0 * 0.85
            raise CffdiError(
                f"could place only {len(kept)} of count={count} landmarks "
                f"min_separation_m={min_separation_m} apart on {area:.0f} m^2; "
                f"use a separation below about {limit:.1f} m or fewer landmarks"
            )
        idx = np.asarray(kept)
        points, faces = candidates[idx], cand_faces[idx]
    normals = np.asarray(shape.mesh.face_normals[faces], dtype=np.float64)
    albedo = rng.uniform(*LANDMARK_ALBEDO_RANGE, size=len(points))
    return Landmarks(points=np.ascontiguousarray(points), normals=normals, albedo=albedo)
