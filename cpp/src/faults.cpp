#include "cffdi/faults.h"

#include <algorithm>
#include <cmath>

#include "cffdi/error.h"

namespace cffdi {

std::string fault_name(FaultKind kind) {
  switch (kind) {
    case FaultKind::None:
      return "none";
    case FaultKind::DynamicScene:
      return "dynamic_scene";
    case FaultKind::SensorDamage:
      return "sensor_damage";
    case FaultKind::VisuallyDeprived:
      return "visually_deprived";
  }
  throw InvalidArgument("unknown FaultKind value " + std::to_string(static_cast<int>(kind)));
}

FaultKind fault_from_name(const std::string& name) {
  for (int k = 0; k < kFaultKindCount; ++k) {
    const auto kind = static_cast<FaultKind>(k);
    if (fault_name(kind) == name) return kind;
  }
  throw InvalidArgument("unknown fault name '" + name +
                        "', expected one of none, dynamic_scene, sensor_damage, "
                        "visually_deprived");
}

namespace {

double uniform(std::mt19937_64& rng, double low, double high) {
  return std::uniform_real_distribution<double>(low, high)(rng);
}

// A uniform point of the disc (uniform in area, hence the square root).
Eigen::Vector2d uniform_in_disc(const Eigen::Vector2d& centre, double radius,
                                std::mt19937_64& rng) {
  const double r = radius * std::sqrt(uniform(rng, 0.0, 1.0));
  const double phi = uniform(rng, 0.0, 2.0 * M_PI);
  return centre + r * Eigen::Vector2d(std::cos(phi), std::sin(phi));
}

void sample_dynamic_scene(FaultScenario& f, const FaultVariant& variant, std::mt19937_64& rng) {
  const double magnitude = uniform(rng, kSlowestSpinFraction, 1.0) * f.severity * kSevereSpinRate;
  const bool positive = std::bernoulli_distribution(0.5)(rng);
  f.spin_rate_rad_s = positive ? magnitude : -magnitude;
  if (variant.spin_axis_tilt_rad > 0.0) {
    const double azimuth = uniform(rng, 0.0, 2.0 * M_PI);
    const double tilt = variant.spin_axis_tilt_rad;
    f.spin_axis = Eigen::Vector3d(std::sin(tilt) * std::cos(azimuth),
                                  std::sin(tilt) * std::sin(azimuth), std::cos(tilt));
  }
}

void sample_sensor_damage(FaultScenario& f, const PinholeCamera& camera,
                          const FaultVariant& variant, std::mt19937_64& rng) {
  const double w = camera.width();
  const double h = camera.height();
  f.lens_radius_px = uniform(rng, 0.15, 0.3) * f.severity * std::min(w, h);
  // The image spans [-0.5, size - 0.5); shrinking it by the radius keeps the disc on it.
  const double rho = f.lens_radius_px;
  f.lens_centre_px = Eigen::Vector2d(uniform(rng, -0.5 + rho, w - 0.5 - rho),
                                     uniform(rng, -0.5 + rho, h - 0.5 - rho));
  f.spurious_rate = f.severity * kSevereSpuriousRate;
  const int n_stuck =
      static_cast<int>(std::lround(f.severity * kSevereStuckCount * uniform(rng, 0.5, 1.0)));
  f.stuck_pixels.resize(n_stuck, 2);
  f.stuck_jitter_px = variant.stuck_jitter_px;
  // Clustered stuck pixels lie in a small disc around one point of the lens region (kept on it).
  Eigen::Vector2d spread_centre = f.lens_centre_px;
  double spread = rho;
  if (variant.stuck_cluster_px > 0.0 && n_stuck > 0) {
    spread = std::min(variant.stuck_cluster_px, rho);
    spread_centre = uniform_in_disc(f.lens_centre_px, rho - spread, rng);
  }
  for (int i = 0; i < n_stuck; ++i) {
    // Stuck pixels are whole pixels (the image mode saturates pixel blocks there), so a draw is
    // rounded to a pixel centre and redrawn when rounding leaves the disc. Any disc of radius
    // >= sqrt(2)/2 holds a pixel centre, and a radius that small only occurs with n_stuck = 0
    // for the default constants; the bound on the attempts only guards hand-made cameras.
    Eigen::Vector2d p = f.lens_centre_px.array().round();
    for (int attempt = 0; attempt < 64; ++attempt) {
      const Eigen::Vector2d q = uniform_in_disc(spread_centre, spread, rng).array().round();
      if (f.in_lens(q) && camera.in_image(q)) {
        p = q;
        break;
      }
    }
    f.stuck_pixels.row(i) = p.transpose();
  }
}

void sample_visually_deprived(FaultScenario& f, const IlluminationWindow& healthy,
                              const FaultVariant& variant, std::mt19937_64& rng) {
  const double s = f.severity;
  const double rise = s * uniform(rng, 0.25, 0.4);
  const double fall = s * uniform(rng, 0.25, 0.4);
  double low = healthy.low + rise;
  double high = healthy.high - fall;
  if (variant.window_shape == WindowShape::Dark) {
    low = healthy.low + rise + fall;
    high = healthy.high;
  } else if (variant.window_shape == WindowShape::Bright) {
    low = healthy.low;
    high = healthy.high - rise - fall;
  }
  // At s = 0 the healthy window is kept as it is, even one narrower than 0.05.
  if (s > 0.0) high = std::max(high, low + 0.05);
  f.window.low = low;
  f.window.high = high;
}

}  // namespace

void IlluminationWindow::validate() const {
  CFFDI_CHECK(std::isfinite(low) && std::isfinite(high) && low < high,
              "the illumination window must be finite with low < high, got [" << low << ", "
                                                                              << high << "]");
}

void FaultScenario::validate() const {
  const int k = static_cast<int>(kind);
  CFFDI_CHECK(k >= 0 && k < kFaultKindCount, "kind: unknown FaultKind value " << k);
  CFFDI_CHECK(std::isfinite(severity) && severity >= 0.0 && severity <= 1.0,
              "severity must lie in [0, 1], got " << severity);
  CFFDI_CHECK(std::isfinite(spin_rate_rad_s), "spin_rate_rad_s must be finite, got "
                                                  << spin_rate_rad_s);
  CFFDI_CHECK(spin_axis.allFinite() && std::abs(spin_axis.norm() - 1.0) <= 1e-6,
              "spin_axis must be a unit vector (within 1e-6)");
  CFFDI_CHECK(lens_centre_px.allFinite(), "lens_centre_px must be finite");
  CFFDI_CHECK(std::isfinite(lens_radius_px) && lens_radius_px >= 0.0,
              "lens_radius_px must be finite and >= 0, got " << lens_radius_px);
  CFFDI_CHECK(std::isfinite(spurious_rate) && spurious_rate >= 0.0 &&
                  spurious_rate <= kMaxSpuriousRate,
              "spurious_rate must lie in [0, " << kMaxSpuriousRate << "] (a frame's cost grows "
                                               << "with it), got " << spurious_rate);
  CFFDI_CHECK(stuck_pixels.allFinite(), "stuck_pixels contain NaN or infinity");
  CFFDI_CHECK(std::isfinite(stuck_jitter_px) && stuck_jitter_px >= 0.0,
              "stuck_jitter_px must be finite and >= 0, got " << stuck_jitter_px);
  window.validate();
}

void FaultVariant::validate() const {
  CFFDI_CHECK(std::isfinite(spin_axis_tilt_rad) && spin_axis_tilt_rad >= 0.0 &&
                  spin_axis_tilt_rad <= 0.5 * M_PI,
              "spin_axis_tilt_rad must lie in [0, pi/2], got " << spin_axis_tilt_rad);
  CFFDI_CHECK(std::isfinite(stuck_jitter_px) && stuck_jitter_px >= 0.0,
              "stuck_jitter_px must be finite and >= 0, got " << stuck_jitter_px);
  CFFDI_CHECK(std::isfinite(stuck_cluster_px) && stuck_cluster_px >= 0.0,
              "stuck_cluster_px must be finite and >= 0, got " << stuck_cluster_px);
  const int shape = static_cast<int>(window_shape);
  CFFDI_CHECK(shape >= 0 && shape <= 2, "window_shape must be Both, Dark or Bright, got " << shape);
}

FaultScenario sample_fault_scenario(FaultKind kind, double severity, const PinholeCamera& camera,
                                    const IlluminationWindow& healthy, std::mt19937_64& rng,
                                    const FaultVariant& variant) {
  variant.validate();
  CFFDI_CHECK(std::isfinite(severity) && severity >= 0.0 && severity <= 1.0,
              "severity must lie in [0, 1], got " << severity);
  healthy.validate();
  FaultScenario f;
  f.kind = kind;
  f.window = healthy;
  f.stuck_pixels.resize(0, 2);
  switch (kind) {
    case FaultKind::None:
      // The healthy scenario has no severity to speak of; 0 keeps "no effect" unambiguous.
      f.severity = 0.0;
      break;
    case FaultKind::DynamicScene:
      f.severity = severity;
      sample_dynamic_scene(f, variant, rng);
      break;
    case FaultKind::SensorDamage:
      f.severity = severity;
      sample_sensor_damage(f, camera, variant, rng);
      break;
    case FaultKind::VisuallyDeprived:
      f.severity = severity;
      sample_visually_deprived(f, healthy, variant, rng);
      break;
    default:
      throw InvalidArgument("unknown FaultKind value " +
                            std::to_string(static_cast<int>(kind)));
  }
  return f;
}

Eigen::Vector3d dynamic_scene_torque(const FaultScenario& fault, const Eigen::Vector3d& rate,
                                     const Eigen::Vector3d& wheel_torque,
                                     const Eigen::Matrix3d& inertia) {
  Eigen::Vector3d tau = Eigen::Vector3d::Zero();
  // Severity 0 must be no effect at all: without this guard a zero spin rate would still
  // cancel the wheels about z and damp the body rate to zero.
  if (fault.kind != FaultKind::DynamicScene || fault.severity <= 0.0) return tau;
  const Eigen::Vector3d& a = fault.spin_axis;
  const double inertia_about_axis = a.dot(inertia * a);
  return a * (-wheel_torque.dot(a) +
              inertia_about_axis * (fault.spin_rate_rad_s - rate.dot(a)) / kSpinTimeConstant);
}

}  // namespace cffdi
