"""Motion blur: one camera frame integrated over its exposure by averaging sub-frame renders.

The dynamic-scene fault δ1 spins the spacecraft about its optical axis; over the exposure the
scene then sweeps across the detector, and in image mode that blur must be in the image for the
corner detector to lose the features, as it does on a real camera (the geometric mode models
the loss instead, see faults.h). :func:`render_exposure` estimates the longest blur streak
(pixels) that the state's body rate ω and velocity v draw over the exposure; below
``blur_threshold_px`` it renders once, otherwise it renders K sub-frames at the midpoints of K
equal parts of [-t_exp / 2, +t_exp / 2],

    q(t) = q ⊗ exp(ω t),   p(t) = p + v t,

(the state's kinematics over a short interval: ω fixed in the body frame, as dq/dt =
1/2 q ⊗ [0, ω]) and averages them, K = min(max_subframes, ceil(streak / 0.5 px)), so that
consecutive sub-frames are at most half a pixel apart wherever the cap allows.

Conventions are the C++ core's (geometry.h, camera.h): state [p, v, q, ω], q = [w, x, y, z]
camera to asteroid, ω in the camera (body) frame; quaternion products come from the core.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from cffdi._core import PinholeCamera, quat_exp, quat_multiply, quat_normalize, quat_to_dcm
from cffdi.errors import CffdiError
from cffdi.world.render import RenderedFrame, Renderer

#: Largest image motion between two consecutive sub-frames that the sub-frame count aims at.
SUBFRAME_STEP_PX: float = 0.5

_STATE_SIZE = 13


def _state(value: object) -> NDArray[np.float64]:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise CffdiError("state must be a (13,) array [p, v, q, ω] of numbers") from exc
    if arr.shape != (_STATE_SIZE,):
        raise CffdiError(f"state must have shape ({_STATE_SIZE},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise CffdiError("state must be finite")
    return arr


def _sample_rays(camera: PinholeCamera) -> NDArray[np.float64]:
    """Camera-frame rays (x, y, 1) through the image corners, edge midpoints and centre: the
    rotational streak is largest at a corner, the translational one at any of them."""
    w, h = camera.width, camera.height
    us = (-0.5, (w - 1) / 2.0, w - 0.5)
    vs = (-0.5, (h - 1) / 2.0, h - 0.5)
    rays = [((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1.0) for u in us for v in vs]
    return np.array(rays)


def blur_streak_px(
    state: NDArray[np.floating] | list[float],
    exposure_s: float,
    camera: PinholeCamera,
    depth_m: float,
) -> float:
    """Longest blur streak (pixels) over the exposure for scene points at camera depth
    ``depth_m`` seen along the image's corners, edge midpoints and centre.

    The apparent velocity of a static point at p_C is v_app = -T(q) v - ω × p_C (the
    sharpness test s4 of reliability.h); its streak is |J(p_C) v_app| t_exp with J the
    projection Jacobian. The rotational part does not depend on the depth, the translational
    part falls with it: pass the nearest depth the scene can have for an upper bound.
    """
    x = _state(state)
    if not (math.isfinite(exposure_s) and exposure_s > 0):
        raise CffdiError(f"exposure_s must be finite and positive, got {exposure_s!r}")
    if not (math.isfinite(depth_m) and depth_m > 0):
        raise CffdiError(f"depth_m must be finite and positive, got {depth_m!r}")
    velocity_camera = quat_to_dcm(quat_normalize(x[6:10])) @ x[3:6]
    rate = x[10:13]
    longest = 0.0
    for ray in _sample_rays(camera):
        p_c = depth_m * ray
        v_app = -velocity_camera - np.cross(rate, p_c)
        streak = float(np.linalg.norm(camera.projection_jacobian(p_c) @ v_app)) * exposure_s
        longest = max(longest, streak)
    return longest


def subframe_count(streak_px: float, *, max_subframes: int, blur_threshold_px: float) -> int:
    """Sub-frames for a streak: 1 at or below the threshold, else ceil(streak / 0.5 px),
    capped at ``max_subframes``."""
    if streak_px <= blur_threshold_px:
        return 1
    return max(1, min(max_subframes, math.ceil(streak_px / SUBFRAME_STEP_PX)))


def render_exposure(
    renderer: Renderer,
    state: NDArray[np.floating] | list[float],
    sun_direction: NDArray[np.floating] | list[float],
    exposure_s: float,
    *,
    gain: float,
    max_subframes: int = 8,
    blur_threshold_px: float = 0.5,
    camera: PinholeCamera,
) -> RenderedFrame:
    """The frame the camera integrates over ``exposure_s`` from ``state`` [p, v, q, ω].

    Without enough motion (streak at most ``blur_threshold_px``) this is exactly
    ``renderer.render(p, q, sun_direction, gain=gain)``. Otherwise the image is the mean of
    the sub-frames' images, rounded once more to uint8 (the renderer quantises each
    sub-frame, an error of at most 0.5 grey levels, well below the sensor's read noise);
    ``depth`` and ``points`` are those of the sub-frame nearest mid-exposure, ``window`` the
    union of the sub-frames' windows. The streak is estimated for the nearest depth the body
    allows, |p| minus its bounding radius, so translation is never under-sampled.
    """
    x = _state(state)
    if not (math.isfinite(exposure_s) and exposure_s > 0):
        raise CffdiError(f"exposure_s must be finite and positive, got {exposure_s!r}")
    if isinstance(max_subframes, bool) or not isinstance(max_subframes, int) or max_subframes < 1:
        raise CffdiError(f"max_subframes must be an int >= 1, got {max_subframes!r}")
    if not (math.isfinite(blur_threshold_px) and blur_threshold_px >= 0):
        raise CffdiError(f"blur_threshold_px must be finite and >= 0, got {blur_threshold_px!r}")
    position, velocity, attitude, rate = x[0:3], x[3:6], x[6:10], x[10:13]
    # Inside the bounding sphere the renderer refuses the position; any positive depth will do
    # for the estimate then, and the renderer reports the real problem.
    nearest = max(float(np.linalg.norm(position)) - renderer.bounding_radius_m, 1e-3)
    streak = blur_streak_px(x, exposure_s, camera, nearest)
    count = subframe_count(streak, max_subframes=max_subframes, blur_threshold_px=blur_threshold_px)
    if count == 1:
        return renderer.render(position, attitude, sun_direction, gain=gain)

    times = exposure_s * ((np.arange(count) + 0.5) / count - 0.5)
    middle = int(np.argmin(np.abs(times)))
    total = np.zeros((renderer.height, renderer.width), dtype=np.float64)
    frames = []
    for k, t in enumerate(times):
        q_t = quat_multiply(attitude, quat_exp(rate * t))
        frame = renderer.render(
            position + velocity * t, q_t, sun_direction, gain=gain, with_points=k == middle
        )
        total += frame.image
        frames.append(frame)
    image = np.clip(np.rint(total / count), 0, 255).astype(np.uint8)
    centre = frames[middle]
    drawn = [f.window for f in frames if f.window[1] > f.window[0] and f.window[3] > f.window[2]]
    if drawn:
        window = (
            min(w[0] for w in drawn),
            max(w[1] for w in drawn),
            min(w[2] for w in drawn),
            max(w[3] for w in drawn),
        )
    else:
        window = (0, 0, 0, 0)
    return RenderedFrame(image, centre.depth, centre.points, window)


__all__ = ["SUBFRAME_STEP_PX", "blur_streak_px", "render_exposure", "subframe_count"]
