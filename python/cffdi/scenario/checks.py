"""The scenario's cross-field checks: rules over keys of several sections, registered with
:func:`~cffdi.scenario.schema.cross_check` and run by the loader once every key they read is
valid on its own. Rules that need the built body (a shape file's extent, its gravity) are
:func:`orbit_problems`, which the simulation runs on the mesh.
"""

from __future__ import annotations

import math

from cffdi.scenario.schema import cross_check

Vec3 = tuple[float, float, float]

# An episode's cost and its time series grow with its steps: about 0.45 ms per dynamics step in
# geometric mode on one core (one time-series row per frame), so 200,000 steps (an hour at
# 0.02 s) take about 90 s; image mode renders a frame every few steps on top.
MAX_DYNAMICS_STEPS = 200_000
# Below this the body is a speck: measured on the default body, PnP fails in 77-90 % of frames
# at 21 px and less (20 km and beyond), and works from 36 px (12 km) with 100 landmarks.
MIN_BODY_SPAN_PX = 32.0


@cross_check(
    "simulation.camera_rate_hz",
    "simulation.dynamics_dt_s",
    doc="1/camera_rate_hz is a whole number of dynamics steps (within 1e-9 s).",
)
def _camera_period(rate_hz: float, dt_s: float) -> str | None:
    period = 1.0 / rate_hz
    steps = round(period / dt_s)
    if steps >= 1 and abs(period - steps * dt_s) <= 1e-9:
        return None
    hint = 1.0 / (max(steps, 1) * dt_s)
    return (
        f"the camera period 1/{rate_hz:g} Hz = {period:g} s is {period / dt_s:.6g} dynamics "
        f"steps of simulation.dynamics_dt_s = {dt_s:g} s; it must be a whole number "
        f"(e.g. camera_rate_hz = {hint:.9g})"
    )


@cross_check(
    "simulation.duration_s",
    "simulation.dynamics_dt_s",
    doc=f"duration_s lasts at least one dynamics step and at most {MAX_DYNAMICS_STEPS:,}, so"
    " that a run stays finite (about 90 s of geometric mode on one core).",
)
def _duration(duration_s: float, dt_s: float) -> str | None:
    if duration_s < dt_s:
        return f"{duration_s:g} s is shorter than one step of simulation.dynamics_dt_s = {dt_s:g} s"
    steps = duration_s / dt_s
    if steps <= MAX_DYNAMICS_STEPS:
        return None
    return (
        f"{duration_s:g} s is {steps:.4g} steps of simulation.dynamics_dt_s = {dt_s:g} s, more"
        f" than the {MAX_DYNAMICS_STEPS:,} an episode may take (at most"
        f" {MAX_DYNAMICS_STEPS * dt_s:g} s at this step)"
    )


@cross_check(
    "world.long_axis_m",
    "world.equivalent_diameter_m",
    doc="long_axis_m exceeds equivalent_diameter_m (only a sphere has them equal).",
)
def _long_axis(long_axis_m: float, diameter_m: float) -> str | None:
    if long_axis_m > diameter_m:
        return None
    return f"{long_axis_m:g} m must exceed world.equivalent_diameter_m = {diameter_m:g} m"


@cross_check(
    "orbit.radius_m",
    "world.long_axis_m",
    "world.shape",
    doc="radius_m exceeds half of world.long_axis_m, so the orbit clears the generated body (a"
    " shape file's own extent is checked once it is loaded).",
)
def _orbit_radius(radius_m: float, long_axis_m: float, shape: str) -> str | None:
    if shape != "generated" or radius_m > 0.5 * long_axis_m:
        return None
    return (
        f"{radius_m:g} m is inside the body: it must exceed half of "
        f"world.long_axis_m = {long_axis_m:g} m, i.e. {0.5 * long_axis_m:g} m"
    )


@cross_check(
    "orbit.radius_m",
    "world.long_axis_m",
    "world.shape",
    "camera.width",
    "camera.fov_deg",
    doc=f"from radius_m the generated body spans at least {MIN_BODY_SPAN_PX:g} px of the image"
    " (a shape file's once it is loaded).",
)
def _body_span(
    radius_m: float, long_axis_m: float, shape: str, width_px: int, fov_deg: float
) -> str | None:
    if shape != "generated":
        return None
    return body_span_problem(radius_m, long_axis_m, width_px, fov_deg)


def body_span_problem(
    radius_m: float, long_axis_m: float, width_px: int, fov_deg: float
) -> str | None:
    """Why a body of that long axis is too small in the image from that orbit, or None."""
    focal_px = 0.5 * width_px / math.tan(math.radians(fov_deg) / 2.0)
    span_px = focal_px * long_axis_m / radius_m
    if span_px >= MIN_BODY_SPAN_PX:
        return None
    farthest = focal_px * long_axis_m / MIN_BODY_SPAN_PX
    return (
        f"{radius_m:g} m is too far: the {long_axis_m:g} m body would span {span_px:.3g} px of"
        f" the image, fewer than the {MIN_BODY_SPAN_PX:g} px the pose needs (this camera allows"
        f" at most {farthest:.6g} m)"
    )


def orbit_problems(
    radius_m: float,
    bounding_radius_m: float,
    long_axis_m: float,
    gm_m3_s2: float,
    srp_acceleration_m_s2: float,
    width_px: int,
    fov_deg: float,
) -> list[str]:
    """What makes the orbit impossible around a built body, as ``orbit.radius_m`` lines.

    The orbit must clear every vertex, the body must not be a speck, and solar radiation
    pressure must leave a displaced terminator orbit: its sunward pull on an orbit of radius r
    is at most 2 GM / (3 sqrt(3) r^2), at an offset of r / sqrt(2).
    """
    problems = []
    if radius_m <= bounding_radius_m:
        problems.append(
            f"{radius_m:g} m is inside the body: its vertices reach {bounding_radius_m:.6g} m"
            " from its centre of mass"
        )
    span = body_span_problem(radius_m, long_axis_m, width_px, fov_deg)
    if span is not None:
        problems.append(span)
    pull = 2.0 * gm_m3_s2 / (3.0 * math.sqrt(3.0) * radius_m**2)
    if srp_acceleration_m_s2 > pull:
        farthest = math.sqrt(2.0 * gm_m3_s2 / (3.0 * math.sqrt(3.0) * srp_acceleration_m_s2))
        problems.append(
            f"{radius_m:g} m is too far for a terminator orbit: solar radiation pressure"
            f" ({srp_acceleration_m_s2:.3g} m/s^2) exceeds the most gravity can balance there"
            f" ({pull:.3g} m/s^2), so the spacecraft would drift away; at most {farthest:.6g} m"
            " with this body and spacecraft.srp_area_m2"
        )
    return problems


@cross_check(
    "fdi.severity_prior",
    doc="severity_prior is [low, high] with low <= high and high > 0.",
)
def _severity_prior(prior: tuple[float, float]) -> str | None:
    low, high = prior
    if low > high:
        return f"[{low:g}, {high:g}] is empty: the low end must not exceed the high end"
    if high <= 0.0:
        return "[0, 0] holds no fault: the high end must be > 0"
    return None


@cross_check(
    "fdi.admissible_torque_nm",
    "spacecraft.max_torque_nm",
    doc="admissible_torque_nm is within the wheels' limit about the camera's x and z axes.",
)
def _admissible_torque(torque_nm: float, limit_nm: Vec3) -> str | None:
    reach = min(limit_nm[0], limit_nm[2])
    if torque_nm <= reach:
        return None
    return (
        f"{torque_nm:g} N m exceeds the wheels' limit about x or z, spacecraft.max_torque_nm ="
        f" {list(limit_nm)}: the candidates would saturate to the same torque"
    )


@cross_check(
    "perception.illumination_low",
    "perception.illumination_high",
    doc="illumination_low is below illumination_high.",
)
def _illumination(low: float, high: float) -> str | None:
    if low < high:
        return None
    return f"{low:g} must be below perception.illumination_high = {high:g}"


@cross_check(
    "spacecraft.inertia_kg_m2",
    doc="the principal moments satisfy the triangle inequality, as a rigid body's must.",
)
def _inertia(moments: Vec3) -> str | None:
    a, b, c = moments
    tolerance = 1e-12 * (a + b + c)
    if a + b >= c - tolerance and b + c >= a - tolerance and a + c >= b - tolerance:
        return None
    return (
        f"principal moments {list(moments)} are not those of a rigid body: each must be at "
        "most the sum of the other two"
    )


@cross_check(
    "fault.onset_s",
    "simulation.duration_s",
    "fault.kind",
    doc="onset_s is before the end of the episode, so that the fault acts (unless kind is none).",
)
def _onset(onset_s: float, duration_s: float, kind: str) -> str | None:
    if kind == "none" or onset_s < duration_s:
        return None
    return (
        f"{onset_s:g} s is not before the end of the episode, simulation.duration_s ="
        f' {duration_s:g} s: the {kind} fault would never act (kind = "none" flies no fault)'
    )


@cross_check(
    "perception.min_inliers",
    "world.landmarks",
    doc="min_inliers is at most half of world.landmarks: the camera sees at most the side of the"
    " body that faces it.",
)
def _inliers(min_inliers: int, landmarks: int) -> str | None:
    if 2 * min_inliers <= landmarks:
        return None
    return (
        f"{min_inliers} inliers cannot come from world.landmarks = {landmarks}: the camera sees at"
        f" most the side of the body that faces it, about {landmarks // 2} landmarks"
    )


@cross_check("name", doc="name has no control characters: it labels one line of results.csv.")
def _name(name: str) -> str | None:
    if name.isprintable():
        return None
    return (
        f"{name!r} has a control character (a line break, a tab...); results.csv keeps one line"
        " per episode"
    )
