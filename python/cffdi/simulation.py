"""Everything a scenario file describes, built once: the body, its landmarks and texture, the
camera, the dynamics, the nominal controller and the initial state.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from cffdi._core import (
    MILD_SEVERITY,
    AssociationConfig,
    AttitudeGains,
    Dynamics,
    EkfConfig,
    Environment,
    FaultKind,
    FaultVariant,
    GeometricDetectionConfig,
    IlluminationWindow,
    ImageNoiseConfig,
    LandmarkMap,
    MeshRayCaster,
    NadirPointingController,
    PerceptionPipeline,
    PinholeCamera,
    PipelineConfig,
    PnpConfig,
    ReliabilityConfig,
    ReliabilityRegistry,
    SpacecraftParams,
    WindowShape,
    fault_from_name,
)
from cffdi.errors import ScenarioError
from cffdi.scenario import Scenario
from cffdi.scenario.checks import orbit_problems
from cffdi.world.albedo import AlbedoModel
from cffdi.world.landmarks import Landmarks, sample_landmarks
from cffdi.world.orbit import initial_state, sun_terminator_orbit
from cffdi.world.render import Renderer
from cffdi.world.shape import ShapeModel, generate_apophis_like, load_shape

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class Simulation:
    """The built scenario. The renderer and the ray caster are made on first use (each costs a
    scene build)."""

    scenario: Scenario
    shape: ShapeModel
    landmarks: Landmarks
    albedo: AlbedoModel
    camera: PinholeCamera
    dynamics: Dynamics
    controller: NadirPointingController
    sun_direction: Vector
    initial_state: Vector
    process_noise_sigma: Vector
    landmark_map: LandmarkMap
    pipeline_config: PipelineConfig
    reliability_config: ReliabilityConfig
    healthy_window: IlluminationWindow
    image_noise: ImageNoiseConfig

    @cached_property
    def renderer(self) -> Renderer:
        """Ray-casting renderer of the body through the scenario's camera."""
        return Renderer(self.shape, self.albedo, self.camera)

    @cached_property
    def ray_caster(self) -> MeshRayCaster:
        """The shape model's landmark occlusion and cast shadows, for the truth's geometric
        detection and the counterfactual model alike (raycast.h)."""
        mesh = self.shape.mesh
        return MeshRayCaster(mesh.vertices, mesh.faces)

    def make_pipeline(self) -> PerceptionPipeline:
        """A fresh perception pipeline (EKF, reliability window) for one episode."""
        return PerceptionPipeline(
            self.landmark_map,
            self.camera,
            self.dynamics,
            self.pipeline_config,
            ReliabilityRegistry.paper(self.reliability_config),
        )

    @property
    def fault_kind(self) -> FaultKind:
        """The scenario's fault δ_j."""
        return fault_from_name(self.scenario.fault.kind)

    @property
    def fault_severity(self) -> float:
        """Severity in [0, 1]: mild 0.35, severe 1, or the scenario's custom level."""
        fault = self.scenario.fault
        return {"mild": MILD_SEVERITY, "severe": 1.0}.get(fault.severity, fault.severity_level)

    @property
    def fault_variant(self) -> FaultVariant:
        """How the truth's fault generator differs from the hypotheses' (the mismatch section)."""
        m = self.scenario.mismatch
        return FaultVariant(
            spin_axis_tilt_rad=float(np.radians(m.spin_axis_tilt_deg)),
            stuck_jitter_px=m.stuck_jitter_px,
            stuck_cluster_px=m.stuck_cluster_px,
            window_shape=getattr(WindowShape, m.window_shape),
        )

    def fault_active(self, t: float) -> bool:
        """Whether the scenario's fault acts at time t."""
        fault = self.scenario.fault
        if fault.kind == "none" or t < fault.onset_s - 1e-9:
            return False
        return fault.duration_s == 0.0 or t < fault.onset_s + fault.duration_s - 1e-9

    @property
    def dynamics_dt_s(self) -> float:
        """Integration step of the truth dynamics and of the attitude controller."""
        return self.scenario.simulation.dynamics_dt_s

    @property
    def steps_per_frame(self) -> int:
        """Dynamics steps between two camera frames (the FDI step)."""
        sim = self.scenario.simulation
        return round(1.0 / (sim.camera_rate_hz * sim.dynamics_dt_s))

    @property
    def frame_count(self) -> int:
        """Camera frames in the episode, the first at t = 0."""
        sim = self.scenario.simulation
        return round(sim.duration_s * sim.camera_rate_hz) + 1


def build_shape(scenario: Scenario) -> ShapeModel:
    """The generated Apophis-like body, or the scenario's shape file."""
    world = scenario.world
    if world.shape == "generated":
        return generate_apophis_like(
            seed=world.shape_seed,
            subdivisions=world.subdivisions,
            equivalent_diameter_m=world.equivalent_diameter_m,
            long_axis_m=world.long_axis_m,
            craters=world.craters,
            boulders=world.boulders,
            bulk_density_kg_m3=world.bulk_density_kg_m3,
        )
    return load_shape(
        world.shape, scale=world.shape_scale, bulk_density_kg_m3=world.bulk_density_kg_m3
    )


def build_simulation(scenario: Scenario, shape: ShapeModel | None = None) -> Simulation:
    """Build every part of `scenario`; pass `shape` to reuse a body already built."""
    shape = build_shape(scenario) if shape is None else shape
    world = scenario.world
    landmarks = sample_landmarks(shape, count=world.landmarks, seed=world.landmark_seed)
    albedo = AlbedoModel(shape, landmarks, seed=world.albedo_seed)
    cam = scenario.camera
    camera = PinholeCamera.from_fov(cam.width, cam.height, np.radians(cam.fov_deg), cam.exposure_s)

    sc = scenario.spacecraft
    spacecraft = SpacecraftParams(
        mass_kg=sc.mass_kg,
        inertia_kg_m2=np.asarray(sc.inertia_kg_m2),
        max_torque_nm=np.asarray(sc.max_torque_nm),
        srp_area_m2=sc.srp_area_m2,
        srp_reflectivity=sc.srp_reflectivity,
    )
    sun_direction = np.asarray(scenario.sun.direction, dtype=np.float64)
    environment = Environment(
        gm_m3_s2=shape.gm_m3_s2,
        sun_direction=sun_direction,
        solar_distance_au=scenario.sun.distance_au,
        solar_radiation_pressure=sc.srp_area_m2 > 0.0,
    )
    dynamics = Dynamics(spacecraft, environment)
    gains = AttitudeGains(
        natural_frequency_rad_s=scenario.controller.natural_frequency_rad_s,
        damping_ratio=scenario.controller.damping_ratio,
    )
    controller = NadirPointingController(dynamics, gains)

    srp = float(np.linalg.norm(dynamics.solar_radiation_acceleration()))
    _check_orbit(scenario, shape, srp)
    orbit = sun_terminator_orbit(
        shape.gm_m3_s2,
        scenario.orbit.radius_m,
        sun_direction,
        np.radians(scenario.orbit.phase_deg),
        retrograde=scenario.orbit.retrograde,
        srp_acceleration_m_s2=srp,
    )
    x0 = initial_state(
        orbit,
        controller,
        pointing_error_rad=np.radians(sc.initial_pointing_error_deg),
        rate_offset_rad_s=np.asarray(sc.initial_rate_rad_s),
    )
    noise = scenario.noise
    sigma = np.repeat(
        [
            noise.process_position_m,
            noise.process_velocity_m_s,
            noise.process_attitude_rad,
            noise.process_rate_rad_s,
        ],
        3,
    ).astype(np.float64)
    per = scenario.perception
    window = IlluminationWindow(low=per.illumination_low, high=per.illumination_high)
    detection = GeometricDetectionConfig(
        pixel_noise_px=scenario.camera.pixel_noise_px,
        max_view_angle_rad=float(np.radians(per.max_view_angle_deg)),
        gain=scenario.camera.gain,
        blur_scale_px=per.blur_scale_px,
        clipped_noise_px=per.clipped_noise_px,
    )
    density = np.repeat(
        [
            per.ekf_position_noise,
            per.ekf_velocity_noise,
            per.ekf_attitude_noise,
            per.ekf_rate_noise,
        ],
        3,
    ).astype(np.float64)
    # One view angle for both: PipelineConfig gives the association the detection's.
    pipeline_config = PipelineConfig(
        detection=detection,
        association=AssociationConfig(gate_px=per.association_gate_px),
        pnp=PnpConfig(
            ransac_threshold_px=per.ransac_threshold_px,
            ransac_iterations=per.ransac_iterations,
            min_inliers=per.min_inliers,
            huber_scale_px=per.huber_scale_px,
            pixel_sigma_px=max(scenario.camera.pixel_noise_px, 0.1),
        ),
        ekf=EkfConfig(process_noise_density=density),
    )
    reliability = ReliabilityConfig(
        scales=np.asarray(scenario.reliability.scales, dtype=np.float64),
        stationary_tolerance_px=scenario.reliability.stationary_tolerance_px,
        interframe_weights=np.asarray(scenario.reliability.interframe_weights, dtype=np.float64),
    )
    return Simulation(
        scenario=scenario,
        shape=shape,
        landmarks=landmarks,
        albedo=albedo,
        camera=camera,
        dynamics=dynamics,
        controller=controller,
        sun_direction=sun_direction / np.linalg.norm(sun_direction),
        initial_state=x0,
        process_noise_sigma=sigma,
        landmark_map=LandmarkMap(landmarks.points, landmarks.normals, landmarks.albedo),
        pipeline_config=pipeline_config,
        reliability_config=reliability,
        healthy_window=window,
        image_noise=ImageNoiseConfig(read_noise_dn=per.read_noise_dn),
    )


def _check_orbit(scenario: Scenario, shape: ShapeModel, srp_acceleration_m_s2: float) -> None:
    """The orbit's rules on the built body: a shape file's extent is known only now."""
    problems = orbit_problems(
        scenario.orbit.radius_m,
        shape.bounding_radius_m,
        shape.long_axis_m,
        shape.gm_m3_s2,
        srp_acceleration_m_s2,
        scenario.camera.width,
        scenario.camera.fov_deg,
    )
    if not problems:
        return
    body = "" if scenario.world.shape == "generated" else f" (world.shape = {scenario.world.shape})"
    where = f" {scenario.source}" if scenario.source is not None else ""
    lines = "\n".join(f"orbit.radius_m: {line}{body}" for line in problems)
    raise ScenarioError(
        f"invalid scenario{where} ({len(problems)} problem{'s' * (len(problems) > 1)}):\n{lines}"
    )
