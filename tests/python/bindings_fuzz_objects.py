"""Valid instances of the classes of ``cffdi._core`` for the fuzzing (bindings_fuzz.py): each
built fresh, from the default scenario's simulation where a class needs one."""

from __future__ import annotations

import pickle
from collections.abc import Callable
from functools import cache
from typing import Any

import numpy as np

from cffdi import _core


def classes() -> dict[str, type]:
    """The bound classes by name."""
    return {
        k: v
        for k, v in vars(_core).items()
        if isinstance(v, type) and v.__module__ == "cffdi._core"
    }


@cache
def _simulation() -> Any:
    from cffdi.scenario import Scenario
    from cffdi.simulation import build_simulation

    return build_simulation(Scenario())


def _sampler(samples: int = 4) -> Any:
    from cffdi.sampler import make_sampler

    return make_sampler(_simulation(), (0.35, 1.0), samples)


def _map() -> Any:
    return _simulation().landmark_map


def _ray_caster() -> Any:
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]) * 500.0
    return _core.MeshRayCaster(v, np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]))


def _state() -> np.ndarray:
    x = np.zeros(13)
    x[0:3] = (0.0, 0.0, -1000.0)
    x[6] = 1.0
    return x


def _draws(seed: int) -> np.ndarray:
    return np.random.default_rng(seed).normal(size=(40, 6))


def _gaussian() -> Any:
    return _core.GaussianModel(np.zeros(6), np.eye(6))


def _diagnoser() -> Any:
    return _core.Diagnoser(_sampler(), [_core.FaultKind.none, _core.FaultKind.sensor_damage])


def _scored() -> Any:
    diagnoser = _diagnoser()
    sun = _simulation().sun_direction
    covariance = np.eye(12) * 1e-6
    return diagnoser.score_control(_state(), covariance, np.zeros(3), sun, _core.Rng(0))


def _planner() -> Any:
    config = _core.PlannerConfig(simulations=2, hold_frames=1)
    return _core.MctsPlanner(config, _core.NadirPointingController(_simulation().dynamics))


def _planned() -> Any:
    planner = _planner()
    sun = _simulation().sun_direction
    plan = planner.plan(_diagnoser(), _state(), np.eye(12) * 1e-6, sun)
    return planner, plan


def _initialised_pipeline() -> Any:
    pipeline = _simulation().make_pipeline()
    pipeline.initialize(_simulation().initial_state, np.eye(12))
    return pipeline


# Values of the arguments typed Any, by name.
NAMED_VALUES: dict[str, Callable[[], Any]] = {
    "healthy_per_control": lambda: [_draws(0), _draws(1)],
    "hypotheses": lambda: [_core.FaultKind.none, _core.FaultKind.sensor_damage],
    "weights": lambda: np.array([0.5, 0.5]),
    "log_likelihoods": lambda: np.zeros(2),
    "test_noise": lambda: np.full(6, 0.1),
}


# Valid instances of the classes whose constructor needs arguments.
_BUILDERS: dict[str, Callable[[], Any]] = {
    "PinholeCamera": lambda: _simulation().camera,
    "Environment": lambda: _core.Environment(gm_m3_s2=4.46e5),
    "Dynamics": lambda: _simulation().dynamics,
    "NadirPointingController": lambda: _core.NadirPointingController(_simulation().dynamics),
    "LandmarkMap": _map,
    "Detections": lambda: _core.Detections(np.zeros((2, 2)), np.array([0, -1])),
    "MeshRayCaster": _ray_caster,
    "Ekf": lambda: _core.Ekf(_simulation().dynamics),
    "ReliabilityContext": lambda: _core.ReliabilityContext(_map(), _simulation().camera),
    "ReliabilityTest": _core.make_feature_count_test,
    "ReliabilityRegistry": lambda: _simulation().make_pipeline().registry,
    "PipelineConfig": lambda: _simulation().pipeline_config,
    "PerceptionPipeline": lambda: _simulation().make_pipeline(),
    "GaussianModel": _gaussian,
    "GaussianMixture": lambda: _core.mixture_of([_gaussian()]),
    "KernelDensity": lambda: _core.fit_kde(np.random.default_rng(0).normal(size=(40, 6))),
    "EffectDistribution": lambda: _core.effect_distribution([_draws(0)]),
    "FrameResult": lambda: _initialised_pipeline().process(np.zeros((0, 2)), 0.1),
    "InformationMetrics": lambda: _core.information_metrics(
        [_gaussian(), _gaussian()], _core.mixture_of([_gaussian()]), 10, _core.Rng(0)
    ),
    "PassiveFdiResult": lambda: _core.PassiveFdi().step(np.zeros(4)),
    "PoseCorrection": lambda: _core.correct_with_pose(
        _state(), np.eye(12), _core.PoseEstimate(), 22.46
    ),
    "CounterfactualSampler": _sampler,
    "Diagnoser": _diagnoser,
    "ControlScore": _scored,
    "MctsPlanner": _planner,
    "Plan": lambda: _planned()[1],
    "PlanNode": lambda: _planned()[0].node(0),
    "FaultKind": lambda: _core.FaultKind.sensor_damage,
    "WindowShape": lambda: _core.WindowShape(0),
    "PoseStatus": lambda: _core.PoseStatus(0),
    "UpdateStatus": lambda: _core.UpdateStatus(0),
    "BandwidthRule": lambda: _core.BandwidthRule(0),
    "DensityModel": lambda: _core.DensityModel(0),
}


def valid_instance(name: str) -> Any:
    """A fresh, valid instance of the bound class `name`."""
    builder = _BUILDERS.get(name)
    obj = builder() if builder else classes()[name]()
    # Shared objects (the simulation's) are copied where they can be, so no call changes them.
    if name in ("PinholeCamera", "Dynamics", "LandmarkMap", "PipelineConfig"):
        try:
            obj = pickle.loads(pickle.dumps(obj))
        except Exception:
            pass
    return obj
