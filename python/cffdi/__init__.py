"""cffdi: counterfactual fault diagnosis for robot perception.

The compiled core (:mod:`cffdi._core`) is re-exported here; conventions for frames,
quaternions ([w, x, y, z], scalar first, Hamilton, body to asteroid) and units (SI) are those of
the C++ headers in ``cpp/include/cffdi``.
"""

from cffdi._core import (
    STATE_SIZE,
    TANGENT_SIZE,
    AttitudeGains,
    Dynamics,
    Environment,
    NadirPointingController,
    PinholeCamera,
    SpacecraftParams,
    make_state,
    quat_angle_between,
    quat_conjugate,
    quat_exp,
    quat_identity,
    quat_log,
    quat_multiply,
    quat_normalize,
    quat_rotate,
    quat_to_dcm,
    quat_to_rotation,
    rotation_to_quat,
    skew,
    state_difference,
    state_plus,
)
from cffdi.errors import CffdiError, ScenarioError, ShapeModelError

__version__ = "0.1.0"

__all__ = [
    "STATE_SIZE",
    "TANGENT_SIZE",
    "AttitudeGains",
    "CffdiError",
    "Dynamics",
    "Environment",
    "NadirPointingController",
    "PinholeCamera",
    "ScenarioError",
    "ShapeModelError",
    "SpacecraftParams",
    "make_state",
    "quat_angle_between",
    "quat_conjugate",
    "quat_exp",
    "quat_identity",
    "quat_log",
    "quat_multiply",
    "quat_normalize",
    "quat_rotate",
    "quat_to_dcm",
    "quat_to_rotation",
    "rotation_to_quat",
    "skew",
    "state_difference",
    "state_plus",
]
