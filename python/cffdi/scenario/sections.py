"""The scenario's sections: one frozen dataclass per ``[table]``, each field one documented key.

To add a section, write a ``@config_section`` dataclass whose fields are :func:`setting` calls
and add one :func:`section` field to :class:`Scenario`; loading, validation, ``to_dict``,
``docs/scenario.md`` and ``scenarios/default.toml`` all follow from that (regenerate the last
two with ``python -m cffdi.scenario --write docs/scenario.md`` and
``python -m cffdi.scenario --toml --write scenarios/default.toml``).

Frames and units follow the rest of cffdi: SI units except where a key's name says otherwise
(``_deg``, ``_au``, ``_px``), vectors in the asteroid-fixed frame unless documented as body
frame.  The generated body's numbers default to 99942 Apophis (equivalent diameter about
340 m, long axis about 450 m, bulk density about 2.6 g/cm^3).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from cffdi.scenario.active import ActiveConfig
from cffdi.scenario.core_defaults import (
    COUNTERFACTUAL,
    DETECTION,
    ENVIRONMENT,
    GAINS,
    SPACECRAFT,
    camera_rate_hz,
    diagonal,
    floats,
)
from cffdi.scenario.perception import (
    FaultConfig,
    FdiConfig,
    MismatchConfig,
    PerceptionConfig,
    ReliabilityConfig,
)
from cffdi.scenario.schema import config_section, section, section_to_dict, setting

Vec3 = tuple[float, float, float]


@config_section
class SimulationConfig:
    """Time base of an episode; the camera must tick on dynamics steps so frames are exact."""

    duration_s: float = setting(10.0, "Length of the episode.", unit="s", gt=0.0)
    dynamics_dt_s: float = setting(
        COUNTERFACTUAL.dt, "Integration step of the truth dynamics (RK4).", unit="s", gt=0.0, le=1.0
    )
    camera_rate_hz: float = setting(
        camera_rate_hz(),
        "Frame rate; 1/camera_rate_hz must be a whole number of dynamics steps.",
        unit="Hz",
        gt=0.0,
    )


@config_section
class WorldConfig:
    """The target body and its map; the seeds make a generated body reproducible."""

    shape: str = setting(
        "generated",
        '"generated" builds an Apophis-like body; otherwise a shape model file, '
        "relative to the scenario file's folder.",
        kind="path",
    )
    shape_scale: float = setting(
        1.0, "Shape file units to metres (1000 for a model in km).", unit="m/unit", gt=0.0
    )
    shape_seed: int = setting(7, "Seed of the generated body's shape.", ge=0)
    subdivisions: int = setting(
        6,
        "Icosphere subdivision level of the generated body (20 * 4^n faces).",
        ge=3,
        le=8,
        limit="level 8 has 1.3 million faces and takes about 9 s to generate on one core; each"
        " level quadruples faces and time.",
    )
    equivalent_diameter_m: float = setting(
        340.0,
        "Diameter of the sphere with the generated body's volume.",
        unit="m",
        ge=1.0,
        le=1e6,
    )
    long_axis_m: float = setting(
        450.0,
        "Longest extent of the generated body; must exceed equivalent_diameter_m.",
        unit="m",
        ge=1.0,
        le=3e6,
    )
    craters: int = setting(
        60,
        "Number of craters on the generated body.",
        ge=0,
        le=1000,
        limit="each crater costs about 0.5 ms of generation at subdivisions 6 on one core, a"
        " cost that grows with the vertices (16 times as many at 8).",
    )
    boulders: int = setting(
        150,
        "Number of boulders on the generated body.",
        ge=0,
        le=2000,
        limit="each boulder costs about 0.2 ms of generation at subdivisions 6 on one core, a"
        " cost that grows with the vertices (16 times as many at 8).",
    )
    bulk_density_kg_m3: float = setting(
        2600.0, "Bulk density; gives the body's mass and gravity.", unit="kg/m^3", gt=0.0
    )
    landmarks: int = setting(
        400, "Number of surface landmarks (the known keypoints of the map).", ge=4, le=100000
    )
    landmark_seed: int = setting(3, "Seed of the landmark placement.", ge=0)
    albedo_seed: int = setting(11, "Seed of the surface albedo texture.", ge=0)


@config_section
class SunConfig:
    """Illumination; the body's rotation is neglected, so the sun is fixed in its frame."""

    direction: Vec3 = setting(
        floats(ENVIRONMENT.sun_direction),
        "Direction from the asteroid towards the sun, asteroid frame.",
        nonzero=True,
        normalise=True,
    )
    distance_au: float = setting(
        ENVIRONMENT.solar_distance_au,
        "Sun distance; scales irradiance and radiation pressure.",
        unit="AU",
        gt=0.0,
    )


@config_section
class OrbitConfig:
    """The reference trajectory: a circular sun-terminator orbit about the centre of mass."""

    radius_m: float = setting(
        1000.0, "Orbit radius; must exceed half of world.long_axis_m.", unit="m", gt=0.0
    )
    phase_deg: float = setting(
        0.0, "Initial position along the orbit.", unit="deg", ge=-360.0, le=360.0
    )
    retrograde: bool = setting(False, "Fly the orbit in the opposite sense.")


_IMAGE_LIMIT = (
    "image mode casts a ray per pixel and frame: about 8 s per frame at 4096 x 4096 on one core"
    " (0.25 s at 512 x 512)."
)


@config_section
class CameraConfig:
    """The pinhole camera; exposure enters the paper's sharpness test s4 and motion blur."""

    width: int = setting(512, "Image width.", unit="px", ge=64, le=4096, limit=_IMAGE_LIMIT)
    height: int = setting(
        512, "Image height (H of the paper's tests).", unit="px", ge=64, le=4096, limit=_IMAGE_LIMIT
    )
    fov_deg: float = setting(30.0, "Horizontal field of view.", unit="deg", gt=1.0, lt=120.0)
    exposure_s: float = setting(0.04, "Exposure time t_exp.", unit="s", gt=0.0)
    gain: float = setting(DETECTION.gain, "Renderer gain from radiance to pixel value.", gt=0.0)
    pixel_noise_px: float = setting(
        DETECTION.pixel_noise_px,
        "Geometric mode: standard deviation of the detected keypoints; 0.2 px is the image "
        "mode's corner detector on the landmark marks (benchmarks/bench_detectors.py).",
        unit="px",
        ge=0.0,
    )


@config_section
class SpacecraftConfig:
    """Rigid-body parameters; the body frame is aligned with the camera axes, as in the paper."""

    mass_kg: float = setting(SPACECRAFT.mass_kg, "Spacecraft mass.", unit="kg", gt=0.0)
    inertia_kg_m2: Vec3 = setting(
        diagonal(SPACECRAFT.inertia_kg_m2),
        "Principal moments of inertia J_c, body axes.",
        unit="kg m^2",
        gt=0.0,
    )
    max_torque_nm: Vec3 = setting(
        floats(SPACECRAFT.max_torque_nm),
        "Reaction wheel torque limit per body axis.",
        unit="N m",
        gt=0.0,
    )
    srp_area_m2: float = setting(
        SPACECRAFT.srp_area_m2,
        "Area facing the sun, for solar radiation pressure.",
        unit="m^2",
        ge=0.0,
    )
    srp_reflectivity: float = setting(
        SPACECRAFT.srp_reflectivity,
        "Radiation pressure coefficient C_r (1 absorbs, 2 mirrors).",
        ge=1.0,
        le=2.0,
    )
    initial_pointing_error_deg: float = setting(
        0.0,
        "Angle between the boresight and the body's centre at t = 0.",
        unit="deg",
        ge=0.0,
        le=180.0,
    )
    initial_rate_rad_s: Vec3 = setting(
        (0.0, 0.0, 0.0), "Angular velocity at t = 0, body axes.", unit="rad/s"
    )


@config_section
class ControllerConfig:
    """The nadir-pointing attitude controller, specified by its closed-loop response."""

    natural_frequency_rad_s: float = setting(
        GAINS.natural_frequency_rad_s, "Closed-loop natural frequency.", unit="rad/s", gt=0.0
    )
    damping_ratio: float = setting(GAINS.damping_ratio, "Closed-loop damping ratio.", gt=0.0)


@config_section
class NoiseConfig:
    """Process noise of the truth dynamics: standard deviations added per dynamics step."""

    process_position_m: float = setting(0.0, "Position noise per step.", unit="m", ge=0.0)
    process_velocity_m_s: float = setting(1e-5, "Velocity noise per step.", unit="m/s", ge=0.0)
    process_attitude_rad: float = setting(1e-5, "Attitude noise per step.", unit="rad", ge=0.0)
    process_rate_rad_s: float = setting(1e-5, "Angular-rate noise per step.", unit="rad/s", ge=0.0)


@config_section
class Scenario:
    """A whole scenario; equal contents compare equal whatever file they came from.

    ``source`` is the file it was loaded from (None when built from a dict) and is not a key
    of the file; relative shape paths have already been resolved against its folder, so a
    scenario stays meaningful when passed to another process.
    """

    name: str = setting("default", "Label written into summary.json and results.", nonempty=True)
    seed: int = setting(
        0,
        "Seed of the episode's random draws; --seed overrides it.",
        ge=0,
    )
    mode: Literal["geometric", "image"] = setting(
        "geometric",
        "Truth perception model: projected keypoints, or rendered images.",
        choices=("geometric", "image"),
    )
    simulation: SimulationConfig = section(SimulationConfig, "Time base of an episode.")
    world: WorldConfig = section(WorldConfig, "The target body, its map and its texture.")
    sun: SunConfig = section(SunConfig, "Illumination.")
    orbit: OrbitConfig = section(OrbitConfig, "The reference sun-terminator orbit.")
    camera: CameraConfig = section(CameraConfig, "The pinhole camera and image formation.")
    spacecraft: SpacecraftConfig = section(SpacecraftConfig, "Rigid-body parameters.")
    controller: ControllerConfig = section(ControllerConfig, "The attitude controller.")
    noise: NoiseConfig = section(NoiseConfig, "Process noise of the truth dynamics.")
    fault: FaultConfig = section(FaultConfig, "The fault injected into the truth simulation.")
    mismatch: MismatchConfig = section(
        MismatchConfig, "How the truth's fault differs from the diagnoser's hypotheses."
    )
    perception: PerceptionConfig = section(PerceptionConfig, "The perception pipeline.")
    reliability: ReliabilityConfig = section(ReliabilityConfig, "The reliability tests.")
    fdi: FdiConfig = section(FdiConfig, "Fault detection and isolation.")
    active: ActiveConfig = section(
        ActiveConfig, "Active FDI: when it perturbs the controller, and the planner."
    )
    source: Path | None = dataclasses.field(default=None, compare=False)

    def to_dict(self) -> dict[str, Any]:
        """Nested plain values (lists, not tuples) that :func:`scenario_from_dict` accepts."""
        return section_to_dict(self)

    def with_overrides(self, overrides: Mapping[str, Any]) -> Scenario:
        """A re-validated copy with dotted keys replaced, e.g. ``{"camera.width": 640}``."""
        from cffdi.scenario.load import with_overrides

        return with_overrides(self, overrides)


__all__ = [
    "CameraConfig",
    "ControllerConfig",
    "NoiseConfig",
    "OrbitConfig",
    "Scenario",
    "SimulationConfig",
    "SpacecraftConfig",
    "SunConfig",
    "WorldConfig",
]

# Registers the cross-field checks; they read keys of every section.
import cffdi.scenario.checks  # noqa: E402, F401
