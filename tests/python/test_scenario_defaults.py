"""The scenario's defaults are the C++ structs' (DESIGN.md: a config's defaults live in its C++
struct and every other layer reads them from there): each key that feeds a C++ config field
equals that field's default in ``cffdi._core``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cffdi import _core
from cffdi.scenario import Scenario
from cffdi.scenario.schema import iter_sections, iter_specs
from cffdi.world.render import DEFAULT_GAIN

_ENV = _core.Environment(gm_m3_s2=1.0)
_CF = _core.CounterfactualConfig()
_EKF = _core.EkfConfig().process_noise_density

# Scenario key -> the default of the C++ field it sets.
FROM_CORE = {
    "simulation.dynamics_dt_s": _CF.dt,
    "simulation.camera_rate_hz": 1.0 / (_CF.steps_per_frame * _CF.dt),
    "sun.direction": _ENV.sun_direction,
    "sun.distance_au": _ENV.solar_distance_au,
    "camera.gain": _core.GeometricDetectionConfig().gain,
    "camera.pixel_noise_px": _core.GeometricDetectionConfig().pixel_noise_px,
    "spacecraft.mass_kg": _core.SpacecraftParams().mass_kg,
    "spacecraft.inertia_kg_m2": np.diag(_core.SpacecraftParams().inertia_kg_m2),
    "spacecraft.max_torque_nm": _core.SpacecraftParams().max_torque_nm,
    "spacecraft.srp_area_m2": _core.SpacecraftParams().srp_area_m2,
    "spacecraft.srp_reflectivity": _core.SpacecraftParams().srp_reflectivity,
    "controller.natural_frequency_rad_s": _core.AttitudeGains().natural_frequency_rad_s,
    "controller.damping_ratio": _core.AttitudeGains().damping_ratio,
    "mismatch.spin_axis_tilt_deg": math.degrees(_core.FaultVariant().spin_axis_tilt_rad),
    "mismatch.stuck_jitter_px": _core.FaultVariant().stuck_jitter_px,
    "mismatch.stuck_cluster_px": _core.FaultVariant().stuck_cluster_px,
    "mismatch.window_shape": _core.FaultVariant().window_shape.name,
    "perception.max_view_angle_deg": math.degrees(
        _core.GeometricDetectionConfig().max_view_angle_rad
    ),
    "perception.illumination_low": _core.IlluminationWindow().low,
    "perception.illumination_high": _core.IlluminationWindow().high,
    "perception.blur_scale_px": _core.GeometricDetectionConfig().blur_scale_px,
    "perception.clipped_noise_px": _core.GeometricDetectionConfig().clipped_noise_px,
    "perception.association_gate_px": _core.AssociationConfig().gate_px,
    "perception.ransac_threshold_px": _core.PnpConfig().ransac_threshold_px,
    "perception.ransac_iterations": _core.PnpConfig().ransac_iterations,
    "perception.min_inliers": _core.PnpConfig().min_inliers,
    "perception.huber_scale_px": _core.PnpConfig().huber_scale_px,
    "perception.ekf_position_noise": _EKF[0],
    "perception.ekf_velocity_noise": _EKF[3],
    "perception.ekf_attitude_noise": _EKF[6],
    "perception.ekf_rate_noise": _EKF[9],
    "perception.read_noise_dn": _core.ImageNoiseConfig().read_noise_dn,
    "reliability.scales": _core.ReliabilityConfig().scales,
    "reliability.interframe_weights": _core.ReliabilityConfig().interframe_weights,
    "reliability.stationary_tolerance_px": _core.ReliabilityConfig().stationary_tolerance_px,
    "fdi.samples": _CF.samples,
    "fdi.density": _core.DiagnoserConfig().density.name,
    "fdi.tau": _core.DiagnoserConfig().tau,
    "fdi.cumulative": _core.DiagnoserConfig().cumulative,
    "fdi.count_likelihood": _core.DiagnoserConfig().count_likelihood,
    "fdi.severity_posterior": _core.DiagnoserConfig().severity_posterior,
    "fdi.test_noise": _core.DiagnoserConfig().test_noise,
    "fdi.weight_floor": _core.DiagnoserConfig().weight_floor,
    "fdi.outlier_weight": _core.DiagnoserConfig().outlier_weight,
    "fdi.severity_prior": (_CF.severity_low, _CF.severity_high),
    **{
        f"active.{k}": getattr(_core.PlannerConfig(), k)
        for k in (
            *("depth", "simulations", "time_budget_ms", "exploration", "discount"),
            *("widening", "tracking_weight", "tracking_tolerance", "hold_frames"),
        )
    },
}

# Keys with no C++ default: the scenario's own (the world, the orbit, the truth's noise and
# fault, the camera's geometry, the episode's length and what only the Python layer reads).
SCENARIO_ONLY = {
    "name", "seed", "mode", "simulation.duration_s",
    *(f"world.{k}" for k, _ in iter_specs(type(Scenario().world))),
    *(f"orbit.{k}" for k, _ in iter_specs(type(Scenario().orbit))),
    *(f"noise.{k}" for k, _ in iter_specs(type(Scenario().noise))),
    *(f"fault.{k}" for k, _ in iter_specs(type(Scenario().fault))),
    "camera.width", "camera.height", "camera.fov_deg", "camera.exposure_s",
    "spacecraft.initial_pointing_error_deg", "spacecraft.initial_rate_rad_s",
    "perception.initial_position_sigma_m", "perception.initial_attitude_sigma_deg",
    "fdi.start_s",
    # 0 is DiagnoserConfig's empty admissible_torques: the applied torque alone.
    "fdi.admissible_torque_nm",
    # What only the episode's active control reads (cffdi.active): when to probe, and the
    # admissible set's levels, from which the planner's perturbations are built.
    "active.confidence", "active.probe", "active.perturbation_levels",
}  # fmt: skip


def _defaults() -> dict[str, object]:
    s = Scenario()
    values: dict[str, object] = {k: getattr(s, k) for k, _spec in iter_specs(Scenario)}
    for name, _cls, _doc in iter_sections(Scenario):
        for key, _spec in iter_specs(type(getattr(s, name))):
            values[f"{name}.{key}"] = getattr(getattr(s, name), key)
    return values


@pytest.mark.parametrize("key", sorted(FROM_CORE))
def test_the_default_is_the_core_struct_default(key: str) -> None:
    value, expected = _defaults()[key], FROM_CORE[key]
    if isinstance(value, str):
        assert value == str(expected).lower()
    else:
        # Exactly: the scenario reads the number, it does not restate it.
        assert np.array_equal(np.asarray(value, dtype=float), np.asarray(expected, dtype=float))


def test_every_key_is_read_from_the_core_or_the_scenario_own() -> None:
    keys = set(_defaults())
    assert set(FROM_CORE) | SCENARIO_ONLY == keys
    assert not set(FROM_CORE) & SCENARIO_ONLY, "a key is in both groups"


def test_the_renderer_gain_is_the_detection_model_gain() -> None:
    assert DEFAULT_GAIN == _core.GeometricDetectionConfig().gain
