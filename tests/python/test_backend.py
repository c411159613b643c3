"""The perception back-end from Python: PnP (RANSAC + Ceres), its OpenCV-only peer, the EKF."""

from __future__ import annotations

import pickle
from concurrent.futures import ThreadPoolExecutor

import cv2
import numpy as np
import pytest
from numpy.typing import NDArray

from cffdi._core import (
    Dynamics,
    Ekf,
    EkfConfig,
    Environment,
    PinholeCamera,
    PnpConfig,
    PoseEstimate,
    PoseStatus,
    SpacecraftParams,
    UpdateStatus,
    estimate_pose,
    estimate_pose_opencv_only,
    make_state,
    pose_status_name,
    quat_angle_between,
    quat_exp,
    quat_multiply,
    quat_to_dcm,
    rotation_to_quat,
    update_status_name,
)
from cffdi.errors import CffdiError

Array = NDArray[np.float64]


@pytest.fixture(scope="module")
def camera() -> PinholeCamera:
    return PinholeCamera.from_fov(512, 512, np.radians(30.0), 0.05)


def look_at(position: Array) -> Array:
    """Attitude (camera to asteroid) of a camera at `position` looking at the origin."""
    z = -position / np.linalg.norm(position)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return rotation_to_quat(np.column_stack([x, y, z]))


# The PnP of the scenes with 0.5 px pixel noise: a RANSAC threshold of 6 sigma of that noise.
# The default (1 px) is 5 sigma of the scenarios' 0.2 px and would cut these scenes' tails.
HALF_PIXEL_PNP = PnpConfig(ransac_threshold_px=3.0)


def scene(
    camera: PinholeCamera, seed: int, n: int = 150, noise_px: float = 0.0
) -> tuple[Array, Array, Array, Array]:
    """Landmarks of a 340 m sphere-ish body seen from 1 km: points, pixels, position, attitude."""
    rng = np.random.default_rng(seed)
    position = rng.normal(size=3)
    position *= 1000.0 / np.linalg.norm(position)
    attitude = quat_multiply(look_at(position), quat_exp(rng.uniform(-0.04, 0.04, 3)))
    u = rng.normal(size=(20 * n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    points = 170.0 * rng.uniform(0.85, 1.15, (len(u), 1)) * u
    facing = np.einsum("ij,ij->i", u, position - points) > 0.0
    in_camera = PinholeCamera.to_camera_frame(points, position, attitude)
    visible = facing & camera.in_fov(in_camera)
    points = points[visible][:n]
    pixels = camera.project(in_camera[visible][:n])
    pixels = pixels + rng.normal(0.0, noise_px, pixels.shape) if noise_px > 0 else pixels
    return points, pixels, position, attitude


def test_enums_and_their_names() -> None:
    assert int(PoseStatus.ok) == 0
    assert [pose_status_name(s) for s in PoseStatus.__members__.values()] == list(
        PoseStatus.__members__
    )
    assert [update_status_name(s) for s in UpdateStatus.__members__.values()] == [
        "accepted",
        "rejected",
        "skipped",
    ]


def test_configs_take_keywords_validate_and_pickle() -> None:
    c = PnpConfig(ransac_threshold_px=2.0, min_inliers=10, refine=False)
    assert (c.ransac_threshold_px, c.min_inliers, c.refine) == (2.0, 10, False)
    assert PnpConfig().ransac_iterations == 100
    c.huber_scale_px = 2.5
    assert pickle.loads(pickle.dumps(c)).huber_scale_px == 2.5
    with pytest.raises(CffdiError, match="ransac_threshold_px"):
        PnpConfig(ransac_threshold_px=0.0)
    with pytest.raises(CffdiError, match="ransac_confidence"):
        PnpConfig(ransac_confidence=1.0)
    with pytest.raises(CffdiError, match="pixel_sigma_px"):
        c.pixel_sigma_px = -1.0
    with pytest.raises(CffdiError, match="min_correspondences"):
        c.min_correspondences = 3

    e = EkfConfig(process_noise_density=np.full(12, 1e-3), gate_chi2=30.0)
    np.testing.assert_array_equal(e.process_noise_density, np.full(12, 1e-3))
    assert EkfConfig().gate_chi2 == pytest.approx(22.46)
    assert pickle.loads(pickle.dumps(e)).gate_chi2 == 30.0
    with pytest.raises(CffdiError, match="process_noise_density"):
        EkfConfig(process_noise_density=np.ones(11))
    with pytest.raises(CffdiError, match="process_noise_density"):
        e.process_noise_density = -np.ones(12)
    with pytest.raises(CffdiError, match="gate_chi2"):
        EkfConfig(gate_chi2=float("nan"))


def test_estimate_pose_returns_a_pose_estimate(camera: PinholeCamera) -> None:
    points, pixels, position, attitude = scene(camera, 1, noise_px=0.5)
    est = estimate_pose(points, pixels, camera, HALF_PIXEL_PNP)
    assert est.ok and est.status == PoseStatus.ok
    assert est.position.shape == (3,) and est.attitude.shape == (4,)
    assert est.covariance.shape == (6, 6)
    np.testing.assert_allclose(est.covariance, est.covariance.T, atol=0.0)
    assert np.all(np.linalg.eigvalsh(est.covariance) > 0.0)
    assert isinstance(est.inliers, list) and len(est.inliers) >= len(points) - 2
    assert 0.5 < est.rms_reprojection_px < 0.9
    assert np.linalg.norm(est.position - position) < 5.0
    assert quat_angle_between(est.attitude, attitude) < 5e-3
    prior = make_state(position, np.zeros(3), attitude, np.zeros(3))
    seeded = estimate_pose(points, pixels, camera, HALF_PIXEL_PNP, prior)
    np.testing.assert_allclose(seeded.position, est.position, atol=1e-9)
    assert pickle.loads(pickle.dumps(est)).inliers == est.inliers


def test_bad_inputs_name_the_argument(camera: PinholeCamera) -> None:
    points, pixels, _, _ = scene(camera, 2, n=20)
    with pytest.raises(CffdiError, match="'points'"):
        estimate_pose(points[:, :2], pixels, camera)
    with pytest.raises(CffdiError, match="'pixels'"):
        estimate_pose(points, pixels[:-1], camera)
    with pytest.raises(CffdiError, match="'points'"):
        estimate_pose(points.astype(str), pixels, camera)
    with pytest.raises(CffdiError, match="'prior'"):
        estimate_pose(points, pixels, camera, PnpConfig(), np.zeros(12))
    with pytest.raises(CffdiError, match="'pixels'"):
        estimate_pose_opencv_only(points, None, camera)
    with pytest.raises(TypeError):
        estimate_pose(points, pixels, "camera")  # type: ignore[arg-type]
    # NaN rows are camera data, reported as a status rather than raised.
    pixels = pixels.copy()
    pixels[10, 0] = np.nan
    assert estimate_pose(points, pixels, camera).status == PoseStatus.non_finite
    assert estimate_pose_opencv_only(points, pixels, camera).status == PoseStatus.non_finite
    few = estimate_pose(points[:5], pixels[:5], camera)
    assert few.status == PoseStatus.too_few_correspondences and not few.ok


def test_matches_opencv_python_solvepnp_without_noise(camera: PinholeCamera) -> None:
    k = camera.intrinsic_matrix()
    for seed in range(5):
        points, pixels, position, attitude = scene(camera, 10 + seed)
        ok, rvec, tvec = cv2.solvePnP(points, pixels, k, None, flags=cv2.SOLVEPNP_ITERATIVE)
        assert ok
        r_cv = cv2.Rodrigues(rvec)[0]
        cv_position = -r_cv.T @ tvec.ravel()
        cv_attitude = rotation_to_quat(r_cv.T)
        ours = estimate_pose(points, pixels, camera)
        peer = estimate_pose_opencv_only(points, pixels, camera)
        for est, tol in ((ours, 1e-6), (peer, 1e-9)):
            assert est.ok
            assert np.linalg.norm(est.position - cv_position) < tol
            assert quat_angle_between(est.attitude, cv_attitude) < tol
        # Both are the true pose; ours to round-off (OpenCV's LM stops earlier).
        assert np.linalg.norm(ours.position - position) < 1e-6
        assert quat_angle_between(ours.attitude, attitude) < 1e-8
        np.testing.assert_allclose(quat_to_dcm(ours.attitude), r_cv, atol=1e-8)


def test_estimate_pose_runs_from_threads(camera: PinholeCamera) -> None:
    frames = [scene(camera, 20 + i, noise_px=0.5) for i in range(8)]
    config = PnpConfig()
    serial = [estimate_pose(p, q, camera, config).position for p, q, _, _ in frames]

    def run(i: int) -> Array:
        p, q, _, _ = frames[i % len(frames)]
        return estimate_pose(p, q, camera, config).position

    with ThreadPoolExecutor(max_workers=4) as pool:
        threaded = list(pool.map(run, range(4 * len(frames))))
    for i, position in enumerate(threaded):
        np.testing.assert_array_equal(position, serial[i % len(frames)])


def make_dynamics() -> Dynamics:
    return Dynamics(SpacecraftParams(), Environment(gm_m3_s2=3.5))


def orbit_state() -> Array:
    r = 1000.0
    return make_state(
        [r, 0.0, 0.0], [0.0, np.sqrt(3.5 / r), 0.0], quat_exp([0.3, -1.2, 0.4]), [0.002, 0, 0.001]
    )


def test_ekf_predicts_updates_and_gates() -> None:
    dyn = make_dynamics()
    ekf = Ekf(dyn)
    assert not ekf.initialized
    with pytest.raises(CffdiError, match="initialize"):
        ekf.predict(np.zeros(3), 0.1)
    with pytest.raises(CffdiError, match="'x'"):
        ekf.initialize(np.zeros(12), np.eye(12))
    with pytest.raises(CffdiError, match="covariance"):
        ekf.initialize(orbit_state(), -np.eye(12))
    with pytest.raises(CffdiError, match="'covariance'"):
        ekf.initialize(orbit_state(), np.eye(6))

    truth = orbit_state()
    ekf.initialize(truth, np.diag(np.repeat([4.0, 1e-4, 1e-4, 1e-6], 3)))
    assert ekf.initialized and np.isnan(ekf.last_innovation_chi2)
    with pytest.raises(CffdiError, match="'dt'"):
        ekf.predict(np.zeros(3), float("inf"))
    ekf.predict(np.zeros(3), 0.1)
    truth = dyn.step(truth, np.zeros(3), 0.1)
    np.testing.assert_allclose(ekf.state, truth, atol=1e-12)
    assert ekf.state.shape == (13,) and ekf.covariance.shape == (12, 12)

    cov = np.diag(np.repeat([1.0, 1e-6], 3))
    good = PoseEstimate(PoseStatus.ok, truth[0:3] + 0.5, truth[6:10], cov)
    assert ekf.update_pose(good) == UpdateStatus.accepted
    assert 0.0 < ekf.last_innovation_chi2 < EkfConfig().gate_chi2
    predicted = ekf.state
    jump = PoseEstimate(PoseStatus.ok, truth[0:3] + np.array([0.0, 100.0, 0.0]), truth[6:10], cov)
    assert ekf.update_pose(jump) == UpdateStatus.rejected
    failed = PoseEstimate(PoseStatus.ransac_failed, truth[0:3], truth[6:10], cov)
    assert ekf.update_pose(failed) == UpdateStatus.skipped
    np.testing.assert_array_equal(ekf.state, predicted)
    assert np.all(np.linalg.eigvalsh(ekf.covariance) > 0.0)
    with pytest.raises(CffdiError, match="'covariance'"):
        PoseEstimate(PoseStatus.ok, np.zeros(3), [1.0, 0, 0, 0], np.triu(np.ones((6, 6))))
    with pytest.raises(CffdiError, match="'attitude'"):
        PoseEstimate(PoseStatus.ok, np.zeros(3), np.zeros(4), np.eye(6))


def test_ekf_fuses_estimate_pose_on_a_simulated_flight(camera: PinholeCamera) -> None:
    """Poses from projected landmarks along an orbit: the filter beats the single-frame error."""
    dyn = make_dynamics()
    rng = np.random.default_rng(5)
    u = rng.normal(size=(3000, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    landmarks = 170.0 * rng.uniform(0.85, 1.15, (len(u), 1)) * u
    # Looking at the centre; over 15 s the orbit turns the line of sight by 0.05 degrees only.
    p0 = np.array([1000.0, 0.0, 0.0])
    truth = make_state(p0, [0.0, np.sqrt(3.5 / 1000.0), 0.0], look_at(p0), np.zeros(3))
    ekf = Ekf(dyn, EkfConfig())
    ekf.initialize(truth, np.diag(np.repeat([25.0, 1e-4, 1e-4, 1e-6], 3)))
    frame_errors, filter_errors = [], []
    for frame in range(150):
        for _ in range(5):
            truth = dyn.step(truth, np.zeros(3), 0.02)
            ekf.predict(np.zeros(3), 0.02)
        pc = PinholeCamera.to_camera_frame(landmarks, truth[0:3], truth[6:10])
        facing = np.einsum("ij,ij->i", u, truth[0:3] - landmarks) > 0.0
        visible = facing & camera.in_fov(pc)
        pixels = camera.project(pc[visible]) + rng.normal(0.0, 0.5, (int(visible.sum()), 2))
        est = estimate_pose(landmarks[visible], pixels, camera, HALF_PIXEL_PNP, ekf.state)
        assert est.ok
        assert ekf.update_pose(est) != UpdateStatus.skipped
        if frame >= 100:
            frame_errors.append(np.linalg.norm(est.position - truth[0:3]))
            filter_errors.append(np.linalg.norm(ekf.state[0:3] - truth[0:3]))
    rms_frame = np.sqrt(np.mean(np.square(frame_errors)))
    rms_filter = np.sqrt(np.mean(np.square(filter_errors)))
    assert rms_filter < 0.5 * rms_frame
