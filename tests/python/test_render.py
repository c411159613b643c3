"""Albedo model and renderer: conventions, shadows, determinism, detectability."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
import trimesh
from scipy import ndimage
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

import cffdi
from cffdi.errors import CffdiError
from cffdi.world import (
    ALBEDO_MAX,
    ALBEDO_MIN,
    AlbedoModel,
    Landmarks,
    RenderedFrame,
    Renderer,
    ShapeModel,
    generate_apophis_like,
    sample_landmarks,
)

WIDTH = HEIGHT = 512
FOV_DEG = 30.0


Camera = cffdi.PinholeCamera


@dataclass(frozen=True)
class BadCamera:
    """A camera-like object the C++ class would refuse to build."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int


def make_camera(width: int = WIDTH, height: int = HEIGHT, fov_deg: float = FOV_DEG) -> Camera:
    f = (width / 2.0) / math.tan(math.radians(fov_deg) / 2.0)
    camera = cffdi.PinholeCamera.from_fov(width, height, math.radians(fov_deg), 0.01)
    assert camera.fx == pytest.approx(f, rel=1e-12)
    return camera


def look_at(position, target=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0), roll_deg: float = 0.0):
    """Quaternion [w, x, y, z] whose rotation matrix has columns x_c, y_c, z_c (in A), with
    z_c pointing from ``position`` at ``target``; ``roll_deg`` turns the camera about z_c."""
    p = np.asarray(position, dtype=float)
    z_c = np.asarray(target, dtype=float) - p
    z_c /= np.linalg.norm(z_c)
    up = np.asarray(up, dtype=float)
    if abs(up @ z_c) > 0.99:
        up = np.array([0.0, 1.0, 0.0])
    x_c = np.cross(z_c, up)
    x_c /= np.linalg.norm(x_c)
    y_c = np.cross(z_c, x_c)
    a = math.radians(roll_deg)
    x_c, y_c = math.cos(a) * x_c + math.sin(a) * y_c, -math.sin(a) * x_c + math.cos(a) * y_c
    xyzw = Rotation.from_matrix(np.column_stack([x_c, y_c, z_c])).as_quat()
    return np.array([xyzw[3], xyzw[0], xyzw[1], xyzw[2]])


def project(camera: Camera, position, quaternion, points):
    """Pixels (u, v) and camera-frame points of asteroid-frame points, by the C++ camera."""
    pc = Camera.to_camera_frame(np.asarray(points, float), np.asarray(position, float), quaternion)
    uv = camera.project(pc)
    return uv[:, 0], uv[:, 1], pc


@pytest.fixture(scope="session")
def world():
    shape = generate_apophis_like()
    landmarks = sample_landmarks(shape, count=400, seed=1, min_separation_m=10.0)
    albedo = AlbedoModel(shape, landmarks, seed=2)
    camera = make_camera()
    return shape, landmarks, albedo, Renderer(shape, albedo, camera), camera


SUN = np.array([1.0, 0.3, 1.0]) / np.linalg.norm([1.0, 0.3, 1.0])
NADIR = np.array([0.0, 0.0, 1000.0])


@pytest.fixture(scope="session")
def nadir_frame(world) -> RenderedFrame:
    renderer = world[3]
    return renderer.render(NADIR, look_at(NADIR, up=(0.0, 1.0, 0.0)), SUN)


#: A landmark seen more obliquely than this (60 degrees from its normal) does not count as
#: visible: its patch is foreshortened more than 2x, and on relief that is not planar at the
#: metre scale the pixel whose hit is nearest in 3D then drifts from the projection (up to
#: ~1.05 px at 65-70 degrees on this body, several px at grazing incidence and on the limb,
#: while <= 0.8 px within 60 degrees). Detectors lose such features anyway.
MIN_VIEW_COSINE = math.cos(math.radians(60.0))


def visible_landmarks(
    shape: ShapeModel, landmarks: Landmarks, camera, position, quaternion, margin_px: float = 1.0
):
    """Indices of landmarks in the image, facing the camera no more obliquely than 60 degrees
    and not hidden behind the body, decided without the renderer (trimesh's ray queries)."""
    u, v, pc = project(camera, position, quaternion, landmarks.points)
    to_cam = np.asarray(position) - landmarks.points
    view_cos = np.einsum("ij,ij->i", landmarks.normals, to_cam) / np.linalg.norm(to_cam, axis=1)
    inside = (
        (pc[:, 2] > 0)
        & (u > margin_px)
        & (u < camera.width - 1 - margin_px)
        & (v > margin_px)
        & (v < camera.height - 1 - margin_px)
        & (view_cos > MIN_VIEW_COSINE)
    )
    idx = np.flatnonzero(inside)
    dirs = to_cam[idx] / np.linalg.norm(to_cam[idx], axis=1, keepdims=True)
    blocked = shape.mesh.ray.intersects_any(
        landmarks.points[idx] + 1e-3 * landmarks.normals[idx], dirs
    )
    return idx[~blocked], u, v, pc


# --- conventions ------------------------------------------------------------------------------


def test_frame_types_and_shapes(nadir_frame):
    assert nadir_frame.image.dtype == np.uint8 and nadir_frame.image.shape == (HEIGHT, WIDTH)
    assert nadir_frame.depth.dtype == np.float32 and nadir_frame.depth.shape == (HEIGHT, WIDTH)
    assert nadir_frame.points.dtype == np.float32
    assert nadir_frame.points.shape == (HEIGHT, WIDTH, 3)


def test_body_visible_from_one_km(world, nadir_frame):
    shape = world[0]
    hit = nadir_frame.depth > 0
    assert 0.2 < hit.mean() < 0.8  # the body fills a good part of the frame, not all of it
    assert hit[HEIGHT // 2, WIDTH // 2]  # we are looking at the centre of mass
    assert np.all(np.isnan(nadir_frame.points[~hit]))
    assert not np.any(np.isnan(nadir_frame.points[hit]))
    assert np.all(nadir_frame.image[~hit] == 0)
    d = nadir_frame.depth[hit]
    r = shape.bounding_radius_m
    assert d.min() > 1000.0 - r - 1e-3 and d.max() < 1000.0 + r
    assert (nadir_frame.image[hit] > 0).mean() > 0.5  # most of the visible surface is sunlit


@pytest.mark.parametrize(
    ("target", "empty_window"),
    [
        ((0.0, 0.0, 2000.0), True),  # looking away: the bounding sphere is behind the camera
        ((0.0, 509.0, 0.0), False),
    ],  # 27 deg off: the sphere grazes the frame, the body does not
)
def test_nothing_visible_looking_away(world, target, empty_window):
    renderer = world[3]
    frame = renderer.render(NADIR, look_at(NADIR, target=target, up=(0.0, 1.0, 0.0)), SUN)
    assert (frame.window == (0, 0, 0, 0)) == empty_window
    assert not frame.image.any()
    assert not frame.depth.any()
    assert np.all(np.isnan(frame.points))


def test_depth_is_camera_frame_z_of_the_hit_point(world, nadir_frame):
    camera = world[4]
    q = look_at(NADIR, up=(0.0, 1.0, 0.0))
    hit = np.argwhere(nadir_frame.depth > 0)
    sample = hit[:: max(1, len(hit) // 2000)]
    pts = nadir_frame.points[sample[:, 0], sample[:, 1]].astype(np.float64)
    u, v, pc = project(camera, NADIR, q, pts)
    # float32 storage: 1e-4 m at 1 km would already be 1e-7 relative; allow 1 mm.
    np.testing.assert_allclose(pc[:, 2], nadir_frame.depth[sample[:, 0], sample[:, 1]], atol=1e-3)
    # ...and each hit point projects back onto the centre of its own pixel.
    np.testing.assert_allclose(u, sample[:, 1], atol=2e-3)
    np.testing.assert_allclose(v, sample[:, 0], atol=2e-3)


@pytest.mark.parametrize(
    ("position", "roll_deg"),
    [
        ((0.0, 0.0, 1000.0), 0.0),
        ((0.0, 0.0, 1000.0), 37.0),
        ((0.0, -1000.0, 0.0), -70.0),
        ((-1000.0, 0.0, 0.0), 10.0),
        ((0.0, 0.0, -1000.0), 5.0),
        ((1000.0, 0.0, 0.0), 0.0),
    ],
)
def test_landmarks_project_onto_their_own_pixels(world, position, roll_deg):
    """The key contract: the pinhole projection of a landmark lands within one pixel of the
    pixel whose rendered hit point is nearest to that landmark, for every visible landmark."""
    shape, landmarks, _, renderer, camera = world
    q = look_at(position, roll_deg=roll_deg)
    frame = renderer.render(position, q, SUN)
    visible, u, v, _ = visible_landmarks(shape, landmarks, camera, position, q)
    assert len(visible) >= 30
    hit = np.argwhere(frame.depth > 0)
    tree = cKDTree(frame.points[hit[:, 0], hit[:, 1]].astype(np.float64))
    dist, nearest = tree.query(landmarks.points[visible])
    rows, cols = hit[nearest, 0], hit[nearest, 1]
    offset = np.hypot(cols - u[visible], rows - v[visible])
    assert offset.max() <= 1.0, f"worst landmark {visible[offset.argmax()]}: {offset.max():.2f} px"
    # The nearest hit is within a pixel footprint (about 1 m at 1 km) of the landmark.
    assert np.median(dist) < 0.6 and dist.max() < 3.0


# --- shading and shadows ----------------------------------------------------------------------


def test_lambertian_brightness_follows_incidence(world):
    """Without shadows, a pixel's value is gain * albedo * cos(incidence) of its face."""
    shape, _, albedo, renderer, _ = world
    q = look_at(NADIR, up=(0.0, 1.0, 0.0))
    frame = renderer.render(NADIR, q, SUN, shadows=False, gain=300.0)
    hit = np.argwhere(frame.depth > 0)[::97]
    pts = frame.points[hit[:, 0], hit[:, 1]].astype(np.float64)
    dirs = pts - NADIR
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    _, _, faces = shape.mesh.ray.intersects_location(
        np.repeat(NADIR[None], len(dirs), axis=0), dirs, multiple_hits=False
    )
    # Evaluate the albedo on the hit faces with barycentrics from the hit points.
    bary = trimesh.triangles.points_to_barycentric(shape.mesh.triangles[faces], pts)
    a = albedo.evaluate(faces, bary[:, 1], bary[:, 2], pts)
    expected = 300.0 * a * np.maximum(shape.mesh.face_normals[faces] @ SUN, 0.0)
    observed = frame.image[hit[:, 0], hit[:, 1]].astype(float)
    # Rounding to uint8 (0.5) plus float32 hit points that may sit on a neighbouring face.
    assert np.median(np.abs(observed - np.clip(expected, 0, 255))) <= 0.5
    assert np.mean(np.abs(observed - np.clip(expected, 0, 255)) <= 1.0) > 0.97


def test_shadows_only_darken(world):
    renderer = world[3]
    q = look_at(NADIR, up=(0.0, 1.0, 0.0))
    low_sun = np.array([1.0, 0.0, 0.25])
    with_shadows = renderer.render(NADIR, q, low_sun)
    without = renderer.render(NADIR, q, low_sun, shadows=False)
    assert np.all(with_shadows.image <= without.image)
    np.testing.assert_array_equal(with_shadows.depth, without.depth)
    lit_without = without.image > 0
    darkened = (with_shadows.image == 0) & lit_without
    # Boulders and crater rims cast long shadows at a low sun: a visible share, not all.
    assert 0.03 < darkened.sum() / lit_without.sum() < 0.6


def test_cast_shadow_lands_where_geometry_puts_it():
    """A small sphere above a big one, sun overhead: the big sphere's top is in shadow."""
    big = trimesh.creation.icosphere(subdivisions=5, radius=100.0)
    small = trimesh.creation.icosphere(subdivisions=4, radius=20.0)
    small.apply_translation([0.0, 0.0, 150.0])
    shape = ShapeModel(
        mesh=trimesh.util.concatenate([big, small]), bulk_density_kg_m3=2000.0, name="two spheres"
    )
    empty = Landmarks(points=np.zeros((0, 3)), normals=np.zeros((0, 3)), albedo=np.zeros(0))
    albedo = AlbedoModel(shape, empty, seed=0, contrast=0.01)
    camera = make_camera(256, 256)
    renderer = Renderer(shape, albedo, camera)
    position = np.array([800.0, 0.0, 400.0])
    q = look_at(position, target=(0.0, 0.0, 100.0))
    sun = np.array([0.0, 0.0, 1.0])
    shadowed = renderer.render(position, q, sun)
    lit = renderer.render(position, q, sun, shadows=False)
    targets = np.array([[0.0, 0.0, 100.0], [0.0, 12.0, 99.3], [0.0, 0.0, -100.0]])
    u, v, _ = project(camera, position, q, targets)
    cols, rows = np.rint(u).astype(int), np.rint(v).astype(int)
    # Under the small sphere: dark with shadows, bright without.
    assert np.all(shadowed.image[rows[:2], cols[:2]] == 0)
    assert np.all(lit.image[rows[:2], cols[:2]] > 120)  # 550 * 0.3 * cos(~0) = 165
    # Away from the shadow disc (x = 60 m on the top), lit in both.
    u2, v2, _ = project(camera, position, q, np.array([[60.0, 0.0, 80.0]]))
    r2, c2 = int(np.rint(v2[0])), int(np.rint(u2[0]))
    assert shadowed.image[r2, c2] == lit.image[r2, c2] > 100


def test_ambient_lifts_shadows(world):
    renderer = world[3]
    q = look_at(NADIR, up=(0.0, 1.0, 0.0))
    dark = renderer.render(NADIR, q, np.array([1.0, 0.0, 0.25]))
    lifted = renderer.render(NADIR, q, np.array([1.0, 0.0, 0.25]), ambient=0.05)
    hit = dark.depth > 0
    assert np.all(lifted.image[hit] >= dark.image[hit])
    assert lifted.image[hit & (dark.image == 0)].mean() > 3.0


def test_default_gain_gives_mid_grey_without_much_saturation(nadir_frame):
    lit = nadir_frame.image[nadir_frame.image > 0]
    assert 70 < lit.mean() < 180
    assert np.mean(lit == 255) < 0.01


# --- determinism and the window ---------------------------------------------------------------


def test_render_is_deterministic(world, nadir_frame):
    shape, landmarks, _, renderer, camera = world
    again = renderer.render(NADIR, look_at(NADIR, up=(0.0, 1.0, 0.0)), SUN)
    np.testing.assert_array_equal(again.image, nadir_frame.image)
    np.testing.assert_array_equal(again.depth, nadir_frame.depth)
    rebuilt = Renderer(shape, AlbedoModel(shape, landmarks, seed=2), camera)
    other = rebuilt.render(NADIR, look_at(NADIR, up=(0.0, 1.0, 0.0)), SUN)
    np.testing.assert_array_equal(other.image, nadir_frame.image)


def test_albedo_seed_changes_texture_only(world, nadir_frame):
    shape, landmarks, _, _, camera = world
    other = Renderer(shape, AlbedoModel(shape, landmarks, seed=3), camera)
    frame = other.render(NADIR, look_at(NADIR, up=(0.0, 1.0, 0.0)), SUN)
    np.testing.assert_array_equal(frame.depth, nadir_frame.depth)
    assert np.mean(frame.image != nadir_frame.image) > 0.1


def test_window_changes_nothing(world):
    renderer = world[3]
    position = np.array([0.0, 0.0, 1000.0])
    q = look_at(position, target=(200.0, 150.0, 0.0), up=(0.0, 1.0, 0.0))
    windowed = renderer.render(position, q, SUN)
    full = renderer.render(position, q, SUN, use_window=False)
    np.testing.assert_array_equal(windowed.image, full.image)
    np.testing.assert_array_equal(windowed.depth, full.depth)
    row0, row1, col0, col1 = windowed.window
    assert (row1 - row0) * (col1 - col0) < 0.6 * HEIGHT * WIDTH
    assert (full.depth[:, 0] > 0).any() or (full.depth[-1, :] > 0).any()  # cut by the border


def test_window_shrinks_with_range(world):
    renderer = world[3]
    far = np.array([0.0, 0.0, 5000.0])
    frame = renderer.render(far, look_at(far, up=(0.0, 1.0, 0.0)), SUN, with_points=False)
    assert frame.points is None
    row0, row1, col0, col1 = frame.window
    # Bounding sphere of ~240 m at 5 km: about 2 * 240 / 5000 * f = 92 px across.
    assert (row1 - row0) < 0.3 * HEIGHT and (col1 - col0) < 0.3 * WIDTH
    assert frame.depth[HEIGHT // 2, WIDTH // 2] > 0


# --- detectability ----------------------------------------------------------------------------


def shi_tomasi_corners(image: np.ndarray, quality: float = 0.01) -> np.ndarray:
    """GFTT's criterion in numpy: local maxima (5x5) of the structure tensor's smaller
    eigenvalue (3x3 window), above ``quality`` times the image's largest."""
    f = image.astype(np.float64)
    gx, gy = ndimage.sobel(f, axis=1), ndimage.sobel(f, axis=0)
    sxx = ndimage.uniform_filter(gx * gx, 3)
    syy = ndimage.uniform_filter(gy * gy, 3)
    sxy = ndimage.uniform_filter(gx * gy, 3)
    lmin = 0.5 * (sxx + syy - np.sqrt((sxx - syy) ** 2 + 4.0 * sxy**2))
    peaks = (lmin == ndimage.maximum_filter(lmin, size=5)) & (lmin > quality * lmin.max())
    return np.argwhere(peaks)


def test_texture_gives_corner_detectors_plenty(nadir_frame):
    image = nadir_frame.image
    interior = ndimage.binary_erosion(image > 0, iterations=2)
    gy, gx = np.gradient(image.astype(np.float64))
    assert np.mean(np.hypot(gx, gy)[interior] > 10.0) > 0.12
    assert len(shi_tomasi_corners(image)) > 300


def test_a_corner_at_most_sunlit_landmarks(world, nadir_frame):
    shape, landmarks, _, _, camera = world
    q = look_at(NADIR, up=(0.0, 1.0, 0.0))
    visible, u, v, _ = visible_landmarks(shape, landmarks, camera, NADIR, q, margin_px=4.0)
    sunlit = visible[(landmarks.normals[visible] @ SUN > 0.2)]
    cols, rows = np.rint(u[sunlit]).astype(int), np.rint(v[sunlit]).astype(int)
    sunlit = sunlit[nadir_frame.image[rows, cols] > 0]  # drop those in cast shadow
    assert len(sunlit) > 50
    corners = shi_tomasi_corners(nadir_frame.image)
    dist, _ = cKDTree(corners[:, ::-1].astype(float)).query(np.column_stack([u, v])[sunlit])
    assert np.mean(dist <= 2.0) > 0.75


def test_albedo_values_and_marks(world):
    shape, landmarks, albedo, _, _ = world
    assert np.all((albedo.vertex_albedo >= ALBEDO_MIN) & (albedo.vertex_albedo <= ALBEDO_MAX))
    assert 0.25 < albedo.vertex_albedo.mean() < 0.35
    # At a landmark itself the mark is at its darkest.
    tree_faces = cKDTree(shape.mesh.triangles_center).query(landmarks.points)[1]
    at_mark = albedo.evaluate(
        tree_faces, np.full(len(landmarks), 1 / 3), np.full(len(landmarks), 1 / 3), landmarks.points
    )
    np.testing.assert_allclose(at_mark, albedo.mark_dark_albedo)
    # On the ring, the landmark's own albedo.
    axis = np.eye(3)[np.argmin(np.abs(landmarks.normals), axis=1)]
    tangent = np.cross(landmarks.normals, axis)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    ring = albedo.evaluate(
        tree_faces,
        np.full(len(landmarks), 1 / 3),
        np.full(len(landmarks), 1 / 3),
        landmarks.points + 0.8 * albedo.mark_radius_m * tangent,
    )
    np.testing.assert_allclose(ring, landmarks.albedo)


def test_albedo_model_validates(world):
    shape, landmarks = world[0], world[1]
    for kwargs, name in [
        ({"mean_albedo": 1.5}, "mean_albedo"),
        ({"contrast": -1.0}, "contrast"),
        ({"octaves": 0}, "octaves"),
        ({"mark_pit_fraction": 2.0}, "mark_pit"),
    ]:
        with pytest.raises(CffdiError, match=name):
            AlbedoModel(shape, landmarks, **kwargs)


# --- input validation -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "name"),
    [
        (([0.0, 1000.0], None, None), "position"),
        (([0.0, np.nan, 1000.0], None, None), "position"),
        (([0.0, 0.0, 100.0], None, None), "position"),  # inside the bounding sphere
        ((None, [1.0, 0.0, 0.0, 0.01], None), "quaternion"),
        ((None, [1.0, 0.0, 0.0], None), "quaternion"),
        ((None, None, [0.0, 0.0, 0.0]), "sun_direction"),
        ((None, None, [np.inf, 0.0, 0.0]), "sun_direction"),
        ((None, None, "sun"), "sun_direction"),
        ((None, None, None, {"gain": -1.0}), "gain"),
        ((None, None, None, {"ambient": np.nan}), "ambient"),
    ],
)
def test_render_rejects_bad_input(world, args, name):
    renderer = world[3]
    position, quaternion, sun, *kwargs = args
    position = NADIR if position is None else position
    quaternion = look_at(NADIR) if quaternion is None else quaternion
    sun = SUN if sun is None else sun
    with pytest.raises(CffdiError, match=name):  # a ValueError, as the library promises
        renderer.render(position, quaternion, sun, **(kwargs[0] if kwargs else {}))


def test_renderer_rejects_bad_camera(world):
    shape, _, albedo, _, _ = world
    with pytest.raises(CffdiError, match="camera"):
        Renderer(shape, albedo, object())  # type: ignore[arg-type]
    with pytest.raises(CffdiError, match="camera"):
        Renderer(shape, albedo, BadCamera(fx=-1.0, fy=1.0, cx=0.0, cy=0.0, width=4, height=4))
