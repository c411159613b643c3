"""The Sun-terminator orbit and the initial state of the default scenario."""

from __future__ import annotations

import numpy as np
import pytest

import cffdi
from cffdi import CffdiError
from cffdi.world.orbit import initial_state, orbit_plane_basis, sun_terminator_orbit

GM = 3.5


@pytest.mark.parametrize("sun", [[1, 0, 0], [0, 0, 1], [0.3, -0.8, 0.5]])
def test_orbit_plane_is_normal_to_the_sun_and_prograde_about_it(sun: list[float]) -> None:
    s = np.asarray(sun, float) / np.linalg.norm(sun)
    e1, e2, s_back = orbit_plane_basis(np.asarray(sun, float))
    np.testing.assert_allclose(
        np.stack([e1, e2, s_back]) @ np.stack([e1, e2, s_back]).T, np.eye(3), atol=1e-12
    )
    for phase in np.linspace(0, 2 * np.pi, 7):
        orbit = sun_terminator_orbit(GM, 1000.0, np.asarray(sun, float), phase)
        assert abs(orbit.position @ s) < 1e-12
        assert np.linalg.norm(orbit.position) == pytest.approx(1000.0, rel=1e-12)
        assert np.linalg.norm(orbit.velocity) == pytest.approx(np.sqrt(GM / 1000.0), rel=1e-12)
        normal = np.cross(orbit.position, orbit.velocity)
        assert normal @ s == pytest.approx(np.linalg.norm(normal), rel=1e-12)
        retro = sun_terminator_orbit(GM, 1000.0, np.asarray(sun, float), phase, retrograde=True)
        np.testing.assert_allclose(retro.velocity, -orbit.velocity)


def test_srp_displaces_the_plane_so_gravity_balances_the_pressure() -> None:
    a_srp = 2e-8
    orbit = sun_terminator_orbit(
        GM, 1000.0, np.array([1.0, 0, 0]), 0.3, srp_acceleration_m_s2=a_srp
    )
    r = np.linalg.norm(orbit.position)
    gravity_along_sun = -GM * orbit.position[0] / r**3
    assert gravity_along_sun == pytest.approx(a_srp, rel=1e-5)
    # With SRP on, the displaced orbit stays on its plane far better than the undisplaced one.
    environment = cffdi.Environment(GM, sun_direction=[1, 0, 0])
    spacecraft = cffdi.SpacecraftParams(srp_area_m2=1.0, mass_kg=5.0)
    dynamics = cffdi.Dynamics(spacecraft, environment)
    a = float(np.linalg.norm(dynamics.solar_radiation_acceleration()))
    drift = {}
    for label, srp in (("displaced", a), ("plain", 0.0)):
        o = sun_terminator_orbit(GM, 1000.0, np.array([1.0, 0, 0]), 0.0, srp_acceleration_m_s2=srp)
        x0 = cffdi.make_state(o.position, o.velocity, [1, 0, 0, 0], [0, 0, 0])
        traj = dynamics.propagate(x0, np.zeros((600, 3)), 60.0)  # 10 hours
        drift[label] = np.ptp(traj[:, 0])
    assert drift["displaced"] < 0.2 * drift["plain"]


def test_initial_state_points_the_camera_with_the_requested_error() -> None:
    dynamics = cffdi.Dynamics(cffdi.SpacecraftParams(), cffdi.Environment(GM))
    controller = cffdi.NadirPointingController(dynamics)
    orbit = sun_terminator_orbit(GM, 1000.0, np.array([1.0, 0, 0]), 0.5)
    nadir = initial_state(orbit, controller)
    assert cffdi.NadirPointingController.pointing_error(nadir) < 1e-12
    tilted = initial_state(
        orbit,
        controller,
        pointing_error_rad=np.radians(5.0),
        rate_offset_rad_s=np.array([0.0, 0.0, 0.01]),
    )
    assert np.degrees(cffdi.NadirPointingController.pointing_error(tilted)) == pytest.approx(
        5.0, rel=1e-9
    )
    np.testing.assert_allclose(tilted[10:13] - nadir[10:13], [0.0, 0.0, 0.01], atol=1e-15)


def test_bad_orbit_arguments_are_named() -> None:
    with pytest.raises(CffdiError, match="radius_m"):
        sun_terminator_orbit(GM, -1.0, np.array([1.0, 0, 0]))
    with pytest.raises(CffdiError, match="sun_direction"):
        sun_terminator_orbit(GM, 1000.0, np.zeros(3))
    with pytest.raises(CffdiError, match="gm_m3_s2"):
        sun_terminator_orbit(0.0, 1000.0, np.array([1.0, 0, 0]))
