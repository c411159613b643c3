"""The C++ structs' defaults, as the scenario's keys read them.

DESIGN.md: a config's defaults live in its C++ struct and every other layer reads them from
there. The sections take each such key's default from the instances below instead of
restating the number; tests/python/test_scenario_defaults.py checks every key against
``cffdi._core``.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from cffdi import _core

SPACECRAFT = _core.SpacecraftParams()
# G M has no default (it is the body's); any positive value gives the other fields' defaults.
ENVIRONMENT = _core.Environment(gm_m3_s2=1.0)
GAINS = _core.AttitudeGains()
DETECTION = _core.GeometricDetectionConfig()
ASSOCIATION = _core.AssociationConfig()
PNP = _core.PnpConfig()
EKF = _core.EkfConfig()
RELIABILITY = _core.ReliabilityConfig()
WINDOW = _core.IlluminationWindow()
IMAGE_NOISE = _core.ImageNoiseConfig()
COUNTERFACTUAL = _core.CounterfactualConfig()
DIAGNOSER = _core.DiagnoserConfig()
PLANNER = _core.PlannerConfig()
VARIANT = _core.FaultVariant()


def floats(values: Iterable[Any]) -> tuple[float, ...]:
    """A numpy vector of the bindings as the tuple of Python floats a vector key holds."""
    return tuple(float(v) for v in values)


def diagonal(matrix: Any) -> tuple[float, float, float]:
    """The principal moments of a diagonal inertia matrix."""
    return (float(matrix[0][0]), float(matrix[1][1]), float(matrix[2][2]))


def enum_name(value: Any) -> str:
    """An enum value of the bindings as the scenario's lower-case choice."""
    return str(value.name).lower()


def camera_rate_hz() -> float:
    """The frame rate of the sampler's default frame: steps_per_frame steps of dt."""
    return 1.0 / (COUNTERFACTUAL.steps_per_frame * COUNTERFACTUAL.dt)


__all__ = [
    "ASSOCIATION",
    "COUNTERFACTUAL",
    "DETECTION",
    "DIAGNOSER",
    "EKF",
    "ENVIRONMENT",
    "GAINS",
    "IMAGE_NOISE",
    "PLANNER",
    "PNP",
    "RELIABILITY",
    "SPACECRAFT",
    "VARIANT",
    "WINDOW",
    "camera_rate_hz",
    "diagonal",
    "enum_name",
    "floats",
]
