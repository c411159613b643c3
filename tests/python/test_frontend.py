"""The geometric front-end from Python: the detection model against a numpy re-derivation, the
association against scipy's k-d tree, and the checks at the boundary."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from scipy.spatial import cKDTree

from cffdi._core import (
    AssociationConfig,
    Detections,
    FaultKind,
    FaultScenario,
    GeometricDetectionConfig,
    IlluminationWindow,
    LandmarkMap,
    MeshVisibility,
    PinholeCamera,
    Rng,
    associate,
    detect_geometric,
    detectable_landmarks,
    make_state,
    rotation_to_quat,
    sample_fault_scenario,
)
from cffdi.errors import CffdiError

CAMERA = PinholeCamera.from_fov(512, 512, np.radians(30.0), 0.04)
SUN = np.array([0.3, -0.2, -1.0])
GEN = np.random.default_rng(4)


def blob_map(n: int = 500) -> LandmarkMap:
    """Landmarks on a sphere of radius 300 m around the origin, normals outward."""
    d = GEN.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return LandmarkMap(300.0 * d, d, GEN.uniform(0.05, 0.6, size=n))


def looking_at_origin(position: np.ndarray) -> np.ndarray:
    """A state at `position` whose optical axis points at the origin."""
    z = -position / np.linalg.norm(position)
    x = np.cross([0.0, 0.0, 1.0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    rotation = np.column_stack([x, y, z])  # body to asteroid
    return make_state(position, np.zeros(3), rotation_to_quat(rotation), np.zeros(3))


MAP = blob_map()
X = looking_at_origin(np.array([1000.0, 200.0, 100.0]))


def facing_mask(m: LandmarkMap, x: np.ndarray, max_view_angle_rad: float) -> np.ndarray:
    d = m.points - x[0:3]
    cos_view = -np.einsum("ij,ij->i", m.normals, d) / np.linalg.norm(d, axis=1)
    return cos_view > np.cos(max_view_angle_rad)


def numpy_detectable(
    m: LandmarkMap, x: np.ndarray, config: GeometricDetectionConfig, low: float, high: float
) -> np.ndarray:
    facing = facing_mask(m, x, config.max_view_angle_rad)
    sun = SUN / np.linalg.norm(SUN)
    b = config.gain * m.albedo * np.maximum(0.0, m.normals @ sun) / 255.0
    lit = (b >= low) & (b <= high)
    pc = PinholeCamera.to_camera_frame(m.points, x[0:3], x[6:10])
    with np.errstate(invalid="ignore"):
        px = CAMERA.project(pc)
    in_fov = (pc[:, 2] > 0) & CAMERA.in_image(px)
    return np.flatnonzero(facing & lit & in_fov)


def test_detectable_landmarks_match_a_numpy_rederivation() -> None:
    config = GeometricDetectionConfig()
    ids = detectable_landmarks(MAP, CAMERA, X, SUN, config, FaultScenario())
    assert ids.dtype == np.int64
    assert len(ids) > 50
    np.testing.assert_array_equal(ids, numpy_detectable(MAP, X, config, 0.08, 0.97))
    narrow = FaultScenario()
    narrow.window = IlluminationWindow(low=0.3, high=0.5)
    np.testing.assert_array_equal(
        detectable_landmarks(MAP, CAMERA, X, SUN, config, narrow),
        numpy_detectable(MAP, X, config, 0.3, 0.5),
    )


def test_detect_geometric_is_reproducible_and_noisy_around_the_projection() -> None:
    config = GeometricDetectionConfig(pixel_noise_px=0.5)
    a = detect_geometric(MAP, CAMERA, X, SUN, config, FaultScenario(), Rng(3))
    b = detect_geometric(MAP, CAMERA, X, SUN, config, FaultScenario(), Rng(3))
    np.testing.assert_array_equal(a.pixels, b.pixels)
    ids = detectable_landmarks(MAP, CAMERA, X, SUN, config, FaultScenario())
    np.testing.assert_array_equal(a.truth_landmark, ids)
    truth = CAMERA.project(PinholeCamera.to_camera_frame(MAP.points[ids], X[0:3], X[6:10]))
    error = a.pixels - truth
    assert 0.3 < error.std() < 0.7
    assert len(a) == len(ids)
    c = pickle.loads(pickle.dumps(a))
    np.testing.assert_array_equal(c.pixels, a.pixels)
    np.testing.assert_array_equal(c.truth_landmark, a.truth_landmark)


def test_sensor_damage_adds_points_without_landmarks() -> None:
    f = FaultScenario()
    f.kind = FaultKind.sensor_damage
    f.severity = 1.0
    f.lens_centre_px = [256.0, 256.0]
    f.lens_radius_px = 80.0
    f.spurious_rate = 20.0
    f.stuck_pixels = np.array([[250.0, 260.0], [270.0, 240.0]])
    d = detect_geometric(MAP, CAMERA, X, SUN, GeometricDetectionConfig(), f, Rng(9))
    fake = d.truth_landmark == -1
    assert fake.sum() >= 2
    assert f.in_lens(d.pixels[fake]).all()
    # The lens hides true features by their noise-free projection (noise may cross the rim).
    truth_px = CAMERA.project(
        PinholeCamera.to_camera_frame(MAP.points[d.truth_landmark[~fake]], X[0:3], X[6:10])
    )
    assert not f.in_lens(truth_px).any()
    np.testing.assert_array_equal(d.pixels[-2:], f.stuck_pixels)


def test_mesh_visibility_from_bool_arrays() -> None:
    config = GeometricDetectionConfig()
    ids = detectable_landmarks(MAP, CAMERA, X, SUN, config, FaultScenario())
    occluded = np.zeros(MAP.size, dtype=bool)
    occluded[ids[:10]] = True
    vis = MeshVisibility(occluded=occluded, shadowed=None)
    np.testing.assert_array_equal(vis.occluded, occluded)
    assert vis.shadowed.shape == (0,)
    got = detectable_landmarks(MAP, CAMERA, X, SUN, config, FaultScenario(), visibility=vis)
    np.testing.assert_array_equal(got, ids[10:])
    with pytest.raises(CffdiError, match="occluded"):
        MeshVisibility(occluded=np.zeros(MAP.size), shadowed=None)
    with pytest.raises(CffdiError, match="shadowed"):
        MeshVisibility(occluded=None, shadowed=np.zeros((2, 2), dtype=bool))
    with pytest.raises(CffdiError, match="occluded"):
        detectable_landmarks(
            MAP, CAMERA, X, SUN, config, FaultScenario(), MeshVisibility(occluded=[True, False])
        )
    with pytest.raises(CffdiError, match="visibility"):
        detect_geometric(MAP, CAMERA, X, SUN, config, FaultScenario(), Rng(0), visibility=3)


def test_landmark_map_checks_name_the_argument() -> None:
    p, n, a = MAP.points, MAP.normals, MAP.albedo
    assert len(LandmarkMap(p, n, a)) == MAP.size
    with pytest.raises(CffdiError, match="points"):
        LandmarkMap(p[:, :2], n, a)
    with pytest.raises(CffdiError, match="normals"):
        LandmarkMap(p, np.where(np.arange(3) == 0, np.nan, n), a)
    with pytest.raises(CffdiError, match="albedo"):
        LandmarkMap(p, n, np.full(len(a), 1.5))
    with pytest.raises(CffdiError, match="unit"):
        LandmarkMap(p, 2.0 * n, a)
    with pytest.raises(CffdiError, match="same number"):
        LandmarkMap(p, n[:-1], a)
    restored = pickle.loads(pickle.dumps(MAP))
    np.testing.assert_array_equal(restored.points, MAP.points)


def test_configs_check_their_values() -> None:
    with pytest.raises(CffdiError, match="pixel_noise_px"):
        GeometricDetectionConfig(pixel_noise_px=-1.0)
    with pytest.raises(CffdiError, match="max_view_angle_rad"):
        GeometricDetectionConfig(max_view_angle_rad=4.0)
    config = GeometricDetectionConfig()
    with pytest.raises(CffdiError, match="blur_scale_px"):
        config.blur_scale_px = 0.0
    with pytest.raises(CffdiError, match="clipped_noise_px"):
        GeometricDetectionConfig(clipped_noise_px=-0.1)
    with pytest.raises(CffdiError, match="clipped_noise_px"):
        config.clipped_noise_px = float("nan")
    with pytest.raises(CffdiError, match="gate_px"):
        AssociationConfig(gate_px=0.0)
    with pytest.raises(CffdiError, match="'x'"):
        detectable_landmarks(MAP, CAMERA, X[:12], SUN)
    with pytest.raises(CffdiError, match="sun_direction"):
        detectable_landmarks(MAP, CAMERA, X, [0.0, np.nan, 1.0])
    with pytest.raises(CffdiError, match="truth_landmark"):
        Detections(np.zeros((2, 2)), np.array([0]))


def kdtree_mutual_nearest(
    pixels: np.ndarray, predicted: np.ndarray, ids: np.ndarray, gate: float
) -> np.ndarray:
    dist_p, near_p = cKDTree(predicted).query(pixels, distance_upper_bound=gate)
    dist_d, near_d = cKDTree(pixels).query(predicted, distance_upper_bound=gate)
    out = np.full(len(pixels), -1)
    for j, (dist, k) in enumerate(zip(dist_p, near_p, strict=True)):
        if np.isfinite(dist) and np.isfinite(dist_d[k]) and near_d[k] == j:
            out[j] = ids[k]
    return out


def test_association_matches_scipy_mutual_nearest_neighbours() -> None:
    config = GeometricDetectionConfig(pixel_noise_px=0.5)
    d = detect_geometric(MAP, CAMERA, X, SUN, config, FaultScenario(), Rng(5))
    # Add clutter, and predict from a slightly wrong state.
    clutter = GEN.uniform(0.0, 511.0, size=(150, 2))
    pixels = np.vstack([d.pixels, clutter])
    x_pred = make_state(X[0:3] + np.array([2.0, -1.0, 0.5]), X[3:6], X[6:10], X[10:13])
    got = associate(pixels, MAP, CAMERA, x_pred, config, AssociationConfig(gate_px=6.0))
    pc = PinholeCamera.to_camera_frame(MAP.points, x_pred[0:3], x_pred[6:10])
    facing = facing_mask(MAP, x_pred, config.max_view_angle_rad)
    with np.errstate(invalid="ignore"):
        px = CAMERA.project(pc)
    visible = facing & (pc[:, 2] > 0) & CAMERA.in_image(px)
    expected = kdtree_mutual_nearest(pixels, px[visible], np.flatnonzero(visible), 6.0)
    np.testing.assert_array_equal(got, expected)
    # At the truth state, the true ids come back.
    at_truth = associate(d.pixels, MAP, CAMERA, X, config, AssociationConfig())
    assert (at_truth == d.truth_landmark).mean() >= 0.99
    with pytest.raises(CffdiError, match="pixels"):
        associate(np.zeros((3, 3)), MAP, CAMERA, X)


def test_default_scenario_detection_and_association(default_simulation: object) -> None:
    from cffdi.simulation import Simulation

    assert isinstance(default_simulation, Simulation)
    sim = default_simulation
    x = sim.initial_state
    config = sim.pipeline_config.detection
    healthy = detect_geometric(
        sim.landmark_map, sim.camera, x, sim.sun_direction, config, FaultScenario(), Rng(0)
    )
    assert len(healthy) >= 20
    ids = associate(healthy.pixels, sim.landmark_map, sim.camera, x, config)
    assert (ids == healthy.truth_landmark).mean() >= 0.99
    base = set(detectable_landmarks(sim.landmark_map, sim.camera, x, sim.sun_direction, config))
    rng = Rng(1)
    for _ in range(10):
        dark = sample_fault_scenario(
            FaultKind.visually_deprived, 1.0, sim.camera, sim.healthy_window, rng
        )
        narrowed = detectable_landmarks(
            sim.landmark_map, sim.camera, x, sim.sun_direction, config, dark
        )
        assert set(narrowed) <= base
