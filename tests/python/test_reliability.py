"""Reliability tests from Python: the registry, the frames, and tests written in Python evaluated
next to the C++ ones."""

from __future__ import annotations

import gc
import pickle

import numpy as np
import pytest

from cffdi._core import (
    FrameRecord,
    GeometricDetectionConfig,
    LandmarkMap,
    PinholeCamera,
    PoseStatus,
    ReliabilityConfig,
    ReliabilityContext,
    ReliabilityRegistry,
    ReliabilityTest,
    _benchmark_reliability,
    make_feature_count_test,
    make_interframe_test,
    make_state,
    quat_exp,
    state_difference,
)
from cffdi.errors import CffdiError

CAMERA = PinholeCamera.from_fov(512, 512, np.radians(30.0), 0.04)
POINTS = np.array([[10.0, 20.0, 1000.0], [-30.0, 5.0, 800.0], [50.0, -40.0, 1200.0]])
NORMALS = np.tile([0.0, 0.0, -1.0], (3, 1))
MAP = LandmarkMap(POINTS, NORMALS, np.full(3, 0.5))
SCALES = np.array([15.0, 5.0, 20.0, 1.0, 2.0, 0.02])


def state(p: list[float], v: list[float], rotvec: list[float], w: list[float]) -> np.ndarray:
    return make_state(np.array(p), np.array(v), quat_exp(np.array(rotvec)), np.array(w))


X_OLD = state([0, 0, 0], [0.1, 0, 0], [0, 0, 0], [0, 0, 0.01])
X_NOW = state([1, 0, 0], [0.1, 0.2, 0], [0, 0, 0.001], [0, 0, 0.02])


def window() -> list[FrameRecord]:
    old = FrameRecord(
        time_s=0.0,
        estimate=X_OLD,
        pixels=[[300, 200], [250, 260], [100, 100]],
        landmarks=[0, 1, -1],
    )
    now = FrameRecord(
        time_s=0.1,
        estimate=X_NOW,
        pixels=[[299, 200], [100.0005, 100], [50, 50]],
        landmarks=[0, -1, 2],
    )
    return [old, now]


class TimeSpan(ReliabilityTest):
    """A test written in Python: the time spanned by the window, and what it saw of the context."""

    def __init__(self) -> None:
        super().__init__()
        self.seen: list[tuple[int, int]] = []
        self.contexts: list[ReliabilityContext] = []

    def name(self) -> str:
        return "time_span"

    def statistic(self, window: list[FrameRecord], context: ReliabilityContext) -> float:
        self.seen.append((context.map.size, context.camera.height))
        self.contexts.append(context)
        return window[-1].time_s - window[0].time_s


class ManyFeatures(ReliabilityTest):
    def name(self) -> str:
        return "detections"

    def higher_is_healthy(self) -> bool:
        return True

    def statistic(self, window: list[FrameRecord], context: ReliabilityContext) -> float:
        return float(len(window[-1].landmarks))


def test_paper_registry_on_a_hand_built_window() -> None:
    registry = ReliabilityRegistry.paper()
    assert registry.window == 2
    assert registry.size == len(registry) == 6
    assert registry.names == [
        "feature_count",
        "stationary_pixels",
        "ego_motion",
        "sharpness",
        "optical_flow",
        "interframe",
    ]
    np.testing.assert_array_equal(registry.scales, SCALES)
    s = registry.statistics(window(), MAP, CAMERA)
    assert s[0] == 2.0  # landmarks 0 and 2
    assert s[1] == 1.0  # (100.0005, 100) stayed within the 1e-3 px tolerance
    np.testing.assert_allclose(
        s[2], np.linalg.norm(X_NOW[3:6]) + np.sqrt(2) * 512 * np.linalg.norm(X_NOW[10:13]), 1e-12
    )
    weights = np.repeat(ReliabilityConfig().interframe_weights, 3)
    np.testing.assert_allclose(
        s[5], np.linalg.norm(weights * state_difference(X_NOW, X_OLD)), rtol=1e-12
    )
    r = registry.evaluate(window(), MAP, CAMERA)
    expected = np.tanh(s / SCALES)
    expected[0] = 1.0 - expected[0]
    np.testing.assert_allclose(r, expected, rtol=1e-14)
    np.testing.assert_allclose(registry.normalise(s), r, rtol=0)


def test_a_python_test_is_evaluated_with_the_cpp_ones() -> None:
    registry = ReliabilityRegistry.paper()
    span = TimeSpan()
    registry.add(span, 0.5)
    registry.add(ManyFeatures(), 10.0)  # the registry alone keeps this one alive
    gc.collect()
    assert registry.names[-2:] == ["time_span", "detections"]
    s = registry.statistics(window(), MAP, CAMERA)
    paper = ReliabilityRegistry.paper().statistics(window(), MAP, CAMERA)
    np.testing.assert_array_equal(s[:6], paper)
    np.testing.assert_allclose(s[6:], [0.1, 3.0], rtol=1e-12)
    r = registry.evaluate(window(), MAP, CAMERA)
    np.testing.assert_allclose(r[6], np.tanh(0.1 / 0.5), rtol=1e-12)
    np.testing.assert_allclose(r[7], 1.0 - np.tanh(3.0 / 10.0), rtol=1e-12)
    assert span.seen[0] == (3, 512)


def test_a_python_test_is_called_back_with_the_gil_released() -> None:
    # The benchmark loop runs in C++ without the GIL; the trampoline must take it back.
    registry = ReliabilityRegistry.paper()
    span = TimeSpan()
    registry.add(span, 1.0)
    x0 = state([0, 0, -1000], [0, 0, 0], [0, 0, 0], [0, 0, 0])
    out = _benchmark_reliability(
        MAP, CAMERA, x0, x0, [0, 0, -1], GeometricDetectionConfig(), registry, 3
    )
    assert len(span.seen) == 3
    np.testing.assert_allclose(out["reliability"][6], np.tanh(0.1), rtol=1e-12)


def test_a_lent_context_stays_safe_after_the_call() -> None:
    registry = ReliabilityRegistry(2)
    span = TimeSpan()
    registry.add(span, 1.0)
    registry.evaluate(window(), MAP, CAMERA)
    kept = span.contexts[0]
    assert kept.map.size == 3  # read during the call: a valid copy
    np.testing.assert_array_equal(kept.map.points, POINTS)

    class Lazy(ReliabilityTest):
        def __init__(self) -> None:
            super().__init__()
            self.context: ReliabilityContext | None = None

        def name(self) -> str:
            return "lazy"

        def statistic(self, window: list[FrameRecord], context: ReliabilityContext) -> float:
            self.context = context
            return 0.0

    lazy = Lazy()
    other = ReliabilityRegistry(2)
    other.add(lazy, 1.0)
    other.evaluate(window(), MAP, CAMERA)
    assert lazy.context is not None
    with pytest.raises(CffdiError, match="no longer valid"):
        _ = lazy.context.camera


def test_python_test_errors_surface() -> None:
    class Raises(ReliabilityTest):
        def name(self) -> str:
            return "raises"

        def statistic(self, window: list[FrameRecord], context: ReliabilityContext) -> float:
            raise KeyError("from python")

    class Wrong(ReliabilityTest):
        def name(self) -> str:
            return "wrong"

        def statistic(self, window: list[FrameRecord], context: ReliabilityContext) -> float:
            return "high"  # type: ignore[return-value]

    class Nameless(ReliabilityTest):
        pass

    registry = ReliabilityRegistry(2)
    registry.add(Raises(), 1.0)
    with pytest.raises(KeyError, match="from python"):
        registry.evaluate(window(), MAP, CAMERA)
    registry = ReliabilityRegistry(2)
    registry.add(Wrong(), 1.0)
    with pytest.raises(CffdiError, match="float"):
        registry.evaluate(window(), MAP, CAMERA)
    with pytest.raises(CffdiError, match="name"):
        ReliabilityRegistry(2).add(Nameless(), 1.0)


def test_cpp_tests_are_callable_from_python() -> None:
    context = ReliabilityContext(MAP, CAMERA)
    assert context.map.size == 3
    feature_count = make_feature_count_test()
    assert feature_count.name() == "feature_count"
    assert feature_count.higher_is_healthy()
    assert feature_count.statistic(window(), context) == 2.0
    np.testing.assert_allclose(
        make_interframe_test().statistic(window(), context),
        np.linalg.norm(state_difference(X_NOW, X_OLD)),
        rtol=1e-12,
    )
    with pytest.raises(CffdiError, match="2 frames"):
        make_interframe_test().statistic(window()[:1], context)
    with pytest.raises(TypeError):
        ReliabilityContext(MAP, MAP)  # type: ignore[arg-type]


def test_registry_errors() -> None:
    registry = ReliabilityRegistry.paper()
    with pytest.raises(CffdiError, match="null"):
        registry.add(None, 1.0)  # type: ignore[arg-type]
    with pytest.raises(CffdiError, match="scale"):
        registry.add(TimeSpan(), 0.0)
    with pytest.raises(CffdiError, match="feature_count"):
        registry.add(make_feature_count_test(), 1.0)
    assert registry.size == 6
    with pytest.raises(CffdiError, match="window"):
        registry.evaluate(window()[:1], MAP, CAMERA)
    with pytest.raises(CffdiError, match="window"):
        registry.evaluate([window()[0], 3], MAP, CAMERA)  # type: ignore[list-item]
    with pytest.raises(CffdiError, match="window"):
        registry.evaluate("frames", MAP, CAMERA)  # type: ignore[arg-type]
    with pytest.raises(CffdiError, match="statistics"):
        registry.normalise(np.zeros(5))
    with pytest.raises(CffdiError, match="window"):
        ReliabilityRegistry(0)
    bad = window()
    bad[1].landmarks = [0, 7, 1]
    with pytest.raises(CffdiError, match="landmark 7"):
        registry.evaluate(bad, MAP, CAMERA)


def test_frame_record_and_config_checks_and_pickle() -> None:
    f = FrameRecord(pixels=np.zeros((2, 2)))
    np.testing.assert_array_equal(f.landmarks, [-1, -1])
    assert f.landmarks.dtype == np.int64
    with pytest.raises(CffdiError, match="landmarks"):
        FrameRecord(pixels=np.zeros((2, 2)), landmarks=[0])
    with pytest.raises(CffdiError, match="landmarks"):
        FrameRecord(pixels=np.zeros((1, 2)), landmarks=[-2])
    with pytest.raises(CffdiError, match="estimate"):
        FrameRecord(estimate=np.zeros(12))
    with pytest.raises(CffdiError, match="pixels"):
        FrameRecord(pixels=np.full((1, 2), np.nan))
    with pytest.raises(CffdiError, match="pose_status"):
        FrameRecord(pose_status=0)  # type: ignore[arg-type]
    assert FrameRecord(pose_status=PoseStatus.ransac_failed).pose_status == PoseStatus.ransac_failed
    g = pickle.loads(pickle.dumps(window()[1]))
    np.testing.assert_array_equal(g.pixels, window()[1].pixels)
    np.testing.assert_array_equal(g.landmarks, [0, -1, 2])
    np.testing.assert_array_equal(g.estimate, X_NOW)
    assert g.pose_status == window()[1].pose_status

    config = ReliabilityConfig(scales=2 * SCALES, stationary_tolerance_px=0.1)
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(config)).scales, 2 * SCALES)
    np.testing.assert_array_equal(ReliabilityRegistry.paper(config).scales, 2 * SCALES)
    with pytest.raises(CffdiError, match="scales"):
        ReliabilityConfig(scales=np.zeros(6))
    with pytest.raises(CffdiError, match="scales"):
        ReliabilityConfig(scales=np.ones(5))
    with pytest.raises(CffdiError, match="stationary_tolerance_px"):
        ReliabilityConfig(stationary_tolerance_px=-1.0)
