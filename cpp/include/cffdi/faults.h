// Perception faults as interventions do(δ_j) on named nodes of the pipeline, and the
// randomised fault scenarios they draw (the paper's Sec. V-A and its Cases 1-3).
//
// A FaultScenario is one draw of a fault's random parameters. The truth simulation draws one
// per episode at onset; the counterfactual sampler draws N per hypothesis and FDI step, from the
// very same distributions (sample_fault_scenario), so the predicted and the observed reliability
// tests come from one model. Severity s in [0, 1] interpolates every distribution between its
// mild (s = kMildSeverity) and severe (s = 1) ends; s = 0 is no effect at all.
//
//   δ1 dynamic scene (node: the scene's relative motion). A disturbance about the optical axis
//      overpowers the reaction wheels and drives the body rate about +z_C to the spin rate ω_s
//      with time constant τ_s: τ_d = -u_z + J_zz (ω_s - ω_z) / τ_s.
//      ω_s ~ U(kSlowestSpinFraction, 1) · s · kSevereSpinRate, sign ±1 with equal odds.
//      Geometric mode: a feature whose blur streak over the exposure is streak = |H_blur v_app|
//      is lost with probability 1 - exp(-streak / blur_scale_px), so most features whose streak
//      exceeds the blur scale are lost (only under δ1 of positive severity).
//      Image mode: the exposure integrates the motion (sub-frame renders averaged).
//   δ2 sensor damage (node: the image formation). From onset a lens region, a disc of centre
//      c ~ U(image shrunk by the radius) and radius ρ ~ U(0.15, 0.3) · s · min(W, H), produces
//      random pixel values: true features inside are lost; each frame adds Poisson(λ) spurious
//      features at uniform random positions inside the disc, λ = s · kSevereSpuriousRate; and
//      n_stuck = round(s · kSevereStuckCount · U(0.5, 1)) stuck pixels, placed once per scenario
//      at pixel centres (whole u, v) inside the disc, are detected at exactly the same place
//      every frame.
//   δ3 visually deprived (node: the illumination selection C(e)). The window of detectable
//      brightness [b_lo, b_hi] narrows: b_lo = b_lo0 + s · U(0.25, 0.4),
//      b_hi = b_hi0 - s · U(0.25, 0.4) (never below b_lo + 0.05): features on saturated,
//      high-illumination ground and on dark, low-illumination ground are not detected.
//
// Every fault's image effects act through the physics, not the label: the blur of detection.h
// follows the streak the camera's motion makes, under δ0 as under δ1.
//
// Variants (FaultVariant): the truth's generator can be told to differ from the hypotheses' (the
// scenario's `mismatch` section), to test a diagnoser against a world that is not its own
// model. The default variant is the model above and draws exactly its numbers.
//   δ1 spin_axis_tilt_rad: the disturbance spins the body about an axis tilted by this angle
//      from +z_C, towards a uniformly drawn azimuth: τ_d = a (-(u · a) + J_aa (ω_s - ω · a) / τ_s)
//      with J_aa = a^T J a, which is the formula above for a = +z_C.
//   δ2 stuck_jitter_px: each stuck pixel is detected N(0, jitter²) per axis off its place, each
//      frame (a stuck pixel that a corner refiner localises with noise);
//      stuck_cluster_px: the stuck pixels lie within this radius of one uniform point of the
//      disc instead of spreading over it (0: spread, the model).
//   δ3 window_shape: Both (the model), Dark (only b_lo rises, by the sum of both draws: a dim,
//      under-exposed scene) or Bright (only b_hi falls, by the sum: glare).
#pragma once

#include <Eigen/Core>
#include <random>
#include <string>

#include "cffdi/camera.h"

namespace cffdi {

enum class FaultKind { None = 0, DynamicScene = 1, SensorDamage = 2, VisuallyDeprived = 3 };

inline constexpr int kFaultKindCount = 4;
inline constexpr double kMildSeverity = 0.35;
inline constexpr double kSevereSpinRate = 0.5;       // rad/s
inline constexpr double kSlowestSpinFraction = 0.25;  // ω_s ~ U(this, 1) · s · kSevereSpinRate
inline constexpr double kSpinTimeConstant = 0.3;     // s
inline constexpr double kSevereSpuriousRate = 25.0;  // features per frame
inline constexpr int kSevereStuckCount = 30;
// Upper bound of FaultScenario::spurious_rate. Each spurious feature is a Poisson draw's worth of
// work (a speckle in image mode, a detection the pipeline associates in geometric mode), so the
// cost of a frame grows linearly with the rate (1e9 took a minute a frame); 1e4, 400 times the
// severe rate, already covers a 128 x 128 px disc with speckles and keeps a frame in milliseconds.
inline constexpr double kMaxSpuriousRate = 1e4;

// "none", "dynamic_scene", "sensor_damage", "visually_deprived" (the names of summary.json).
std::string fault_name(FaultKind kind);
// Throws InvalidArgument for an unknown name.
FaultKind fault_from_name(const std::string& name);

// The illumination window of the healthy camera, in normalised brightness
// b = gain · albedo · max(0, n · s) / 255 (the renderer's pixel value over 255).
struct IlluminationWindow {
  double low = 0.08;
  double high = 0.97;

  // Throws InvalidArgument unless both ends are finite and low < high: an empty window detects
  // nothing, silently.
  void validate() const;
};

struct FaultScenario {
  FaultKind kind = FaultKind::None;
  double severity = 0.0;
  // δ1
  double spin_rate_rad_s = 0.0;
  Eigen::Vector3d spin_axis = Eigen::Vector3d::UnitZ();  // unit, body (= camera) frame
  // δ2
  Eigen::Vector2d lens_centre_px = Eigen::Vector2d::Zero();
  double lens_radius_px = 0.0;
  double spurious_rate = 0.0;
  Eigen::Matrix<double, Eigen::Dynamic, 2> stuck_pixels;
  double stuck_jitter_px = 0.0;
  // δ3
  IlluminationWindow window;

  // Throws InvalidArgument naming the field that is out of range: a FaultKind outside δ0..δ3, a
  // severity outside [0, 1], a spin axis that is not unit (1e-6), a lens region that is not
  // finite, a spurious rate outside [0, kMaxSpuriousRate], non-finite stuck pixels, a negative
  // jitter or an invalid window.
  void validate() const;

  bool in_lens(const Eigen::Vector2d& pixel) const {
    // A zero radius is "no lens region" (severity 0), not a single broken point.
    return lens_radius_px > 0.0 &&
           (pixel - lens_centre_px).squaredNorm() <= lens_radius_px * lens_radius_px;
  }
};

enum class WindowShape { Both = 0, Dark = 1, Bright = 2 };

// How the truth's fault generator differs from the hypotheses' (see above); the default is none.
struct FaultVariant {
  double spin_axis_tilt_rad = 0.0;  // in [0, pi/2]
  double stuck_jitter_px = 0.0;     // >= 0
  double stuck_cluster_px = 0.0;    // >= 0; 0 spreads the stuck pixels over the disc
  WindowShape window_shape = WindowShape::Both;

  // Throws InvalidArgument naming the field that is out of range.
  void validate() const;
};

// One draw of the kind's randomised scenario at the given severity (checked to lie in [0, 1]);
// `healthy` is the window that δ3 narrows. FaultKind::None gives the healthy scenario (severity
// 0, window `healthy`).
FaultScenario sample_fault_scenario(FaultKind kind, double severity, const PinholeCamera& camera,
                                    const IlluminationWindow& healthy, std::mt19937_64& rng,
                                    const FaultVariant& variant = {});

// The disturbance torque (body frame) of δ1 for the body rate ω and the wheels' torque u; zero
// unless the fault is δ1 of positive severity.
Eigen::Vector3d dynamic_scene_torque(const FaultScenario& fault, const Eigen::Vector3d& rate,
                                     const Eigen::Vector3d& wheel_torque,
                                     const Eigen::Matrix3d& inertia);

}  // namespace cffdi
