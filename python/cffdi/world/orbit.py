"""The Sun-terminator orbit of the default scenario and its initial state.

A Sun-terminator orbit keeps the spacecraft over the day-night boundary: its plane is normal to
the sun direction, so the orbit normal points at the sun and the camera, looking at the
asteroid's centre, always sees a half-lit body with the terminator across the image. Solar
radiation pressure pushes the spacecraft away from the sun; the classic remedy, used here, is to
displace the orbit's centre anti-sunward by d = a_srp r^3 / GM so that the component of gravity
along the sun line balances the pressure.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cffdi._core import NadirPointingController, make_state, quat_exp, quat_multiply
from cffdi.errors import CffdiError

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class OrbitState:
    """Position and velocity in the asteroid frame (m, m/s)."""

    position: Vector
    velocity: Vector


def _unit(v: NDArray[np.float64], name: str) -> Vector:
    v = np.asarray(v, dtype=np.float64)
    norm = float(np.linalg.norm(v))
    if v.shape != (3,) or not np.isfinite(norm) or norm == 0.0:
        raise CffdiError(f"{name} must be a finite non-zero 3-vector, got {v!r}")
    return v / norm


def orbit_plane_basis(sun_direction: NDArray[np.float64]) -> tuple[Vector, Vector, Vector]:
    """Right-handed (e1, e2, s): e1 and e2 span the orbit plane, s points at the sun."""
    s = _unit(sun_direction, "sun_direction")
    helper = np.eye(3)[int(np.argmin(np.abs(s)))]
    e1 = np.cross(s, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(s, e1)
    return e1, e2, s


def sun_terminator_orbit(
    gm_m3_s2: float,
    radius_m: float,
    sun_direction: NDArray[np.float64],
    phase_rad: float = 0.0,
    *,
    retrograde: bool = False,
    srp_acceleration_m_s2: float = 0.0,
) -> OrbitState:
    """Circular Sun-terminator orbit of the given radius, at `phase_rad` along the orbit.

    Prograde orbits have their angular momentum along the sun direction. The plane is displaced
    anti-sunward to balance a solar radiation pressure of `srp_acceleration_m_s2` (magnitude).
    """
    if not (np.isfinite(gm_m3_s2) and gm_m3_s2 > 0.0):
        raise CffdiError(f"gm_m3_s2 must be positive, got {gm_m3_s2}")
    if not (np.isfinite(radius_m) and radius_m > 0.0):
        raise CffdiError(f"radius_m must be positive, got {radius_m}")
    if not (np.isfinite(srp_acceleration_m_s2) and srp_acceleration_m_s2 >= 0.0):
        raise CffdiError(f"srp_acceleration_m_s2 must be >= 0, got {srp_acceleration_m_s2}")
    e1, e2, s = orbit_plane_basis(sun_direction)
    offset = srp_acceleration_m_s2 * radius_m**3 / gm_m3_s2
    in_plane = radius_m * (np.cos(phase_rad) * e1 + np.sin(phase_rad) * e2)
    position = in_plane - offset * s
    # The in-plane radius feels GM / |p|^3 of radial pull; the circular speed uses it.
    distance = float(np.linalg.norm(position))
    speed = np.sqrt(gm_m3_s2 * radius_m**2 / distance**3)
    direction = -np.sin(phase_rad) * e1 + np.cos(phase_rad) * e2
    velocity = speed * (-direction if retrograde else direction)
    return OrbitState(position=position, velocity=velocity)


def initial_state(
    orbit: OrbitState,
    controller: NadirPointingController,
    *,
    pointing_error_rad: float = 0.0,
    rate_offset_rad_s: NDArray[np.float64] | None = None,
) -> Vector:
    """State [p, v, q, omega] on the orbit with the nadir-pointing attitude.

    A pointing error is applied as a rotation about the camera's x axis (the image rows tilt
    along the track), so the same number always means the same initial view; the body rate is
    the nadir frame's rate plus `rate_offset_rad_s` (body frame).
    """
    q_nadir = controller.desired_attitude(orbit.position, orbit.velocity)
    q = quat_multiply(q_nadir, quat_exp(np.array([pointing_error_rad, 0.0, 0.0])))
    omega = controller.desired_rate(orbit.position, orbit.velocity)
    if rate_offset_rad_s is not None:
        omega = omega + np.asarray(rate_offset_rad_s, dtype=np.float64)
    return make_state(orbit.position, orbit.velocity, q, omega)
