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
    // Stored exactly unit, so that the facing and brightness tests need no division.
    normals.row(i) /= norm;
    CFFDI_CHECK(albedo[i] > 0.0 && albedo[i] <= 1.0,
                "landmark map: albedo " << i << " must lie in (0, 1], got " << albedo[i]);
  }
}

namespace {

void check_detection_inputs(const LandmarkMap& map, const State& x,
                            const Eigen::Vector3d& sun_direction,
                            const GeometricDetectionConfig& config, const FaultScenario& fault,
                            const MeshVisibility& visibility) {
  CFFDI_CHECK(x.allFinite(), "state x contains NaN or infinity");
  CFFDI_CHECK(sun_direction.allFinite() && sun_direction.norm() > 0.0,
              "sun_direction must be finite and non-zero");
  CFFDI_CHECK(std::isfinite(config.pixel_noise_px) && config.pixel_noise_px >= 0.0,
              "pixel_noise_px must be finite and >= 0, got " << config.pixel_noise_px);
  CFFDI_CHECK(std::isfinite(config.max_view_angle_rad) && config.max_view_angle_rad > 0.0 &&
                  config.max_view_angle_rad <= M_PI,
              "max_view_angle_rad must lie in (0, pi], got " << config.max_view_angle_rad);
  CFFDI_CHECK(std::isfinite(config.gain) && config.gain > 0.0,
              "gain must be positive and finite, got " << config.gain);
  CFFDI_CHECK(std::isfinite(config.blur_scale_px) && config.blur_scale_px > 0.0,
              "blur_scale_px must be positive and finite, got " << config.blur_scale_px);
  CFFDI_CHECK(std::isfinite(fault.window.low) && std::isfinite(fault.window.high),
              "the fault's illumination window must be finite");
  CFFDI_CHECK(std::isfinite(fault.lens_radius_px) && fault.lens_radius_px >= 0.0 &&
                  fault.lens_centre_px.allFinite(),
              "the fault's lens region must be finite with a radius >= 0");
  CFFDI_CHECK(std::isfinite(fault.spurious_rate) && fault.spurious_rate >= 0.0,
              "the fault's spurious_rate must be finite and >= 0, got " << fault.spurious_rate);
  CFFDI_CHECK(fault.stuck_pixels.allFinite(), "the fault's stuck pixels contain NaN or infinity");
  const auto n = static_cast<std::size_t>(map.size());
  CFFDI_CHECK(visibility.occluded.empty() || visibility.occluded.size() == n,
              "visibility.occluded has " << visibility.occluded.size()
                                         << " entries, the map has " << n << " landmarks");
  CFFDI_CHECK(visibility.shadowed.empty() || visibility.shadowed.size() == n,
              "visibility.shadowed has " << visibility.shadowed.size()
                                         << " entries, the map has " << n << " landmarks");
}

// The pose quantities every landmark needs, computed once per call.
struct View {
  Eigen::Matrix3d dcm;       // T(q), asteroid to camera
  Eigen::Vector3d position;  // p, asteroid frame
  Eigen::Vector3d velocity_camera;  // T(q) v
  Eigen::Vector3d rate;             // ω, camera frame
};

View make_view(const State& x) {
  View view;
  view.dcm = quat_to_dcm(quat_normalize(x.segment<4>(kAttitude)));
  view.position = x.segment<3>(kPosition);
  view.velocity_camera = view.dcm * x.segment<3>(kVelocity);
  view.rate = x.segment<3>(kRate);
  return view;
}

// True when the landmark faces the camera at `view`; `d` = q_i - p, the ray from the camera.
// n · (p - q) / |p - q| > cos(max) is written without the division.
inline bool facing(const Eigen::Vector3d& normal, const Eigen::Vector3d& d, double cos_max) {
  const double dist = d.norm();
  return dist > 0.0 && -normal.dot(d) > cos_max * dist;
}

// Calls visit(i, p_camera, pixel) for every landmark of Q(x, e) before the random effects, in
// increasing i: the single pass over the map that both detectable_landmarks and
// detect_geometric are made of, so the two cannot disagree.
template <class Visit>
void for_each_detectable(const LandmarkMap& map, const PinholeCamera& camera, const View& view,
                         const Eigen::Vector3d& sun_unit, const GeometricDetectionConfig& config,
                         const FaultScenario& fault, const MeshVisibility& visibility,
                         Visit&& visit) {
  const double cos_max = std::cos(config.max_view_angle_rad);
  const double brightness_scale = config.gain / 255.0;
  const bool use_occlusion = !visibility.occluded.empty();
  const bool use_shadow = !visibility.shadowed.empty();
  const bool lens = fault.kind == FaultKind::SensorDamage && fault.lens_radius_px > 0.0;
  const double low = fault.window.low;
  const double high = fault.window.high;
  const Eigen::Index n = map.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    if (use_occlusion && visibility.occluded[iu]) continue;
    if (use_shadow && visibility.shadowed[iu]) continue;
    const Eigen::Vector3d normal = map.normals.row(i).transpose();
    const Eigen::Vector3d d = map.points.row(i).transpose() - view.position;
    if (!facing(normal, d, cos_max)) continue;
    const double b = brightness_scale * map.albedo[i] * std::max(0.0, normal.dot(sun_unit));
    if (b < low || b > high) continue;
    const Eigen::Vector3d p_camera = view.dcm * d;
    if (p_camera.z() <= 0.0) continue;
    const Eigen::Vector2d pixel = camera.project(p_camera);
    if (!camera.in_image(pixel)) continue;
    if (lens && fault.in_lens(pixel)) continue;
    visit(static_cast<int>(i), p_camera, pixel);
  }
}

}  // namespace

std::vector<int> detectable_landmarks(const LandmarkMap& map, const PinholeCamera& camera,
                                      const State& x, const Eigen::Vector3d& sun_direction,
                                      const GeometricDetectionConfig& config,
                                      const FaultScenario& fault,
                                      const MeshVisibility& visibility) {
  check_detection_inputs(map, x, sun_direction, config, fault, visibility);
  const View view = make_view(x);
  std::vector<int> out;
  out.reserve(static_cast<std::size_t>(map.size()));
  for_each_detectable(map, camera, view, sun_direction.normalized(), config, fault, visibility,
                      [&out](int i, const Eigen::Vector3d&, const Eigen::Vector2d&) {
                        out.push_back(i);
                      });
  return out;
}

Detections detect_geometric(const LandmarkMap& map, const PinholeCamera& camera, const State& x,
                            const Eigen::Vector3d& sun_direction,
                            const GeometricDetectionConfig& config, const FaultScenario& fault,
                            std::mt19937_64& rng, const MeshVisibility& visibility) {
  check_detection_inputs(map, x, sun_direction, config, fault, visibility);
  const View view = make_view(x);
  const bool blur = fault.kind == FaultKind::DynamicScene && fault.severity > 0.0;
  const bool damage = fault.kind == FaultKind::SensorDamage;
  const bool disc = damage && fault.lens_radius_px > 0.0;

  // Drawn first so that the output is allocated once at its largest size.
  int n_spurious = 0;
  if (disc && fault.spurious_rate > 0.0) {
    n_spurious = std::poisson_distribution<int>(fault.spurious_rate)(rng);
  }
  const Eigen::Index n_stuck = damage ? fault.stuck_pixels.rows() : 0;
  const Eigen::Index capacity = map.size() + n_spurious + n_stuck;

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
  cv::RNG noise(rng());
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double sigma = config.pixel_noise_px;
  const double inv_blur_scale = 1.0 / config.blur_scale_px;
  for_each_detectable(
      map, camera, view, sun_direction.normalized(), config, fault, visibility,
      [&](int i, const Eigen::Vector3d& p_camera, const Eigen::Vector2d& pixel) {
        if (blur) {
          const Eigen::Vector3d v_app = -view.velocity_camera - view.rate.cross(p_camera);
          const double streak = (camera.blur_matrix(p_camera) * v_app).norm();
          // Lost with probability 1 - exp(-streak / scale), i.e. kept when u < exp(...).
          if (unit(rng) >= std::exp(-streak * inv_blur_scale)) return;
        }
        Eigen::Vector2d noisy = pixel;
        if (sigma > 0.0) {
          noisy.x() += noise.gaussian(sigma);
          noisy.y() += noise.gaussian(sigma);
        }
        push(noisy, i);
      });

  for (int k = 0; k < n_spurious; ++k) {
    const double r = fault.lens_radius_px * std::sqrt(unit(rng));
    const double phi = 2.0 * M_PI * unit(rng);
    const Eigen::Vector2d p = fault.lens_centre_px + r * Eigen::Vector2d(std::cos(phi), std::sin(phi));
    // A hand-made disc may overhang the image; a detector never reports beyond it.
    if (camera.in_image(p)) push(p, -1);
  }
  for (Eigen::Index k = 0; k < n_stuck; ++k) push(fault.stuck_pixels.row(k).transpose(), -1);

  if (count < capacity) out.pixels = out.pixels.topRows(count).eval();
  return out;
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
  CFFDI_CHECK(std::isfinite(config.gate_px) && config.gate_px > 0.0,
              "gate_px must be positive and finite, got " << config.gate_px);
  CFFDI_CHECK(predicted.allFinite(), "predicted state contains NaN or infinity");
  CFFDI_CHECK(std::isfinite(detection.max_view_angle_rad) && detection.max_view_angle_rad > 0.0 &&
                  detection.max_view_angle_rad <= M_PI,
              "max_view_angle_rad must lie in (0, pi], got " << detection.max_view_angle_rad);
  const View view = make_view(predicted);
  const double cos_max = std::cos(detection.max_view_angle_rad);

  std::vector<Point2> predictions;
  predictions.reserve(static_cast<std::size_t>(map.size()));
  for (Eigen::Index i = 0; i < map.size(); ++i) {
    const Eigen::Vector3d d = map.points.row(i).transpose() - view.position;
    if (!facing(map.normals.row(i).transpose(), d, cos_max)) continue;
    const Eigen::Vector3d p_camera = view.dcm * d;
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
