"""Shape models and landmarks: generation, loading, validation."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import trimesh
from scipy.spatial.distance import pdist

from cffdi.errors import CffdiError, ShapeModelError
from cffdi.world import (
    DEFAULT_BULK_DENSITY_KG_M3,
    GRAVITATIONAL_CONSTANT,
    LANDMARK_ALBEDO_RANGE,
    Landmarks,
    ShapeModel,
    generate_apophis_like,
    load_shape,
    sample_landmarks,
)


@pytest.fixture(scope="session")
def default_shape() -> ShapeModel:
    return generate_apophis_like()


@pytest.fixture(scope="session")
def small_shape() -> ShapeModel:
    """A coarse body for tests that only need some valid shape quickly."""
    return generate_apophis_like(seed=5, subdivisions=4, craters=10, boulders=10)


# --- generation -------------------------------------------------------------------------------


def test_default_shape_is_a_closed_solid(default_shape):
    mesh = default_shape.mesh
    assert mesh.is_watertight
    assert mesh.is_winding_consistent
    assert mesh.volume > 0
    assert len(mesh.faces) == 81920  # icosphere subdivision 6: displacement keeps topology
    assert mesh.euler_number == 2  # a sphere's topology: no handles, no extra shells


def test_default_shape_has_relief(default_shape):
    # Craters and boulders make the radius vary at short range: neighbouring vertices differ
    # by more than a smooth bilobed body's would.
    mesh = default_shape.mesh
    radius = np.linalg.norm(mesh.vertices, axis=1)
    edge_dr = np.abs(radius[mesh.edges_unique[:, 0]] - radius[mesh.edges_unique[:, 1]])
    assert np.percentile(edge_dr, 99) > 1.0


def test_default_shape_is_bilobed(default_shape):
    # Cross-section area along the long axis has a waist (the neck) between two maxima.
    v = default_shape.mesh.vertices
    bins = np.linspace(v[:, 0].min(), v[:, 0].max(), 25)
    which = np.digitize(v[:, 0], bins)
    width = np.array(
        [
            np.ptp(v[which == i, 1]) * np.ptp(v[which == i, 2]) if np.sum(which == i) > 3 else 0.0
            for i in range(1, len(bins))
        ]
    )
    inner = width[3:-3]
    neck = int(np.argmin(inner))
    assert 0 < neck < len(inner) - 1
    assert inner[:neck].max() > 1.1 * inner[neck]
    assert inner[neck + 1 :].max() > 1.1 * inner[neck]


def test_same_seed_same_vertices(default_shape):
    again = generate_apophis_like(seed=0)
    np.testing.assert_array_equal(again.mesh.vertices, default_shape.mesh.vertices)
    np.testing.assert_array_equal(again.mesh.faces, default_shape.mesh.faces)


def test_different_seed_different_vertices(default_shape):
    other = generate_apophis_like(seed=1)
    assert other.mesh.vertices.shape == default_shape.mesh.vertices.shape
    assert np.max(np.abs(other.mesh.vertices - default_shape.mesh.vertices)) > 1.0


@pytest.mark.parametrize(
    ("kwargs", "diameter", "long_axis"),
    [
        ({}, 340.0, 450.0),
        (
            {"seed": 3, "subdivisions": 4, "equivalent_diameter_m": 300.0, "long_axis_m": 420.0},
            300.0,
            420.0,
        ),
    ],
)
def test_dimensions_within_two_percent(default_shape, kwargs, diameter, long_axis):
    shape = default_shape if not kwargs else generate_apophis_like(**kwargs)
    assert shape.equivalent_diameter_m == pytest.approx(diameter, rel=0.02)
    assert shape.long_axis_m == pytest.approx(long_axis, rel=0.02)
    # Independent of the property's own principal-axis code: the x extent is the long axis.
    assert np.ptp(shape.mesh.vertices[:, 0]) == pytest.approx(long_axis, rel=0.02)


def test_centred_and_aligned_with_principal_axes(default_shape):
    mesh = default_shape.mesh
    size = default_shape.long_axis_m
    np.testing.assert_allclose(mesh.center_mass, 0.0, atol=1e-9 * size)
    inertia = np.asarray(mesh.moment_inertia)
    off = inertia - np.diag(np.diag(inertia))
    assert np.max(np.abs(off)) < 1e-8 * np.max(np.abs(inertia))
    assert inertia[0, 0] < inertia[1, 1] <= inertia[2, 2]  # x = long axis (least moment)


def test_gravitational_parameter(default_shape):
    rho = DEFAULT_BULK_DENSITY_KG_M3
    expected = GRAVITATIONAL_CONSTANT * rho * default_shape.mesh.volume
    assert default_shape.gm_m3_s2 == pytest.approx(expected, rel=1e-9)
    # Cross-check the mass against trimesh's own integration with a density.
    mesh = default_shape.mesh.copy()
    mesh.density = rho
    assert default_shape.mass_kg == pytest.approx(mesh.mass, rel=1e-9)
    assert default_shape.equivalent_diameter_m == pytest.approx(
        (6.0 * default_shape.volume_m3 / math.pi) ** (1.0 / 3.0), rel=1e-12
    )


def test_bounding_radius(default_shape):
    radius = default_shape.bounding_radius_m
    assert radius == pytest.approx(np.max(np.linalg.norm(default_shape.mesh.vertices, axis=1)))
    assert default_shape.long_axis_m / 2.0 <= radius < default_shape.long_axis_m


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"subdivisions": 0}, "subdivisions"),
        ({"subdivisions": 2.5}, "subdivisions"),
        ({"craters": -1}, "craters"),
        ({"boulders": 1.5}, "boulders"),
        ({"equivalent_diameter_m": -1.0}, "equivalent_diameter_m"),
        ({"long_axis_m": float("nan")}, "long_axis_m"),
        ({"long_axis_m": 300.0}, "long_axis_m"),
        ({"bulk_density_kg_m3": 0.0}, "bulk_density_kg_m3"),
    ],
)
def test_generate_rejects_bad_arguments(kwargs, name):
    with pytest.raises(ShapeModelError, match=name):
        generate_apophis_like(subdivisions=kwargs.pop("subdivisions", 2), **kwargs)


# --- loading ----------------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".obj", ".ply", ".stl"])
def test_load_round_trip(small_shape, tmp_path, suffix):
    path = tmp_path / f"body{suffix}"
    small_shape.mesh.export(path)
    loaded = load_shape(path)
    assert loaded.name == "body"
    assert len(loaded.mesh.faces) == len(small_shape.mesh.faces)
    assert len(loaded.mesh.vertices) == len(small_shape.mesh.vertices)
    # OBJ writes about 8 significant digits: volumes agree to that, not to the last bit.
    assert loaded.volume_m3 == pytest.approx(small_shape.volume_m3, rel=1e-6)
    np.testing.assert_allclose(loaded.mesh.center_mass, 0.0, atol=1e-6)


def test_load_scales_and_recentres(small_shape, tmp_path):
    mesh_km = small_shape.mesh.copy()
    mesh_km.apply_translation([100.0, -50.0, 20.0])  # off-centre in the file
    mesh_km.apply_scale(1e-3)
    path = tmp_path / "apophis_km.obj"
    mesh_km.export(path)
    loaded = load_shape(path, scale=1000.0, bulk_density_kg_m3=2000.0)
    assert loaded.volume_m3 == pytest.approx(small_shape.volume_m3, rel=1e-5)
    assert loaded.bulk_density_kg_m3 == 2000.0
    np.testing.assert_allclose(loaded.mesh.center_mass, 0.0, atol=1e-6)


def test_load_flips_inside_out_mesh(small_shape, tmp_path):
    inverted = small_shape.mesh.copy()
    inverted.invert()
    path = tmp_path / "inside_out.ply"
    inverted.export(path)
    # PLY stores float32 coordinates.
    assert load_shape(path).volume_m3 == pytest.approx(small_shape.volume_m3, rel=1e-6)


def test_load_missing_file_names_path(tmp_path):
    path = tmp_path / "nowhere.obj"
    with pytest.raises(ShapeModelError, match=r"nowhere\.obj"):
        load_shape(path)


def test_load_fills_a_missing_face(small_shape, tmp_path):
    holed = small_shape.mesh.copy()
    keep = np.ones(len(holed.faces), dtype=bool)
    keep[0] = False
    holed.update_faces(keep)
    path = tmp_path / "holed.obj"
    holed.export(path)
    loaded = load_shape(path)
    assert loaded.repair is not None
    assert (loaded.repair.filled_holes, loaded.repair.added_faces) == (1, 1)
    assert loaded.mesh.is_watertight
    assert loaded.volume_m3 == pytest.approx(small_shape.volume_m3, rel=1e-3)


def test_load_unsupported_extension(tmp_path):
    path = tmp_path / "body.xyz"
    path.write_text("1 2 3\n")
    with pytest.raises(ShapeModelError, match=r"body\.xyz.*unsupported"):
        load_shape(path)


def test_load_file_without_faces(tmp_path):
    path = tmp_path / "points.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    with pytest.raises(ShapeModelError, match=r"points\.obj.*no faces"):
        load_shape(path)


@pytest.mark.parametrize("suffix", [".obj", ".ply", ".stl"])
def test_load_garbage_names_the_file_and_nothing_internal(tmp_path, suffix):
    path = tmp_path / f"garbage{suffix}"
    path.write_bytes(b"\x00\x01" + np.random.default_rng(0).bytes(3000))
    with pytest.raises(ShapeModelError, match=rf"garbage\{suffix}: (not|neither) a") as info:
        load_shape(path)
    # The parsers' own failures (a missing optional decoder, an overflowing count) stay inside.
    assert "module" not in str(info.value) and "Overflow" not in str(info.value)


def test_load_bad_scale(small_shape, tmp_path):
    path = tmp_path / "body.obj"
    small_shape.mesh.export(path)
    with pytest.raises(ShapeModelError, match="scale"):
        load_shape(path, scale=0.0)


def test_load_concatenates_a_scene(monkeypatch, tmp_path):
    path = tmp_path / "two.obj"
    path.write_text("# stands in for a multi-body file\n")
    a = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    b = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    b.apply_translation([5.0, 0.0, 0.0])
    scene = trimesh.Scene([a, b])
    monkeypatch.setattr(trimesh, "load", lambda *args, **kwargs: scene)
    loaded = load_shape(path)
    assert len(loaded.mesh.faces) == len(a.faces) + len(b.faces)
    assert loaded.volume_m3 == pytest.approx(a.volume + b.volume, rel=1e-9)


def test_shape_model_validates(small_shape):
    with pytest.raises(ShapeModelError, match="bulk_density_kg_m3"):
        ShapeModel(mesh=small_shape.mesh, bulk_density_kg_m3=-1.0, name="x")
    with pytest.raises(ShapeModelError, match="Trimesh"):
        ShapeModel(mesh="not a mesh", bulk_density_kg_m3=1.0, name="x")  # type: ignore[arg-type]


# --- landmarks --------------------------------------------------------------------------------


def test_landmarks_lie_on_the_surface_with_outward_normals(default_shape):
    lm = sample_landmarks(default_shape, count=300, seed=4)
    assert isinstance(lm, Landmarks) and len(lm) == 300
    assert lm.points.dtype == np.float64 and lm.points.shape == (300, 3)
    np.testing.assert_allclose(np.linalg.norm(lm.normals, axis=1), 1.0, atol=1e-12)
    # A ray from just outside along -n must come back to the point through a front face.
    origins = lm.points + 0.05 * lm.normals
    locations, index_ray, _ = default_shape.mesh.ray.intersects_location(
        origins, -lm.normals, multiple_hits=False
    )
    assert len(index_ray) == 300
    gap = np.linalg.norm(locations - lm.points[index_ray], axis=1)
    assert np.max(gap) < 1e-3
    lo, hi = LANDMARK_ALBEDO_RANGE
    assert np.all((lm.albedo >= lo) & (lm.albedo <= hi))


def test_landmarks_are_area_uniform(default_shape):
    mesh = default_shape.mesh
    lm = sample_landmarks(default_shape, count=4000, seed=9)
    positive = mesh.triangles_center[:, 0] > 0.0
    p = mesh.area_faces[positive].sum() / mesh.area
    observed = np.mean(lm.points[:, 0] > 0.0)
    sigma = math.sqrt(p * (1.0 - p) / 4000)
    assert abs(observed - p) < 4.0 * sigma + 2e-3  # + face-straddling slack


def test_landmarks_deterministic(default_shape):
    a = sample_landmarks(default_shape, count=50, seed=2)
    b = sample_landmarks(default_shape, count=50, seed=2)
    c = sample_landmarks(default_shape, count=50, seed=3)
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.albedo, b.albedo)
    assert not np.allclose(a.points, c.points)


def test_landmarks_min_separation(default_shape):
    lm = sample_landmarks(default_shape, count=400, seed=1, min_separation_m=12.0)
    assert len(lm) == 400
    assert pdist(lm.points).min() >= 12.0
    again = sample_landmarks(default_shape, count=400, seed=1, min_separation_m=12.0)
    np.testing.assert_array_equal(lm.points, again.points)


def test_landmarks_impossible_separation(small_shape):
    with pytest.raises(CffdiError, match="min_separation_m"):
        sample_landmarks(small_shape, count=400, seed=0, min_separation_m=200.0)


@pytest.mark.parametrize("count", [0, -3, 2.5, True])
def test_landmarks_bad_count(small_shape, count):
    with pytest.raises(CffdiError, match="count"):
        sample_landmarks(small_shape, count=count)


def test_landmarks_bad_separation(small_shape):
    with pytest.raises(CffdiError, match="min_separation_m"):
        sample_landmarks(small_shape, count=10, min_separation_m=-1.0)


def test_landmarks_validate_shapes():
    with pytest.raises(CffdiError, match="normals"):
        Landmarks(points=np.zeros((3, 3)), normals=np.zeros((2, 3)), albedo=np.zeros(3))
    with pytest.raises(CffdiError, match="finite"):
        Landmarks(points=np.full((1, 3), np.nan), normals=np.zeros((1, 3)), albedo=np.zeros(1))


def test_path_objects_and_strings_both_work(small_shape, tmp_path):
    path = tmp_path / "body.ply"
    small_shape.mesh.export(path)
    assert load_shape(str(path)).volume_m3 == pytest.approx(load_shape(Path(path)).volume_m3)
