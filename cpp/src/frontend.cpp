#include "cffdi/frontend.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "cffdi/error.h"

namespace cffdi {

LandmarkMap::LandmarkMap(Eigen::Matrix<double, Eigen::Dynamic, 3> points_in,
                         Eigen::Matrix<double, Eigen::Dynamic, 3> normals_in,
                         Eigen::VectorXd albedo_in)
    : points(std::move(points_in)), normals(std::move(normals_in)), albedo(std::move(albedo_in)) {
  CFFDI_CHECK(normals.rows() == points.rows() && albedo.size() == points.rows(),
              "landmark map: points, normals and albedo must have the same number of rows, got "
                  << points.rows() << ", " << normals.rows() << " and " << albedo.size());
  CFFDI_CHECK(points.allFinite(), "landmark map: points contain NaN or infinity");
  CFFDI_CHECK(normals.allFinite(), "landmark map: normals contain NaN or infinity");
  CFFDI_CHECK(albedo.allFinite(), "landmark map: albedo contains NaN or infinity");
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const double norm = normals.row(i).norm();
    CFFDI_CHECK(std::abs(norm - 1.0) <= 1e-6,
                "landmark map: normal " << i << " must be a unit vector (within 1e-6), its norm is "
                                        << norm);
    // Stored unit to round-off, so that the facing and brightness tests need no division. A
    // normal within a few ulp of unit is kept as it is: dividing it again would move it by an
    // ulp, and a map rebuilt from a map's arrays (its pickle) would not equal the map.
    if (std::abs(norm - 1.0) > 8.0 * std::numeric_limits<double>::epsilon()) normals.row(i) /= norm;
    CFFDI_CHECK(albedo[i] > 0.0 && albedo[i] <= 1.0,
                "landmark map: albedo " << i << " must lie in (0, 1], got " << albedo[i]);
  }
}

void GeometricDetectionConfig::validate() const {
  CFFDI_CHECK(std::isfinite(pixel_noise_px) && pixel_noise_px >= 0.0,
              "pixel_noise_px must be finite and >= 0, got " << pixel_noise_px);
  CFFDI_CHECK(std::isfinite(max_view_angle_rad) && max_view_angle_rad > 0.0 &&
                  max_view_angle_rad <= M_PI,
              "max_view_angle_rad must lie in (0, pi], got " << max_view_angle_rad);
  CFFDI_CHECK(std::isfinite(gain) && gain > 0.0, "gain must be positive and finite, got " << gain);
  CFFDI_CHECK(std::isfinite(blur_scale_px) && blur_scale_px > 0.0,
              "blur_scale_px must be positive and finite, got " << blur_scale_px);
}

void check_landmark_ids(const std::vector<int>& ids, Eigen::Index rows, const char* name) {
  CFFDI_CHECK(ids.size() == static_cast<std::size_t>(rows),
              name << ": expected one id per pixel row (" << rows << "), got " << ids.size());
  for (const int id : ids) {
    CFFDI_CHECK(id >= -1, name << ": ids must be >= -1 (-1: no landmark), got " << id);
  }
}

void Detections::validate() const {
  CFFDI_CHECK(pixels.allFinite(), "pixels contain NaN or infinity");
  check_landmark_ids(truth_landmark, pixels.rows(), "truth_landmark");
}

void AssociationConfig::validate() const {
  CFFDI_CHECK(std::isfinite(gate_px) && gate_px > 0.0,
              "gate_px must be positive and finite, got " << gate_px);
}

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

// True when the landmark faces the camera; `d` = q_i - p, the ray from the camera.
// n · (p - q) / |p - q| > cos(max) is written without the division.
inline bool facing(const Eigen::Vector3d& normal, const Eigen::Vector3d& d, double cos_max) {
  const double dist = d.norm();
  return dist > 0.0 && -normal.dot(d) > cos_max * dist;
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
  out.hidden_ids.clear();
  if (out.camera_points.rows() < n) {
    out.camera_points.resize(n, 3);
    out.pixels.resize(n, 2);
    out.brightness.resize(n);
    out.hidden_pixels.resize(n, 2);
  }
  Eigen::Index count = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    const bool hidden = (use_occlusion && visibility.occluded[iu]) ||
                        (use_shadow && visibility.shadowed[iu]);
    const Eigen::Vector3d normal = map.normals.row(i).transpose();
    const Eigen::Vector3d d = map.points.row(i).transpose() - position;
    if (!facing(normal, d, cos_max)) continue;
    const Eigen::Vector3d p_camera = dcm * d;
    if (p_camera.z() <= 0.0) continue;
    const Eigen::Vector2d pixel = camera.project(p_camera);
    if (!camera.in_image(pixel)) continue;
    if (hidden) {
      out.hidden_pixels.row(static_cast<Eigen::Index>(out.hidden_ids.size())) = pixel.transpose();
      out.hidden_ids.push_back(static_cast<int>(i));
      continue;
    }
    out.ids.push_back(static_cast<int>(i));
    out.camera_points.row(count) = p_camera.transpose();
    out.pixels.row(count) = pixel.transpose();
    out.brightness[count] = brightness_scale * map.albedo[i] * std::max(0.0, normal.dot(sun_unit));
    ++count;
  }
}

}  // namespace

void project_landmarks(const LandmarkMap& map, const PinholeCamera& camera, const State& x,
                       const Eigen::Vector3d& sun_direction,
                       const GeometricDetectionConfig& config, ProjectedLandmarks& out,
                       const MeshVisibility& visibility) {
  check_geometry_inputs(map, x, sun_direction, config, visibility);
  project_unchecked(map, camera, x, sun_direction, config, out, visibility);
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
                            std::mt19937_64& rng) {
  check_fault_inputs(config, fault);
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
  const double sigma = config.pixel_noise_px;
  cv::RNG noise(rng());
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double inv_blur_scale = 1.0 / config.blur_scale_px;
  // Whatever moves the camera blurs the image: the streak follows from the state's motion under
  // every fault, the healthy camera included (its slow nadir-pointing motion streaks by a
  // thousandth of a pixel, a slew by pixels).
  const State& x = projected.state;
  const Eigen::Vector3d velocity_camera =
      quat_to_dcm(quat_normalize(x.segment<4>(kAttitude))) * x.segment<3>(kVelocity);
  const Eigen::Vector3d rate = x.segment<3>(kRate);
  const bool blur = camera.exposure_s() > 0.0;
  for (Eigen::Index k = 0; k < n_projected; ++k) {
    const Eigen::Vector2d pixel = projected.pixels.row(k).transpose();
    if (!selected(fault, lens, projected.brightness[k], pixel)) continue;
    if (blur) {
      const Eigen::Vector3d p_camera = projected.camera_points.row(k).transpose();
      const Eigen::Vector3d v_app = -velocity_camera - rate.cross(p_camera);
      const double streak = camera.blur_streak(p_camera, v_app);
      // Lost with probability 1 - exp(-streak / scale), i.e. kept when u < exp(...).
      if (unit(rng) >= std::exp(-streak * inv_blur_scale)) continue;
    }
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

namespace {

struct Point2 {
  double u, v;
  int id;  // landmark index (predictions) or detection index (detections)
};

bool by_u(const Point2& a, const Point2& b) { return a.u < b.u || (a.u == b.u && a.id < b.id); }

// For each point of `from`, the position in `to` (sorted by u) of its nearest neighbour within
// the gate, or -1. Sweeps the band |u_to - u_from| <= gate found by binary search, so the cost is
// O(|from| log |to|) plus the points in the bands: a handful when features are spread over the
// image.
void nearest_within(const std::vector<Point2>& from, const std::vector<Point2>& to, double gate,
                    std::vector<int>& best) {
  const double gate2 = gate * gate;
  best.assign(from.size(), -1);
  for (std::size_t a = 0; a < from.size(); ++a) {
    const Point2& p = from[a];
    auto it = std::lower_bound(to.begin(), to.end(), p.u - gate,
                               [](const Point2& q, double u) { return q.u < u; });
    double best_d2 = std::numeric_limits<double>::infinity();
    for (; it != to.end() && it->u <= p.u + gate; ++it) {
      const double du = it->u - p.u;
      const double dv = it->v - p.v;
      const double d2 = du * du + dv * dv;
      // Strict: of equidistant candidates the first in sweep order (lower id) wins.
      if (d2 <= gate2 && d2 < best_d2) {
        best_d2 = d2;
        best[a] = static_cast<int>(it - to.begin());
      }
    }
  }
}

}  // namespace

std::vector<int> associate(const Eigen::Matrix<double, Eigen::Dynamic, 2>& pixels,
                           const LandmarkMap& map, const PinholeCamera& camera,
                           const State& predicted, const GeometricDetectionConfig& detection,
                           const AssociationConfig& config) {
  config.validate();
  CFFDI_CHECK(predicted.allFinite(), "predicted state contains NaN or infinity");
  detection.validate();
  const Eigen::Matrix3d dcm = quat_to_dcm(quat_normalize(predicted.segment<4>(kAttitude)));
  const Eigen::Vector3d position = predicted.segment<3>(kPosition);
  const double cos_max = std::cos(detection.max_view_angle_rad);

  std::vector<Point2> predictions;
  predictions.reserve(static_cast<std::size_t>(map.size()));
  for (Eigen::Index i = 0; i < map.size(); ++i) {
    const Eigen::Vector3d d = map.points.row(i).transpose() - position;
    if (!facing(map.normals.row(i).transpose(), d, cos_max)) continue;
    const Eigen::Vector3d p_camera = dcm * d;
    if (!camera.in_fov(p_camera)) continue;
    const Eigen::Vector2d px = camera.project(p_camera);
    predictions.push_back({px.x(), px.y(), static_cast<int>(i)});
  }
  std::vector<Point2> detections;
  detections.reserve(static_cast<std::size_t>(pixels.rows()));
  for (Eigen::Index j = 0; j < pixels.rows(); ++j) {
    // A non-finite detection matches nothing (it would poison the sort order).
    if (std::isfinite(pixels(j, 0)) && std::isfinite(pixels(j, 1))) {
      detections.push_back({pixels(j, 0), pixels(j, 1), static_cast<int>(j)});
    }
  }
  std::sort(predictions.begin(), predictions.end(), by_u);
  std::sort(detections.begin(), detections.end(), by_u);

  std::vector<int> det_best;   // per sorted detection: position in predictions
  std::vector<int> pred_best;  // per sorted prediction: position in detections
  nearest_within(detections, predictions, config.gate_px, det_best);
  nearest_within(predictions, detections, config.gate_px, pred_best);

  std::vector<int> out(static_cast<std::size_t>(pixels.rows()), -1);
  for (std::size_t a = 0; a < detections.size(); ++a) {
    const int k = det_best[a];
    if (k >= 0 && pred_best[static_cast<std::size_t>(k)] == static_cast<int>(a)) {
      out[static_cast<std::size_t>(detections[a].id)] = predictions[static_cast<std::size_t>(k)].id;
    }
  }
  return out;
}

}  // namespace cffdi
