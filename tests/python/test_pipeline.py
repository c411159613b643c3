"""The perception pipeline through the bindings: statuses the caller can act on, never a crash."""

from __future__ import annotations

import numpy as np
import pytest

from cffdi import CffdiError, PoseStatus, UpdateStatus
from cffdi.simulation import Simulation


@pytest.fixture
def pipeline(default_simulation: Simulation):
    p = default_simulation.make_pipeline()
    p.initialize(default_simulation.initial_state, np.eye(12) * 1e-4)
    return p


@pytest.mark.parametrize("count", [0, 1, 3])
def test_too_few_correspondences_is_a_status(pipeline, count: int) -> None:
    before = pipeline.estimate.copy()
    result = pipeline.process(np.full((count, 2), 256.0), 0.0)
    assert result.pose.status == PoseStatus.too_few_correspondences
    assert result.update == UpdateStatus.skipped
    np.testing.assert_array_equal(result.estimate, before)


@pytest.mark.parametrize("value", [0, 255])
def test_blank_images_give_no_features_and_no_pose(pipeline, value: int) -> None:
    result = pipeline.process_image(np.full((512, 512), value, dtype=np.uint8), 0.0)
    assert result.detections == 0
    assert not result.pose.ok
    assert result.update == UpdateStatus.skipped


def test_bad_arguments_raise_naming_them(pipeline) -> None:
    with pytest.raises(CffdiError, match="image"):
        pipeline.process_image(np.zeros((512, 512), dtype=np.float32), 0.0)
    with pytest.raises(CffdiError, match="image"):
        pipeline.process_image(np.zeros((64, 64), dtype=np.uint8), 0.0)
    with pytest.raises(CffdiError, match="pixels"):
        pipeline.process(np.zeros((5, 3)), 0.0)
    with pytest.raises(CffdiError, match="pixels"):
        pipeline.process(np.full((5, 2), np.nan), 0.0)


def test_a_nan_pose_is_a_status(default_simulation: Simulation) -> None:
    from cffdi import PnpConfig, estimate_pose

    points = default_simulation.landmarks.points[:10]
    pixels = np.full((10, 2), 200.0)
    pixels[3] = np.nan
    pose = estimate_pose(points, pixels, default_simulation.camera, PnpConfig())
    assert pose.status == PoseStatus.non_finite
    ekf_pipeline = default_simulation.make_pipeline()
    ekf_pipeline.initialize(default_simulation.initial_state, np.eye(12) * 1e-4)
    # A frame whose detections all fall outside the gate leaves the filter as predicted.
    result = ekf_pipeline.process(np.array([[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]]), 0.0)
    assert result.update == UpdateStatus.skipped
