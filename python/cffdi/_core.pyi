"""
cffdi's C++ core: geometry, camera, dynamics and control (see the cffdi package).
"""
from __future__ import annotations
import numpy
import numpy.typing
import typing
__all__: list[str] = ['AttitudeGains', 'Dynamics', 'Environment', 'NadirPointingController', 'PinholeCamera', 'STATE_SIZE', 'SpacecraftParams', 'TANGENT_SIZE', 'make_state', 'quat_angle_between', 'quat_conjugate', 'quat_exp', 'quat_identity', 'quat_log', 'quat_multiply', 'quat_normalize', 'quat_rotate', 'quat_to_dcm', 'quat_to_rotation', 'rotation_to_quat', 'skew', 'state_difference', 'state_plus']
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
    def step(self, x: numpy.typing.ArrayLike, torque: numpy.typing.ArrayLike, dt: typing.SupportsFloat | typing.SupportsIndex, process_noise: numpy.typing.ArrayLike = None) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 1]"]:
        """
        One RK4 step.
        
        Parameters
        ----------
        x : (13,) array_like
        torque : (3,) array_like
            Commanded body torque, N m; saturated before use.
        dt : float
            Step, s.
        process_noise : (12,) array_like, optional
            Tangent-space noise w applied after the step: x' = step ⊕ w.
        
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
    def __init__(self, natural_frequency_rad_s: typing.SupportsFloat | typing.SupportsIndex = 0.8, damping_ratio: typing.SupportsFloat | typing.SupportsIndex = 0.9) -> None:
        """
        k_p = wn^2 and k_d = 2 zeta wn of the PD law.
        """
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
def make_state(position: numpy.typing.ArrayLike, velocity: numpy.typing.ArrayLike, attitude: numpy.typing.ArrayLike, rate: numpy.typing.ArrayLike) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[13, 1]"]:
    """
    Assemble a state [p, v, q, omega]; the quaternion is normalised.
    
    Returns
    -------
    (13,) ndarray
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
STATE_SIZE: int = 13
TANGENT_SIZE: int = 12
