"""Surface albedo: procedural texture plus one visible mark per landmark.

Image-mode perception runs real OpenCV detectors (FAST, GFTT, ORB) on rendered frames, so the
surface needs texture at the scale of a few pixels (about 1 m at 1 km with a 512 px, 30 degree
camera) and each map landmark must look like a feature at its own projection, or association
to the map would test nothing. Two layers:

- background: multi-octave 3D value noise evaluated once per mesh vertex (cheap to build,
  seeded) and interpolated across each face with the barycentric coordinates the ray tracer
  returns, so a frame costs three gathers per pixel;
- marks: around each landmark a dark paraboloid pit inside a bright ring (the landmark's own
  albedo). The pit is strictly darkest at the landmark, so FAST, GFTT and ORB fire within
  a pixel or so of its projection; only hits on faces near some landmark (about a tenth)
  are looked up in a k-d tree.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from cffdi.errors import CffdiError
from cffdi.world.landmarks import Landmarks
from cffdi.world.shape import ShapeModel

#: Bounds that every albedo value is clipped to: no surface is perfectly black or white.
ALBEDO_MIN: float = 0.02
ALBEDO_MAX: float = 1.0

_LATTICE = 256


def _value_noise(
    points: NDArray[np.float64], perm: NDArray[np.int64], values: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Value noise in [-1, 1] at ``points`` given in lattice units (smoothstep trilinear)."""
    cell = np.floor(points)
    frac = points - cell
    w = frac * frac * (3.0 - 2.0 * frac)
    ix, iy, iz = (cell.astype(np.int64) % _LATTICE).T
    out = np.zeros(len(points))
    for dx in (0, 1):
        wx = w[:, 0] if dx else 1.0 - w[:, 0]
        hx = perm[(ix + dx) % _LATTICE]
        for dy in (0, 1):
            wy = w[:, 1] if dy else 1.0 - w[:, 1]
            hy = perm[(hx + iy + dy) % _LATTICE]
            for dz in (0, 1):
                wz = w[:, 2] if dz else 1.0 - w[:, 2]
                out += wx * wy * wz * values[perm[(hy + iz + dz) % _LATTICE]]
    return out


def fractal_noise(
    points: NDArray[np.float64],
    rng: np.random.Generator,
    *,
    base_wavelength_m: float,
    octaves: int,
    persistence: float,
) -> NDArray[np.float64]:
    """Sum of ``octaves`` value-noise layers, wavelength halving and amplitude times
    ``persistence`` each octave; every octave gets its own lattice and offset from ``rng``
    so that layers do not line up. Standardised to zero mean and unit deviation over
    ``points``, so that the caller's contrast parameter means the same for any body."""
    total = np.zeros(len(points))
    amplitude = 1.0
    for k in range(octaves):
        perm = rng.permutation(_LATTICE).astype(np.int64)
        values = rng.uniform(-1.0, 1.0, size=_LATTICE)
        offset = rng.uniform(0.0, _LATTICE, size=3)
        total += amplitude * _value_noise(
            points / (base_wavelength_m / 2.0**k) + offset, perm, values
        )
        amplitude *= persistence
    std = float(total.std())
    return (total - total.mean()) / std if std > 0 else total


class AlbedoModel:
    """Albedo at ray hits: seeded background texture plus landmark marks.

    Parameters are fixed at construction; :meth:`evaluate` is what the renderer calls.
    ``landmark_mark_radius_m`` defaults to 3.5 m, a mark about 7 px across at 1 km with a
    512 px, 30 degree camera (1.05 m per pixel); the pit covers ``mark_pit_fraction`` of the
    radius. The defaults were tuned with OpenCV 4.14 on rendered frames at 0.7 to 1.5 km:
    FAST's 3 px circle must fall on the ring while the pit covers the 3x3 neighbourhood that
    non-maximum suppression compares, which only holds over a range of scales.
    ``contrast`` is the background albedo's relative standard deviation (before clipping).
    """

    def __init__(
        self,
        shape: ShapeModel,
        landmarks: Landmarks,
        *,
        seed: int = 0,
        mean_albedo: float = 0.3,
        contrast: float = 0.3,
        base_wavelength_m: float = 60.0,
        octaves: int = 5,
        persistence: float = 0.75,
        landmark_mark_radius_m: float = 3.5,
        mark_pit_fraction: float = 0.6,
        mark_dark_albedo: float = 0.03,
    ) -> None:
        for name, value in (("mean_albedo", mean_albedo), ("mark_dark_albedo", mark_dark_albedo)):
            if not (math.isfinite(value) and ALBEDO_MIN <= value <= ALBEDO_MAX):
                raise CffdiError(f"{name} must be in [{ALBEDO_MIN}, {ALBEDO_MAX}], got {value!r}")
        for name, value in (
            ("contrast", contrast),
            ("base_wavelength_m", base_wavelength_m),
            ("persistence", persistence),
            ("landmark_mark_radius_m", landmark_mark_radius_m),
        ):
            if not (math.isfinite(value) and value > 0):
                raise CffdiError(f"{name} must be finite and positive, got {value!r}")
        if not (math.isfinite(mark_pit_fraction) and 0 < mark_pit_fraction <= 1):
            raise CffdiError(f"mark_pit_fraction must be in (0, 1], got {mark_pit_fraction!r}")
        if not isinstance(octaves, int) or octaves < 1:
            raise CffdiError(f"octaves must be a positive int, got {octaves!r}")
        if len(landmarks) and not np.all(
            (landmarks.albedo >= ALBEDO_MIN) & (landmarks.albedo <= ALBEDO_MAX)
        ):
            raise CffdiError(f"landmarks.albedo must lie in [{ALBEDO_MIN}, {ALBEDO_MAX}]")

        mesh = shape.mesh
        rng = np.random.default_rng(seed)
        noise = fractal_noise(
            np.asarray(mesh.vertices, dtype=np.float64),
            rng,
            base_wavelength_m=base_wavelength_m,
            octaves=octaves,
            persistence=persistence,
        )
        self.vertex_albedo: NDArray[np.float64] = np.clip(
            mean_albedo * (1.0 + contrast * noise), ALBEDO_MIN, ALBEDO_MAX
        )
        #: (F, 3) albedo at each face's three corners: one gather per hit instead of two.
        self._face_albedo = np.ascontiguousarray(self.vertex_albedo[mesh.faces])
        self.landmarks = landmarks
        self.mark_radius_m = float(landmark_mark_radius_m)
        self.mark_dark_albedo = float(mark_dark_albedo)
        self._pit_radius_m = self.mark_radius_m * float(mark_pit_fraction)
        self._mark_albedo = np.clip(landmarks.albedo, ALBEDO_MIN, ALBEDO_MAX)
        if len(landmarks):
            self._tree: cKDTree | None = cKDTree(landmarks.points)
            # A face can hold mark pixels if a landmark lies within the mark radius plus the
            # face's own reach (centroid to farthest corner) of its centroid.
            centroids = np.asarray(mesh.triangles_center)
            reach = np.max(np.linalg.norm(mesh.triangles - centroids[:, None, :], axis=2), axis=1)
            dist, _ = self._tree.query(
                centroids, distance_upper_bound=self.mark_radius_m + float(reach.max())
            )
            self._face_near_mark = dist <= self.mark_radius_m + reach
        else:
            self._tree = None
            self._face_near_mark = np.zeros(len(mesh.faces), dtype=bool)

    def evaluate(
        self,
        face_index: NDArray[np.integer],
        bary_u: NDArray[np.floating],
        bary_v: NDArray[np.floating],
        points: NDArray[np.floating],
    ) -> NDArray[np.float64]:
        """Albedo at hits on faces ``face_index`` with barycentric ``(u, v)`` (embree's: the
        weights of a face's second and third vertex) at asteroid-frame ``points`` (N, 3)."""
        corners = self._face_albedo[face_index]
        u = np.asarray(bary_u, dtype=np.float64)
        v = np.asarray(bary_v, dtype=np.float64)
        albedo = (
            corners[:, 0]
            + u * (corners[:, 1] - corners[:, 0])
            + v * (corners[:, 2] - corners[:, 0])
        )
        if self._tree is not None:
            near = np.flatnonzero(self._face_near_mark[face_index])
            if near.size:
                dist, idx = self._tree.query(points[near], distance_upper_bound=self.mark_radius_m)
                inside = np.isfinite(dist)
                hits = near[inside]
                ring = self._mark_albedo[idx[inside]]
                # Paraboloid pit: strictly darkest at the landmark itself, so a detector's
                # non-maximum suppression keeps exactly the pixel nearest the landmark (a
                # flat-bottomed disc ties its pixels and OpenCV's FAST then drops them all).
                pit = np.minimum(dist[inside] / self._pit_radius_m, 1.0) ** 2
                albedo[hits] = self.mark_dark_albedo + (ring - self.mark_dark_albedo) * pit
        return albedo
