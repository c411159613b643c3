"""Scenario files: TOML read with ``tomllib``, validated against one schema.

The schema is the set of frozen dataclasses in :mod:`cffdi.scenario.sections`; each field
carries its type, default, range, unit and doc, and the loader, ``docs/scenario.md`` and
``scenarios/default.toml`` are all derived from it.  Typical use::

    from cffdi.scenario import load_scenario
    scenario = load_scenario("scenarios/default.toml")
    scenario.camera.width, scenario.world.shape, scenario.sun.direction

Every failure is a :class:`~cffdi.errors.ScenarioError` listing all problems at once.
This package imports nothing heavy (no numpy), so ``cffdi validate`` starts fast.
"""

from cffdi.errors import ScenarioError
from cffdi.scenario.docs import schema_markdown, to_toml
from cffdi.scenario.load import (
    load_scenario,
    parse_overrides,
    scenario_from_dict,
    validate_file,
    with_named_overrides,
    with_overrides,
)
from cffdi.scenario.schema import CROSS_CHECKS, CrossCheck, Spec
from cffdi.scenario.sections import (
    CameraConfig,
    ControllerConfig,
    NoiseConfig,
    OrbitConfig,
    Scenario,
    SimulationConfig,
    SpacecraftConfig,
    SunConfig,
    WorldConfig,
)

__all__ = [
    "CROSS_CHECKS",
    "CameraConfig",
    "ControllerConfig",
    "CrossCheck",
    "NoiseConfig",
    "OrbitConfig",
    "Scenario",
    "ScenarioError",
    "SimulationConfig",
    "SpacecraftConfig",
    "Spec",
    "SunConfig",
    "WorldConfig",
    "load_scenario",
    "parse_overrides",
    "scenario_from_dict",
    "schema_markdown",
    "to_toml",
    "validate_file",
    "with_named_overrides",
    "with_overrides",
]
