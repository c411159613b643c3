#include "cffdi/detection.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>

#include "cffdi/error.h"

namespace cffdi {

namespace {

void check_geometry_inputs(const LandmarkMap& map, const State& x,
                           const Eigen::Vector3d& sun_direction,
                           const GeometricDetectionConfig& config,
                           const MeshVisibility& visibility) {
  CFFDI_CHECK(x.allFinite(), "state x contains NaN or infinity");
  CFFDI_CHECK(sun_direction.allFinite() && sun_direction.norm() > 0.0,
              "sun_direction must be finite and non-zero");
  config.validate();
  const auto n = static_cast<std::size_t>(map.size());
  CFFDI_CHECK(visibility.occluded.empty() || visibility.occluded.size() == n,
              "visibility.occluded has " << visibility.occluded.size()
                                         << " entries, the map has " << n << " landmarks");
  CFFDI_CHECK(visibility.shadowed.empty() || visibility.shadowed.size() == n,
              "visibility.shadowed has " << visibility.shadowed.size()
                                         << " entries, the map has " << n << " landmarks");
}

void check_fault_inputs(const GeometricDetectionConfig& config, const FaultScenario& fault) {
  config.validate();
  fault.validate();
}
// The fault-dependent, noise-free selection of a projected landmark: the illumination window
// of C(e) and the broken lens region. Shared by detectable_landmarks and detect_projected, so
// the two cannot disagree.
inline bool selected(const FaultScenario& fault, bool lens, double brightness,
                     const Eigen::Vector2d& pixel) {
  if (brightness < fault.window.low || brightness > fault.window.high) return false;
  return !(lens && fault.in_lens(pixel));
}

bool has_lens(const FaultScenario& fault) {
  return fault.kind == FaultKind::SensorDamage && fault.lens_radius_px > 0.0;
}

// The blur's survival odds of `out`'s landmarks at out.state.
void fill_blur_survival(const PinholeCamera& camera, const GeometricDetectionConfig& config,
                        const Eigen::Matrix3d& dcm, ProjectedLandmarks& out) {
  const auto n = static_cast<Eigen::Index>(out.ids.size());
  // Whatever moves the camera blurs the image: the streak follows from the state's motion under
  // every fault, the healthy camera included (its slow nadir-pointing motion streaks by a
  // thousandth of a pixel, a slew by pixels).
  if (!(camera.exposure_s() > 0.0)) {
    out.blur_survival.head(n).setOnes();
    return;
  }
  const Eigen::Vector3d velocity_camera = dcm * out.state.segment<3>(kVelocity);
  const Eigen::Vector3d rate = out.state.segment<3>(kRate);
  const double inv_blur_scale = 1.0 / config.blur_scale_px;
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Vector3d p_camera = out.camera_points.row(k).transpose();
    const Eigen::Vector3d v_app = -velocity_camera - rate.cross(p_camera);
    out.blur_survival[k] = std::exp(-camera.blur_streak(p_camera, v_app) * inv_blur_scale);
  }
}

void project_unchecked(const LandmarkMap& map, const PinholeCamera& camera, const State& x,
                       const Eigen::Vector3d& sun_direction,
                       const GeometricDetectionConfig& config, ProjectedLandmarks& out,
                       const MeshVisibility& visibility) {
  const Eigen::Matrix3d dcm = quat_to_dcm(quat_normalize(x.segment<4>(kAttitude)));
  const Eigen::Vector3d position = x.segment<3>(kPosition);
  const Eigen::Vector3d sun_unit = sun_direction.normalized();
  const double cos_max = std::cos(config.max_view_angle_rad);
  const double brightness_scale = config.gain / 255.0;
  const bool use_occlusion = !visibility.occluded.empty();
  const bool use_shadow = !visibility.shadowed.empty();
  const Eigen::Index n = map.size();
  out.state = x;
  out.ids.clear();
  if (out.camera_points.rows() < n) {
    out.camera_points.resize(n, 3);
    out.pixels.resize(n, 2);
    out.brightness.resize(n);
    out.blur_survival.resize(n);
  }
  Eigen::Index count = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    if ((use_occlusion && visibility.occluded[iu]) || (use_shadow && visibility.shadowed[iu])) {
      continue;
    }
    const Eigen::Vector3d normal = map.normals.row(i).transpose();
    const Eigen::Vector3d d = map.points.row(i).transpose() - position;
    if (!faces_camera(normal, d, cos_max)) continue;
    const Eigen::Vector3d p_camera = dcm * d;
    if (p_camera.z() <= 0.0) continue;
    const Eigen::Vector2d pixel = camera.project(p_camera);
    if (!camera.in_image(pixel)) continue;
    out.ids.push_back(static_cast<int>(i));
    out.camera_points.row(count) = p_camera.transpose();
    out.pixels.row(count) = pixel.transpose();
    out.brightness[count] = brightness_scale * map.albedo[i] * std::max(0.0, normal.dot(sun_unit));
    ++count;
  }
  fill_blur_survival(camera, config, dcm, out);
}

}  // namespace

void project_landmarks(const LandmarkMap& map, const PinholeCamera& camera, const State& x,
                       const Eigen::Vector3d& sun_direction,
                       const GeometricDetectionConfig& config, ProjectedLandmarks& out,
                       const MeshVisibility& visibility) {
  check_geometry_inputs(map, x, sun_direction, config, visibility);
  project_unchecked(map, camera, x, sun_direction, config, out, visibility);
}

void set_projected_rate(ProjectedLandmarks& projected, const State& x,
                        const PinholeCamera& camera, const GeometricDetectionConfig& config) {
  CFFDI_CHECK(x.allFinite(), "state x contains NaN or infinity");
  CFFDI_CHECK(x.head<kRate>() == projected.state.head<kRate>(),
              "set_projected_rate: x differs from the projected state beyond the body rate");
  config.validate();
  projected.state = x;
  fill_blur_survival(camera, config, quat_to_dcm(quat_normalize(x.segment<4>(kAttitude))),
                     projected);
}

std::vector<int> detectable_landmarks(const LandmarkMap& map, const PinholeCamera& camera,
                                      const State& x, const Eigen::Vector3d& sun_direction,
                                      const GeometricDetectionConfig& config,
                                      const FaultScenario& fault,
                                      const MeshVisibility& visibility) {
  check_geometry_inputs(map, x, sun_direction, config, visibility);
  check_fault_inputs(config, fault);
  ProjectedLandmarks projected;
  project_unchecked(map, camera, x, sun_direction, config, projected, visibility);
  const bool lens = has_lens(fault);
  std::vector<int> out;
  out.reserve(projected.ids.size());
  for (std::size_t k = 0; k < projected.ids.size(); ++k) {
    const auto row = static_cast<Eigen::Index>(k);
    if (selected(fault, lens, projected.brightness[row], projected.pixels.row(row).transpose())) {
      out.push_back(projected.ids[k]);
    }
  }
  return out;
}

Detections detect_projected(const ProjectedLandmarks& projected, const PinholeCamera& camera,
                            const GeometricDetectionConfig& config, const FaultScenario& fault,
                            std::mt19937_64& rng, BlurExposed* exposed) {
  check_fault_inputs(config, fault);
  if (exposed != nullptr) {
    exposed->ids.clear();
    exposed->loss_probability.clear();
  }
  const bool damage = fault.kind == FaultKind::SensorDamage;
  const bool lens = has_lens(fault);

  // Drawn first so that the output is allocated once at its largest size.
  int n_spurious = 0;
  if (lens && fault.spurious_rate > 0.0) {
    n_spurious = std::poisson_distribution<int>(fault.spurious_rate)(rng);
  }
  const Eigen::Index n_stuck = damage ? fault.stuck_pixels.rows() : 0;
  const auto n_projected = static_cast<Eigen::Index>(projected.ids.size());
  const Eigen::Index capacity = n_projected + n_spurious + n_stuck;

  Detections out;
  out.pixels.resize(capacity, 2);
  out.truth_landmark.reserve(static_cast<std::size_t>(capacity));
  Eigen::Index count = 0;
  const auto push = [&out, &count](const Eigen::Vector2d& pixel, int id) {
    out.pixels.row(count++) = pixel.transpose();
    out.truth_landmark.push_back(id);
  };

  // The pixel noise is the bulk of the draws (two per feature) and the counterfactual sampler
  // makes thousands per FDI step: OpenCV's ziggurat normals, seeded from the caller's
  // generator, cost a fraction of std::normal_distribution's polar method.
  const double sigma = config.localisation_noise_px(fault.window.low, fault.window.high);
  cv::RNG noise(rng());
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const bool blur = camera.exposure_s() > 0.0;
  for (Eigen::Index k = 0; k < n_projected; ++k) {
    const Eigen::Vector2d pixel = projected.pixels.row(k).transpose();
    if (!selected(fault, lens, projected.brightness[k], pixel)) continue;
    if (exposed != nullptr) {
      exposed->ids.push_back(projected.ids[static_cast<std::size_t>(k)]);
      exposed->loss_probability.push_back(blur ? 1.0 - projected.blur_survival[k] : 0.0);
    }
    // Lost with probability 1 - exp(-streak / scale), i.e. kept when u < exp(...).
    if (blur && unit(rng) >= projected.blur_survival[k]) continue;
    Eigen::Vector2d noisy = pixel;
    if (sigma > 0.0) {
      noisy.x() += noise.gaussian(sigma);
      noisy.y() += noise.gaussian(sigma);
    }
    push(noisy, projected.ids[static_cast<std::size_t>(k)]);
  }

  std::uniform_real_distribution<double> symmetric(-1.0, 1.0);
  for (int k = 0; k < n_spurious; ++k) {
    // Uniform in the disc by rejection from its square (accepted with probability π/4):
    // cheaper than the polar form's square root, sine and cosine.
    Eigen::Vector2d offset;
    do {
      offset = {symmetric(rng), symmetric(rng)};
    } while (offset.squaredNorm() > 1.0);
    const Eigen::Vector2d p = fault.lens_centre_px + fault.lens_radius_px * offset;
    // A hand-made disc may overhang the image; a detector never reports beyond it.
    if (camera.in_image(p)) push(p, -1);
  }
  for (Eigen::Index k = 0; k < n_stuck; ++k) {
    Eigen::Vector2d p = fault.stuck_pixels.row(k).transpose();
    if (fault.stuck_jitter_px > 0.0) {
      p.x() += noise.gaussian(fault.stuck_jitter_px);
      p.y() += noise.gaussian(fault.stuck_jitter_px);
    }
    push(p, -1);
  }

  if (count < capacity) out.pixels.conservativeResize(count, 2);
  return out;
}

Detections detect_geometric(const LandmarkMap& map, const PinholeCamera& camera, const State& x,
                            const Eigen::Vector3d& sun_direction,
                            const GeometricDetectionConfig& config, const FaultScenario& fault,
                            std::mt19937_64& rng, const MeshVisibility& visibility) {
  check_geometry_inputs(map, x, sun_direction, config, visibility);
  check_fault_inputs(config, fault);
  ProjectedLandmarks projected;
  project_unchecked(map, camera, x, sun_direction, config, projected, visibility);
  return detect_projected(projected, camera, config, fault, rng);
}

}  // namespace cffdi
