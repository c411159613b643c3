"""Faults from Python: the Rng every draw goes through, the fault scenarios and the δ1 torque."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

from cffdi._core import (
    MILD_SEVERITY,
    SEVERE_SPIN_RATE,
    SPIN_TIME_CONSTANT,
    FaultKind,
    FaultScenario,
    FaultVariant,
    GeometricDetectionConfig,
    IlluminationWindow,
    LandmarkMap,
    PinholeCamera,
    Rng,
    WindowShape,
    detect_geometric,
    dynamic_scene_torque,
    fault_from_name,
    fault_name,
    sample_fault_scenario,
)
from cffdi.errors import CffdiError

CAMERA = PinholeCamera.from_fov(512, 512, np.radians(30.0), 0.04)
HEALTHY = IlluminationWindow(low=0.08, high=0.97)
NAMES = ["none", "dynamic_scene", "sensor_damage", "visually_deprived"]


def draw(rng: Rng, n: int = 5) -> list[int]:
    return [rng.next_uint64() for _ in range(n)]


def test_fault_kind_members_are_the_summary_names() -> None:
    assert list(FaultKind.__members__) == NAMES
    for name in NAMES:
        kind = fault_from_name(name)
        assert kind == FaultKind.__members__[name]
        assert fault_name(kind) == name
    with pytest.raises(CffdiError, match="broken_lens"):
        fault_from_name("broken_lens")


def test_rng_same_seed_same_numbers() -> None:
    assert draw(Rng(7)) == draw(Rng(7))
    assert draw(Rng(7)) != draw(Rng(8))
    assert Rng(7) == Rng(7)
    assert Rng(7) != Rng(8)
    # std::mt19937_64's documented 10000th output for the default seed 5489.
    rng = Rng(5489)
    rng.discard(9999)
    assert rng.next_uint64() == 9981545732273789042
    values = [Rng(3).uniform() for _ in range(3)]
    assert len(set(values)) == 1
    assert 0.0 <= values[0] < 1.0


def test_rng_pickles_mid_stream_and_copies_independently() -> None:
    rng = Rng(11)
    draw(rng, 100)
    restored = pickle.loads(pickle.dumps(rng))
    assert restored == rng
    twin = copy.copy(rng)
    deep = copy.deepcopy(rng)
    expected = draw(rng)
    assert draw(restored) == expected
    assert draw(twin) == expected
    assert draw(deep) == expected
    assert rng.copy() == rng


def test_rng_rejects_bad_seeds() -> None:
    Rng(2**64 - 1)
    for bad in (-1, 2**64):
        with pytest.raises(CffdiError, match="seed"):
            Rng(bad)
    with pytest.raises(TypeError):
        Rng("1")  # type: ignore[arg-type]
    with pytest.raises(CffdiError, match="'n'"):
        Rng(1).discard(-1)
    with pytest.raises(TypeError):
        hash(Rng(1))


def test_sampling_is_deterministic_and_advances_the_generator() -> None:
    for kind in FaultKind.__members__.values():
        a, b = Rng(42), Rng(42)
        fa = sample_fault_scenario(kind, 0.8, CAMERA, HEALTHY, a)
        fb = sample_fault_scenario(kind, 0.8, CAMERA, HEALTHY, b)
        assert pickle.dumps(fa) == pickle.dumps(fb)
        assert a == b
    rng = Rng(1)
    first = sample_fault_scenario(FaultKind.dynamic_scene, 1.0, CAMERA, HEALTHY, rng)
    second = sample_fault_scenario(FaultKind.dynamic_scene, 1.0, CAMERA, HEALTHY, rng)
    assert first.spin_rate_rad_s != second.spin_rate_rad_s


def test_sampled_ranges() -> None:
    rng = Rng(5)
    s = MILD_SEVERITY
    for _ in range(200):
        spin = sample_fault_scenario(FaultKind.dynamic_scene, s, CAMERA, HEALTHY, rng)
        assert 0.25 * s * SEVERE_SPIN_RATE <= abs(spin.spin_rate_rad_s) <= s * SEVERE_SPIN_RATE
        damage = sample_fault_scenario(FaultKind.sensor_damage, s, CAMERA, HEALTHY, rng)
        assert 0.15 * s * 512 <= damage.lens_radius_px <= 0.3 * s * 512
        assert damage.stuck_pixels.shape[1] == 2
        assert damage.in_lens(damage.stuck_pixels).all()
        dark = sample_fault_scenario(FaultKind.visually_deprived, s, CAMERA, HEALTHY, rng)
        assert HEALTHY.low + 0.25 * s - 1e-12 <= dark.window.low <= HEALTHY.low + 0.4 * s + 1e-12
        assert dark.window.high >= dark.window.low + 0.05 - 1e-12
    healthy = sample_fault_scenario(FaultKind.none, 0.9, CAMERA, HEALTHY, rng)
    assert healthy.kind == FaultKind.none
    assert healthy.severity == 0.0
    assert (healthy.window.low, healthy.window.high) == (HEALTHY.low, HEALTHY.high)


def test_sampling_rejects_bad_severity() -> None:
    for bad in (-0.1, 1.5, float("nan")):
        with pytest.raises(CffdiError, match="severity"):
            sample_fault_scenario(FaultKind.sensor_damage, bad, CAMERA, HEALTHY, Rng(0))


def test_fault_scenario_attributes_are_checked_and_pickle() -> None:
    f = FaultScenario()
    assert f.kind == FaultKind.none
    assert f.stuck_pixels.shape == (0, 2)
    f.kind = FaultKind.sensor_damage
    f.severity = 0.5
    f.lens_centre_px = [100.0, 120.0]
    f.lens_radius_px = 10.0
    f.spurious_rate = 3.0
    f.stuck_pixels = np.array([[100.0, 121.0], [95.0, 118.0]])
    f.window = IlluminationWindow(low=0.1, high=0.8)
    g = pickle.loads(pickle.dumps(f))
    assert g.kind == f.kind
    np.testing.assert_array_equal(g.stuck_pixels, f.stuck_pixels)
    np.testing.assert_array_equal(g.lens_centre_px, [100.0, 120.0])
    assert (g.window.low, g.window.high) == (0.1, 0.8)
    assert g.in_lens(np.array([105.0, 120.0]))
    assert not g.in_lens(np.array([111.0, 120.0]))
    np.testing.assert_array_equal(g.in_lens(np.array([[100.0, 120.0], [0.0, 0.0]])), [True, False])

    for name, bad in (
        ("severity", 1.5),
        ("lens_radius_px", -1.0),
        ("spurious_rate", float("inf")),
        ("spin_rate_rad_s", float("nan")),
        ("lens_centre_px", [1.0, 2.0, 3.0]),
        ("stuck_pixels", np.zeros((3, 3))),
    ):
        with pytest.raises(CffdiError, match=name):
            setattr(f, name, bad)
    with pytest.raises(CffdiError, match="low"):
        IlluminationWindow(low=0.9, high=0.1)


def test_dynamic_scene_torque() -> None:
    f = FaultScenario()
    f.kind = FaultKind.dynamic_scene
    f.severity = 1.0
    f.spin_rate_rad_s = 0.2
    rate = np.array([0.01, 0.0, 0.05])
    wheels = np.array([0.0, 0.0, 0.003])
    expected = -0.003 + 0.3 * (0.2 - 0.05) / SPIN_TIME_CONSTANT
    for inertia in (np.array([0.4, 0.5, 0.3]), np.diag([0.4, 0.5, 0.3])):
        np.testing.assert_allclose(
            dynamic_scene_torque(f, rate, wheels, inertia), [0.0, 0.0, expected], atol=1e-15
        )
    with pytest.raises(CffdiError, match="inertia"):
        dynamic_scene_torque(f, rate, wheels, np.ones((2, 2)))
    with pytest.raises(CffdiError, match="rate"):
        dynamic_scene_torque(f, [0.0, 0.0], wheels, np.ones(3))
    f.kind = FaultKind.sensor_damage
    np.testing.assert_array_equal(dynamic_scene_torque(f, rate, wheels, np.ones(3)), np.zeros(3))


def test_default_variant_draws_the_hypotheses_numbers() -> None:
    for kind in (FaultKind.dynamic_scene, FaultKind.sensor_damage, FaultKind.visually_deprived):
        a = sample_fault_scenario(kind, 0.7, CAMERA, HEALTHY, Rng(4))
        b = sample_fault_scenario(kind, 0.7, CAMERA, HEALTHY, Rng(4), FaultVariant())
        assert pickle.dumps(a) == pickle.dumps(b)


def test_variants_change_the_truths_generator() -> None:
    rng = Rng(9)
    tilt = np.radians(30.0)
    for _ in range(50):
        spin = sample_fault_scenario(
            FaultKind.dynamic_scene,
            1.0,
            CAMERA,
            HEALTHY,
            rng,
            FaultVariant(spin_axis_tilt_rad=tilt),
        )
        assert np.linalg.norm(spin.spin_axis) == pytest.approx(1.0)
        assert spin.spin_axis[2] == pytest.approx(np.cos(np.radians(30.0)))
        damage = sample_fault_scenario(
            FaultKind.sensor_damage,
            1.0,
            CAMERA,
            HEALTHY,
            rng,
            FaultVariant(stuck_jitter_px=0.3, stuck_cluster_px=5.0),
        )
        assert damage.stuck_jitter_px == 0.3
        stuck = damage.stuck_pixels
        # Whole pixels within the cluster's radius (plus rounding) of their centroid.
        assert np.linalg.norm(stuck - stuck.mean(axis=0), axis=1).max() <= 2 * (5.0 + 1.0)
        dark = sample_fault_scenario(
            FaultKind.visually_deprived,
            1.0,
            CAMERA,
            HEALTHY,
            rng,
            FaultVariant(window_shape=WindowShape.dark),
        )
        assert dark.window.high == HEALTHY.high
        assert HEALTHY.low + 0.5 - 1e-12 <= dark.window.low <= HEALTHY.low + 0.8 + 1e-12
        bright = sample_fault_scenario(
            FaultKind.visually_deprived,
            1.0,
            CAMERA,
            HEALTHY,
            rng,
            FaultVariant(window_shape=WindowShape.bright),
        )
        assert bright.window.low == HEALTHY.low


def test_a_tilted_spin_axis_drives_the_rate_along_it() -> None:
    f = FaultScenario()
    f.kind = FaultKind.dynamic_scene
    f.severity = 1.0
    f.spin_rate_rad_s = 0.2
    axis = np.array([np.sin(0.5), 0.0, np.cos(0.5)])
    f.spin_axis = axis
    inertia = np.array([0.4, 0.5, 0.3])
    tau = dynamic_scene_torque(f, np.zeros(3), np.zeros(3), inertia)
    np.testing.assert_allclose(np.cross(tau, axis), 0.0, atol=1e-15)
    assert tau @ axis == pytest.approx(axis @ (inertia * axis) * 0.2 / SPIN_TIME_CONSTANT)
    with pytest.raises(CffdiError, match="spin_axis"):
        f.spin_axis = [1.0, 1.0, 0.0]


def test_jittered_stuck_pixels_move_and_still_ones_do_not() -> None:
    damage = sample_fault_scenario(FaultKind.sensor_damage, 1.0, CAMERA, HEALTHY, Rng(3))
    landmarks = LandmarkMap(np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]), np.array([0.5]))
    x = np.array([0.0, 0.0, -1000.0, 0, 0, 0, 1.0, 0, 0, 0, 0, 0, 0])
    config = GeometricDetectionConfig(pixel_noise_px=0.0)
    sun = np.array([0.0, 0.0, -1.0])
    stuck = {tuple(p) for p in damage.stuck_pixels}

    def stuck_detections(jitter: float, seed: int) -> np.ndarray:
        damage.stuck_jitter_px = jitter
        damage.spurious_rate = 0.0
        d = detect_geometric(landmarks, CAMERA, x, sun, config, damage, Rng(seed))
        return np.asarray(d.pixels)[-len(stuck) :]

    still = [stuck_detections(0.0, s) for s in (1, 2)]
    np.testing.assert_array_equal(still[0], still[1])
    moved = [stuck_detections(0.5, s) for s in (1, 2)]
    shift = np.linalg.norm(moved[0] - moved[1], axis=1)
    assert (shift > 1e-3).all()
    assert np.std(moved[0] - damage.stuck_pixels) == pytest.approx(0.5, rel=0.35)
    with pytest.raises(CffdiError, match="stuck_jitter_px"):
        damage.stuck_jitter_px = -1.0


def test_variant_fields_are_checked() -> None:
    for name, bad in (
        ("spin_axis_tilt_rad", 2.0),
        ("stuck_jitter_px", -0.1),
        ("stuck_cluster_px", float("nan")),
    ):
        with pytest.raises(CffdiError, match=name):
            FaultVariant(**{name: bad})
        v = FaultVariant()
        with pytest.raises(CffdiError, match=name):
            setattr(v, name, bad)
        assert getattr(v, name) == 0.0  # a refused value changes nothing
