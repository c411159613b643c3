"""Ray-traced images of the shape model for image-mode perception.

Conventions (owned by the C++ core's headers, repeated here because this module must match):

- asteroid frame A: origin at the centre of mass, axes fixed to the body; the spacecraft
  position ``p`` is given in A, in metres;
- ``q = [w, x, y, z]``: unit Hamilton quaternion, scalar first, mapping camera-frame vectors
  into A: ``v_A = R(q) v_C``;
- camera frame C: +z the optical axis, +x to the right (column u grows), +y down (row v
  grows); pinhole ``u = fx x/z + cx``, ``v = fy y/z + cy``; pixel (row v, col u) is the ray
  through the pixel centre (u, v) at integer coordinates;
- ``sun_direction``: unit vector in A from the asteroid towards the sun.

Image formation is Lambertian, ``I = gain * albedo * max(0, n.s)``, with cast shadows traced
towards the sun and an optional ambient term, background 0, rounded and clipped to uint8.
Shading uses the face normals, not interpolated vertex normals: the shadow rays see the same
flat facets, so shading and shadows agree at the terminator (smooth normals on flat geometry
light facets that a shadow ray then finds occluded, which gives jagged terminator artefacts),
the landmark normals are face normals too, and it costs one gather.

Speed: embree (through embreex) traces one ray per pixel, only inside the image rectangle the
body's bounding sphere can cover, and one shadow ray per lit hit. Primary rays are not
normalised: their camera-frame z component is 1, so embree's hit distance ``tfar`` *is* the
camera-frame depth.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from embreex import rtcore_scene as rtcs
from embreex.mesh_construction import TriangleMesh
from numpy.typing import NDArray

from cffdi._core import GeometricDetectionConfig, quat_to_rotation
from cffdi.errors import CffdiError
from cffdi.world.albedo import AlbedoModel
from cffdi.world.shape import ShapeModel

#: Default gain: the mean surface albedo (0.3) at normal incidence gives grey level 165 and a
#: 45 degree incidence about 115; the brightest texture and landmark rings reach 255 only
#: near normal incidence (well under 1% of lit pixels saturate in typical views).
#: It is the C++ detection model's gain, which the geometric mode's brightness b_i uses.
DEFAULT_GAIN: float = GeometricDetectionConfig().gain

#: Quaternions farther than this from unit norm are rejected rather than normalised: a drift
#: that large is a bug upstream, a smaller one is integration rounding and is normalised away.
QUATERNION_NORM_TOLERANCE: float = 1e-6

_NOT_OCCLUDED = -1  # embreex's OCCLUDED query returns -1 for a free ray, the geometry id if not


class CameraLike(Protocol):
    """Pinhole intrinsics; ``cffdi.PinholeCamera`` provides exactly these."""

    @property
    def fx(self) -> float: ...
    @property
    def fy(self) -> float: ...
    @property
    def cx(self) -> float: ...
    @property
    def cy(self) -> float: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...


@dataclass(frozen=True, eq=False)
class RenderedFrame:
    """One rendered frame.

    ``image`` (H, W) uint8; ``depth`` (H, W) float32 camera-frame z of the visible surface,
    0 where no surface; ``points`` (H, W, 3) float32 asteroid-frame hit points, NaN where no
    surface, or None when not requested; ``window`` (row0, row1, col0, col1) the half-open
    pixel rectangle in which rays were cast (nothing outside it can show the body).
    """

    image: NDArray[np.uint8]
    depth: NDArray[np.float32]
    points: NDArray[np.float32] | None
    window: tuple[int, int, int, int]


def _vector(value: object, name: str, size: int) -> NDArray[np.float64]:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise CffdiError(f"{name} must be a ({size},) array of numbers") from exc
    if arr.shape != (size,):
        raise CffdiError(f"{name} must have shape ({size},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise CffdiError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def _tangent_range(centre_along: float, centre_z: float, radius: float) -> tuple[float, float]:
    """Extreme slopes a/z over a sphere whose centre projects to (a, z) in one plane, z > r."""
    theta = math.atan2(centre_along, centre_z)
    alpha = math.asin(min(1.0, radius / math.hypot(centre_along, centre_z)))
    return math.tan(theta - alpha), math.tan(theta + alpha)


class Renderer:
    """Renders the shape model with an albedo model through a pinhole camera.

    The embree scene and the per-face arrays are built once here (about 0.2 s for 82k
    faces); :meth:`render` is then cheap enough for closed-loop episodes.
    """

    def __init__(
        self,
        shape: ShapeModel,
        albedo_model: AlbedoModel,
        camera: CameraLike,
        *,
        shadow_offset_m: float | None = None,
    ) -> None:
        try:
            fx, fy = float(camera.fx), float(camera.fy)
            cx, cy = float(camera.cx), float(camera.cy)
            width, height = int(camera.width), int(camera.height)
        except (AttributeError, TypeError, ValueError) as exc:
            raise CffdiError("camera must have float fx, fy, cx, cy and int width, height") from exc
        if not all(math.isfinite(v) for v in (fx, fy, cx, cy)) or fx <= 0 or fy <= 0:
            raise CffdiError(f"camera needs finite fx, fy > 0 and finite cx, cy, got {camera!r}")
        if width <= 0 or height <= 0:
            raise CffdiError(f"camera width and height must be positive, got {width}x{height}")
        self.shape = shape
        self.albedo_model = albedo_model
        self.fx, self.fy, self.cx, self.cy = fx, fy, cx, cy
        self.width, self.height = width, height
        self.bounding_radius_m = shape.bounding_radius_m
        if shadow_offset_m is None:
            # 1e-4 of the body's size: 3 orders above float32 rounding of the hit points,
            # 2 orders below a pixel footprint at typical range.
            shadow_offset_m = 1e-4 * self.bounding_radius_m
        if not (math.isfinite(shadow_offset_m) and shadow_offset_m >= 0):
            raise CffdiError(f"shadow_offset_m must be finite and >= 0, got {shadow_offset_m!r}")
        self.shadow_offset_m = float(shadow_offset_m)

        mesh = shape.mesh
        self._scene = rtcs.EmbreeScene()
        self._embree_mesh = TriangleMesh(self._scene, np.asarray(mesh.triangles, np.float32))
        self._face_normals = np.ascontiguousarray(mesh.face_normals, dtype=np.float64)
        # Camera-frame ray directions (x, y, 1) of every pixel centre, float32 as embree wants.
        xs = (np.arange(width, dtype=np.float64) - cx) / fx
        ys = (np.arange(height, dtype=np.float64) - cy) / fy
        grid = np.ones((height, width, 3), dtype=np.float32)
        grid[:, :, 0] = xs[None, :]
        grid[:, :, 1] = ys[:, None]
        self._camera_dirs = grid

    def _window(self, position: NDArray[np.float64], rot: NDArray[np.float64]) -> tuple[int, ...]:
        """Pixel rectangle (row0, row1, col0, col1) covering the bounding sphere's image."""
        centre = rot.T @ (-position)  # asteroid centre in the camera frame
        r = self.bounding_radius_m
        if centre[2] <= -r:
            return (0, 0, 0, 0)  # entirely behind the camera
        if centre[2] <= r * 1.000001:
            return (0, self.height, 0, self.width)  # straddles the image plane: no bound
        lo_x, hi_x = _tangent_range(float(centre[0]), float(centre[2]), r)
        lo_y, hi_y = _tangent_range(float(centre[1]), float(centre[2]), r)
        col0 = max(0, math.floor(self.fx * lo_x + self.cx) - 1)
        col1 = min(self.width, math.ceil(self.fx * hi_x + self.cx) + 2)
        row0 = max(0, math.floor(self.fy * lo_y + self.cy) - 1)
        row1 = min(self.height, math.ceil(self.fy * hi_y + self.cy) + 2)
        if col0 >= col1 or row0 >= row1:
            return (0, 0, 0, 0)
        return (row0, row1, col0, col1)

    def render(
        self,
        position: NDArray[np.floating] | list[float],
        quaternion: NDArray[np.floating] | list[float],
        sun_direction: NDArray[np.floating] | list[float],
        *,
        gain: float = DEFAULT_GAIN,
        ambient: float = 0.0,
        shadows: bool = True,
        with_points: bool = True,
        use_window: bool = True,
        timings: dict[str, float] | None = None,
    ) -> RenderedFrame:
        """Render from ``position`` (A, m) with attitude ``quaternion`` (camera to A) under
        ``sun_direction`` (A, towards the sun; normalised here).

        ``ambient`` is an irradiance fraction added to every visible point, so shadowed and
        unlit surface is not pure black (0, the default: black shadows, as in space).
        ``shadows=False`` skips the shadow rays, ``with_points=False`` skips the (H, W, 3)
        hit-point array, ``use_window=False`` casts rays through every pixel (benchmarks).
        If ``timings`` is a dict, it receives the seconds spent in ``primary``, ``shadow``
        and ``shading``.
        """
        p = _vector(position, "position", 3)
        if float(np.linalg.norm(p)) <= self.bounding_radius_m:
            raise CffdiError(
                f"position must lie outside the bounding sphere (radius "
                f"{self.bounding_radius_m:.1f} m), got |position| = {np.linalg.norm(p):.1f} m"
            )
        q = _vector(quaternion, "quaternion", 4)
        qn = float(np.linalg.norm(q))
        if abs(qn - 1.0) > QUATERNION_NORM_TOLERANCE:
            raise CffdiError(
                f"quaternion must be unit (|q| within {QUATERNION_NORM_TOLERANCE} of 1), "
                f"got |q| = {qn!r}"
            )
        s = _vector(sun_direction, "sun_direction", 3)
        sn = float(np.linalg.norm(s))
        if sn == 0.0:
            raise CffdiError("sun_direction must be non-zero")
        s = s / sn
        for name, value in (("gain", gain), ("ambient", ambient)):
            if not (math.isfinite(value) and value >= 0):
                raise CffdiError(f"{name} must be finite and >= 0, got {value!r}")
        rot = quat_to_rotation(q / qn)

        t0 = time.perf_counter()
        h_img, w_img = self.height, self.width
        image = np.zeros((h_img, w_img), dtype=np.uint8)
        depth = np.zeros((h_img, w_img), dtype=np.float32)
        points = np.full((h_img, w_img, 3), np.nan, dtype=np.float32) if with_points else None
        window = (0, h_img, 0, w_img) if not use_window else self._window(p, rot)
        row0, row1, col0, col1 = window
        if row1 <= row0 or col1 <= col0:
            if timings is not None:
                timings.update(primary=time.perf_counter() - t0, shadow=0.0, shading=0.0)
            return RenderedFrame(image, depth, points, window)

        # Primary rays: d_A = R (x, y, 1); float32 throughout (embree's type) is 1e-7 relative.
        dirs = self._camera_dirs[row0:row1, col0:col1].reshape(-1, 3) @ rot.T.astype(np.float32)
        origins = np.broadcast_to(p.astype(np.float32), dirs.shape)
        hits = self._scene.run(origins, dirs, output=1)
        prim = hits["primID"]
        hit = np.flatnonzero(prim >= 0)
        face = prim[hit]
        z = hits["tfar"][hit].astype(np.float64)
        pts = p + z[:, None] * dirs[hit].astype(np.float64)
        t1 = time.perf_counter()

        normals = self._face_normals[face]
        cos_sun = normals @ s
        irradiance = np.maximum(cos_sun, 0.0)
        if shadows:
            lit = np.flatnonzero(cos_sun > 0.0)
            if lit.size:
                shadow_origins = (pts[lit] + self.shadow_offset_m * normals[lit]).astype(np.float32)
                shadow_dirs = np.broadcast_to(s.astype(np.float32), shadow_origins.shape)
                occluded = self._scene.run(shadow_origins, shadow_dirs, query="OCCLUDED")
                irradiance[lit[occluded != _NOT_OCCLUDED]] = 0.0
        t2 = time.perf_counter()

        albedo = self.albedo_model.evaluate(face, hits["u"][hit], hits["v"][hit], pts)
        intensity = gain * albedo * (irradiance + ambient)
        win_h, win_w = row1 - row0, col1 - col0
        image_window = np.zeros(win_h * win_w, dtype=np.uint8)
        image_window[hit] = np.clip(np.rint(intensity), 0, 255).astype(np.uint8)
        image[row0:row1, col0:col1] = image_window.reshape(win_h, win_w)
        depth_window = np.zeros(win_h * win_w, dtype=np.float32)
        depth_window[hit] = z
        depth[row0:row1, col0:col1] = depth_window.reshape(win_h, win_w)
        if points is not None:
            points_window = np.full((win_h * win_w, 3), np.nan, dtype=np.float32)
            points_window[hit] = pts
            points[row0:row1, col0:col1] = points_window.reshape(win_h, win_w, 3)
        if timings is not None:
            timings.update(primary=t1 - t0, shadow=t2 - t1, shading=time.perf_counter() - t2)
        return RenderedFrame(image, depth, points, window)
