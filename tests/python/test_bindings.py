"""The compiled core seen from Python: conventions against scipy and OpenCV, and the checks
at the boundary (every bad argument raises CffdiError naming it; nothing crashes)."""

from __future__ import annotations

import pickle

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import cffdi
from cffdi import CffdiError

RNG = np.random.default_rng(1234)


def random_quats(n: int) -> np.ndarray:
    q = RNG.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_rotation_matches_scipy_scalar_first_convention() -> None:
    for q in random_quats(50):
        expected = Rotation.from_quat(q, scalar_first=True).as_matrix()
        np.testing.assert_allclose(cffdi.quat_to_rotation(q), expected, atol=1e-12)
        np.testing.assert_allclose(cffdi.quat_to_dcm(q), expected.T, atol=1e-12)
        np.testing.assert_allclose(
            cffdi.quat_log(q), Rotation.from_quat(q, scalar_first=True).as_rotvec(), atol=1e-9
        )


def test_hamilton_product_composes_like_scipy() -> None:
    a, b = random_quats(2)
    ra = Rotation.from_quat(a, scalar_first=True)
    rb = Rotation.from_quat(b, scalar_first=True)
    expected = (ra * rb).as_matrix()
    np.testing.assert_allclose(
        cffdi.quat_to_rotation(cffdi.quat_multiply(a, b)), expected, atol=1e-12
    )


def test_projection_matches_opencv_project_points() -> None:
    camera = cffdi.PinholeCamera.from_fov(512, 384, np.radians(30.0), 0.01)
    points_asteroid = RNG.uniform(-200, 200, size=(100, 3))
    position = np.array([0.0, 0.0, 1000.0])
    # Looking down -z with the image's x along +x.
    attitude = cffdi.rotation_to_quat(np.diag([1.0, -1.0, -1.0]))
    pixels = camera.project(
        cffdi.PinholeCamera.to_camera_frame(points_asteroid, position, attitude)
    )
    dcm = cffdi.quat_to_dcm(attitude)
    rvec, _ = cv2.Rodrigues(dcm)
    tvec = -dcm @ position
    expected, _ = cv2.projectPoints(points_asteroid, rvec, tvec, camera.intrinsic_matrix(), None)
    np.testing.assert_allclose(pixels, expected.reshape(-1, 2), atol=1e-9)


def test_state_difference_round_trip() -> None:
    for q_a, q_b in zip(random_quats(20), random_quats(20), strict=True):
        a = cffdi.make_state(RNG.normal(size=3), RNG.normal(size=3), q_a, RNG.normal(size=3))
        b = cffdi.make_state(RNG.normal(size=3), RNG.normal(size=3), q_b, RNG.normal(size=3))
        d = cffdi.state_difference(a, b)
        assert d.shape == (12,)
        back = cffdi.state_plus(b, d)
        np.testing.assert_allclose(cffdi.state_difference(back, a), np.zeros(12), atol=1e-9)


def test_propagate_equals_repeated_steps_and_is_deterministic() -> None:
    dynamics = cffdi.Dynamics(cffdi.SpacecraftParams(), cffdi.Environment(gm_m3_s2=3.5))
    x0 = cffdi.make_state([0, 1000, 0], [0, 0, 0.059], [1, 0, 0, 0], [0.01, -0.02, 0.03])
    torques = RNG.uniform(-0.01, 0.01, size=(40, 3))
    trajectory = dynamics.propagate(x0, torques, 0.05)
    assert trajectory.shape == (41, 13)
    x = x0
    for k, u in enumerate(torques):
        x = dynamics.step(x, u, 0.05)
        np.testing.assert_array_equal(trajectory[k + 1], x)
    np.testing.assert_array_equal(dynamics.propagate(x0, torques, 0.05), trajectory)


def test_jacobians_are_returned_as_arrays() -> None:
    dynamics = cffdi.Dynamics(cffdi.SpacecraftParams(), cffdi.Environment(gm_m3_s2=3.5))
    x0 = cffdi.make_state([0, 1000, 0], [0, 0, 0.059], [1, 0, 0, 0], [0.0, 0.0, 0.0])
    f, g = dynamics.jacobians(x0, np.zeros(3), 0.1)
    assert f.shape == (13, 13) and g.shape == (13, 3)
    np.testing.assert_allclose(dynamics.input_matrix(x0, 0.1), g)
    np.testing.assert_allclose(g[10:13], 0.1 * np.diag(1 / np.array([0.4, 0.5, 0.3])), rtol=1e-6)


def test_objects_pickle() -> None:
    camera = cffdi.PinholeCamera(900.0, 901.0, 255.0, 256.0, 512, 512, 0.02)
    assert repr(pickle.loads(pickle.dumps(camera))) == repr(camera)
    dynamics = cffdi.Dynamics(cffdi.SpacecraftParams(mass_kg=12.0), cffdi.Environment(3.5))
    back = pickle.loads(pickle.dumps(dynamics))
    assert back.spacecraft.mass_kg == 12.0 and back.environment.gm_m3_s2 == 3.5


def _dynamics() -> cffdi.Dynamics:
    return cffdi.Dynamics(cffdi.SpacecraftParams(), cffdi.Environment(gm_m3_s2=3.5))


GOOD_X = np.r_[0, 1000, 0, 0, 0, 0.059, 1, 0, 0, 0, 0, 0, 0].astype(float)

BAD_CALLS = [
    ("q", "shape", lambda: cffdi.quat_to_rotation([1.0, 0.0, 0.0])),
    ("q", "NaN", lambda: cffdi.quat_to_rotation([np.nan, 0.0, 0.0, 1.0])),
    ("q", "dtype", lambda: cffdi.quat_to_rotation(np.array(["a", "b", "c", "d"]))),
    ("q", "dtype", lambda: cffdi.quat_to_rotation(np.ones(4, dtype=complex))),
    ("q", "None", lambda: cffdi.quat_to_rotation(None)),
    ("rotation", "shape", lambda: cffdi.rotation_to_quat(np.eye(4))),
    ("rotation", "orthonormal", lambda: cffdi.rotation_to_quat(2 * np.eye(3))),
    ("x_b", "shape", lambda: cffdi.state_difference(GOOD_X, GOOD_X[:12])),
    ("dx", "infinity", lambda: cffdi.state_plus(GOOD_X, np.full(12, np.inf))),
    ("x", "shape", lambda: _dynamics().step(GOOD_X[:10], np.zeros(3), 0.1)),
    ("torque", "NaN", lambda: _dynamics().step(GOOD_X, [np.nan, 0, 0], 0.1)),
    ("dt", "finite", lambda: _dynamics().step(GOOD_X, np.zeros(3), float("nan"))),
    ("dt", "positive", lambda: _dynamics().step(GOOD_X, np.zeros(3), -1.0)),
    ("process_noise", "shape", lambda: _dynamics().step(GOOD_X, np.zeros(3), 0.1, np.zeros(13))),
    ("torques", "shape", lambda: _dynamics().propagate(GOOD_X, np.zeros((5, 2)), 0.1)),
    ("quaternion", "unit norm", lambda: _dynamics().step(GOOD_X * 2, np.zeros(3), 0.1)),
    ("inertia_kg_m2", "shape", lambda: cffdi.SpacecraftParams(inertia_kg_m2=np.ones(4))),
    (
        "inertia_kg_m2",
        "positive definite",
        lambda: cffdi.Dynamics(
            cffdi.SpacecraftParams(inertia_kg_m2=[1.0, -1.0, 1.0]), cffdi.Environment(3.5)
        ),
    ),
    (
        "gm_m3_s2",
        "positive",
        lambda: cffdi.Dynamics(cffdi.SpacecraftParams(), cffdi.Environment(0.0)),
    ),
    (
        "sun_direction",
        "non-zero",
        lambda: cffdi.Dynamics(
            cffdi.SpacecraftParams(), cffdi.Environment(3.5, sun_direction=np.zeros(3))
        ),
    ),
    (
        "points_camera",
        "shape",
        lambda: cffdi.PinholeCamera.from_fov(64, 64, 0.5, 0.01).project(np.zeros(3)),
    ),
    ("fov_x_rad", "(0, pi)", lambda: cffdi.PinholeCamera.from_fov(64, 64, 4.0, 0.01)),
    ("fx", "positive", lambda: cffdi.PinholeCamera(-1.0, 1.0, 0.0, 0.0, 64, 64, 0.01)),
    (
        "point_camera",
        "z must be > 0",
        lambda: cffdi.PinholeCamera.from_fov(64, 64, 0.5, 0.01).blur_matrix([0, 0, -1]),
    ),
    (
        "damping_ratio",
        "positive",
        lambda: cffdi.NadirPointingController(_dynamics(), cffdi.AttitudeGains(damping_ratio=0.0)),
    ),
    (
        "position",
        "non-zero",
        lambda: cffdi.NadirPointingController(_dynamics()).desired_attitude(
            np.zeros(3), np.ones(3)
        ),
    ),
]


@pytest.mark.parametrize(
    ("name", "expectation", "call"), BAD_CALLS, ids=[f"{n}-{e}" for n, e, _ in BAD_CALLS]
)
def test_bad_input_raises_cffdi_error_naming_the_argument(
    name: str, expectation: str, call
) -> None:
    with pytest.raises(CffdiError) as info:
        call()
    message = str(info.value)
    assert name in message
    assert expectation.split()[0].lower() in message.lower() or expectation in ("None",)
    assert isinstance(info.value, ValueError)


def test_integer_arrays_are_accepted_as_floats() -> None:
    np.testing.assert_allclose(cffdi.quat_to_rotation(np.array([1, 0, 0, 0])), np.eye(3))
