"""Scenario sections of the perception system: the fault to inject, the pipeline's settings,
the reliability tests' constants and the diagnosis. The C++ headers they feed (faults.h,
image_effects.h, detection.h, association.h, pnp.h, ekf.h, reliability.h, diagnoser.h) document
the models behind each key.
"""

from __future__ import annotations

import math
from typing import Literal

from cffdi._core import MILD_SEVERITY
from cffdi.scenario.core_defaults import (
    ASSOCIATION,
    COUNTERFACTUAL,
    DETECTION,
    DIAGNOSER,
    EKF,
    IMAGE_NOISE,
    PNP,
    RELIABILITY,
    VARIANT,
    WINDOW,
    enum_name,
    floats,
)
from cffdi.scenario.schema import config_section, setting

FAULT_NAMES = ("none", "dynamic_scene", "sensor_damage", "visually_deprived")
Vec6 = tuple[float, float, float, float, float, float]


@config_section
class FaultConfig:
    """The fault do(δ_j) injected into the truth simulation; faults.h gives its distributions."""

    kind: Literal["none", "dynamic_scene", "sensor_damage", "visually_deprived"] = setting(
        "none", "Which fault, by its summary.json name.", choices=FAULT_NAMES
    )
    severity: Literal["mild", "severe", "custom"] = setting(
        "severe",
        f'Severity: "mild" ({MILD_SEVERITY:g}) or "severe" (1.0), or "custom" for severity_level.',
        choices=("mild", "severe", "custom"),
    )
    severity_level: float = setting(
        1.0, 'Severity in [0, 1] when severity = "custom".', ge=0.0, le=1.0
    )
    onset_s: float = setting(1.5, "Time the fault starts.", unit="s", ge=0.0)
    duration_s: float = setting(
        0.0, "How long the fault lasts; 0 lasts to the end of the episode.", unit="s", ge=0.0
    )


@config_section
class PerceptionConfig:
    """The front-end and back-end: detection, association, PnP with refinement, the EKF."""

    max_view_angle_deg: float = setting(
        math.degrees(DETECTION.max_view_angle_rad),
        "Landmarks seen further than this from their normal are not detected.",
        unit="deg",
        gt=0.0,
        lt=90.0,
    )
    illumination_low: float = setting(
        WINDOW.low,
        "Healthy window of detectable brightness, lower end (pixel value / 255).",
        ge=0.0,
        lt=1.0,
    )
    illumination_high: float = setting(
        WINDOW.high, "Healthy window of detectable brightness, upper end.", gt=0.0, le=1.0
    )
    blur_scale_px: float = setting(
        DETECTION.blur_scale_px,
        "Geometric mode: a blur streak of s px loses a feature with 1 - exp(-s / scale).",
        unit="px",
        gt=0.0,
    )
    clipped_noise_px: float = setting(
        DETECTION.clipped_noise_px,
        "Localisation noise per axis that a window of detectable brightness clipping the whole"
        " range would add to camera.pixel_noise_px: the model's detections get pixel_noise_px +"
        " clipped_noise_px * (1 - (high - low)). 0 in the geometric mode, whose truth has no such"
        " effect; the image scenarios carry the rendered corners' measured value.",
        unit="px",
        ge=0.0,
    )
    association_gate_px: float = setting(
        ASSOCIATION.gate_px,
        "Largest distance between a detection and a predicted landmark it is matched to.",
        unit="px",
        gt=0.0,
    )
    ransac_threshold_px: float = setting(
        PNP.ransac_threshold_px,
        "Reprojection error of a RANSAC inlier: 5 sigma of the 0.2 px keypoint noise. Wider, the"
        " broken lens's spurious features next to a lost landmark's prediction pass as inliers"
        " and bias the pose by metres.",
        unit="px",
        gt=0.0,
    )
    ransac_iterations: int = setting(
        PNP.ransac_iterations,
        "RANSAC iterations.",
        ge=1,
        le=10000,
        limit="a frame without a consensus runs them all, about 25 us each with 200"
        " correspondences on one core (0.25 s at the bound).",
    )
    min_inliers: int = setting(PNP.min_inliers, "Fewest inliers of an accepted PnP pose.", ge=4)
    huber_scale_px: float = setting(
        PNP.huber_scale_px, "Scale of the Huber loss of the Ceres refinement.", unit="px", gt=0.0
    )
    ekf_position_noise: float = setting(
        float(EKF.process_noise_density[0]),
        "EKF process noise density of the position.",
        unit="m/sqrt(s)",
        gt=0.0,
    )
    ekf_velocity_noise: float = setting(
        float(EKF.process_noise_density[3]),
        "EKF process noise density of the velocity.",
        unit="m/s/sqrt(s)",
        gt=0.0,
    )
    ekf_attitude_noise: float = setting(
        float(EKF.process_noise_density[6]),
        "EKF process noise density of the attitude.",
        unit="rad/sqrt(s)",
        gt=0.0,
    )
    ekf_rate_noise: float = setting(
        float(EKF.process_noise_density[9]),
        "EKF process noise density of the body rate: the truth's, 1e-5 rad/s per 0.02 s step"
        " (noise.process_rate_rad_s), which makes the filter consistent (fault-free NEES of the"
        " rate block about 3 for its 3 dimensions; 5e-3 gave 0.5, and the counterfactual draws"
        " of a rate that wide blurred and moved more than the pipeline's).",
        unit="rad/s/sqrt(s)",
        gt=0.0,
    )
    initial_position_sigma_m: float = setting(
        1.0, "Standard deviation of the EKF's initial position error.", unit="m", ge=0.0
    )
    initial_attitude_sigma_deg: float = setting(
        0.05, "Standard deviation of the EKF's initial attitude error.", unit="deg", ge=0.0
    )
    read_noise_dn: float = setting(
        IMAGE_NOISE.read_noise_dn,
        "Image mode: sensor read noise added to each pixel.",
        unit="DN",
        ge=0.0,
    )


@config_section
class ReliabilityConfig:
    """The reliability tests s1..s6 (reliability.h) over a window of W = 2 frames."""

    scales: Vec6 = setting(
        floats(RELIABILITY.scales),
        "c1..c6 of the normalisation r1 = 1 - tanh(s1/c1), rj = tanh(sj/cj).",
        gt=0.0,
    )
    interframe_weights: tuple[float, float, float, float] = setting(
        floats(RELIABILITY.interframe_weights),
        "Weights of s6's tangent blocks [dp (1/m), dv (s/m), dtheta (1/rad), domega (s/rad)].",
        ge=0.0,
    )
    stationary_tolerance_px: float = setting(
        RELIABILITY.stationary_tolerance_px,
        "Largest displacement of a stationary pixel between two frames.",
        unit="px",
        gt=0.0,
    )


@config_section
class FdiConfig:
    """Fault detection and isolation: when it starts, the counterfactual model, the thresholds."""

    start_s: float = setting(
        1.0, "Diagnosis starts at this time, as in the paper.", unit="s", ge=0.0
    )
    samples: int = setting(
        COUNTERFACTUAL.samples,
        "Counterfactual draws N per hypothesis and FDI step (the paper's 30).",
        ge=2,
        le=1000,
        limit="an FDI step costs about 40 ms (gaussian) or 120 ms (kde, quadratic in N) at 1000"
        " draws on one core, against about 4 ms at 30 (docs/counterfactual.md, Cost).",
    )
    density: Literal["gaussian", "kde"] = setting(
        enum_name(DIAGNOSER.density),
        "Density model of r under each hypothesis: per-test Gaussians, or a kernel density"
        " (Scott's bandwidth) whose kernels carry the tests' noise.",
        choices=("gaussian", "kde"),
    )
    tau: float = setting(
        DIAGNOSER.tau,
        "Likelihood-ratio threshold: a fault is declared when max_j p(r|δ_j)/p(r|δ_0) > tau,"
        " the ratio accumulated over the frames since its likeliest onset when `cumulative`.",
        gt=1.0,
    )
    cumulative: bool = setting(
        DIAGNOSER.cumulative,
        "Page's CUSUM on each hypothesis' log likelihood ratio, S_j = max(0, S_j + λ_j), is"
        " tested against tau, so that a fault that favours its hypothesis by a few nats in"
        " every frame is declared; false: the paper's test of one frame's ratio.",
    )
    count_likelihood: bool = setting(
        DIAGNOSER.count_likelihood,
        "Weigh the feature count r1 by each counterfactual draw's count with its blur losses"
        " left random (a Poisson-binomial per draw, smoothed over the draws), so that a healthy"
        " frame that loses a few features to the blur is scored by the chance of that loss;"
        " false: r1 by its Student t like every other test. The Gaussian density only.",
    )
    severity_posterior: bool = setting(
        DIAGNOSER.severity_posterior,
        "While the evidence since its likeliest onset favours a fault, its hypothesis learns the"
        " fault's severity from those frames (a posterior over the severity prior, which a"
        " fault's severity does not leave from frame to frame) and its counterfactual draws"
        " take their severities from it; false: every step's draws take the prior's.",
    )
    test_noise: Vec6 = setting(
        floats(DIAGNOSER.test_noise),
        "Standard deviation of each test's noise eps_r that the counterfactual model leaves out,"
        " added to every hypothesis' density: `cffdi calibrate` measures it on fault-free"
        " flights (its 'unmodelled noise' line). The default is the geometric mode's; an image"
        " scenario sets its own.",
        gt=0.0,
    )
    severity_prior: tuple[float, float] = setting(
        (COUNTERFACTUAL.severity_low, COUNTERFACTUAL.severity_high),
        "The diagnoser's prior on a fault's severity: each counterfactual draw takes a severity"
        " uniform between these ends (stratified over the draws); the diagnoser never reads"
        " fault.severity. The default spans the mild to the severe end.",
        ge=0.0,
        le=1.0,
    )
    weight_floor: float = setting(
        DIAGNOSER.weight_floor,
        "Smallest hypothesis weight, so a belief can recover.",
        gt=0.0,
        lt=0.25,
    )
    outlier_weight: float = setting(
        DIAGNOSER.outlier_weight,
        "Weight of the uniform component over [0, 1]^6 mixed into every hypothesis' density of"
        " r: a frame that no hypothesis explains (the one after a filter restart, whose belief"
        " is too wide for any model) then moves the weights by little instead of by the tails"
        " of 30 draws.",
        gt=0.0,
        lt=1.0,
    )
    admissible_torque_nm: float = setting(
        0.0,
        "Magnitude u of the admissible torques of the effect distribution the EI is measured"
        " against (the paper's Remark 1): the fault-free predictions at 0 and at ±u about the"
        " camera's x and z axes, the axes its active FDI perturbs, mixed with equal weights; 0"
        " takes the fault-free prediction at the applied torque alone.",
        unit="N m",
        ge=0.0,
    )


@config_section
class MismatchConfig:
    """How the truth's fault differs from the diagnoser's hypotheses (faults.h's FaultVariant):
    the world a diagnoser is tested against need not be its own model. The defaults are no
    difference."""

    spin_axis_tilt_deg: float = setting(
        math.degrees(VARIANT.spin_axis_tilt_rad),
        "dynamic_scene: the spin axis is tilted by this angle from the optical axis, towards a"
        " random azimuth (the hypotheses spin about the optical axis).",
        unit="deg",
        ge=0.0,
        le=90.0,
    )
    stuck_jitter_px: float = setting(
        VARIANT.stuck_jitter_px,
        "sensor_damage: each stuck pixel is detected N(0, jitter^2) per axis off its place, each"
        " frame (the hypotheses' stuck pixels do not move).",
        unit="px",
        ge=0.0,
        le=5.0,
    )
    stuck_cluster_px: float = setting(
        VARIANT.stuck_cluster_px,
        "sensor_damage: the stuck pixels lie within this radius of one point of the broken"
        " region instead of spreading over it; 0 spreads them (the hypotheses' model).",
        unit="px",
        ge=0.0,
    )
    window_shape: Literal["both", "dark", "bright"] = setting(
        enum_name(VARIANT.window_shape),
        "visually_deprived: which ends of the brightness window move: both (the hypotheses'"
        " model), only the dark end (a dim scene) or only the bright end (glare).",
        choices=("both", "dark", "bright"),
    )


__all__ = [
    "FAULT_NAMES",
    "FaultConfig",
    "FdiConfig",
    "MismatchConfig",
    "PerceptionConfig",
    "ReliabilityConfig",
]
