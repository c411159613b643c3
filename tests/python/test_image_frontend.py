"""Image-mode front-end: corner detection and image faults on rendered frames, motion blur."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from scipy.spatial import cKDTree

import cffdi
from cffdi._core import (
    FaultKind,
    FaultScenario,
    ImageDetectionConfig,
    ImageNoiseConfig,
    Rng,
    apply_image_effects,
    detect_corners,
    sample_fault_scenario,
)
from cffdi.errors import CffdiError
from cffdi.simulation import Simulation
from cffdi.world.exposure import blur_streak_px, render_exposure, subframe_count

MATCH_PX = 1.5
#: Measured on the default frame (phase 0, nadir, read noise 2 DN, Rng(0)): 0.86 of the 56
#: visible landmarks lit at n.s >= 0.1 have a detection within 1.5 px (bench_detectors.py
#: gives 0.71 over 12 frames, counting the grazing-lit ones too). Asserted with a margin for
#: noise draws and OpenCV versions.
MIN_RECALL = 0.75


@pytest.fixture(scope="module")
def frame(default_simulation: Simulation):
    sim = default_simulation
    x = sim.initial_state
    return sim.renderer.render(x[0:3], x[6:10], sim.sun_direction, gain=sim.scenario.camera.gain)


@pytest.fixture(scope="module")
def landmarks_px(default_simulation: Simulation, frame) -> np.ndarray:
    """Projections of the landmarks that are visible (on the image, facing the camera, not
    occluded: rendered depth = own depth) and lit (n.s >= 0.1, no cast shadow)."""
    sim = default_simulation
    lm, cam = sim.landmarks, sim.camera
    position, attitude = sim.initial_state[0:3], sim.initial_state[6:10]
    p_c = cffdi.PinholeCamera.to_camera_frame(lm.points, position, attitude)
    uv = cam.project(p_c)
    facing = np.einsum("ij,ij->i", lm.normals, position - lm.points) > 0.0
    keep = np.flatnonzero(cam.in_fov(p_c) & facing & (lm.normals @ sim.sun_direction >= 0.1))
    depth = frame.depth[np.rint(uv[keep, 1]).astype(int), np.rint(uv[keep, 0]).astype(int)]
    keep = keep[np.abs(depth - p_c[keep, 2]) < 1.5]
    origins = lm.points[keep] + 0.05 * lm.normals[keep]
    sun = np.broadcast_to(sim.sun_direction, origins.shape)
    keep = keep[~sim.shape.mesh.ray.intersects_any(origins, sun)]
    assert len(keep) > 30
    return uv[keep]


def healthy_image(sim: Simulation, frame, seed: int = 0) -> np.ndarray:
    return apply_image_effects(frame.image, FaultScenario(), sim.image_noise, Rng(seed))


def recall(detections: np.ndarray, targets: np.ndarray) -> float:
    if len(detections) == 0:
        return 0.0
    dist, _ = cKDTree(detections).query(targets)
    return float(np.mean(dist <= MATCH_PX))


# --- arguments ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("image", "expected"),
    [
        (np.zeros((8, 8), dtype=np.float64), "dtype uint8"),
        (np.zeros((8, 8), dtype=np.int64), "dtype uint8"),
        (np.zeros((8, 8, 3), dtype=np.uint8), "2-D"),
        (np.zeros(64, dtype=np.uint8), "2-D"),
        (np.zeros((0, 8), dtype=np.uint8), "non-empty"),
        (None, "None"),
        ("image.png", "uint8"),
    ],
)
def test_bad_images_raise_naming_the_argument(image, expected):
    with pytest.raises(CffdiError, match=rf"'image'.*{expected}"):
        detect_corners(image)
    with pytest.raises(CffdiError, match=rf"'image'.*{expected}"):
        apply_image_effects(image, FaultScenario(), ImageNoiseConfig(), Rng(0))


def test_non_contiguous_images_are_accepted(frame):
    image = np.ascontiguousarray(frame.image[:, ::-1])[:, ::-1]  # a reversed view
    assert not image.flags.c_contiguous
    np.testing.assert_array_equal(detect_corners(image), detect_corners(frame.image))


def test_constant_images_have_no_corners():
    for value in (0, 128, 255):
        corners = detect_corners(np.full((64, 80), value, dtype=np.uint8))
        assert corners.shape == (0, 2)


def test_configs_take_keywords_and_round_trip():
    config = ImageDetectionConfig(max_features=50, quality_level=0.02, block_size=3)
    assert (config.max_features, config.quality_level, config.block_size) == (50, 0.02, 3)
    assert config.min_distance_px == ImageDetectionConfig().min_distance_px
    config.subpixel = False
    copy = pickle.loads(pickle.dumps(config))
    assert repr(copy) == repr(config)
    assert "subpixel=False" in repr(copy)
    noise = ImageNoiseConfig(read_noise_dn=3.5)
    assert pickle.loads(pickle.dumps(noise)).read_noise_dn == 3.5
    with pytest.raises(TypeError):
        ImageDetectionConfig(50)  # keyword only


def test_bad_configs_raise(frame):
    with pytest.raises(CffdiError, match="max_features"):
        detect_corners(frame.image, ImageDetectionConfig(max_features=0))
    with pytest.raises(CffdiError, match="quality_level"):
        detect_corners(frame.image, ImageDetectionConfig(quality_level=0.0))
    with pytest.raises(CffdiError, match="read_noise_dn"):
        apply_image_effects(frame.image, FaultScenario(), ImageNoiseConfig(read_noise_dn=-1), Rng())


def test_effects_return_a_new_image_and_follow_the_seed(frame):
    original = frame.image.copy()
    a = apply_image_effects(frame.image, FaultScenario(), ImageNoiseConfig(), Rng(3))
    b = apply_image_effects(frame.image, FaultScenario(), ImageNoiseConfig(), Rng(3))
    c = apply_image_effects(frame.image, FaultScenario(), ImageNoiseConfig(), Rng(4))
    np.testing.assert_array_equal(frame.image, original)
    assert a is not frame.image and a.dtype == np.uint8 and a.shape == original.shape
    np.testing.assert_array_equal(a, b)
    assert np.any(a != c)
    noise = a.astype(float) - original
    lit = (original > 10) & (original < 245)  # away from the clipping rails
    assert np.std(noise[lit]) == pytest.approx(np.hypot(2.0, np.sqrt(1 / 12)), rel=0.05)


def test_effects_advance_the_callers_rng(frame):
    rng = Rng(5)
    first = apply_image_effects(frame.image, FaultScenario(), ImageNoiseConfig(), rng)
    second = apply_image_effects(frame.image, FaultScenario(), ImageNoiseConfig(), rng)
    assert np.any(first != second)


# --- detection on rendered frames -----------------------------------------------------------


def test_detections_find_most_visible_lit_landmarks(default_simulation, frame, landmarks_px):
    corners = detect_corners(healthy_image(default_simulation, frame))
    measured = recall(corners, landmarks_px)
    assert measured >= MIN_RECALL, f"recall {measured:.3f} of {len(landmarks_px)} landmarks"
    dist, _ = cKDTree(corners).query(landmarks_px)
    assert np.median(dist[dist <= MATCH_PX]) < 0.4  # subpixel: bench median 0.20 px


def test_sensor_damage_adds_stationary_detections_in_the_lens(default_simulation, frame):
    sim = default_simulation
    fault = sample_fault_scenario(
        FaultKind.sensor_damage, 1.0, sim.camera, sim.healthy_window, Rng(21)
    )
    assert len(fault.stuck_pixels) > 10
    healthy = detect_corners(healthy_image(sim, frame, 1))
    rng = Rng(2)
    damaged = [
        detect_corners(apply_image_effects(frame.image, fault, sim.image_noise, rng))
        for _ in range(2)
    ]
    found = []
    for corners in damaged:
        inside = corners[fault.in_lens(corners)]
        # New detections: nothing of the healthy frame within 1.5 px.
        new = inside[cKDTree(healthy).query(inside)[0] > MATCH_PX]
        assert len(new) >= len(fault.stuck_pixels) + 0.5 * fault.spurious_rate
        # The stuck pixels are found where they are, but for those that a speckle or another
        # stuck block within the refinement window pulls (0.5-0.9 of them within 0.05 px
        # over fault seeds 20-29; 0.76 for this one).
        dist, index = cKDTree(corners).query(fault.stuck_pixels)
        assert np.mean(dist < 1.0) >= 0.8
        assert np.mean(dist < 0.05) >= 0.6
        found.append(corners[index])
    # And at the same place in consecutive frames, to float precision: on the flat disc the
    # refinement sees the very same pixels. Healthy features of a static view jitter with the
    # read noise, but by a median of only 0.07 px: 30% of them repeat within 0.05 px (the
    # stationary-pixel test's default tolerance), about 1 in 300 within 0.001 px.
    moved = np.linalg.norm(found[1] - found[0], axis=1)
    assert np.mean(moved < 1e-3) >= 0.7  # 0.68-1.0 over fault seeds 20-29, 0.9 here
    healthy_next = detect_corners(healthy_image(sim, frame, 2))
    still_healthy = np.sum(cKDTree(healthy).query(healthy_next)[0] < 1e-3)
    assert still_healthy < 0.2 * len(fault.stuck_pixels)


def test_visually_deprived_reduces_detections(default_simulation, frame, landmarks_px):
    sim = default_simulation
    fault = sample_fault_scenario(
        FaultKind.visually_deprived, 1.0, sim.camera, sim.healthy_window, Rng(31)
    )
    healthy = detect_corners(healthy_image(sim, frame, 3))
    deprived = detect_corners(apply_image_effects(frame.image, fault, sim.image_noise, Rng(3)))
    # Measured: 0.86 -> 0.50 of the landmarks, 289 -> 203 detections. The clipped regions'
    # borders make corners of their own (a mild window even adds detections), so the
    # landmarks are the measure, as for s1.
    assert recall(deprived, landmarks_px) < 0.7 * recall(healthy, landmarks_px)
    assert len(deprived) < 0.85 * len(healthy)


# --- motion blur ----------------------------------------------------------------------------


def gradient_energy(image: np.ndarray, min_radius_px: float = 120.0) -> float:
    """Mean squared gradient away from the image centre, where a spin about the optical axis
    blurs (the streak grows with the distance from the principal point)."""
    img = image.astype(float)
    gu = img[1:-1, 2:] - img[1:-1, :-2]
    gv = img[2:, 1:-1] - img[:-2, 1:-1]
    h, w = image.shape
    v, u = np.mgrid[1 : h - 1, 1 : w - 1]
    ring = np.hypot(u - (w - 1) / 2, v - (h - 1) / 2) > min_radius_px
    return float(np.mean((gu**2 + gv**2)[ring]))


def spinning_state(sim: Simulation, spin: float) -> np.ndarray:
    x = sim.initial_state.copy()
    x[10:13] = [0.0, 0.0, spin]
    return x


def test_blur_streak_of_a_spin_is_rate_times_corner_radius(default_simulation):
    sim = default_simulation
    x = spinning_state(sim, 0.3)
    x[3:6] = 0.0
    corner_radius = np.hypot(sim.camera.cx + 0.5, sim.camera.cy + 0.5)
    assert blur_streak_px(x, 0.01, sim.camera, 800.0) == pytest.approx(0.3 * 0.01 * corner_radius)
    assert subframe_count(1.09, max_subframes=8, blur_threshold_px=0.5) == 3
    assert subframe_count(0.5, max_subframes=8, blur_threshold_px=0.5) == 1
    assert subframe_count(40.0, max_subframes=8, blur_threshold_px=0.5) == 8


def test_zero_spin_is_exactly_the_single_render(default_simulation, frame):
    sim = default_simulation
    x = sim.initial_state.copy()
    x[10:13] = 0.0
    exposed = render_exposure(
        sim.renderer,
        x,
        sim.sun_direction,
        sim.camera.exposure_s,
        gain=sim.scenario.camera.gain,
        camera=sim.camera,
    )
    np.testing.assert_array_equal(exposed.image, frame.image)
    np.testing.assert_array_equal(exposed.depth, frame.depth)


def test_spin_about_the_optical_axis_blurs_more_as_it_grows(
    default_simulation, frame, landmarks_px
):
    sim = default_simulation
    exposure = 0.05  # 5 px streaks at the corners for the mild spin, capped at 8 sub-frames
    energies = [gradient_energy(frame.image)]
    for spin in (0.3, 1.0):
        exposed = render_exposure(
            sim.renderer,
            spinning_state(sim, spin),
            sim.sun_direction,
            exposure,
            gain=sim.scenario.camera.gain,
            camera=sim.camera,
        )
        assert exposed.image.dtype == np.uint8
        energies.append(gradient_energy(exposed.image))
    assert energies[0] > 1.3 * energies[1] > 1.3 * 1.3 * energies[2], energies
    # The blur costs the detector the landmarks far from the axis (measured 0.86 -> 0.45).
    still = detect_corners(healthy_image(sim, frame))
    blurred = detect_corners(
        apply_image_effects(exposed.image, FaultScenario(), sim.image_noise, Rng(0))
    )
    assert recall(blurred, landmarks_px) < 0.7 * recall(still, landmarks_px)


def test_render_exposure_rejects_bad_arguments(default_simulation):
    sim = default_simulation
    kwargs = {"gain": 550.0, "camera": sim.camera}
    x = sim.initial_state
    with pytest.raises(CffdiError, match="state"):
        render_exposure(sim.renderer, x[:12], sim.sun_direction, 0.01, **kwargs)
    with pytest.raises(CffdiError, match="exposure_s"):
        render_exposure(sim.renderer, x, sim.sun_direction, 0.0, **kwargs)
    with pytest.raises(CffdiError, match="max_subframes"):
        render_exposure(sim.renderer, x, sim.sun_direction, 0.01, max_subframes=0, **kwargs)
    with pytest.raises(CffdiError, match="blur_threshold_px"):
        render_exposure(sim.renderer, x, sim.sun_direction, 0.01, blur_threshold_px=-1.0, **kwargs)
