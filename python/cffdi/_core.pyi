"""
cffdi's C++ core (see the cffdi package and the headers in cpp/include/cffdi).
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import typing
__all__: list[str] = ['AssociationConfig', 'AttitudeGains', 'BandwidthRule', 'ControlScore', 'CounterfactualConfig', 'CounterfactualSampler', 'DEFAULT_REGULARIZATION', 'DensityModel', 'Detections', 'Diagnoser', 'DiagnoserConfig', 'DiagnosisStep', 'Dynamics', 'EffectDistribution', 'Ekf', 'EkfConfig', 'Environment', 'FAULT_KIND_COUNT', 'FaultKind', 'FaultScenario', 'FaultVariant', 'FrameRecord', 'FrameResult', 'GaussianMixture', 'GaussianModel', 'GeometricDetectionConfig', 'IlluminationWindow', 'ImageDetectionConfig', 'ImageNoiseConfig', 'InformationConfig', 'InformationMetrics', 'KernelDensity', 'LandmarkMap', 'MAX_BLOCK_SIZE', 'MAX_CORNER_DISTANCE_PX', 'MAX_RANSAC_ITERATIONS', 'MAX_SPURIOUS_RATE', 'MILD_SEVERITY', 'MIN_INLIER_FRACTION', 'MctsPlanner', 'MeshRayCaster', 'MeshVisibility', 'NadirPointingController', 'PassiveFdi', 'PassiveFdiConfig', 'PassiveFdiResult', 'PerceptionPipeline', 'PinholeCamera', 'PipelineConfig', 'Plan', 'PlanNode', 'PlannerConfig', 'PnpConfig', 'PoseCorrection', 'PoseEstimate', 'PoseStatus', 'RecoveryConfig', 'ReliabilityConfig', 'ReliabilityContext', 'ReliabilityRegistry', 'ReliabilityTest', 'Rng', 'SEVERE_SPIN_RATE', 'SEVERE_SPURIOUS_RATE', 'SEVERE_STUCK_COUNT', 'SLOWEST_SPIN_FRACTION', 'SPIN_LEARNED_PROBABILITY', 'SPIN_TIME_CONSTANT', 'STATE_SIZE', 'SpacecraftParams', 'TANGENT_SIZE', 'ThresholdBaselineConfig', 'UNCORRECTED_DRAWS', 'UpdateStatus', 'WindowShape', 'admissible_perturbations', 'apply_image_effects', 'associate', 'correct_with_pose', 'detect_corners', 'detect_geometric', 'detectability', 'detectable_landmarks', 'dynamic_scene_torque', 'ed_mixture', 'effect_distribution', 'effective_information', 'estimate_pose', 'estimate_pose_opencv_only', 'fault_from_name', 'fault_name', 'fit_gaussian', 'fit_kde', 'information_metrics', 'isolability', 'kl', 'kl_estimate', 'kl_gaussian', 'make_ego_motion_test', 'make_feature_count_test', 'make_interframe_test', 'make_optical_flow_test', 'make_sharpness_test', 'make_state', 'make_stationary_pixels_test', 'mixture_of', 'pose_covariance', 'pose_information', 'pose_status_name', 'quat_angle_between', 'quat_conjugate', 'quat_exp', 'quat_identity', 'quat_log', 'quat_multiply', 'quat_normalize', 'quat_rotate', 'quat_to_dcm', 'quat_to_rotation', 'rotation_to_quat', 'sample_fault_scenario', 'scott_factor', 'silverman_factor', 'skew', 'state_difference', 'state_plus', 'threshold_baseline', 'update_status_name', 'weighted_ei']
class PinholeCamera:
    """
    Pinhole camera without distortion.
    
    Camera frame: +z optical axis, +x right, +y down (the body frame). A camera-frame point
    (x, y, z) projects to u = fx x / z + cx, v = fy y / z + cy; pixel centres are at integer
    (u, v), so pixel (row v, column u) is the ray through (u, v).
    """
    @staticmethod
    def from_fov(width: typing.SupportsInt | typing.SupportsIndex, height: typing.SupportsInt | typing.SupportsIndex, fov_x_rad: typing.SupportsFloat | typing.SupportsIndex, exposure_s: typing.SupportsFloat | typing.SupportsIndex) -> PinholeCamera:
        """
        Square pixels, principal point at the image centre, horizontal field of view fov_x_rad.
        """
    @staticmethod
    def to_camera_frame(points_asteroid: numpy.typing.ArrayLike, position: numpy.typing.ArrayLike, attitude: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]"]:
        """
        Asteroid-frame points into the camera frame: p_C = T(q) (p_A - position).
        
        Parameters
        ----------
        points_asteroid : (N, 3) array_like
        position : (3,) array_like
            Spacecraft position in the asteroid frame.
        attitude : (4,) array_like
            Quaternion [w, x, y, z] mapping camera-frame vectors into the asteroid frame.
        
        Returns
        -------
        (N, 3) ndarray
        """
    def __getstate__(self) -> tuple[float, float, float, float, int, int, float]:
        ...
    def __init__(self, fx: typing.SupportsFloat | typing.SupportsIndex, fy: typing.SupportsFloat | typing.SupportsIndex, cx: typing.SupportsFloat | typing.SupportsIndex, cy: typing.SupportsFloat | typing.SupportsIndex, width: typing.SupportsInt | typing.SupportsIndex, height: typing.SupportsInt | typing.SupportsIndex, exposure_s: typing.SupportsFloat | typing.SupportsIndex) -> None:
        """
        Parameters
        ----------
        fx, fy : float
            Focal lengths in pixels (> 0).
        cx, cy : float
            Principal point in pixels.
        width, height : int
            Image size in pixels.
        exposure_s : float
            Exposure time in seconds (> 0), used by the blur matrix.
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def blur_matrix(self, point_camera: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 3]"]:
        """
        H_blur of the paper's sharpness test: exposure_s times the projection Jacobian, (2, 3).
        """
    def in_fov(self, points_camera: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.bool], "[m, 1]"]:
        """
        Boolean (N,): camera-frame point is in front of the camera and projects onto the image.
        """
    def in_image(self, pixels: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.bool], "[m, 1]"]:
        """
        Boolean (N,): pixel lies on the image (NaN pixels do not).
        """
    def intrinsic_matrix(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"]:
        """
        The 3 x 3 intrinsic matrix K, as OpenCV takes it.
        """
    def project(self, points_camera: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        """
        Project camera-frame points to pixels.
        
        Parameters
        ----------
        points_camera : (N, 3) array_like
        
        Returns
        -------
        (N, 2) ndarray
            Pixels (u, v); rows of points with z <= 0 are NaN.
        """
    def projection_jacobian(self, point_camera: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 3]"]:
        """
        d(u, v)/d(x, y, z), a (2, 3) ndarray, at a point with z > 0.
        """
    def rays(self, pixels: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]"]:
        """
        Unit camera-frame ray directions (N, 3) through pixels (N, 2) given as (u, v).
        """
    @property
    def cx(self) -> float:
        """
        Principal point u, pixels.
        """
    @property
    def cy(self) -> float:
        """
        Principal point v, pixels.
        """
    @property
    def exposure_s(self) -> float:
        """
        Exposure time, s.
        """
    @property
    def fx(self) -> float:
        """
        Focal length along u, pixels.
        """
    @property
    def fy(self) -> float:
        """
        Focal length along v, pixels.
        """
    @property
    def height(self) -> int:
        """
        Image height, pixels.
        """
    @property
    def width(self) -> int:
        """
        Image width, pixels.
        """
class SpacecraftParams:
    """
    Mass properties, wheels and SRP of the spacecraft.
    """
    def __getstate__(self) -> tuple[float, typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"], float, float]:
        ...
    def __init__(self, mass_kg: typing.SupportsFloat | typing.SupportsIndex = 20.0, inertia_kg_m2: numpy.typing.ArrayLike = [0.4, 0.5, 0.3], max_torque_nm: numpy.typing.ArrayLike = [0.01, 0.01, 0.01], srp_area_m2: typing.SupportsFloat | typing.SupportsIndex = 0.3, srp_reflectivity: typing.SupportsFloat | typing.SupportsIndex = 1.3) -> None:
        """
        Parameters
        ----------
        mass_kg : float
        inertia_kg_m2 : (3,) or (3, 3) array_like
            Principal moments (body axes) or the full inertia matrix.
        max_torque_nm : (3,) array_like
            Reaction-wheel torque limit per body axis.
        srp_area_m2 : float
            Area facing the sun for solar radiation pressure.
        srp_reflectivity : float
            C_r in [0, 2].
        """
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def validate(self) -> None:
        """
        Raise CffdiError naming the field that is out of range.
        """
    @property
    def inertia_kg_m2(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"]:
        """
        Inertia matrix (3, 3), kg m^2.
        """
    @property
    def mass_kg(self) -> float:
        """
        Mass, kg.
        """
    @property
    def max_torque_nm(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        Wheel torque limits (3,), N m.
        """
    @property
    def srp_area_m2(self) -> float:
        """
        SRP area, m^2.
        """
    @property
    def srp_reflectivity(self) -> float:
        """
        SRP coefficient C_r.
        """
class Environment:
    """
    The asteroid's gravity and the sun.
    """
    def __getstate__(self) -> tuple[float, typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"], float, bool]:
        ...
    def __init__(self, gm_m3_s2: typing.SupportsFloat | typing.SupportsIndex, sun_direction: numpy.typing.ArrayLike = [1.0, 0.0, 0.0], solar_distance_au: typing.SupportsFloat | typing.SupportsIndex = 1.0, solar_radiation_pressure: bool = True) -> None:
        """
        Parameters
        ----------
        gm_m3_s2 : float
            Gravitational parameter G M of the asteroid (point mass).
        sun_direction : (3,) array_like
            Towards the sun, in the asteroid frame (normalised).
        solar_distance_au : float
            Heliocentric distance, scales the solar pressure as 1/d^2.
        solar_radiation_pressure : bool
            Whether to apply SRP.
        """
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def validate(self) -> None:
        """
        Raise CffdiError naming the field that is out of range.
        """
    @property
    def gm_m3_s2(self) -> float:
        """
        G M, m^3 s^-2.
        """
    @property
    def solar_distance_au(self) -> float:
        """
        Distance to the sun, au.
        """
    @property
    def solar_radiation_pressure(self) -> bool:
        """
        Whether SRP is applied.
        """
    @property
    def sun_direction(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        Unit vector to the sun, asteroid frame.
        """
class Dynamics:
    """
    Truth dynamics x = [p, v, q, omega] relative to the asteroid.
    
    Point-mass gravity and optional solar radiation pressure in translation; rigid-body attitude
    dynamics with quaternion kinematics; fixed-step RK4 with the (saturated) torque held constant.
    """
    def __getstate__(self) -> tuple[SpacecraftParams, Environment]:
        ...
    def __init__(self, spacecraft: SpacecraftParams, environment: Environment) -> None:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def angular_momentum(self, x: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        R(q) J omega (3,), asteroid frame, N m s.
        """
    def derivative(self, x: numpy.typing.ArrayLike, torque: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 1]"]:
        """
        Continuous-time dx/dt (13,), torque unsaturated.
        """
    def drift(self, x: numpy.typing.ArrayLike, dt: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 1]"]:
        """
        f(x) of x(t+1) = f(x) + g(x) u + w: the step with u = 0.
        """
    def input_matrix(self, x: numpy.typing.ArrayLike, dt: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 3]"]:
        """
        g(x) (13, 3): the step's exact derivative in u at u = 0.
        """
    def jacobians(self, x: numpy.typing.ArrayLike, torque: numpy.typing.ArrayLike, dt: typing.SupportsFloat | typing.SupportsIndex) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 13]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 3]"]]:
        """
        Exact Jacobians (F (13, 13), G (13, 3)) of one step at (x, torque), by autodiff.
        """
    def orbital_energy(self, x: numpy.typing.ArrayLike) -> float:
        """
        Specific orbital energy v^2/2 - GM/|p|, J/kg.
        """
    def propagate(self, x0: numpy.typing.ArrayLike, torques: numpy.typing.ArrayLike, dt: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 13]"]:
        """
        Trajectory under a torque sequence, one RK4 step each (releases the GIL).
        
        Parameters
        ----------
        x0 : (13,) array_like
        torques : (N, 3) array_like
        dt : float
        
        Returns
        -------
        (N + 1, 13) ndarray
            Row 0 is x0.
        """
    def rotational_energy(self, x: numpy.typing.ArrayLike) -> float:
        """
        1/2 omega^T J omega, J.
        """
    def saturate(self, torque: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        Torque clipped to the wheel limits, direction kept.
        """
    def solar_radiation_acceleration(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        a_srp (3,), asteroid frame, m s^-2.
        """
    def step(self, x: numpy.typing.ArrayLike, torque: numpy.typing.ArrayLike, dt: typing.SupportsFloat | typing.SupportsIndex, process_noise: numpy.typing.ArrayLike = None, disturbance: numpy.typing.ArrayLike = None) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 1]"]:
        """
        One RK4 step.
        
        Parameters
        ----------
        x : (13,) array_like
        torque : (3,) array_like
            Commanded body torque, N m; saturated by the wheels before use.
        dt : float
            Step, s.
        process_noise : (12,) array_like, optional
            Tangent-space noise w applied after the step: x' = step ⊕ w.
        disturbance : (3,) array_like, optional
            External body torque, N m, added after the wheels' saturation.
        
        Returns
        -------
        (13,) ndarray
        """
    @property
    def environment(self) -> Environment:
        """
        The Environment.
        """
    @property
    def spacecraft(self) -> SpacecraftParams:
        """
        The SpacecraftParams.
        """
class AttitudeGains:
    """
    Gains of the nadir-pointing controller.
    """
    def __getstate__(self) -> tuple[float, float]:
        ...
    def __init__(self, natural_frequency_rad_s: typing.SupportsFloat | typing.SupportsIndex = 0.8, damping_ratio: typing.SupportsFloat | typing.SupportsIndex = 0.9) -> None:
        """
        k_p = wn^2 and k_d = 2 zeta wn of the PD law.
        """
    def __setstate__(self, arg0: tuple) -> None:
        ...
    @property
    def damping_ratio(self) -> float:
        """
        zeta.
        """
    @property
    def natural_frequency_rad_s(self) -> float:
        """
        wn, rad/s.
        """
class NadirPointingController:
    """
    Quaternion-feedback controller keeping the camera on the asteroid's centre.
    
    The desired frame D has z along -p, y against the orbit normal p x v; the law is
    u = J (-k_p e - k_d (omega - omega_d)) + omega x J omega, saturated by the wheels.
    """
    @staticmethod
    def pointing_error(x: numpy.typing.ArrayLike) -> float:
        """
        Angle (rad) between the optical axis and the direction to the centre.
        """
    def __init__(self, dynamics: Dynamics, gains: AttitudeGains = ...) -> None:
        ...
    def desired_attitude(self, position: numpy.typing.ArrayLike, velocity: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
        """
        Quaternion (4,) of the nadir-pointing frame D.
        """
    def desired_rate(self, position: numpy.typing.ArrayLike, velocity: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        Angular rate (3,) of D, expressed in D, rad/s.
        """
    def reference(self, x: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 1]"]:
        """
        Reference state (13,): x's p and v, attitude D, rate omega_d.
        """
    def torque(self, x: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        Commanded body torque (3,), saturated, N m.
        """
    @property
    def gains(self) -> AttitudeGains:
        """
        The AttitudeGains.
        """
class LandmarkMap:
    """
    The known keypoints M: surface points, outward normals, albedo.
    
    All in the asteroid frame. Normals must be unit vectors (within 1e-6; they are stored exactly
    unit) and albedo must lie in (0, 1].
    """
    def __getstate__(self) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]]:
        ...
    def __init__(self, points: numpy.typing.ArrayLike, normals: numpy.typing.ArrayLike, albedo: numpy.typing.ArrayLike) -> None:
        """
        Parameters
        ----------
        points : (N, 3) array_like
            Landmark positions, asteroid frame, m.
        normals : (N, 3) array_like
            Outward unit normals.
        albedo : (N,) array_like
            Albedo of each landmark's mark, in (0, 1].
        """
    def __len__(self) -> int:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    @property
    def albedo(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        Albedo (N,) (a copy).
        """
    @property
    def normals(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]"]:
        """
        Unit outward normals (N, 3) (a copy).
        """
    @property
    def points(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]"]:
        """
        Positions (N, 3), asteroid frame, m (a copy).
        """
    @property
    def size(self) -> int:
        """
        Number of landmarks N.
        """
class GeometricDetectionConfig:
    """
    Parameters of the geometric detection model (landmarks.h).
    """
    def __getstate__(self) -> tuple[float, float, float, float, float]:
        ...
    def __init__(self, pixel_noise_px: typing.SupportsFloat | typing.SupportsIndex = 0.2, max_view_angle_rad: typing.SupportsFloat | typing.SupportsIndex = 1.2042771838760873, gain: typing.SupportsFloat | typing.SupportsIndex = 550.0, blur_scale_px: typing.SupportsFloat | typing.SupportsIndex = 1.0, clipped_noise_px: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> None:
        """
        Parameters
        ----------
        pixel_noise_px : float
            Standard deviation of a detected pixel per axis (>= 0).
        max_view_angle_rad : float
            Largest angle between a landmark's normal and the line of sight, in (0, pi].
        gain : float
            The renderer's gain, for the brightness b = gain albedo max(0, n . s) / 255 (> 0).
        blur_scale_px : float
            δ1: a feature is lost with probability 1 - exp(-streak / blur_scale_px) (> 0).
        clipped_noise_px : float
            Per-axis localisation noise added at a window of detectable brightness that clips
            everything: the noise is pixel_noise_px + clipped_noise_px (1 - (high - low)) (>= 0;
            0 for the geometric truth).
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def localisation_noise_px(self, window_low: typing.SupportsFloat | typing.SupportsIndex, window_high: typing.SupportsFloat | typing.SupportsIndex) -> float:
        """
        The per-axis localisation noise, px, of a detection through the brightness window [window_low, window_high].
        """
    def validate(self) -> None:
        """
        Raise CffdiError naming the field that is out of range.
        """
    @property
    def blur_scale_px(self) -> float:
        """
        δ1 blur scale, px.
        """
    @blur_scale_px.setter
    def blur_scale_px(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def clipped_noise_px(self) -> float:
        """
        Localisation noise added at a fully clipping brightness window, px.
        """
    @clipped_noise_px.setter
    def clipped_noise_px(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gain(self) -> float:
        """
        Renderer gain used for the brightness.
        """
    @gain.setter
    def gain(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_view_angle_rad(self) -> float:
        """
        Largest angle off the normal at which a landmark is seen, rad.
        """
    @max_view_angle_rad.setter
    def max_view_angle_rad(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def pixel_noise_px(self) -> float:
        """
        Pixel noise standard deviation per axis, px.
        """
    @pixel_noise_px.setter
    def pixel_noise_px(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class Detections:
    """
    The detected features of one frame.
    """
    def __getstate__(self) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"], numpy.typing.NDArray[numpy.int64]]:
        ...
    def __init__(self, pixels: numpy.typing.ArrayLike, truth_landmark: numpy.typing.ArrayLike) -> None:
        """
        Parameters
        ----------
        pixels : (N, 2) array_like
            Detected pixels (u, v).
        truth_landmark : (N,) array_like of int
            The true landmark of each detection, -1 for spurious and stuck ones.
        """
    def __len__(self) -> int:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    @property
    def pixels(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        """
        Detected pixels (N, 2) as (u, v).
        """
    @property
    def truth_landmark(self) -> numpy.typing.NDArray[numpy.int64]:
        """
        Truth only, for diagnostics: the landmark of each detection, -1 when it has none.
        """
class MeshVisibility:
    """
    The mesh's per-landmark answers (MeshRayCaster.landmark_visibility).
    
    Empty arrays mean "use the fast approximation" (facing implies visible, no cast shadows).
    """
    def __init__(self, occluded: numpy.typing.ArrayLike = None, shadowed: numpy.typing.ArrayLike = None) -> None:
        """
        Parameters
        ----------
        occluded : (N,) array_like of bool, optional
            Line of sight from the camera blocked, per landmark of the map.
        shadowed : (N,) array_like of bool, optional
            In a cast shadow, per landmark.
        """
    @property
    def occluded(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        Per landmark: line of sight blocked (empty: not given).
        """
    @property
    def shadowed(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        Per landmark: in a cast shadow (empty: not given).
        """
class MeshRayCaster:
    """
    Ray casting on the shape model with Embree 3: occlusion and cast shadows of landmarks.
    
    The mesh is the body's triangle model in the asteroid frame (metres). Rays are traced in single
    precision; landmark rays start surface_offset_m off the surface along the normal so that a
    landmark's own facet does not hide it. Queries release the GIL and may run from several
    threads at once. See raycast.h.
    """
    def __init__(self, vertices: numpy.typing.ArrayLike, faces: numpy.typing.ArrayLike, surface_offset_m: typing.SupportsFloat | typing.SupportsIndex | None = None) -> None:
        """
        Builds the Embree scene (releases the GIL).
        
        Parameters
        ----------
        vertices : (N, 3) array_like
            Vertex positions, asteroid frame, m.
        faces : (M, 3) array_like of int
            Vertex indices of each triangle, in [0, N).
        surface_offset_m : float, optional
            How far landmark rays start off the surface along the normal (>= 0); by default 1e-4 of
            the bounding radius, the renderer's shadow offset.
        """
    def __repr__(self) -> str:
        ...
    def landmark_visibility(self, points: numpy.typing.ArrayLike, normals: numpy.typing.ArrayLike, camera_position: numpy.typing.ArrayLike, sun_direction: numpy.typing.ArrayLike) -> MeshVisibility:
        """
        The mesh's answers for landmarks: occluded from the camera, in a cast shadow.
        
        What the truth passes to detect_geometric; releases the GIL.
        
        Parameters
        ----------
        points : (N, 3) array_like
            Landmark surface points, asteroid frame, m.
        normals : (N, 3) array_like
            Their outward unit normals.
        camera_position : (3,) array_like
            Asteroid frame, m.
        sun_direction : (3,) array_like
            Towards the sun, asteroid frame (any non-zero length).
        
        Returns
        -------
        MeshVisibility
            Per landmark: line of sight to the camera blocked, ray to the sun blocked.
        """
    def occluded(self, origins: numpy.typing.ArrayLike, directions: numpy.typing.ArrayLike, tfar: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.bool], "[m, 1]"]:
        """
        Whether a triangle lies on each ray segment origin + t direction, t in [0, tfar].
        
        Releases the GIL.
        
        Parameters
        ----------
        origins : (N, 3) array_like
            Ray origins, asteroid frame, m.
        directions : (N, 3) array_like
            Non-zero ray directions (need not be unit).
        tfar : (N,) array_like
            Segment ends in units of the direction's length, >= 0; inf for an unbounded ray.
        
        Returns
        -------
        (N,) ndarray of bool
            True where the segment is blocked.
        """
    @property
    def bounding_radius_m(self) -> float:
        """
        Largest vertex distance from the origin, m.
        """
    @property
    def face_count(self) -> int:
        """
        Triangles M.
        """
    @property
    def surface_offset_m(self) -> float:
        """
        Offset of landmark rays along the normal, m.
        """
    @property
    def vertex_count(self) -> int:
        """
        Vertices N.
        """
class Rng:
    """
    The seeded random generator that every draw of cffdi goes through.
    
    A 64-bit Mersenne Twister (C++'s std::mt19937_64): the same seed gives the same numbers on every
    platform, and the C++ functions that take an Rng advance this very generator, so a sequence of
    calls is reproducible. It pickles (its full state), so a campaign can checkpoint and resume
    mid-stream. Not thread-safe: give each thread its own.
    """
    __hash__: typing.ClassVar[None] = None
    def __copy__(self) -> Rng:
        ...
    def __deepcopy__(self, memo: dict) -> Rng:
        ...
    def __eq__(self, other: typing.Any) -> bool:
        """
        True when both generators are in the same state.
        """
    def __getstate__(self) -> tuple[str]:
        ...
    def __init__(self, seed: int = 0) -> None:
        """
        Parameters
        ----------
        seed : int
            In [0, 2**64).
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def copy(self) -> Rng:
        """
        An independent generator in the same state.
        """
    def discard(self, n: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        Advance the generator by n raw outputs, 0 <= n <= 2**28 (linear in n).
        """
    def next_uint64(self) -> int:
        """
        The next raw 64-bit output, an int in [0, 2**64).
        """
    def uniform(self) -> float:
        """
        A float uniform in [0, 1).
        """
class FaultKind:
    """
    The fault hypotheses δ0..δ3 (faults.h).
    
    Member names are the names of summary.json: none, dynamic_scene, sensor_damage,
    visually_deprived (see fault_name and fault_from_name).
    
    
    Members:
    
      none : δ0, the healthy pipeline.
    
      dynamic_scene : δ1: the scene spins about the optical axis.
    
      sensor_damage : δ2: a broken lens region, spurious and stuck pixels.
    
      visually_deprived : δ3: the illumination window narrows.
    """
    __members__: typing.ClassVar[dict[str, FaultKind]]
    dynamic_scene: typing.ClassVar[FaultKind]
    none: typing.ClassVar[FaultKind]
    sensor_damage: typing.ClassVar[FaultKind]
    visually_deprived: typing.ClassVar[FaultKind]
    @typing.overload
    def __eq__(self, other: FaultKind) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    @typing.overload
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @typing.overload
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: FaultKind) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    @typing.overload
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @typing.overload
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class IlluminationWindow:
    """
    Window [low, high] of detectable brightness.
    
    Brightness is normalised: b = gain * albedo * max(0, n . s) / 255, the renderer's pixel value
    over 255. The healthy camera's window is [0.08, 0.97]; δ3 narrows it.
    """
    def __getstate__(self) -> tuple[float, float]:
        ...
    def __init__(self, low: typing.SupportsFloat | typing.SupportsIndex = 0.08, high: typing.SupportsFloat | typing.SupportsIndex = 0.97) -> None:
        """
        Parameters
        ----------
        low, high : float
            Bounds of the normalised brightness, low < high.
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def validate(self) -> None:
        """
        Raise CffdiError unless low < high, both finite.
        """
    @property
    def high(self) -> float:
        """
        Upper bound: brighter (saturated) landmarks are not detected (> low).
        """
    @high.setter
    def high(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def low(self) -> float:
        """
        Lower bound: darker landmarks are not detected (< high).
        """
    @low.setter
    def low(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class FaultScenario:
    """
    One draw of a fault's random parameters (faults.h).
    
    The default is the healthy scenario. Draw one with sample_fault_scenario; the attributes may
    also be set by hand (each setter checks its value).
    """
    def __getstate__(self) -> tuple:
        ...
    def __init__(self) -> None:
        """
        The healthy scenario: kind none, severity 0, no lens region, the healthy window.
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def in_lens(self, pixel: numpy.typing.ArrayLike) -> typing.Any:
        """
        Whether pixels lie in the broken lens disc (closed; never for radius 0).
        
        Parameters
        ----------
        pixel : (2,) or (N, 2) array_like
            (u, v).
        
        Returns
        -------
        bool or (N,) ndarray of bool
        """
    def validate(self) -> None:
        """
        Raise CffdiError naming the field that is out of range.
        """
    @property
    def kind(self) -> FaultKind:
        """
        The FaultKind.
        """
    @kind.setter
    def kind(self, arg1: FaultKind) -> None:
        ...
    @property
    def lens_centre_px(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        """
        δ2: centre (u, v) of the broken lens disc, pixels, shape (2,).
        """
    @lens_centre_px.setter
    def lens_centre_px(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def lens_radius_px(self) -> float:
        """
        δ2: radius of the broken lens disc, pixels (0: no disc).
        """
    @lens_radius_px.setter
    def lens_radius_px(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def severity(self) -> float:
        """
        Severity in [0, 1]: 0 no effect, MILD_SEVERITY mild, 1 severe.
        """
    @severity.setter
    def severity(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def spin_axis(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        δ1: the unit spin axis, body (= camera) frame; +z_C, the optical axis, by default.
        """
    @spin_axis.setter
    def spin_axis(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def spin_rate_rad_s(self) -> float:
        """
        δ1: the spin rate about spin_axis that the disturbance drives the body to, rad/s (signed).
        """
    @spin_rate_rad_s.setter
    def spin_rate_rad_s(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def spurious_rate(self) -> float:
        """
        δ2: mean number of spurious features per frame inside the disc (Poisson), at most MAX_SPURIOUS_RATE.
        """
    @spurious_rate.setter
    def spurious_rate(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def stuck_jitter_px(self) -> float:
        """
        δ2: per-frame N(0, jitter^2) offset of each stuck pixel's detection, px.
        """
    @stuck_jitter_px.setter
    def stuck_jitter_px(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def stuck_pixels(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        """
        δ2: stuck pixels (N, 2) as (u, v), detected at exactly these places every frame.
        """
    @stuck_pixels.setter
    def stuck_pixels(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def window(self) -> IlluminationWindow:
        """
        The IlluminationWindow in effect (δ3 narrows it; a copy: assign to change it).
        """
    @window.setter
    def window(self, arg1: IlluminationWindow) -> None:
        ...
class WindowShape:
    """
    How a variant of δ3 narrows the window of detectable brightness.
    
    Members:
    
      both : Both ends move in (the hypotheses' model).
    
      dark : Only the dark end rises: a dim scene.
    
      bright : Only the bright end falls: glare.
    """
    __members__: typing.ClassVar[dict[str, WindowShape]]
    both: typing.ClassVar[WindowShape]
    bright: typing.ClassVar[WindowShape]
    dark: typing.ClassVar[WindowShape]
    @typing.overload
    def __eq__(self, other: WindowShape) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    @typing.overload
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @typing.overload
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: WindowShape) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    @typing.overload
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @typing.overload
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class FaultVariant:
    """
    How the truth's fault generator differs from the hypotheses' (faults.h).
    
    The default is no difference. The scenario's ``mismatch`` section sets it for the truth only.
    """
    def __getstate__(self) -> tuple[float, float, float, WindowShape]:
        ...
    def __init__(self, spin_axis_tilt_rad: typing.SupportsFloat | typing.SupportsIndex = 0.0, stuck_jitter_px: typing.SupportsFloat | typing.SupportsIndex = 0.0, stuck_cluster_px: typing.SupportsFloat | typing.SupportsIndex = 0.0, window_shape: WindowShape = ...) -> None:
        """
        Parameters
        ----------
        spin_axis_tilt_rad : float
            δ1: tilt of the spin axis from the optical axis, in [0, pi/2].
        stuck_jitter_px : float
            δ2: per-frame jitter of the stuck pixels, >= 0.
        stuck_cluster_px : float
            δ2: radius of the cluster the stuck pixels lie in, >= 0 (0: spread over the disc).
        window_shape : WindowShape
            δ3: which ends of the brightness window move.
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def validate(self) -> None:
        """
        Raise CffdiError naming the field that is out of range.
        """
    @property
    def spin_axis_tilt_rad(self) -> float:
        """
        δ1: tilt of the spin axis from the optical axis, rad.
        """
    @spin_axis_tilt_rad.setter
    def spin_axis_tilt_rad(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def stuck_cluster_px(self) -> float:
        """
        δ2: radius of the stuck pixels' cluster, px (0: spread).
        """
    @stuck_cluster_px.setter
    def stuck_cluster_px(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def stuck_jitter_px(self) -> float:
        """
        δ2: per-frame jitter of the stuck pixels, px.
        """
    @stuck_jitter_px.setter
    def stuck_jitter_px(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def window_shape(self) -> WindowShape:
        """
        δ3: which ends of the brightness window move.
        """
    @window_shape.setter
    def window_shape(self, arg1: WindowShape) -> None:
        ...
class ImageNoiseConfig:
    """
    The image sensor's noise.
    """
    def __getstate__(self) -> tuple[float]:
        ...
    def __init__(self, *, read_noise_dn: typing.SupportsFloat | typing.SupportsIndex = 2.0) -> None:
        """
        Parameters (keyword only)
        ----------
        read_noise_dn : float
            Standard deviation of the Gaussian read noise, grey levels (>= 0; 0 adds none).
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def validate(self) -> None:
        """
        Raise CffdiError for a bad read noise.
        """
    @property
    def read_noise_dn(self) -> float:
        """
        Read-noise standard deviation, grey levels.
        """
    @read_noise_dn.setter
    def read_noise_dn(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class ImageDetectionConfig:
    """
    Settings of the Shi-Tomasi corner detector of image mode.
    """
    def __getstate__(self) -> tuple[int, float, float, int, bool]:
        ...
    def __init__(self, *, max_features: typing.SupportsInt | typing.SupportsIndex = 1500, quality_level: typing.SupportsFloat | typing.SupportsIndex = 0.01, min_distance_px: typing.SupportsFloat | typing.SupportsIndex = 4.0, block_size: typing.SupportsInt | typing.SupportsIndex = 5, subpixel: bool = True) -> None:
        """
        Parameters (keyword only)
        ----------
        max_features : int
            Most corners returned, the strongest first (> 0).
        quality_level : float
            Corners weaker than this fraction of the strongest one are dropped, in (0, 1].
        min_distance_px : float
            Smallest distance between two corners, pixels, in (0, MAX_CORNER_DISTANCE_PX].
        block_size : int
            Side of the window of the structure tensor, pixels, in [1, MAX_BLOCK_SIZE].
        subpixel : bool
            Refine the corners with Förstner's operator (the better of a corner and a round-blob
            fit; cv::cornerSubPix, a corner fit only, misplaces the landmarks' round marks).
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def validate(self) -> None:
        """
        Raise CffdiError naming the field that is out of range.
        """
    @property
    def block_size(self) -> int:
        """
        Structure-tensor window side, pixels.
        """
    @block_size.setter
    def block_size(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_features(self) -> int:
        """
        Most corners returned.
        """
    @max_features.setter
    def max_features(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def min_distance_px(self) -> float:
        """
        Smallest distance between corners, pixels.
        """
    @min_distance_px.setter
    def min_distance_px(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def quality_level(self) -> float:
        """
        Relative corner strength threshold, (0, 1].
        """
    @quality_level.setter
    def quality_level(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def subpixel(self) -> bool:
        """
        Subpixel refinement (Förstner's operator) on/off.
        """
    @subpixel.setter
    def subpixel(self, arg1: bool) -> None:
        ...
class AssociationConfig:
    """
    Parameters of the association.
    """
    def __getstate__(self) -> tuple[float]:
        ...
    def __init__(self, gate_px: typing.SupportsFloat | typing.SupportsIndex = 6.0) -> None:
        """
        gate_px : float -- detections further than this from every prediction stay unmatched (> 0).
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def validate(self) -> None:
        """
        Raise CffdiError for a bad gate.
        """
    @property
    def gate_px(self) -> float:
        """
        Association gate, px.
        """
    @gate_px.setter
    def gate_px(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PoseStatus:
    """
    Outcome of a pose estimate (pnp.h).
    
    Member names are those of pose_status_name: ok, too_few_correspondences, ransac_failed,
    refinement_failed, non_finite. Only ``ok`` carries a pose; the others are reliability signals.
    
    
    Members:
    
      ok : A refined pose with its covariance.
    
      too_few_correspondences : Fewer correspondences than PnpConfig.min_correspondences.
    
      ransac_failed : No model explained PnpConfig.min_inliers correspondences.
    
      refinement_failed : The refinement did not converge, or the inliers leave the pose undetermined (collinear or coincident landmarks).
    
      non_finite : An input row or the result was NaN or infinite.
    """
    __members__: typing.ClassVar[dict[str, PoseStatus]]
    non_finite: typing.ClassVar[PoseStatus]
    ok: typing.ClassVar[PoseStatus]
    ransac_failed: typing.ClassVar[PoseStatus]
    refinement_failed: typing.ClassVar[PoseStatus]
    too_few_correspondences: typing.ClassVar[PoseStatus]
    @typing.overload
    def __eq__(self, other: PoseStatus) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    @typing.overload
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @typing.overload
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: PoseStatus) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    @typing.overload
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @typing.overload
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class PnpConfig:
    """
    Settings of the PnP RANSAC and its Ceres refinement.
    """
    def __getstate__(self) -> tuple[int, int, float, float, int, bool, float, float]:
        ...
    def __init__(self, min_correspondences: typing.SupportsInt | typing.SupportsIndex = 6, ransac_iterations: typing.SupportsInt | typing.SupportsIndex = 100, ransac_threshold_px: typing.SupportsFloat | typing.SupportsIndex = 1.0, ransac_confidence: typing.SupportsFloat | typing.SupportsIndex = 0.999, min_inliers: typing.SupportsInt | typing.SupportsIndex = 6, refine: bool = True, huber_scale_px: typing.SupportsFloat | typing.SupportsIndex = 1.0, pixel_sigma_px: typing.SupportsFloat | typing.SupportsIndex = 0.5) -> None:
        """
        Parameters
        ----------
        min_correspondences : int
            Fewer correspondences give too_few_correspondences (>= 4).
        ransac_iterations : int
            Most RANSAC samples drawn, in [1, MAX_RANSAC_ITERATIONS]; fewer when the confidence is reached.
        ransac_threshold_px : float
            Reprojection error (pixels, Euclidean) below which a correspondence is an inlier.
        ransac_confidence : float
            Probability in (0, 1) that RANSAC drew an outlier-free sample when it stops early.
        min_inliers : int
            Fewer inliers give ransac_failed (>= 3).
        refine : bool
            Refine the RANSAC pose over its inliers with Ceres (Huber loss).
        huber_scale_px : float
            Scale of the refinement's Huber loss, pixels.
        pixel_sigma_px : float
            Keypoint noise, pixels; scales the reported covariance.
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def validate(self) -> None:
        """
        Raise CffdiError naming the field that is out of range.
        """
    @property
    def huber_scale_px(self) -> float:
        """
        Huber scale of the refinement, pixels.
        """
    @huber_scale_px.setter
    def huber_scale_px(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_correspondences(self) -> int:
        """
        Fewer correspondences give too_few_correspondences.
        """
    @min_correspondences.setter
    def min_correspondences(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def min_inliers(self) -> int:
        """
        Fewer inliers give ransac_failed.
        """
    @min_inliers.setter
    def min_inliers(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def pixel_sigma_px(self) -> float:
        """
        Keypoint noise that scales the covariance, pixels.
        """
    @pixel_sigma_px.setter
    def pixel_sigma_px(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ransac_confidence(self) -> float:
        """
        RANSAC's early-stopping confidence, in (0, 1).
        """
    @ransac_confidence.setter
    def ransac_confidence(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ransac_iterations(self) -> int:
        """
        Most RANSAC samples drawn.
        """
    @ransac_iterations.setter
    def ransac_iterations(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def ransac_threshold_px(self) -> float:
        """
        Inlier reprojection threshold, pixels.
        """
    @ransac_threshold_px.setter
    def ransac_threshold_px(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def refine(self) -> bool:
        """
        Whether the Ceres refinement runs.
        """
    @refine.setter
    def refine(self, arg1: bool) -> None:
        ...
class PoseEstimate:
    """
    A camera pose from 2D-3D correspondences.
    
    position: camera position in the asteroid frame (m); attitude: quaternion [w, x, y, z], camera
    to asteroid; covariance (6, 6) of [dp (m), dtheta (rad, body frame, q = q_hat (x) exp(dtheta))];
    inliers: indices into the correspondences; rms_reprojection_px over the inliers.
    """
    def __getstate__(self) -> tuple[PoseStatus, typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[6, 6]"], list[int], float]:
        ...
    def __init__(self, status: PoseStatus = ..., position: numpy.typing.ArrayLike = [0.0, 0.0, 0.0], attitude: numpy.typing.ArrayLike = [1.0, 0.0, 0.0, 0.0], covariance: numpy.typing.ArrayLike = ..., inliers: numpy.typing.ArrayLike = None, rms_reprojection_px: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> None:
        """
        A pose measurement, e.g. to feed Ekf.update_pose from elsewhere.
        
        The defaults are those of a failed estimate; a measurement passes status=PoseStatus.ok.
        
        Parameters
        ----------
        status : PoseStatus
        position : (3,) array_like
        attitude : (4,) array_like
            Quaternion [w, x, y, z], camera to asteroid; normalised.
        covariance : (6, 6) array_like
            Symmetric covariance of [dp, dtheta].
        inliers : sequence of int, optional
        rms_reprojection_px : float
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    @property
    def attitude(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
        """
        Quaternion (4,) [w, x, y, z], camera to asteroid.
        """
    @property
    def covariance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[6, 6]"]:
        """
        Covariance (6, 6) of [dp, dtheta]; a large diagonal when not ok.
        """
    @property
    def inliers(self) -> list[int]:
        """
        Indices of the inlier correspondences.
        """
    @property
    def ok(self) -> bool:
        """
        True when status is PoseStatus.ok.
        """
    @property
    def position(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        Camera position (3,) in the asteroid frame, m.
        """
    @property
    def rms_reprojection_px(self) -> float:
        """
        RMS reprojection error over the inliers, pixels.
        """
    @property
    def status(self) -> PoseStatus:
        """
        PoseStatus.
        """
class UpdateStatus:
    """
    Outcome of an EKF pose update.
    
    accepted: fused; rejected: the innovation failed the chi-square gate (state unchanged);
    skipped: the pose was not ok or carried no usable information (state unchanged).
    
    
    Members:
    
      accepted : The pose was fused.
    
      rejected : The chi-square gate rejected the innovation.
    
      skipped : No usable pose; the state stays as predicted.
    """
    __members__: typing.ClassVar[dict[str, UpdateStatus]]
    accepted: typing.ClassVar[UpdateStatus]
    rejected: typing.ClassVar[UpdateStatus]
    skipped: typing.ClassVar[UpdateStatus]
    @typing.overload
    def __eq__(self, other: UpdateStatus) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    @typing.overload
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @typing.overload
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: UpdateStatus) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    @typing.overload
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @typing.overload
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class EkfConfig:
    """
    Process noise and gate of the EKF.
    """
    def __getstate__(self) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[12, 1]"], float]:
        ...
    def __init__(self, process_noise_density: numpy.typing.ArrayLike = None, gate_chi2: typing.SupportsFloat | typing.SupportsIndex = 22.46) -> None:
        """
        Parameters
        ----------
        process_noise_density : (12,) array_like, optional
            Per-second noise densities of the tangent blocks [p, v, theta, omega]: Q = diag(d^2) dt.
            None keeps the defaults (ekf.h: 1e-4 for p, 2e-4 for v and theta, 7e-5 for omega).
        gate_chi2 : float
            Pose updates whose squared Mahalanobis innovation exceeds this are rejected (6 dof;
            22.46 is the 0.999 quantile).
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def validate(self) -> None:
        """
        Raise CffdiError naming the field that is out of range.
        """
    @property
    def gate_chi2(self) -> float:
        """
        Chi-square gate of the pose update (6 dof).
        """
    @gate_chi2.setter
    def gate_chi2(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def process_noise_density(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[12, 1]"]:
        """
        Noise densities (12,) of [p, v, theta, omega], per sqrt(s).
        """
    @process_noise_density.setter
    def process_noise_density(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
class PoseCorrection:
    """
    The EKF's gate verdict and corrected state for one pose.
    """
    @property
    def chi2(self) -> float:
        """
        Squared Mahalanobis distance of the innovation (NaN when skipped).
        """
    @property
    def state(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 1]"]:
        """
        The corrected state (13,), the prior unless accepted.
        """
    @property
    def status(self) -> UpdateStatus:
        """
        UpdateStatus of the pose.
        """
class Ekf:
    """
    Extended Kalman filter on x = [p, v, q, omega] with a multiplicative attitude error.
    
    The error state is [dp, dv, dtheta, domega] (12), q = q_hat (x) exp(dtheta). predict() runs
    Dynamics.step with the commanded torque and propagates the covariance with the step's exact
    tangent-space Jacobian; update_pose() fuses a PoseEstimate (Joseph form, chi-square gate).
    """
    def __init__(self, dynamics: Dynamics, config: EkfConfig = ...) -> None:
        ...
    def initialize(self, x: numpy.typing.ArrayLike, covariance: numpy.typing.ArrayLike, error_covariance: typing.Any = None) -> None:
        """
        Start the filter.
        
        Parameters
        ----------
        x : (13,) array_like
            Initial state [p, v, q, omega]; q must be a unit quaternion.
        covariance : (12, 12) array_like
            Symmetric positive definite error-state covariance.
        error_covariance : (12, 12) array_like, optional
            The covariance of the estimate's actual error, where it differs from `covariance` (a
            restart that inflates the filter's on purpose); None: `covariance`. Symmetric positive
            definite.
        """
    def predict(self, torque: numpy.typing.ArrayLike, dt: typing.SupportsFloat | typing.SupportsIndex) -> None:
        """
        Propagate over dt (s, > 0) under the commanded body torque (3,), N m (saturated).
        """
    def update_pose(self, pose: PoseEstimate) -> UpdateStatus:
        """
        Fuse a pose measurement.
        
        Parameters
        ----------
        pose : PoseEstimate
        
        Returns
        -------
        UpdateStatus
            skipped when the pose is not ok or unusable (non-finite, covariance not positive
            definite), rejected when the innovation fails the gate; the state is then unchanged.
        """
    @property
    def covariance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[12, 12]"]:
        """
        Error-state covariance (12, 12).
        """
    @property
    def error_covariance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[12, 12]"]:
        """
        Covariance (12, 12) of the estimate's actual error: propagated and updated with the filter's own transitions and gains, from initialize's error_covariance.
        """
    @property
    def initialized(self) -> bool:
        """
        Whether initialize() was called.
        """
    @property
    def last_innovation_chi2(self) -> float:
        """
        Squared Mahalanobis distance of the last update's innovation; NaN after a skipped update and before the first one.
        """
    @property
    def state(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 1]"]:
        """
        Estimated state (13,).
        """
class FrameRecord:
    """
    What the reliability tests read of one frame.
    """
    def __getstate__(self) -> tuple[float, typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"], numpy.typing.NDArray[numpy.int64], int]:
        ...
    def __init__(self, time_s: typing.SupportsFloat | typing.SupportsIndex = 0.0, estimate: numpy.typing.ArrayLike = None, pixels: numpy.typing.ArrayLike = None, landmarks: numpy.typing.ArrayLike = None, pose_status: PoseStatus | None = None) -> None:
        """
        Parameters
        ----------
        time_s : float
        estimate : (13,) array_like, optional
            The perception's state estimate x̂ (zeros when not given).
        pixels : (N, 2) array_like, optional
            Every detection of the frame, (u, v).
        landmarks : (N,) array_like of int, optional
            Per detection the associated landmark index, or -1 (all -1 when not given).
        pose_status : PoseStatus, optional
            Status of the frame's PnP (PoseStatus.ok when not given).
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def validate(self) -> None:
        """
        Raise CffdiError naming the field that is out of range.
        """
    @property
    def estimate(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 1]"]:
        """
        State estimate (13,) (a copy: assign to change it).
        """
    @estimate.setter
    def estimate(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def landmarks(self) -> numpy.typing.NDArray[numpy.int64]:
        """
        Per detection: landmark index or -1, int64 (N,) (a copy).
        """
    @landmarks.setter
    def landmarks(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def pixels(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        """
        Detections (N, 2) (a copy); the same N as `landmarks`.
        """
    @pixels.setter
    def pixels(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def pose_status(self) -> PoseStatus:
        """
        PoseStatus of the frame's PnP.
        """
    @pose_status.setter
    def pose_status(self, arg1: PoseStatus) -> None:
        ...
    @property
    def time_s(self) -> float:
        """
        Time, s.
        """
    @time_s.setter
    def time_s(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class ReliabilityConfig:
    """
    Scales and tolerance of the paper's six tests.
    """
    def __getstate__(self) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[6, 1]"], float, typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]]:
        ...
    def __init__(self, scales: numpy.typing.ArrayLike = [15.0, 5.0, 20.0, 1.0, 2.0, 0.02], stationary_tolerance_px: typing.SupportsFloat | typing.SupportsIndex = 0.001, interframe_weights: numpy.typing.ArrayLike = [0.01, 1.0, 1.0, 0.1]) -> None:
        """
        Parameters
        ----------
        scales : (6,) array_like
            c1..c6 of the normalisation r1 = 1 - tanh(s1 / c1), rj = tanh(sj / cj); all > 0.
        stationary_tolerance_px : float
            s2 counts detections within this distance of one in the previous frame (>= 0).
        interframe_weights : (4,) array_like
            Weights of s6 for the tangent blocks [dp, dv, dtheta, domega] (see reliability.h).
        """
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def validate(self) -> None:
        """
        Raise CffdiError naming the field that is out of range.
        """
    @property
    def interframe_weights(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
        """
        Weights (4,) of s6's tangent blocks [dp, dv, dtheta, domega].
        """
    @interframe_weights.setter
    def interframe_weights(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def scales(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[6, 1]"]:
        """
        c1..c6 (6,) (a copy: assign to change it).
        """
    @scales.setter
    def scales(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def stationary_tolerance_px(self) -> float:
        """
        Tolerance of s2, px.
        """
    @stationary_tolerance_px.setter
    def stationary_tolerance_px(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class ReliabilityContext:
    """
    What a reliability test may read besides the window.
    
    Attributes `map` (LandmarkMap) and `camera` (PinholeCamera). The context a registry lends to a
    test written in Python is valid during statistic() only (attributes read then stay valid).
    """
    def __init__(self, map: LandmarkMap, camera: PinholeCamera) -> None:
        """
        A context over a map and a camera.
        """
    @property
    def camera(self) -> typing.Any:
        """
        The PinholeCamera.
        """
    @property
    def map(self) -> typing.Any:
        """
        The LandmarkMap.
        """
class ReliabilityTest:
    """
    A reliability test s_j over a window of frames.
    
    Subclass it in Python to add a test to a ReliabilityRegistry next to the C++ ones: call
    super().__init__(), define name() -> str and statistic(window, context) -> float (window: a list
    of FrameRecord, oldest first; context: a ReliabilityContext with `map` and `camera`), and
    optionally higher_is_healthy() -> bool (default False: the test rises under a fault).
    """
    def __init__(self) -> None:
        """
        For subclasses written in Python.
        """
    def __repr__(self) -> str:
        ...
    def higher_is_healthy(self) -> bool:
        """
        True when high values are healthy: normalised 1 - tanh(s / c) instead of tanh(s / c).
        """
    def name(self) -> str:
        """
        The test's name, unique within a registry.
        """
    def statistic(self, window: collections.abc.Sequence[FrameRecord], context: ReliabilityContext) -> float:
        """
        The raw statistic s_j of a window.
        
        Parameters
        ----------
        window : list of FrameRecord
            Oldest first.
        context : ReliabilityContext
        
        Returns
        -------
        float
        """
class ReliabilityRegistry:
    """
    The reliability tests of the FDI, over a window of W frames.
    
    Tests written in C++ and in Python (subclasses of ReliabilityTest) sit side by side; each has a
    scale c_j for its normalisation to [0, 1], where every r_j rises under a fault.
    """
    @staticmethod
    def paper(config: ReliabilityConfig = ...) -> ReliabilityRegistry:
        """
        The paper's s1..s6 (names feature_count, stationary_pixels, ego_motion, sharpness, optical_flow, interframe), W = 2.
        """
    def __init__(self, window: typing.SupportsInt | typing.SupportsIndex = 2) -> None:
        """
        An empty registry over windows of `window` frames (>= 1).
        """
    def __len__(self) -> int:
        ...
    def __repr__(self) -> str:
        ...
    def add(self, test: ReliabilityTest, scale: typing.SupportsFloat | typing.SupportsIndex) -> None:
        """
        Append a test.
        
        Parameters
        ----------
        test : ReliabilityTest
            Kept alive by the registry (a Python subclass too).
        scale : float
            Its normalisation scale c (> 0).
        
        Raises CffdiError for None, a non-positive scale or a name already registered.
        """
    def evaluate(self, window: collections.abc.Sequence[FrameRecord], map: LandmarkMap, camera: PinholeCamera) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        The normalised tests r (D,) of a window: normalise(statistics(window, map, camera)).
        """
    def normalise(self, statistics: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        r (D,) from s (D,): 1 - tanh(s / c) for the healthy-high tests, tanh(s / c) for the others.
        """
    def statistics(self, window: collections.abc.Sequence[FrameRecord], map: LandmarkMap, camera: PinholeCamera) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        Raw statistics s (D,) of a window.
        
        Parameters
        ----------
        window : list of FrameRecord
            Exactly `window` frames, oldest first.
        map : LandmarkMap
        camera : PinholeCamera
        
        Returns
        -------
        (D,) ndarray
        """
    @property
    def names(self) -> list[str]:
        """
        Test names, in order.
        """
    @property
    def scales(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        Normalisation scales (D,).
        """
    @property
    def size(self) -> int:
        """
        Number of tests D.
        """
    @property
    def window(self) -> int:
        """
        Frames per window W.
        """
class RecoveryConfig:
    """
    How the pipeline recovers when the motion outruns the EKF.
    """
    def __getstate__(self) -> tuple[float, int, float]:
        ...
    def __init__(self, gate_px: typing.SupportsFloat | typing.SupportsIndex = 30.0, max_rejections: typing.SupportsInt | typing.SupportsIndex = 2, reset_rate_sigma: typing.SupportsFloat | typing.SupportsIndex = 0.3) -> None:
        """
        Parameters
        ----------
        gate_px : float
            Association gate of the second attempt when PnP fails on the normal gate.
        max_rejections : int
            Consecutive good poses rejected by the EKF's gate before the filter restarts at the pose.
        reset_rate_sigma : float
            Standard deviation (rad/s) of the body rate after a restart.
        """
    def __setstate__(self, arg0: tuple) -> None:
        ...
    @property
    def gate_px(self) -> float:
        """
        Recovery association gate, px.
        """
    @property
    def max_rejections(self) -> int:
        """
        Rejections before a restart.
        """
    @property
    def reset_rate_sigma(self) -> float:
        """
        Rate uncertainty after a restart, rad/s.
        """
class PipelineConfig:
    """
    Settings of every stage of the perception pipeline.
    """
    def __getstate__(self) -> tuple[GeometricDetectionConfig, AssociationConfig, PnpConfig, EkfConfig, ImageDetectionConfig, RecoveryConfig]:
        ...
    def __init__(self, detection: GeometricDetectionConfig = ..., association: AssociationConfig = ..., pnp: PnpConfig = ..., ekf: EkfConfig = ..., image: ImageDetectionConfig = ..., recovery: RecoveryConfig = ...) -> None:
        """
        Each stage's config; the detection config's view angle and gain also shape the association.
        """
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def validate(self) -> None:
        """
        Raise CffdiError naming the stage's bad field.
        """
    @property
    def association(self) -> AssociationConfig:
        """
        AssociationConfig.
        """
    @property
    def detection(self) -> GeometricDetectionConfig:
        """
        GeometricDetectionConfig.
        """
    @property
    def ekf(self) -> EkfConfig:
        """
        EkfConfig.
        """
    @property
    def image(self) -> ImageDetectionConfig:
        """
        ImageDetectionConfig.
        """
    @property
    def pnp(self) -> PnpConfig:
        """
        PnpConfig.
        """
    @property
    def recovery(self) -> RecoveryConfig:
        """
        RecoveryConfig.
        """
class FrameResult:
    """
    What the pipeline made of one frame.
    """
    @property
    def associated(self) -> int:
        """
        Detections matched to a landmark.
        """
    @property
    def covariance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[12, 12]"]:
        """
        EKF error-state covariance (12, 12).
        """
    @property
    def detections(self) -> int:
        """
        Number of detections.
        """
    @property
    def error_covariance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[12, 12]"]:
        """
        Covariance (12, 12) of the estimate's actual error (Ekf.error_covariance).
        """
    @property
    def estimate(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 1]"]:
        """
        EKF state after the update (13,).
        """
    @property
    def filter_reset(self) -> bool:
        """
        Whether the EKF restarted at this frame's pose.
        """
    @property
    def landmarks(self) -> list[int]:
        """
        Per detection: the associated landmark index or -1.
        """
    @property
    def pose(self) -> PoseEstimate:
        """
        The PnP PoseEstimate.
        """
    @property
    def prior(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 1]"]:
        """
        EKF prediction for this frame (13,).
        """
    @property
    def recovery_gate(self) -> bool:
        """
        Whether the association needed the recovery gate.
        """
    @property
    def reliability(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        Normalised reliability tests r (empty until the window is full).
        """
    @property
    def statistics(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        Raw reliability statistics s (empty until the window is full).
        """
    @property
    def time_s(self) -> float:
        """
        Time of the frame, s.
        """
    @property
    def update(self) -> UpdateStatus:
        """
        UpdateStatus of the EKF's pose update.
        """
class PerceptionPipeline:
    """
    The perception pipeline of one camera frame.
    
    Detections -> association through the EKF's predicted pose -> PnP RANSAC + Ceres refinement
    -> EKF update -> reliability tests over the last W frames. Call predict() between frames with
    the commanded torques, then process() (detected pixels) or process_image() (an 8-bit image).
    """
    def __init__(self, map: LandmarkMap, camera: PinholeCamera, dynamics: Dynamics, config: PipelineConfig, registry: ReliabilityRegistry) -> None:
        ...
    def initialize(self, x0: numpy.typing.ArrayLike, p0: numpy.typing.ArrayLike) -> None:
        """
        Start the EKF at x0 (13,) with error covariance p0 (12, 12); empties the window.
        """
    def predict(self, torque: numpy.typing.ArrayLike, dt: typing.SupportsFloat | typing.SupportsIndex) -> None:
        """
        Propagate the EKF over dt (s) under the commanded torque (3,).
        """
    def process(self, pixels: numpy.typing.ArrayLike, time_s: typing.SupportsFloat | typing.SupportsIndex) -> FrameResult:
        """
        Run one frame on detected pixels.
        
        Parameters
        ----------
        pixels : (N, 2) array_like
            Detections (u, v).
        time_s : float
        
        Returns
        -------
        FrameResult
        """
    def process_image(self, image: numpy.typing.ArrayLike, time_s: typing.SupportsFloat | typing.SupportsIndex) -> FrameResult:
        """
        Detect corners on a (H, W) uint8 image, then run the frame; returns a FrameResult.
        """
    @property
    def camera(self) -> PinholeCamera:
        """
        The PinholeCamera.
        """
    @property
    def clutter_density_per_px2(self) -> float:
        """
        The last frame's detections that the association left unmatched, per square pixel (the counterfactual model's association clutter).
        """
    @property
    def consecutive_rejections(self) -> int:
        """
        Poses the EKF's gate rejected in a row up to the last frame.
        """
    @property
    def covariance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[12, 12]"]:
        """
        EKF covariance (12, 12).
        """
    @property
    def error_covariance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[12, 12]"]:
        """
        Covariance (12, 12) of the estimate's actual error: the EKF covariance without the restarts' reset rate sigma (Ekf.error_covariance).
        """
    @property
    def estimate(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 1]"]:
        """
        EKF state (13,).
        """
    @property
    def frames_since_correction(self) -> int:
        """
        Frames in a row up to the last one at which no pose corrected the EKF (no accepted update, no restart); 0 when the last frame's did.
        """
    @property
    def registry(self) -> ReliabilityRegistry:
        """
        The ReliabilityRegistry.
        """
class CounterfactualConfig:
    """
    Draws, frame timing and the hypotheses' severity prior of the counterfactual sampler.
    """
    def __getstate__(self) -> tuple[int, int, float, float, float]:
        ...
    def __init__(self, samples: typing.SupportsInt | typing.SupportsIndex = 30, steps_per_frame: typing.SupportsInt | typing.SupportsIndex = 5, dt: typing.SupportsFloat | typing.SupportsIndex = 0.02, severity_low: typing.SupportsFloat | typing.SupportsIndex = 0.35, severity_high: typing.SupportsFloat | typing.SupportsIndex = 1.0) -> None:
        """
        Parameters
        ----------
        samples : int
            Draws N per hypothesis (>= 1; the paper's 30).
        steps_per_frame : int
            RK4 steps from frame k-1 to frame k (>= 1).
        dt : float
            Seconds per step (> 0).
        severity_low, severity_high : float
            The hypotheses' severity prior U(severity_low, severity_high), within [0, 1], not empty,
            severity_high > 0; by default from MILD_SEVERITY to 1. Equal ends fix the severity.
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def validate(self) -> None:
        """
        Raise CffdiError naming the field that is out of range.
        """
    @property
    def dt(self) -> float:
        """
        Seconds per RK4 step.
        """
    @dt.setter
    def dt(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def samples(self) -> int:
        """
        Draws N per hypothesis.
        """
    @samples.setter
    def samples(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def severity_high(self) -> float:
        """
        Upper end of the hypotheses' severity prior.
        """
    @severity_high.setter
    def severity_high(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def severity_low(self) -> float:
        """
        Lower end of the hypotheses' severity prior.
        """
    @severity_low.setter
    def severity_low(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def steps_per_frame(self) -> int:
        """
        RK4 steps per frame.
        """
    @steps_per_frame.setter
    def steps_per_frame(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class CounterfactualSampler:
    """
    Samples p(r | do(u), do(delta_j)), the paper's eq. (intervention).
    
    Abduction: the EKF belief N(x_hat, P) at frame k-1. Action: the torque u over the frame and
    do(delta_j). Prediction: N draws of the true x_{k-1} from the belief, each with a severity from
    the prior and a fresh fault scenario (sample_fault_scenario), propagated to x_k under u (under
    dynamic_scene the scene's spin is added to the rate about +z_C and the disturbance holds it
    against the wheels), detected on the geometric model, and scored by the registry's tests on
    the pipeline's estimates: x_hat at k-1, and at k the EKF's update of its prediction with the
    pose PnP would measure from the draw's detections, through the filter's own gate. With a
    MeshRayCaster the detections see the mesh's occlusion and cast shadows, cast once per call at the
    belief's mean positions and shared by every draw; without it, facing the camera implies visible.
    See counterfactual.h.
    
    Landmarks that no draw can detect (facing away from every sampled position, or darker than the
    healthy window) are set aside first, which changes no number; the registry's tests see this
    candidate map in their context. The sampler reuses its buffers across calls: use one sampler
    per thread (a call while another thread's call runs raises CffdiError).
    """
    def __init__(self, map: LandmarkMap, camera: PinholeCamera, dynamics: Dynamics, pipeline: PipelineConfig, registry: ReliabilityRegistry, healthy: IlluminationWindow, config: CounterfactualConfig = ..., caster: MeshRayCaster = None) -> None:
        """
        Parameters
        ----------
        map : LandmarkMap
        camera : PinholeCamera
        dynamics : Dynamics
        pipeline : PipelineConfig
            The predicted pipeline's settings: detection, PnP, EKF and recovery.
        registry : ReliabilityRegistry
            Its window must be 2 frames (copied: tests in Python stay shared).
        healthy : IlluminationWindow
            The healthy camera's window, which visually_deprived narrows.
        config : CounterfactualConfig
        caster : MeshRayCaster, optional
            The shape model the detections see (shared, not copied); None for the fast approximation.
        """
    def __repr__(self) -> str:
        ...
    def predict_belief(self, x_estimate: numpy.typing.ArrayLike, covariance: numpy.typing.ArrayLike, torques: numpy.typing.ArrayLike) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[12, 12]"]]:
        """
        The belief the EKF predicts after holding each torque for one frame in turn.
        
        For predictions of a control sequence: sample_all at the returned belief under the sequence's
        next torque predicts the frame after it.
        
        Parameters
        ----------
        x_estimate : (13,) array_like
        covariance : (12, 12) array_like
        torques : (K, 3) array_like
            One torque per frame, body frame, N m (K may be 0).
        
        Returns
        -------
        tuple of (13,) ndarray and (12, 12) ndarray
            The predicted state and covariance.
        """
    def sample(self, x_prev_estimate: numpy.typing.ArrayLike, covariance: numpy.typing.ArrayLike, torque: numpy.typing.ArrayLike, kind: FaultKind, sun_direction: numpy.typing.ArrayLike, rng: Rng, consecutive_rejections: typing.SupportsInt | typing.SupportsIndex = 0, clutter_density_per_px2: typing.SupportsFloat | typing.SupportsIndex = 0.0, frames_since_correction: typing.SupportsInt | typing.SupportsIndex = 0, error_covariance: typing.Any = None) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        """
        Draws of the normalised tests r under do(u), do(kind); releases the GIL.
        
        Parameters
        ----------
        x_prev_estimate : (13,) array_like
            The EKF's estimate at frame k-1, [p, v, q, omega] (the abduction's mean).
        covariance : (12, 12) array_like
            Its covariance over the tangent space [dp, dv, dtheta, domega]; symmetric positive
            semi-definite (zeros give a point belief).
        torque : (3,) array_like
            The control input u held over the frame, body frame, N m.
        kind : FaultKind
            The hypothesis delta_j.
        sun_direction : (3,) array_like
            Towards the sun, asteroid frame (any non-zero length).
        rng : Rng
            Advanced by the draws.
        consecutive_rejections : int
            Poses the pipeline's EKF gate rejected in a row up to frame k-1
            (PerceptionPipeline.consecutive_rejections): a further rejection restarts the filter.
        clutter_density_per_px2 : float
            Detections the association left unmatched at frame k-1, per square pixel
            (PerceptionPipeline.clutter_density_per_px2): the association clutter of the draws.
        frames_since_correction : int
            Frames in a row up to frame k-1 at which no pose corrected the filter
            (PerceptionPipeline.frames_since_correction): how long the truth may have drifted from
            the estimate under a disturbance the filter does not model.
        error_covariance : (12, 12) array_like, optional
            The covariance of the estimate's error at frame k-1 (PerceptionPipeline.error_covariance):
            where the draws put the truth about the estimate, while the filter's gains and gate keep
            `covariance` (they differ after a filter restart). None: `covariance` for both.
        
        Returns
        -------
        (N, D) ndarray
            One row per draw, D = registry.size.
        """
    def sample_all(self, x_prev_estimate: numpy.typing.ArrayLike, covariance: numpy.typing.ArrayLike, torque: numpy.typing.ArrayLike, hypotheses: typing.Any, sun_direction: numpy.typing.ArrayLike, rng: Rng, consecutive_rejections: typing.SupportsInt | typing.SupportsIndex = 0, clutter_density_per_px2: typing.SupportsFloat | typing.SupportsIndex = 0.0, frames_since_correction: typing.SupportsInt | typing.SupportsIndex = 0, error_covariance: typing.Any = None, severities: typing.Any = None) -> list[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]]:
        """
        Draws under each hypothesis, with common belief draws; releases the GIL.
        
        The N belief samples are drawn once and shared by every hypothesis, so the differences
        between the hypotheses' distributions come from the faults alone.
        
        Parameters
        ----------
        x_prev_estimate : (13,) array_like
            The EKF's estimate at frame k-1, [p, v, q, omega] (the abduction's mean).
        covariance : (12, 12) array_like
            Its covariance over the tangent space [dp, dv, dtheta, domega]; symmetric positive
            semi-definite (zeros give a point belief).
        torque : (3,) array_like
            The control input u held over the frame, body frame, N m.
        hypotheses : sequence of FaultKind
            Non-empty, in the order of the result.
        sun_direction : (3,) array_like
        rng : Rng
        consecutive_rejections : int
        clutter_density_per_px2 : float
        frames_since_correction : int
        error_covariance : (12, 12) array_like, optional
            As in sample.
        severities : sequence of (N,) array_like, optional
            Per hypothesis, an empty array (the draws take their severities from the prior, stratified)
            or one severity in [0, 1] per draw, which the draws take instead (Diagnoser.severity_posterior);
            delta_0's must be empty.
        
        Returns
        -------
        list of (N, D) ndarray
            One per hypothesis.
        """
    @property
    def caster(self) -> MeshRayCaster:
        """
        The MeshRayCaster the detections see, or None.
        """
    @property
    def config(self) -> CounterfactualConfig:
        """
        The CounterfactualConfig (a copy).
        """
    @property
    def frame_dt(self) -> float:
        """
        Seconds from frame k-1 to frame k (steps_per_frame * dt).
        """
    @property
    def healthy_window(self) -> IlluminationWindow:
        """
        The healthy IlluminationWindow (a copy).
        """
    @property
    def last_coincidence_chances(self) -> list[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]]:
        """
        Each draw's expected number of stationary coincidences at frame k beyond its own throw, from the last sample or sample_all call.
        
        A list with one (N,) float array per hypothesis: over the landmarks detected in both frames,
        the chance that the detector's pixel noise puts the frame-k detection within the
        stationary-pixels test's tolerance of the frame k-1 one (counterfactual.h, "The stationary
        detections"). Zeros without a stationary-pixels test, a zero tolerance or a noise-free
        detector.
        """
    @property
    def last_feature_counts(self) -> list:
        """
        Each draw's feature count at frame k with its blur losses left random, from the last sample or sample_all call.
        
        A list with one list per hypothesis of one (lost, loss_probability) tuple per draw: the kept
        landmarks that the association predicts and the draw's blur took (without a clutter match in
        their place), and per such kept landmark its chance of being lost to the blur, a (K,) float
        array. An empty array: the draw's count is its own (a wrong match, or no blur); else the count
        is s1 + lost - L, L the Poisson-binomial number of losses (counterfactual.h).
        """
    @property
    def last_severities(self) -> list[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]]:
        """
        The severity each draw took, one (N,) array per hypothesis of the last sample or sample_all call (zeros under delta_0).
        """
    @property
    def last_update_statuses(self) -> list[typing.Annotated[numpy.typing.NDArray[numpy.int32], "[m, 1]"]]:
        """
        The EKF's verdict on each draw's pose at frame k in the last sample or sample_all call.
        
        A list with one (N,) int array per hypothesis, values of UpdateStatus (accepted 0, rejected 1,
        skipped 2): the back-end's own reliability signal, which the pipeline reports beside r
        (FrameResult.update).
        """
    @property
    def pipeline(self) -> PipelineConfig:
        """
        The PipelineConfig (a copy).
        """
    @property
    def registry(self) -> ReliabilityRegistry:
        """
        The ReliabilityRegistry (a copy sharing the tests).
        """
class BandwidthRule:
    """
    Rule of thumb for a KDE's bandwidth factor.
    
    Members:
    
      Scott : n^(-1/(d+4)), scipy's default.
    
      Silverman : (n (d+2) / 4)^(-1/(d+4)).
    """
    Scott: typing.ClassVar[BandwidthRule]
    Silverman: typing.ClassVar[BandwidthRule]
    __members__: typing.ClassVar[dict[str, BandwidthRule]]
    @typing.overload
    def __eq__(self, other: BandwidthRule) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    @typing.overload
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @typing.overload
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: BandwidthRule) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    @typing.overload
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @typing.overload
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class GaussianModel:
    """
    A multivariate normal density N(mean, covariance) of r.
    """
    def __getstate__(self) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]]:
        ...
    def __init__(self, mean: numpy.typing.ArrayLike, covariance: numpy.typing.ArrayLike) -> None:
        """
        Parameters
        ----------
        mean : (D,) array_like
        covariance : (D, D) array_like
            Symmetric positive definite.
        """
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def log_density(self, points: numpy.typing.ArrayLike) -> typing.Any:
        """
        Natural log of the density.
        
        Parameters
        ----------
        points : (M, D) or (D,) array_like
        
        Returns
        -------
        (M,) ndarray, or a float for one point of shape (D,).
        """
    def sample(self, count: typing.SupportsInt | typing.SupportsIndex, rng: Rng) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        """
        Draws from the density.
        
        Parameters
        ----------
        count : int
        rng : Rng
        
        Returns
        -------
        (count, D) ndarray
        """
    @property
    def covariance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        """
        Covariance (D, D).
        """
    @property
    def dimension(self) -> int:
        """
        D, the number of tests.
        """
    @property
    def log_normalizer(self) -> float:
        """
        -0.5 (D log 2 pi + log det covariance).
        """
    @property
    def mean(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        Mean (D,).
        """
class KernelDensity:
    """
    A Gaussian kernel density estimate of r.
    
    (1/N) sum_i N(r; r_i, h^2 Sigma), Sigma the data covariance (ddof = 1) + regularization * I:
    scipy.stats.gaussian_kde when regularization = 0. Built by fit_kde.
    """
    def log_density(self, points: numpy.typing.ArrayLike) -> typing.Any:
        """
        Natural log of the density.
        
        Parameters
        ----------
        points : (M, D) or (D,) array_like
        
        Returns
        -------
        (M,) ndarray, or a float for one point of shape (D,).
        """
    def log_density_leave_one_out(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        Log density at every sample without its own kernel, (N,).
        """
    @property
    def bandwidth_factor(self) -> float:
        """
        The factor h.
        """
    @property
    def count(self) -> int:
        """
        N.
        """
    @property
    def covariance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        """
        Kernel covariance h^2 Sigma.
        """
    @property
    def data_covariance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        """
        Data covariance (D, D), ddof = 1, regularised.
        """
    @property
    def dimension(self) -> int:
        """
        D.
        """
    @property
    def samples(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        """
        The draws (N, D).
        """
class GaussianMixture:
    """
    sum_k w_k N(r; mu_k, Sigma_k), e.g. the ED of Remark 1.
    """
    def __init__(self, weights: numpy.typing.ArrayLike, components: collections.abc.Sequence[GaussianModel]) -> None:
        """
        Parameters
        ----------
        weights : (K,) array_like
            >= 0, summing to 1 within 1e-9.
        components : list of GaussianModel
            K components of one dimension.
        """
    def log_density(self, points: numpy.typing.ArrayLike) -> typing.Any:
        """
        Natural log of the density.
        
        Parameters
        ----------
        points : (M, D) or (D,) array_like
        
        Returns
        -------
        (M,) ndarray, or a float for one point of shape (D,).
        """
    def sample(self, count: typing.SupportsInt | typing.SupportsIndex, rng: Rng) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        """
        Draws (count, D) from the mixture.
        """
    @property
    def components(self) -> list[GaussianModel]:
        """
        The K GaussianModels.
        """
    @property
    def dimension(self) -> int:
        """
        D.
        """
    @property
    def weights(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        Weights (K,).
        """
class DensityModel:
    """
    Density model of r under each hypothesis.
    
    Members:
    
      Gaussian : One Gaussian per hypothesis (closed-form KLs).
    
      Kde : A Gaussian KDE per hypothesis (plug-in KLs).
    """
    Gaussian: typing.ClassVar[DensityModel]
    Kde: typing.ClassVar[DensityModel]
    __members__: typing.ClassVar[dict[str, DensityModel]]
    @typing.overload
    def __eq__(self, other: DensityModel) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    @typing.overload
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @typing.overload
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: DensityModel) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    @typing.overload
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @typing.overload
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class InformationConfig:
    """
    How the information metrics are estimated.
    """
    def __getstate__(self) -> tuple[DensityModel, int, float]:
        ...
    def __init__(self, model: DensityModel = ..., kl_draws: typing.SupportsInt | typing.SupportsIndex = 200, regularization: typing.SupportsFloat | typing.SupportsIndex = 1e-06) -> None:
        """
        Parameters
        ----------
        model : DensityModel
            Density of r under each hypothesis (and of the ED).
        kl_draws : int
            Monte Carlo draws of each KL without a closed form.
        regularization : float
            Added to every fitted covariance's diagonal.
        """
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def validate(self) -> None:
        """
        Raise CffdiError naming the field that is out of range.
        """
    @property
    def kl_draws(self) -> int:
        """
        Monte Carlo draws per KL.
        """
    @kl_draws.setter
    def kl_draws(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def model(self) -> DensityModel:
        """
        DensityModel.
        """
    @model.setter
    def model(self, arg1: DensityModel) -> None:
        ...
    @property
    def regularization(self) -> float:
        """
        Covariance regularisation.
        """
    @regularization.setter
    def regularization(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class InformationMetrics:
    """
    D_detect, D_isolate and EI per fault i = 1..M (index i - 1).
    """
    @property
    def detect(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        D_detect^i = KL(p_i || ED), (M,).
        """
    @property
    def ei(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        EI(u | delta_i) = detect + isolate, (M,).
        """
    @property
    def isolate(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        D_isolate^i = sum_{j != i, j >= 1} KL(p_i || p_j), (M,).
        """
class EffectDistribution:
    """
    The fault-free baseline ED(r) over the admissible controls.
    """
    def log_density(self, points: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        Log ED at points (M, D), (M,).
        """
    @property
    def dimension(self) -> int:
        """
        D.
        """
    @property
    def kde(self) -> KernelDensity:
        """
        The KDE (model Kde).
        """
    @property
    def mixture(self) -> GaussianMixture:
        """
        The mixture (model Gaussian).
        """
    @property
    def model(self) -> DensityModel:
        """
        DensityModel.
        """
class PassiveFdiConfig:
    """
    Threshold, weight floor and latching of the passive FDI.
    """
    def __getstate__(self) -> tuple[float, float, int, bool]:
        ...
    def __init__(self, tau: typing.SupportsFloat | typing.SupportsIndex = 100.0, weight_floor: typing.SupportsFloat | typing.SupportsIndex = 1e-06, clear_after: typing.SupportsInt | typing.SupportsIndex = 0, cumulative: bool = True) -> None:
        """
        Parameters
        ----------
        tau : float
            Likelihood-ratio threshold (> 0): a fault is declared when max_j S_j > log tau.
        weight_floor : float
            Lowest weight, in (0, 1); M * weight_floor < 1 is checked by PassiveFdi.
        clear_after : int
            Consecutive steps below tau that clear a declared fault; 0 latches the declaration.
        cumulative : bool
            S_j is Page's CUSUM max(0, S_j + log(p_j / p_0)) over the steps (True), or this step's
            log(p_j / p_0) alone, the paper's test (False).
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def validate(self) -> None:
        """
        Raise CffdiError naming the field that is out of range.
        """
    @property
    def clear_after(self) -> int:
        """
        Steps below tau that clear a declaration (0: latch).
        """
    @clear_after.setter
    def clear_after(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def cumulative(self) -> bool:
        """
        The test on Page's CUSUM of each log ratio (True) or on one step's (False).
        """
    @cumulative.setter
    def cumulative(self, arg1: bool) -> None:
        ...
    @property
    def log_tau(self) -> float:
        """
        log tau (finite).
        """
    @log_tau.setter
    def log_tau(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def log_weight_floor(self) -> float:
        """
        log of the lowest weight (< 0).
        """
    @log_weight_floor.setter
    def log_weight_floor(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tau(self) -> float:
        """
        The threshold tau (> 0).
        """
    @tau.setter
    def tau(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PassiveFdiResult:
    """
    What one passive FDI step decided.
    """
    def __repr__(self) -> str:
        ...
    @property
    def best(self) -> int:
        """
        j* = argmax_j p_j / p_0, in 1..M.
        """
    @property
    def declared(self) -> bool:
        """
        A fault is declared (latched unless clear_after > 0).
        """
    @property
    def detected(self) -> bool:
        """
        This step's test: detection_statistic > log tau.
        """
    @property
    def detection_statistic(self) -> float:
        """
        max_j S_j (cumulative) or this step's max_j log(p_j / p_0).
        """
    @property
    def isolated(self) -> int:
        """
        argmax_j w_j (1..M) once a fault is declared, else 0 (healthy).
        """
    @property
    def log_likelihood_ratios(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        log(p_j / p_0) for j = 1..M, shape (M,).
        """
    @property
    def max_log_likelihood_ratio(self) -> float:
        """
        max_j log(p_j / p_0).
        """
    @property
    def weights(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        Weights w_1..w_M after the update, shape (M,), summing to 1.
        """
class PassiveFdi:
    """
    Passive FDI: likelihood-ratio detection and Bayes weights (fdi.h).
    
    Weights over the faults delta_1..delta_M live in log space, update at every step by the
    paper's eq. (weight), and are floored so that a belief can recover. A fault is declared when
    max_j p(r' | delta_j) / p(r' | delta_0) exceeds tau; the isolated fault is then argmax_j w_j.
    """
    def __init__(self, fault_count: typing.SupportsInt | typing.SupportsIndex = 3, config: PassiveFdiConfig = ...) -> None:
        """
        Parameters
        ----------
        fault_count : int
            M, the number of fault hypotheses (>= 1).
        config : PassiveFdiConfig
        """
    def reset(self) -> None:
        """
        Back to uniform weights, the cumulative sums at 0, nothing declared.
        """
    def reset_weights(self) -> None:
        """
        Back to uniform weights alone; the cumulative sums and the declaration stay.
        """
    def set_weights(self, weights: numpy.typing.ArrayLike) -> None:
        """
        Replace the weights (M,), each > 0 (normalised and floored).
        """
    def step(self, log_likelihoods: numpy.typing.ArrayLike) -> PassiveFdiResult:
        """
        One FDI step.
        
        Parameters
        ----------
        log_likelihoods : (M + 1,) array_like
            log p(r' | do(u), do(delta_j)) for j = 0 (healthy), 1..M; -inf is allowed.
        
        Returns
        -------
        PassiveFdiResult
        """
    @property
    def config(self) -> PassiveFdiConfig:
        """
        The PassiveFdiConfig (a copy).
        """
    @property
    def cumulative_log_likelihood_ratios(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        S_1..S_M after the last step, shape (M,) (zeros when not cumulative).
        """
    @property
    def declared(self) -> bool:
        """
        A fault is declared.
        """
    @property
    def fault_count(self) -> int:
        """
        M.
        """
    @property
    def log_weights(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        log w_1..log w_M, shape (M,).
        """
    @property
    def most_likely(self) -> int:
        """
        argmax_j w_j in 1..M, declared or not.
        """
    @property
    def steps(self) -> int:
        """
        Steps taken since the last reset.
        """
    @property
    def weights(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        w_1..w_M, shape (M,).
        """
class ThresholdBaselineConfig:
    """
    Thresholds of the baseline FB (the paper's 0.3, 0.5, 0.02).
    """
    def __getstate__(self) -> tuple[float, float, float]:
        ...
    def __init__(self, r6: typing.SupportsFloat | typing.SupportsIndex = 0.3, r2: typing.SupportsFloat | typing.SupportsIndex = 0.5, r1: typing.SupportsFloat | typing.SupportsIndex = 0.02) -> None:
        """
        Parameters
        ----------
        r6, r2, r1 : float
            dynamic_scene above r6, else sensor_damage above r2, else visually_deprived above r1.
        """
    def __setstate__(self, arg0: tuple) -> None:
        ...
    @property
    def r1(self) -> float:
        """
        visually_deprived threshold on r1.
        """
    @property
    def r2(self) -> float:
        """
        sensor_damage threshold on r2.
        """
    @property
    def r6(self) -> float:
        """
        dynamic_scene threshold on r6.
        """
class DiagnoserConfig:
    """
    Settings of the FDI step (diagnoser.h).
    
    Its defaults are the library's: the scenario layer reads them from here. Every setter and the
    unpickling run validate(), so a refused value changes nothing.
    """
    def __getstate__(self) -> tuple:
        ...
    def __init__(self, *, tau: typing.SupportsFloat | typing.SupportsIndex = 100000.0, weight_floor: typing.SupportsFloat | typing.SupportsIndex = 1e-12, outlier_weight: typing.SupportsFloat | typing.SupportsIndex = 1e-09, test_noise: typing.Any = None, density: DensityModel = ..., kl_draws: typing.SupportsInt | typing.SupportsIndex = 200, weigh_update_status: bool = True, admissible_torques: typing.Any = None, cumulative: bool = True, count_likelihood: bool = True, severity_posterior: bool = True) -> None:
        """
        Parameters
        ----------
        tau : float
            Likelihood-ratio threshold (> 1): a fault is declared when max_j p_j / p_0 > tau, p_j
            accumulated over the frames since the likeliest onset when `cumulative`.
        weight_floor : float
            Smallest hypothesis weight, in (0, 1); M * weight_floor < 1 is checked by the Diagnoser.
        outlier_weight : float
            Weight of the uniform outlier component of every density, in (0, 1).
        test_noise : (D,) array_like, optional
            The tests' noise eps_r, each > 0; None keeps the measured noise of the paper's six tests.
        density : DensityModel
            Diagonal Gaussians or kernel densities of r under each hypothesis.
        kl_draws : int
            Monte Carlo draws of a KL without a closed form (>= 1).
        weigh_update_status : bool
            Whether the EKF's verdict on the frame's pose weighs as evidence.
        admissible_torques : (K, 3) array_like, optional
            The admissible torques of the ED (body frame, N m); None or K = 0: the applied torque.
        cumulative : bool
            Page's CUSUM on each log likelihood ratio (True) or the paper's test of one step (False).
        count_likelihood : bool
            Whether the feature-count test is weighed by the draws' counts with their blur losses left
            random (True; the Gaussian density only) or by its Student t like the other tests.
        severity_posterior : bool
            Whether each fault hypothesis learns its fault's severity from the frames since its likeliest
            onset, its draws taking their severities from that posterior (True), or takes every step's
            severities from the prior.
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def validate(self) -> None:
        """
        Raise CffdiError naming the field that is out of range.
        """
    @property
    def admissible_torques(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]"]:
        """
        The admissible torques of the ED, (K, 3), N m; K = 0: the applied torque.
        """
    @admissible_torques.setter
    def admissible_torques(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def count_likelihood(self) -> bool:
        """
        Whether the feature count is weighed with the draws' blur losses left random.
        """
    @count_likelihood.setter
    def count_likelihood(self, arg1: bool) -> None:
        ...
    @property
    def cumulative(self) -> bool:
        """
        Page's CUSUM on each log likelihood ratio, or one step's test (False).
        """
    @cumulative.setter
    def cumulative(self, arg1: bool) -> None:
        ...
    @property
    def density(self) -> DensityModel:
        """
        The DensityModel of r.
        """
    @density.setter
    def density(self, arg1: DensityModel) -> None:
        ...
    @property
    def kl_draws(self) -> int:
        """
        Monte Carlo draws of a KL.
        """
    @kl_draws.setter
    def kl_draws(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def outlier_weight(self) -> float:
        """
        Weight of the uniform outlier component.
        """
    @outlier_weight.setter
    def outlier_weight(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def severity_posterior(self) -> bool:
        """
        Whether the fault hypotheses learn their severity from the frames since their onset.
        """
    @severity_posterior.setter
    def severity_posterior(self, arg1: bool) -> None:
        ...
    @property
    def tau(self) -> float:
        """
        Likelihood-ratio threshold (> 1).
        """
    @tau.setter
    def tau(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def test_noise(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        The tests' noise eps_r, (D,).
        """
    @test_noise.setter
    def test_noise(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def weigh_update_status(self) -> bool:
        """
        Whether the EKF's verdict weighs as evidence.
        """
    @weigh_update_status.setter
    def weigh_update_status(self, arg1: bool) -> None:
        ...
    @property
    def weight_floor(self) -> float:
        """
        Smallest hypothesis weight.
        """
    @weight_floor.setter
    def weight_floor(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class DiagnosisStep:
    """
    What one FDI step concluded.
    """
    def __init__(self, *, declared: bool = False, isolated: typing.SupportsInt | typing.SupportsIndex = 0, weights: typing.Any = None, log_likelihoods: typing.Any = None, max_log_likelihood_ratio: typing.SupportsFloat | typing.SupportsIndex = 0.0, ei: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> None:
        """
        A step's conclusion from given values (for methods other than the Diagnoser's).
        
        Parameters
        ----------
        declared : bool
        isolated : int
            0 for none, else the index 1..M of the isolated hypothesis.
        weights : (M,) array_like, optional
        log_likelihoods : (M + 1,) array_like, optional
        max_log_likelihood_ratio : float
        ei : float
        """
    def __repr__(self) -> str:
        ...
    @property
    def declared(self) -> bool:
        """
        A fault is declared (latched).
        """
    @property
    def ei(self) -> float:
        """
        EI_w of the applied torque.
        """
    @property
    def fault_ei(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        EI(u | delta_j) of the applied torque for j = 1..M, before weighting, (M,); empty for a step built from given values.
        """
    @property
    def isolated(self) -> int:
        """
        0: none; else the index 1..M of the isolated hypothesis.
        """
    @property
    def log_likelihoods(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        log p(r' | delta_j) for j = 0..M as weighed (the outcome with its verdict, and the outliers), (M + 1,).
        """
    @property
    def max_log_likelihood_ratio(self) -> float:
        """
        max_j log(p_j / p_0).
        """
    @property
    def weights(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        w_1..w_M after the update, (M,).
        """
class ControlScore:
    """
    The EI of one control, scored without an FDI step.
    """
    def __repr__(self) -> str:
        ...
    @property
    def ei(self) -> float:
        """
        EI_w with the weights it was scored with, nats.
        """
    @property
    def fault_ei(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        EI(u | delta_j) for j = 1..M, (M,), nats.
        """
class Diagnoser:
    """
    Passive FDI (PF), one step per camera frame (diagnoser.h).
    
    The counterfactual sampler predicts r under every hypothesis delta_0..delta_M from the EKF
    belief and the applied torque; the frame's outcome (each test at 0, at 1 or inside [0, 1], and
    the EKF's verdict), counted among the draws, and the densities fitted to the draws of that
    outcome weigh the observed r' into likelihood ratios against delta_0 (detection) and Bayes
    weights over the faults (isolation); the weighted EI of the applied torque is measured against
    the effect distribution over the admissible torques. Not thread-safe: one Diagnoser per thread
    (a call while another thread's step runs raises CffdiError).
    """
    def __init__(self, sampler: CounterfactualSampler, hypotheses: typing.Any, config: DiagnoserConfig = ...) -> None:
        """
        Parameters
        ----------
        sampler : CounterfactualSampler
            Copied: the Diagnoser owns its sampler and its buffers.
        hypotheses : sequence of FaultKind
            delta_0 (FaultKind.none) first, then at least one fault, no duplicates
            (cffdi.scm.fault_hypotheses gives the model's).
        config : DiagnoserConfig
            Its test_noise needs one value per test of the sampler.
        """
    def __repr__(self) -> str:
        ...
    def reset(self) -> None:
        """
        Uniform weights, nothing declared, every fault's severity from the prior (a new episode).
        """
    def score_control(self, x_estimate: numpy.typing.ArrayLike, covariance: numpy.typing.ArrayLike, torque: numpy.typing.ArrayLike, sun_direction: numpy.typing.ArrayLike, rng: Rng, consecutive_rejections: typing.SupportsInt | typing.SupportsIndex = 0, clutter_density_per_px2: typing.SupportsFloat | typing.SupportsIndex = 0.0, weights: typing.Any = None, frames_since_correction: typing.SupportsInt | typing.SupportsIndex = 0, error_covariance: typing.Any = None) -> ControlScore:
        """
        EI of one control without an FDI step; releases the GIL.
        
        Samples every hypothesis at the belief under the torque and measures EI(u | delta_j) and EI_w
        as a step there would: against the ED of that belief (delta_0 at the torque, or the mixture
        over config.admissible_torques), with the current weights or the given ones. The weights and the
        detection are left as they are (diagnoser.h).
        
        Parameters
        ----------
        x_estimate : (13,) array_like
            The belief's estimate at the frame before the scored one, [p, v, q, omega].
        covariance : (12, 12) array_like
            Its covariance over the tangent space.
        torque : (3,) array_like
            The torque held over the scored frame, body frame, N m.
        sun_direction : (3,) array_like
            Towards the sun, asteroid frame.
        rng : Rng
            Advanced by the hypotheses' draws and the KL draws; the ED's candidates draw from copies.
        consecutive_rejections : int
            Poses the pipeline's EKF gate rejected in a row up to the belief's frame.
        clutter_density_per_px2 : float
            Detections the association left unmatched, per square pixel.
        weights : (M,) array_like, optional
            Weights of the faults (>= 0, summing to 1); None takes passive.weights.
        frames_since_correction : int
            Frames in a row without a pose correcting the filter, up to the belief's frame.
        error_covariance : (12, 12) array_like, optional
            The covariance of the estimate's error at the belief's frame; None: `covariance`.
        
        Returns
        -------
        ControlScore
        """
    def step(self, x_prev_estimate: numpy.typing.ArrayLike, covariance: numpy.typing.ArrayLike, torque: numpy.typing.ArrayLike, r: numpy.typing.ArrayLike, sun_direction: numpy.typing.ArrayLike, rng: Rng, consecutive_rejections: typing.SupportsInt | typing.SupportsIndex = 0, clutter_density_per_px2: typing.SupportsFloat | typing.SupportsIndex = 0.0, update_status: typing.Any = None, frames_since_correction: typing.SupportsInt | typing.SupportsIndex = 0, error_covariance: typing.Any = None) -> DiagnosisStep:
        """
        One FDI step; releases the GIL.
        
        Samples every hypothesis at the belief, fits their densities in units of the tests' noise,
        weighs the observed tests and the EKF's verdict, updates the passive FDI and measures the
        weighted EI of the applied torque against this step's ED (diagnoser.h).
        
        Parameters
        ----------
        x_prev_estimate : (13,) array_like
            The EKF's estimate at frame k-1, [p, v, q, omega].
        covariance : (12, 12) array_like
            Its covariance over the tangent space [dp, dv, dtheta, domega].
        torque : (3,) array_like
            The torque applied over the frame, body frame, N m.
        r : (D,) array_like
            The tests r' the pipeline observed at frame k (finite).
        sun_direction : (3,) array_like
            Towards the sun, asteroid frame (any non-zero length).
        rng : Rng
            Advanced by the hypotheses' draws and the KL draws.
        consecutive_rejections : int
            Poses the pipeline's EKF gate rejected in a row up to frame k-1.
        clutter_density_per_px2 : float
            Detections the association left unmatched at frame k-1, per square pixel.
        update_status : UpdateStatus or int, optional
            The EKF's verdict on the pose at frame k; None leaves it out of the evidence.
        frames_since_correction : int
            Frames in a row up to frame k-1 at which no pose corrected the filter
            (PerceptionPipeline.frames_since_correction).
        error_covariance : (12, 12) array_like, optional
            The covariance of the estimate's error at frame k-1 (PerceptionPipeline.error_covariance):
            where the draws put the truth about the estimate, while the filter's gains and gate keep
            `covariance` (they differ after a filter restart). None: `covariance` for both.
        
        Returns
        -------
        DiagnosisStep
        """
    @property
    def config(self) -> DiagnoserConfig:
        """
        The DiagnoserConfig (a copy).
        """
    @property
    def effect_distribution(self) -> EffectDistribution:
        """
        The EffectDistribution of the last step or score_control, in units of test_noise (a copy).
        """
    @property
    def fault_count(self) -> int:
        """
        M, the faults.
        """
    @property
    def hypotheses(self) -> list[FaultKind]:
        """
        delta_0..delta_M, a list of FaultKind.
        """
    @property
    def passive(self) -> PassiveFdi:
        """
        The PassiveFdi with its weights (a copy).
        """
    @property
    def sampler(self) -> CounterfactualSampler:
        """
        The CounterfactualSampler (a copy).
        """
    @property
    def severity_posterior(self) -> list[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]]:
        """
        Each hypothesis' posterior over its fault's severity (a copy).
        
        A list with one (N,) array per hypothesis: the masses of N equal bins of the severity prior
        that the next step's draws take their severities from, learnt from the frames since the
        likeliest onset (DiagnoserConfig.severity_posterior; diagnoser.h, "the severity"); an empty
        array is the prior (always for delta_0).
        """
class PlannerConfig:
    """
    Settings of the MCTS planner (planner.h).
    
    Its defaults are the library's, chosen by benchmarks/bench_planner.py. Every setter and the
    unpickling run validate(), so a refused value changes nothing.
    """
    def __getstate__(self) -> tuple:
        ...
    def __init__(self, *, depth: typing.SupportsInt | typing.SupportsIndex = 1, simulations: typing.SupportsInt | typing.SupportsIndex = 9, time_budget_ms: typing.SupportsFloat | typing.SupportsIndex = 0.0, exploration: typing.SupportsFloat | typing.SupportsIndex = 0.7, discount: typing.SupportsFloat | typing.SupportsIndex = 1.0, widening: typing.SupportsFloat | typing.SupportsIndex = 1.0, tracking_weight: typing.SupportsFloat | typing.SupportsIndex = 1000.0, tracking_tolerance: typing.SupportsFloat | typing.SupportsIndex = 0.02, hold_frames: typing.SupportsInt | typing.SupportsIndex = 5, perturbations: typing.Any = None, seed: typing.Any = 0) -> None:
        """
        Parameters
        ----------
        depth : int
            k, tree levels below the root (>= 1).
        simulations : int
            Simulations per plan (>= 1); the node pool holds simulations + 1 nodes.
        time_budget_ms : float
            Wall clock per plan (anytime, at least one simulation runs); 0: none.
        exploration : float
            c of UCB (>= 0), on Q normalised to [0, 1] by the range seen in the search.
        discount : float
            gamma, in (0, 1].
        widening : float
            alpha of progressive widening, in (0, 1]: a node gets children while fewer than ceil(N^alpha).
        tracking_weight : float
            lambda of the tracking penalty (>= 0), nats per unit of |x - x_d|.
        tracking_tolerance : float
            epsilon of the tracking penalty (>= 0).
        hold_frames : int
            Frames a tree edge holds its control (>= 1); the last one is scored.
        perturbations : (K, 3) array_like, optional
            U, added to the nominal torque (body frame, N m), K >= 1; None keeps
            admissible_perturbations of the default wheels' limit.
        seed : int
            Seed of the planner's generators, in [0, 2**64).
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def validate(self) -> None:
        """
        Raise CffdiError naming the field that is out of range.
        """
    @property
    def depth(self) -> int:
        """
        k, tree levels below the root (>= 1).
        """
    @depth.setter
    def depth(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def discount(self) -> float:
        """
        gamma, in (0, 1].
        """
    @discount.setter
    def discount(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def exploration(self) -> float:
        """
        c of UCB (>= 0).
        """
    @exploration.setter
    def exploration(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def hold_frames(self) -> int:
        """
        Frames an edge holds its control.
        """
    @hold_frames.setter
    def hold_frames(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def perturbations(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]"]:
        """
        U, (K, 3), N m, added to the nominal torque.
        """
    @perturbations.setter
    def perturbations(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def seed(self) -> int:
        """
        Seed of the planner's generators, in [0, 2**64).
        """
    @seed.setter
    def seed(self, arg1: typing.Any) -> None:
        ...
    @property
    def simulations(self) -> int:
        """
        Simulations per plan (>= 1).
        """
    @simulations.setter
    def simulations(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def time_budget_ms(self) -> float:
        """
        Wall clock per plan, ms; 0: none.
        """
    @time_budget_ms.setter
    def time_budget_ms(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tracking_tolerance(self) -> float:
        """
        epsilon of the penalty (>= 0).
        """
    @tracking_tolerance.setter
    def tracking_tolerance(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tracking_weight(self) -> float:
        """
        lambda of the penalty (>= 0).
        """
    @tracking_weight.setter
    def tracking_weight(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def widening(self) -> float:
        """
        alpha of progressive widening, in (0, 1].
        """
    @widening.setter
    def widening(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PlanNode:
    """
    One node of the search tree (a copy), reached by its edge.
    """
    def __repr__(self) -> str:
        ...
    @property
    def children(self) -> list[int]:
        """
        Indices of the child nodes, in the order they were added.
        """
    @property
    def covariance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[12, 12]"]:
        """
        Its covariance, (12, 12).
        """
    @property
    def depth(self) -> int:
        """
        0 for the root.
        """
    @property
    def ei(self) -> float:
        """
        EI_w of the edge.
        """
    @property
    def estimate(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 1]"]:
        """
        The predicted estimate after the edge, (13,).
        """
    @property
    def evaluated(self) -> bool:
        """
        The edge's reward is computed.
        """
    @property
    def expanded(self) -> bool:
        """
        A simulation has reached the node.
        """
    @property
    def parent(self) -> int:
        """
        Index of the parent node; -1 for the root.
        """
    @property
    def penalty(self) -> float:
        """
        P of the edge.
        """
    @property
    def perturbation(self) -> int:
        """
        The edge's row of the perturbations; -1 for the root.
        """
    @property
    def q(self) -> float:
        """
        Q(h, u), the mean discounted return through the edge.
        """
    @property
    def reward(self) -> float:
        """
        EI_w - lambda P of the edge (cached).
        """
    @property
    def rollout(self) -> float:
        """
        The rollout's discounted return from this node (cached).
        """
    @property
    def torque(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        The torque applied over the edge's scored frame, (3,), N m.
        """
    @property
    def visits(self) -> int:
        """
        N(h, u), simulations through the edge.
        """
class Plan:
    """
    What one plan chose.
    """
    def __repr__(self) -> str:
        ...
    @property
    def best(self) -> int:
        """
        Row of the perturbations of u* (the root's best Q).
        """
    @property
    def edges(self) -> int:
        """
        Edges scored (reward calls): a rollout's edges count once, however many prior-control children take them.
        """
    @property
    def elapsed_ms(self) -> float:
        """
        Wall clock of the plan, ms.
        """
    @property
    def nodes(self) -> int:
        """
        Nodes in the tree, the root included.
        """
    @property
    def perturbation(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        u*, (3,), N m.
        """
    @property
    def simulations(self) -> int:
        """
        Simulations run.
        """
    @property
    def timed_out(self) -> bool:
        """
        The wall-clock budget ended the search before the simulations did.
        """
    @property
    def torque(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        saturate(nominal torque at the estimate + u*), (3,), N m: the torque to apply.
        """
    @property
    def value(self) -> float:
        """
        Q of u*.
        """
class MctsPlanner:
    """
    Active FDI (AF): MCTS-UCB over the admissible perturbations (planner.h).
    
    Each tree edge holds a perturbation of the nominal controller for hold_frames frames of the
    EKF's prediction; its reward is the Diagnoser's EI_w of the last frame minus lambda times the
    tracking penalty. Deterministic from the seed and the plan counter. Not thread-safe: one
    planner per thread (a call while another thread's plan runs raises CffdiError).
    """
    def __init__(self, config: PlannerConfig, controller: NadirPointingController) -> None:
        """
        Parameters
        ----------
        config : PlannerConfig
        controller : NadirPointingController
            The nominal controller: its torque is the prior control, its reference the tracking target.
        """
    def __repr__(self) -> str:
        ...
    def node(self, index: typing.SupportsInt | typing.SupportsIndex) -> PlanNode:
        """
        A copy of node `index` of the last plan's tree (0: the root).
        """
    def plan(self, diagnoser: Diagnoser, x_estimate: numpy.typing.ArrayLike, covariance: numpy.typing.ArrayLike, sun_direction: numpy.typing.ArrayLike, consecutive_rejections: typing.SupportsInt | typing.SupportsIndex = 0, clutter_density_per_px2: typing.SupportsFloat | typing.SupportsIndex = 0.0, weights: typing.Any = None, frames_since_correction: typing.SupportsInt | typing.SupportsIndex = 0, error_covariance: typing.Any = None) -> Plan:
        """
        One plan at the EKF belief; releases the GIL.
        
        Runs the MCTS with the reward EI_w - lambda P: the Diagnoser's score_control at each edge's
        scored frame (the EI a step there would report, against that belief's ED), with the root's
        weights at every depth (planner.h). Advances the plan counter of the common random numbers.
        
        Parameters
        ----------
        diagnoser : Diagnoser
            Scores the edges; its weights are the root's unless `weights` is given. Its ED is the last
            edge's afterwards.
        x_estimate : (13,) array_like
            The EKF's estimate at the FDI step, [p, v, q, omega].
        covariance : (12, 12) array_like
            Its covariance over the tangent space.
        sun_direction : (3,) array_like
            Towards the sun, asteroid frame.
        consecutive_rejections : int
            Poses the pipeline's EKF gate rejected in a row (kept through the tree).
        clutter_density_per_px2 : float
            Detections the association left unmatched, per square pixel (kept through the tree).
        weights : (M,) array_like, optional
            Weights of the faults (>= 0, summing to 1); None takes diagnoser.passive.weights.
        frames_since_correction : int
            Frames in a row without a pose correcting the filter (kept through the tree).
        error_covariance : (12, 12) array_like, optional
            The covariance of the estimate's error at the root (PerceptionPipeline.error_covariance);
            deeper nodes use their predicted covariance. None: `covariance`.
        
        Returns
        -------
        Plan
            u* and the torque to apply, saturate(nominal torque + u*).
        """
    def reset(self) -> None:
        """
        Sets the plan counter back to 0, so the next plans repeat those of a new planner.
        """
    def tree(self) -> list[PlanNode]:
        """
        The last plan's tree as a list of PlanNode copies, the root first; empty before.
        """
    @property
    def capacity(self) -> int:
        """
        Size of the node pool, simulations + 1.
        """
    @property
    def config(self) -> PlannerConfig:
        """
        The PlannerConfig (a copy).
        """
    @property
    def node_count(self) -> int:
        """
        Nodes in the last plan's tree; 0 before the first plan.
        """
    @property
    def plans(self) -> int:
        """
        Plans made since construction or reset().
        """
def _benchmark_reliability(map: LandmarkMap, camera: PinholeCamera, x_previous: numpy.typing.ArrayLike, x: numpy.typing.ArrayLike, sun_direction: numpy.typing.ArrayLike, config: GeometricDetectionConfig, registry: ReliabilityRegistry, repeats: typing.SupportsInt | typing.SupportsIndex) -> dict:
    """
    Benchmark helper (benchmarks/bench_reliability.py), not API.
    
    Repeats, in C++ with the GIL released: detectable_landmarks at x (healthy), two FrameRecords
    (estimates x_previous and x, the detected landmarks projected at each) and registry.evaluate.
    
    Returns
    -------
    dict
        Mean microseconds per repeat of each part ('detectable_us', 'records_us', 'evaluate_us',
        'total_us'), the number detected and the last reliability vector.
    """
def admissible_perturbations(max_torque_nm: numpy.typing.ArrayLike, levels: typing.SupportsInt | typing.SupportsIndex = 2) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]"]:
    """
    The paper's admissible perturbations, (1 + 4 levels, 3), N m.
    
    0, then +-(l / levels) a_x about x_C and +-(l / levels) a_z about z_C for l = levels..1, a the
    wheels' limit; y stays zero, kept for pointing. levels = 2 gives {0, +-a, +-a/2} on x and z.
    
    Parameters
    ----------
    max_torque_nm : (3,) array_like
        The wheels' limit per axis (SpacecraftParams.max_torque_nm); x and z must be > 0.
    levels : int
        Magnitudes per direction (>= 1).
    """
def apply_image_effects(image: numpy.typing.ArrayLike, fault: FaultScenario, noise: ImageNoiseConfig, rng: Rng) -> numpy.typing.NDArray[numpy.uint8]:
    """
    The sensor's noise and the fault's image-domain effects, on a copy of the image.
    
    In this order: read noise N(0, read_noise_dn^2) on every pixel (rounded, clipped to 0..255);
    for visually_deprived, brightness below window.low * 255 becomes 0 and above
    window.high * 255 becomes 255; for sensor_damage, the lens disc takes one uniform random grey
    level in [0, 191] (its scene is lost), Poisson(spurious_rate) saturated 3 x 3 speckles at
    uniform random places inside it, and saturated 3 x 3 blocks at fault.stuck_pixels (the same
    every call, so the detector finds them at the same place every frame).
    
    Parameters
    ----------
    image : (H, W) ndarray of uint8
        Not modified.
    fault : FaultScenario
    noise : ImageNoiseConfig
    rng : Rng
        Advanced by the draws (none when read_noise_dn = 0 and there is no lens disc).
    
    Returns
    -------
    (H, W) ndarray of uint8
        A new image.
    """
def associate(pixels: numpy.typing.ArrayLike, map: LandmarkMap, camera: PinholeCamera, predicted: numpy.typing.ArrayLike, detection: GeometricDetectionConfig = ..., config: AssociationConfig = ...) -> numpy.typing.NDArray[numpy.int64]:
    """
    Match detections to landmarks through the predicted state.
    
    The landmarks in the field of view and facing the camera at `predicted` are projected;
    detections and projections are paired when each is the other's nearest within the gate
    (a sort-and-sweep along u, O((N + M) log(N + M))).
    
    Parameters
    ----------
    pixels : (N, 2) array_like
        Detections (u, v).
    map : LandmarkMap
    camera : PinholeCamera
    predicted : (13,) array_like
        The predicted state (never the truth, in the pipeline).
    detection : GeometricDetectionConfig
        Its max_view_angle_rad decides which landmarks face the camera.
    config : AssociationConfig
    
    Returns
    -------
    (N,) ndarray of int64
        Per detection the landmark index, or -1.
    """
def correct_with_pose(prior: numpy.typing.ArrayLike, covariance: numpy.typing.ArrayLike, pose: PoseEstimate, gate_chi2: typing.SupportsFloat | typing.SupportsIndex) -> PoseCorrection:
    """
    The EKF's pose update of a prior without its covariance: the test and correction of Ekf.update_pose.
    
    Parameters
    ----------
    prior : (13,) array_like
    covariance : (12, 12) array_like
    pose : PoseEstimate
    gate_chi2 : float
        The chi-square gate (EkfConfig.gate_chi2).
    
    Returns
    -------
    PoseCorrection
    """
def detect_corners(image: numpy.typing.ArrayLike, config: ImageDetectionConfig = ...) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
    """
    Shi-Tomasi corners of a grey image, refined to subpixel accuracy.
    
    Parameters
    ----------
    image : (H, W) ndarray of uint8
        Row v, column u; copied only if not C-contiguous.
    config : ImageDetectionConfig
    
    Returns
    -------
    (N, 2) ndarray
        Corners (u, v) in pixels, pixel centres at integers; the strongest first. A constant
        image (all black, all white) gives N = 0.
    """
def detect_geometric(map: LandmarkMap, camera: PinholeCamera, x: numpy.typing.ArrayLike, sun_direction: numpy.typing.ArrayLike, config: GeometricDetectionConfig, fault: FaultScenario, rng: Rng, visibility: MeshVisibility | None = None) -> Detections:
    """
    The full geometric detection at the truth state x (the paper's eq. (detectfeature)).
    
    The detectable landmarks, less those lost to motion blur under δ1, with N(0, pixel_noise_px^2)
    pixel noise per axis; under δ2, plus Poisson(spurious_rate) spurious features uniform in the lens
    disc and every stuck pixel (exact), all with truth id -1.
    
    Parameters
    ----------
    map : LandmarkMap
    camera : PinholeCamera
    x : (13,) array_like
    sun_direction : (3,) array_like
    config : GeometricDetectionConfig
    fault : FaultScenario
    rng : Rng
        Advanced by the draws.
    visibility : MeshVisibility, optional
    
    Returns
    -------
    Detections
    """
def detectability(p_i: GaussianModel, ed: GaussianMixture, draws: typing.SupportsInt | typing.SupportsIndex, rng: Rng) -> float:
    """
    D_detect = KL(p_i || ED) (eq. detect); exact when the ED has one component.
    
    Parameters
    ----------
    p_i : GaussianModel
    ed : GaussianMixture
    draws : int
    rng : Rng
    """
def detectable_landmarks(map: LandmarkMap, camera: PinholeCamera, x: numpy.typing.ArrayLike, sun_direction: numpy.typing.ArrayLike, config: GeometricDetectionConfig = ..., fault: FaultScenario = ..., visibility: MeshVisibility | None = None) -> numpy.typing.NDArray[numpy.int64]:
    """
    The landmarks of Q(x, e) before the random effects, in increasing order.
    
    In the field of view, facing the camera, not occluded or shadowed (when `visibility` is given),
    inside the fault's brightness window and, under δ2, outside the lens disc.
    
    Parameters
    ----------
    map : LandmarkMap
    camera : PinholeCamera
    x : (13,) array_like
        State [p, v, q, omega].
    sun_direction : (3,) array_like
        Towards the sun, asteroid frame (normalised here).
    config : GeometricDetectionConfig
    fault : FaultScenario
    visibility : MeshVisibility, optional
        The mesh's occlusion and shadows; None uses the fast approximation.
    
    Returns
    -------
    (M,) ndarray of int64
        Landmark indices.
    """
def dynamic_scene_torque(fault: FaultScenario, rate: numpy.typing.ArrayLike, wheel_torque: numpy.typing.ArrayLike, inertia: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
    """
    The disturbance torque of δ1, body frame, N m.
    
    tau = a (-(u . a) + J_aa (spin_rate - omega . a) / SPIN_TIME_CONSTANT) about the fault's unit
    spin_axis a (J_aa = a^T J a; for a = +z_C, tau_z = -u_z + J_zz (spin_rate - omega_z) / tau_s),
    and zero unless the fault is a dynamic scene of positive severity.
    
    Parameters
    ----------
    fault : FaultScenario
    rate : (3,) array_like
        Body rate omega, rad/s.
    wheel_torque : (3,) array_like
        The reaction wheels' torque u, N m.
    inertia : (3,) or (3, 3) array_like
        Principal moments or the inertia matrix, kg m^2.
    
    Returns
    -------
    (3,) ndarray
    """
def ed_mixture(healthy_per_control: collections.abc.Sequence[GaussianModel]) -> GaussianMixture:
    """
    The ED as the equal-weight mixture of the fault-free Gaussians per control.
    """
def effect_distribution(healthy_per_control: typing.Any, config: InformationConfig = ...) -> EffectDistribution:
    """
    The ED (eq. ED): a Gaussian mixture (Remark 1) or a KDE of the pooled draws.
    
    Parameters
    ----------
    healthy_per_control : list of (N_k, D) array_like
        Draws of r under delta_0 at each admissible control.
    config : InformationConfig
    
    Returns
    -------
    EffectDistribution
    """
def effective_information(hypotheses: typing.Any, ed: EffectDistribution, config: InformationConfig, rng: Rng) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
    """
    EI(u | delta_i) for i = 1..M, (M,); see information_metrics.
    """
def estimate_pose(points: numpy.typing.ArrayLike, pixels: numpy.typing.ArrayLike, camera: PinholeCamera, config: PnpConfig = ..., prior: numpy.typing.ArrayLike = None) -> PoseEstimate:
    """
    Camera pose from 2D-3D correspondences: RANSAC (OpenCV), then Ceres with a Huber loss.
    
    Releases the GIL.
    
    Parameters
    ----------
    points : (N, 3) array_like
        Landmark positions in the asteroid frame, m.
    pixels : (N, 2) array_like
        Their detected pixels (u, v). Rows with NaN give PoseStatus.non_finite.
    camera : PinholeCamera
    config : PnpConfig
    prior : (13,) array_like, optional
        A state (e.g. the EKF prediction) whose pose competes with RANSAC's model: it is used only
        when it explains strictly more correspondences.
    
    Returns
    -------
    PoseEstimate
    """
def estimate_pose_opencv_only(points: numpy.typing.ArrayLike, pixels: numpy.typing.ArrayLike, camera: PinholeCamera) -> PoseEstimate:
    """
    Camera pose from OpenCV's solvePnP (iterative, all points, no RANSAC, no refinement).
    
    The peer of estimate_pose in the benchmarks; its covariance uses the residuals' own scale.
    Releases the GIL.
    
    Parameters
    ----------
    points : (N, 3) array_like
    pixels : (N, 2) array_like
    camera : PinholeCamera
    
    Returns
    -------
    PoseEstimate
    """
def fault_from_name(name: str) -> FaultKind:
    """
    The FaultKind of a summary.json name; raises CffdiError for an unknown name.
    """
def fault_name(kind: FaultKind) -> str:
    """
    The summary.json name of a FaultKind: 'none', 'dynamic_scene', 'sensor_damage' or 'visually_deprived'.
    """
def fit_gaussian(samples: numpy.typing.ArrayLike, regularization: typing.SupportsFloat | typing.SupportsIndex = 1e-06) -> GaussianModel:
    """
    Gaussian fit: the sample mean and the ddof = 1 covariance + regularization * I.
    
    Parameters
    ----------
    samples : (N, D) array_like
        N >= 2 draws of r.
    regularization : float
        Added to the covariance's diagonal, so that a test constant over every draw still gives a
        proper density.
    
    Returns
    -------
    GaussianModel
    
    Raises
    ------
    CffdiError
        Fewer than 2 draws, NaN, or a covariance singular to machine precision.
    """
@typing.overload
def fit_kde(samples: numpy.typing.ArrayLike, bandwidth: BandwidthRule = ..., regularization: typing.SupportsFloat | typing.SupportsIndex = 1e-06) -> KernelDensity:
    """
    Gaussian KDE with a rule-of-thumb bandwidth factor, or a given factor (overload).
    
    Parameters
    ----------
    samples : (N, D) array_like
        N >= 2 draws of r.
    bandwidth : BandwidthRule or float
        Scott (default), Silverman, or the factor h > 0 itself (e.g. from
        cffdi.density.select_bandwidth_factor).
    regularization : float
        Added to the data covariance's diagonal before scaling by h^2.
    
    Returns
    -------
    KernelDensity
    """
@typing.overload
def fit_kde(samples: numpy.typing.ArrayLike, bandwidth: typing.SupportsFloat | typing.SupportsIndex, regularization: typing.SupportsFloat | typing.SupportsIndex = 1e-06) -> KernelDensity:
    """
    Gaussian KDE with the bandwidth factor h = bandwidth.
    """
@typing.overload
def information_metrics(models: collections.abc.Sequence[GaussianModel], ed: GaussianMixture, kl_draws: typing.SupportsInt | typing.SupportsIndex, rng: Rng) -> InformationMetrics:
    """
    D_detect, D_isolate and EI from fitted Gaussians (models[0] = delta_0).
    
    Parameters
    ----------
    models : list of GaussianModel
    ed : GaussianMixture
    kl_draws : int
    rng : Rng
    
    Returns
    -------
    InformationMetrics
    """
@typing.overload
def information_metrics(hypotheses: typing.Any, ed: EffectDistribution, config: InformationConfig, rng: Rng) -> InformationMetrics:
    """
    D_detect, D_isolate and EI (eqs. detect, isolate, EI) from draws of r at one control.
    
    Parameters
    ----------
    hypotheses : list of (N_j, D) array_like
        Index 0 delta_0, 1..M the faults.
    ed : EffectDistribution or None
        None: the ED is the fault-free density at this control alone.
    config : InformationConfig
    rng : Rng
    
    Returns
    -------
    InformationMetrics
    """
def isolability(i: typing.SupportsInt | typing.SupportsIndex, models: collections.abc.Sequence[GaussianModel]) -> float:
    """
    D_isolate^i = sum_{j = 1..M, j != i} KL(p_i || p_j) (eq. isolate).
    
    Parameters
    ----------
    i : int
        Fault index in 1..M.
    models : list of GaussianModel
        models[0] = delta_0, models[1..M] the faults.
    """
@typing.overload
def kl(p: GaussianModel, q: GaussianMixture, draws: typing.SupportsInt | typing.SupportsIndex, rng: Rng) -> float:
    """
    KL(p || q) by Monte Carlo over `draws` draws of p, nats.
    
    Parameters
    ----------
    p : GaussianModel or GaussianMixture
    q : GaussianMixture or KernelDensity
    draws : int
    rng : Rng
    """
@typing.overload
def kl(p: GaussianModel, q: KernelDensity, draws: typing.SupportsInt | typing.SupportsIndex, rng: Rng) -> float:
    """
    KL(p || q) by Monte Carlo over `draws` draws of p, nats.
    
    Parameters
    ----------
    p : GaussianModel or GaussianMixture
    q : GaussianMixture or KernelDensity
    draws : int
    rng : Rng
    """
@typing.overload
def kl(p: GaussianMixture, q: GaussianMixture, draws: typing.SupportsInt | typing.SupportsIndex, rng: Rng) -> float:
    """
    KL(p || q) by Monte Carlo over `draws` draws of p, nats.
    
    Parameters
    ----------
    p : GaussianModel or GaussianMixture
    q : GaussianMixture or KernelDensity
    draws : int
    rng : Rng
    """
@typing.overload
def kl(p: KernelDensity, q: KernelDensity) -> float:
    """
    KL(p || q) of a KDE p over its own samples, log p leave-one-out (no draws), nats.
    """
@typing.overload
def kl(p: KernelDensity, q: GaussianModel) -> float:
    """
    KL(p || q) of a KDE p over its own samples, log p leave-one-out (no draws), nats.
    """
@typing.overload
def kl(p: KernelDensity, q: GaussianMixture) -> float:
    """
    KL(p || q) of a KDE p over its own samples, log p leave-one-out (no draws), nats.
    """
def kl_estimate(log_p: numpy.typing.ArrayLike, log_q: numpy.typing.ArrayLike) -> float:
    """
    Plug-in KL estimate mean(log_p - log_q).
    
    Parameters
    ----------
    log_p, log_q : (N,) array_like
        log p and log q at N draws of p (log_q may be -inf: the estimate is then inf).
    
    Returns
    -------
    float
    """
def kl_gaussian(p: GaussianModel, q: GaussianModel) -> float:
    """
    KL(p || q) of two Gaussians in closed form, nats.
    """
def make_ego_motion_test() -> ReliabilityTest:
    """
    s3 = |v̂_k| + sqrt(2) H |ω̂_k|, H the image height in pixels.
    """
def make_feature_count_test() -> ReliabilityTest:
    """
    s1 = |Q_k|, the number of landmarks associated at the last frame (higher is healthy).
    """
def make_interframe_test(block_weights: numpy.typing.ArrayLike = [1.0, 1.0, 1.0, 1.0]) -> ReliabilityTest:
    """
    s6 = |W (x̂_k ⊖ x̂_{k-1})|, W weighing the tangent blocks [dp, dv, dtheta, domega].
    """
def make_optical_flow_test() -> ReliabilityTest:
    """
    s5: the summed image displacement of the landmarks seen in both frames, over s1.
    """
def make_sharpness_test() -> ReliabilityTest:
    """
    s4: the mean blur streak |H_blur v_app| (pixels) over the landmarks of the last frame.
    """
def make_state(position: numpy.typing.ArrayLike, velocity: numpy.typing.ArrayLike, attitude: numpy.typing.ArrayLike, rate: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 1]"]:
    """
    Assemble a state [p, v, q, omega]; the quaternion is normalised.
    
    Returns
    -------
    (13,) ndarray
    """
def make_stationary_pixels_test(tolerance_px: typing.SupportsFloat | typing.SupportsIndex) -> ReliabilityTest:
    """
    s2: detections of the last frame within tolerance_px of a detection of the frame before.
    """
def mixture_of(components: collections.abc.Sequence[GaussianModel]) -> GaussianMixture:
    """
    The equal-weight mixture of the components (the paper's Remark 1).
    """
def pose_covariance(information: numpy.typing.ArrayLike, camera_points: numpy.typing.ArrayLike) -> typing.Any:
    """
    The inverse of pose_information, or None when a direction of the pose is unobserved.
    
    Parameters
    ----------
    information : (6, 6) array_like
    camera_points : (N, 3) array_like
        The points it came from (their mean depth scales the conditioning test).
    
    Returns
    -------
    (6, 6) ndarray or None
    """
def pose_information(camera_points: numpy.typing.ArrayLike, dcm: numpy.typing.ArrayLike, camera: PinholeCamera, sigma_px: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[6, 6]"]:
    """
    Fisher information of a pose's [dp, dtheta] from landmarks seen at camera-frame points.
    
    sum_i J_i^T J_i / sigma^2 with J_i = J_pi(p_C,i) [-T, [p_C,i]x]; estimate_pose's covariance is
    its inverse at the refined pose (with the refinement's Huber weights).
    
    Parameters
    ----------
    camera_points : (N, 3) array_like
        The landmarks in the camera frame, m.
    dcm : (3, 3) array_like
        T, the asteroid-to-camera rotation.
    camera : PinholeCamera
    sigma_px : float
        Pixel noise, > 0.
    
    Returns
    -------
    (6, 6) ndarray
    """
def pose_status_name(status: PoseStatus) -> str:
    """
    The name of a PoseStatus: 'ok', 'too_few_correspondences', 'ransac_failed', 'refinement_failed' or 'non_finite'.
    """
def quat_angle_between(a: numpy.typing.ArrayLike, b: numpy.typing.ArrayLike) -> float:
    """
    Angle (rad, in [0, pi]) of the rotation between two attitudes.
    """
def quat_conjugate(q: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
    """
    Conjugate [w, -x, -y, -z]; the inverse of a unit quaternion.
    """
def quat_exp(rotation_vector: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
    """
    Exponential map: rotation vector (axis * angle) to unit quaternion.
    """
def quat_identity() -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
    """
    The identity quaternion [1, 0, 0, 0] (scalar first, Hamilton).
    """
def quat_log(q: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
    """
    Logarithm map: unit quaternion to rotation vector with angle in [0, pi].
    """
def quat_multiply(a: numpy.typing.ArrayLike, b: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
    """
    Hamilton product a ⊗ b of quaternions [w, x, y, z].
    
    Parameters
    ----------
    a, b : (4,) array_like
    
    Returns
    -------
    (4,) ndarray
    """
def quat_normalize(q: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
    """
    q / |q|; raises CffdiError for a zero quaternion.
    """
def quat_rotate(q: numpy.typing.ArrayLike, v: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
    """
    R(q) @ v: a body-frame vector expressed in the asteroid frame.
    """
def quat_to_dcm(q: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"]:
    """
    The paper's direction cosine matrix T(q) = R(q)^T, asteroid frame to body frame.
    """
def quat_to_rotation(q: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"]:
    """
    Rotation matrix R(q), body frame to asteroid frame.
    
    Parameters
    ----------
    q : (4,) array_like
        Unit quaternion [w, x, y, z].
    
    Returns
    -------
    (3, 3) ndarray
    """
def rotation_to_quat(rotation: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
    """
    Unit quaternion (w >= 0) of an orthonormal rotation matrix.
    
    Parameters
    ----------
    rotation : (3, 3) array_like
        Proper rotation; raises CffdiError if it is not orthonormal with determinant +1.
    
    Returns
    -------
    (4,) ndarray
    """
def sample_fault_scenario(kind: FaultKind, severity: typing.SupportsFloat | typing.SupportsIndex, camera: PinholeCamera, healthy: IlluminationWindow, rng: Rng, variant: FaultVariant = ...) -> FaultScenario:
    """
    One draw of a fault's randomised scenario (the distributions of faults.h).
    
    Parameters
    ----------
    kind : FaultKind
    severity : float
        In [0, 1]; 0 gives a scenario without effect, FaultKind.none the healthy scenario.
    camera : PinholeCamera
        Its image size bounds the lens disc of δ2.
    healthy : IlluminationWindow
        The healthy window, which δ3 narrows.
    rng : Rng
        Advanced by the draw.
    variant : FaultVariant
        How the generator differs from the hypotheses' (the default: not at all).
    
    Returns
    -------
    FaultScenario
    """
def scott_factor(count: typing.SupportsInt | typing.SupportsIndex, dimension: typing.SupportsInt | typing.SupportsIndex) -> float:
    """
    Scott's bandwidth factor n^(-1/(d+4)).
    """
def silverman_factor(count: typing.SupportsInt | typing.SupportsIndex, dimension: typing.SupportsInt | typing.SupportsIndex) -> float:
    """
    Silverman's bandwidth factor (n (d+2) / 4)^(-1/(d+4)).
    """
def skew(v: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"]:
    """
    Skew-symmetric matrix of a 3-vector.
    
    Parameters
    ----------
    v : (3,) array_like
    
    Returns
    -------
    (3, 3) ndarray S with S @ a == np.cross(v, a).
    """
def state_difference(x_a: numpy.typing.ArrayLike, x_b: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[12, 1]"]:
    """
    The paper's state difference x_a ⊖ x_b.
    
    Parameters
    ----------
    x_a, x_b : (13,) array_like
        States [p, v, q, omega].
    
    Returns
    -------
    (12,) ndarray
        [dp, dv, dtheta, domega]; dtheta = log(q_b^* ⊗ q_a) in the body frame of x_b.
    """
def state_plus(x: numpy.typing.ArrayLike, dx: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 1]"]:
    """
    x ⊕ dx, the inverse of state_difference: state_plus(b, state_difference(a, b)) == a.
    
    Parameters
    ----------
    x : (13,) array_like
    dx : (12,) array_like
    
    Returns
    -------
    (13,) ndarray
    """
def threshold_baseline(r: numpy.typing.ArrayLike, config: ThresholdBaselineConfig = ...) -> FaultKind:
    """
    The paper's threshold baseline FB.
    
    dynamic_scene if r6 > 0.3; else sensor_damage if r2 > 0.5; else visually_deprived if r1 > 0.02;
    else none.
    
    Parameters
    ----------
    r : (6,) array_like
        The normalised tests r1..r6.
    config : ThresholdBaselineConfig
    
    Returns
    -------
    FaultKind
    """
def update_status_name(status: UpdateStatus) -> str:
    """
    The name of an UpdateStatus: 'accepted', 'rejected' or 'skipped'.
    """
def weighted_ei(ei: numpy.typing.ArrayLike, weights: numpy.typing.ArrayLike) -> float:
    """
    EI_w = sum_i w_i EI_i (eq. EI_weighted).
    
    Parameters
    ----------
    ei : (M,) array_like
    weights : (M,) array_like
        >= 0, summing to 1 within 1e-9.
    """
DEFAULT_REGULARIZATION: float = 1e-06
FAULT_KIND_COUNT: int = 4
MAX_BLOCK_SIZE: int = 63
MAX_CORNER_DISTANCE_PX: float = 32768.0
MAX_RANSAC_ITERATIONS: int = 100000
MAX_SPURIOUS_RATE: float = 10000.0
MILD_SEVERITY: float = 0.35
MIN_INLIER_FRACTION: float = 0.4
SEVERE_SPIN_RATE: float = 0.5
SEVERE_SPURIOUS_RATE: float = 25.0
SEVERE_STUCK_COUNT: int = 30
SLOWEST_SPIN_FRACTION: float = 0.25
SPIN_LEARNED_PROBABILITY: float = 0.5
SPIN_TIME_CONSTANT: float = 0.3
STATE_SIZE: int = 13
TANGENT_SIZE: int = 12
UNCORRECTED_DRAWS: int = 8
