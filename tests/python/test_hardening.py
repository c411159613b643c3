"""Bad use of the bindings gives a clear error, never a crash, a hang or a silent bad value."""

from __future__ import annotations

import pickle
import subprocess
import sys
import threading

import numpy as np
import pytest

import cffdi._core as core
from cffdi._core import (
    MAX_SPURIOUS_RATE,
    CounterfactualSampler,
    Detections,
    Environment,
    FaultKind,
    FaultScenario,
    FrameRecord,
    IlluminationWindow,
    ImageDetectionConfig,
    ReliabilityRegistry,
    ReliabilityTest,
    Rng,
    SpacecraftParams,
    detect_corners,
)
from cffdi.distributions import FAULT_KINDS, make_sampler
from cffdi.errors import CffdiError
from cffdi.simulation import Simulation

# Attributes every Python object has, which never reach the C++ value.
_PYTHON_ATTRIBUTES = frozenset(dir(object)) | {
    "__dict__",
    "__module__",
    "__weakref__",
    "__members__",
}


def _bound_classes() -> list[type]:
    return [v for v in vars(core).values() if isinstance(v, type) and v.__module__ == "cffdi._core"]


def _uninitialised_use(cls: type) -> list[str]:
    """Names of cls's methods and properties used on cls.__new__(cls) that did not refuse it."""
    obj = cls.__new__(cls)  # type: ignore[call-overload]
    accepted = []
    for name, member in vars(cls).items():
        if name in _PYTHON_ATTRIBUTES - {"__repr__", "__hash__", "__eq__"} or name in {
            "__setstate__",
            "__init__",
        }:
            continue
        if isinstance(member, (staticmethod, classmethod)) or not (
            isinstance(member, property) or callable(member)
        ):
            continue
        try:
            if isinstance(member, property):
                getattr(obj, name)
            else:
                getattr(obj, name)()
        except TypeError as e:
            # A method that takes arguments fails on its arity before it reads the object.
            if "not initialised" not in str(e) and "incompatible function arguments" not in str(e):
                accepted.append(f"{name}: {e}")
            continue
        except CffdiError as e:
            accepted.append(f"{name}: {e}")
            continue
        accepted.append(name)
    return accepted


def test_every_class_refuses_an_uninitialised_instance() -> None:
    classes = _bound_classes()
    assert len(classes) > 40
    for cls in classes:
        assert _uninitialised_use(cls) == [], cls.__name__
        if "__getstate__" in vars(cls):
            with pytest.raises(TypeError, match=f"{cls.__name__} is not initialised"):
                pickle.dumps(cls.__new__(cls))  # type: ignore[call-overload]


def test_uninitialised_instances_as_arguments_and_the_reported_reproducers() -> None:
    with pytest.raises(TypeError, match="PassiveFdi is not initialised"):
        core.PassiveFdi.__new__(core.PassiveFdi).reset()
    with pytest.raises(TypeError, match="ReliabilityContext is not initialised"):
        _ = core.ReliabilityContext.__new__(core.ReliabilityContext).map
    with pytest.raises(TypeError, match="LandmarkMap is not initialised"):
        len(core.LandmarkMap.__new__(core.LandmarkMap))
    with pytest.raises(TypeError, match="SpacecraftParams is not initialised"):
        core.Dynamics(SpacecraftParams.__new__(SpacecraftParams), Environment(1.0))
    # __setstate__ is how pickle initialises an instance made by __new__: it still works.
    f = FaultScenario.__new__(FaultScenario)
    f.__setstate__(FaultScenario().__getstate__())
    assert f.kind == FaultKind.none


def test_detect_corners_bounds_min_distance() -> None:
    image = np.random.default_rng(0).integers(0, 256, (64, 64)).astype(np.uint8)
    assert len(detect_corners(image, ImageDetectionConfig(min_distance_px=1e4))) > 0
    with pytest.raises(CffdiError, match="min_distance_px"):
        ImageDetectionConfig(min_distance_px=2.5e9)
    config = ImageDetectionConfig()
    with pytest.raises(CffdiError, match="min_distance_px"):
        config.min_distance_px = 3e9
    assert config.min_distance_px == 4.0  # a refused value changes nothing
    with pytest.raises(CffdiError, match="min_distance_px"):
        ImageDetectionConfig.__new__(ImageDetectionConfig).__setstate__((1500, 0.01, 3e9, 5, True))


def test_values_that_keep_a_run_finite_are_bounded() -> None:
    f = FaultScenario()
    f.spurious_rate = MAX_SPURIOUS_RATE
    with pytest.raises(CffdiError, match="spurious_rate"):
        f.spurious_rate = 1e9
    assert f.spurious_rate == MAX_SPURIOUS_RATE
    with pytest.raises(CffdiError, match="'n'"):
        Rng(0).discard(2**40)
    Rng(0).discard(1000)
    with pytest.raises(CffdiError, match="image size"):
        core.PinholeCamera.from_fov(100_000, 64, 1.0, 0.01)


def test_setters_and_setstate_run_validate() -> None:
    w = IlluminationWindow()
    with pytest.raises(CffdiError, match="low < high"):
        w.low = 0.99
    with pytest.raises(CffdiError, match="low < high"):
        w.high = 0.01
    assert (w.low, w.high) == (0.08, 0.97)
    state = SpacecraftParams().__getstate__()
    with pytest.raises(CffdiError, match="mass_kg"):
        SpacecraftParams.__new__(SpacecraftParams).__setstate__((-1.0, *state[1:]))
    with pytest.raises(CffdiError, match="gm_m3_s2"):
        Environment.__new__(Environment).__setstate__((-5.0, np.ones(3), 1.0, True))
    with pytest.raises(CffdiError, match="truth_landmark"):
        Detections.__new__(Detections).__setstate__((np.zeros((3, 2)), np.arange(5)))
    with pytest.raises(CffdiError, match="FaultKind"):
        FaultKind(99)
    with pytest.raises(CffdiError, match="FaultKind"):
        FaultKind.__new__(FaultKind).__setstate__(99)
    assert pickle.loads(pickle.dumps(FaultKind.sensor_damage)) == FaultKind.sensor_damage
    state = FaultScenario().__getstate__()
    with pytest.raises(CffdiError, match="FaultKind"):
        FaultScenario.__new__(FaultScenario).__setstate__((99, *state[1:]))
    # Every config round-trips through pickle and its validate().
    for cls in _bound_classes():
        if hasattr(cls, "validate") and hasattr(cls, "__getstate__"):
            try:
                obj = cls()
            except TypeError:
                continue
            obj.validate()
            pickle.loads(pickle.dumps(obj)).validate()


def test_reliability_outputs_are_checked() -> None:
    registry = ReliabilityRegistry.paper()
    with pytest.raises(CffdiError, match="feature_count"):
        registry.normalise(-np.ones(6))
    r = registry.normalise(np.ones(6))
    assert ((r >= 0.0) & (r <= 1.0)).all()

    class NanTest(ReliabilityTest):
        def name(self) -> str:
            return "nan"

        def statistic(self, window: object, context: object) -> float:
            return float("nan")

    registry = ReliabilityRegistry(1)
    registry.add(NanTest(), 1.0)
    camera = core.PinholeCamera.from_fov(64, 64, 1.0, 0.01)
    landmarks = core.LandmarkMap(np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]), np.ones(1))
    with pytest.raises(CffdiError, match="'nan' returned nan"):
        registry.evaluate([FrameRecord()], landmarks, camera)


def test_one_sampler_from_four_threads_errors_instead_of_crashing(
    default_simulation: Simulation,
) -> None:
    sampler: CounterfactualSampler = make_sampler(default_simulation, 1.0, 30)
    sim = default_simulation
    errors: list[str] = []
    done: list[int] = []

    def work(seed: int) -> None:
        rng = Rng(seed)
        for _ in range(5):
            try:
                sampler.sample_all(
                    sim.initial_state,
                    np.zeros((12, 12)),
                    np.zeros(3),
                    list(FAULT_KINDS),
                    sim.sun_direction,
                    rng,
                )
                done.append(seed)
            except CffdiError as e:
                errors.append(str(e))

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(done) + len(errors) == 20
    assert all("in use by another thread; use one per thread" in e for e in errors)


def test_a_shared_rng_is_refused_while_another_thread_draws_from_it() -> None:
    # In a child process, so that a regression crashes it and not the test session.
    code = """
import threading, numpy as np
from cffdi._core import FaultScenario, ImageNoiseConfig, Rng, apply_image_effects
from cffdi.errors import CffdiError
rng, image, noise, errors = Rng(0), np.zeros((1024, 1024), np.uint8), ImageNoiseConfig(), []
def work():
    for _ in range(20):
        try:
            apply_image_effects(image, FaultScenario(), noise, rng)
        except CffdiError as e:
            errors.append(str(e))
threads = [threading.Thread(target=work) for _ in range(4)]
[t.start() for t in threads]
[t.join() for t in threads]
assert all("Rng is in use by another thread" in e for e in errors), errors
"""
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_ransac_iterations_are_bounded() -> None:
    core.PnpConfig(ransac_iterations=core.MAX_RANSAC_ITERATIONS)
    with pytest.raises(CffdiError, match="ransac_iterations"):
        core.PnpConfig(ransac_iterations=2**31 - 1)


def _pickled_by_hand() -> list[object]:
    """One valid instance of each class whose pickle is written out in its bind file."""
    camera = core.PinholeCamera.from_fov(64, 64, 0.5, 0.01)
    points = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    return [
        Rng(3),
        core.GaussianModel(np.zeros(2), np.eye(2)),
        camera,
        core.PoseEstimate(),
        core.DiagnoserConfig(),
        core.Dynamics(SpacecraftParams(), Environment(1.0)),
        FaultScenario(),
        core.LandmarkMap(points, points, np.full(3, 0.5)),
        Detections(np.zeros((2, 2)), np.array([0, -1])),
        FrameRecord(),
    ]


@pytest.mark.parametrize("obj", _pickled_by_hand(), ids=lambda o: type(o).__name__)
def test_a_pickled_state_entry_of_the_wrong_type_is_a_clean_error(obj: object) -> None:
    # Found by scripts/fuzz_bindings.py: pybind11's RuntimeError "Unable to cast Python instance
    # of type <class 'float'> to C++ type '?'", e.g. for Rng.__setstate__((1e12,)).
    cls = type(obj)
    state = obj.__getstate__()  # type: ignore[attr-defined]
    for i in range(len(state)):
        tampered = (*state[:i], object(), *state[i + 1 :])
        with pytest.raises(CffdiError, match=r"argument '\w+'"):
            cls.__new__(cls).__setstate__(tampered)  # type: ignore[call-overload]
    with pytest.raises(CffdiError, match=f"argument 'state': not a pickled {cls.__name__}"):
        cls.__new__(cls).__setstate__((*state, 0))  # type: ignore[call-overload]


def test_the_fuzzed_pickled_rng_names_its_state() -> None:
    with pytest.raises(CffdiError, match="an entry of a pickled Rng has the wrong type"):
        Rng.__new__(Rng).__setstate__((1e12,))


def test_a_landmark_map_pickles_to_an_equal_map(default_simulation: Simulation) -> None:
    # Found by the fuzzing: the constructor divided every normal by its norm again, so the
    # unpickled map's normals differed from the map's by an ulp.
    m = default_simulation.landmark_map
    copy = pickle.loads(pickle.dumps(m))
    for a, b in zip(m.__getstate__(), copy.__getstate__(), strict=True):
        assert np.array_equal(a, b)


def test_rng_discard_is_bounded_to_about_a_second() -> None:
    # Found by the fuzzing: discard(2**31) ran for more than 10 s (5 ns an output).
    with pytest.raises(CffdiError, match=r"argument 'n': must lie in \[0, 2\*\*28\]"):
        Rng(0).discard(2**28 + 1)


def test_an_uninitialised_ray_caster_is_refused_by_the_sampler(
    default_simulation: Simulation,
) -> None:
    # Found by the fuzzing: the shared_ptr argument gave pybind11's RuntimeError "Unable to cast
    # from non-held to held instance".
    sim = default_simulation
    args = (
        sim.landmark_map,
        sim.camera,
        sim.dynamics,
        sim.pipeline_config,
        sim.make_pipeline().registry,
        sim.healthy_window,
    )
    uninitialised = core.MeshRayCaster.__new__(core.MeshRayCaster)
    with pytest.raises(TypeError, match="MeshRayCaster is not initialised"):
        CounterfactualSampler(*args, caster=uninitialised)
    sampler = CounterfactualSampler(*args, caster=sim.ray_caster)
    assert sampler.caster is sim.ray_caster
    assert CounterfactualSampler(*args).caster is None
