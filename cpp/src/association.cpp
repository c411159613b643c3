#include "cffdi/association.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cffdi/error.h"

namespace cffdi {

void AssociationConfig::validate() const {
  CFFDI_CHECK(std::isfinite(gate_px) && gate_px > 0.0,
              "gate_px must be positive and finite, got " << gate_px);
  CFFDI_CHECK(std::isfinite(max_view_angle_rad) && max_view_angle_rad > 0.0 &&
                  max_view_angle_rad <= M_PI,
              "max_view_angle_rad must lie in (0, pi], got " << max_view_angle_rad);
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
                           const State& predicted, const AssociationConfig& config) {
  config.validate();
  CFFDI_CHECK(predicted.allFinite(), "predicted state contains NaN or infinity");
  const Eigen::Matrix3d dcm = quat_to_dcm(quat_normalize(predicted.segment<4>(kAttitude)));
  const Eigen::Vector3d position = predicted.segment<3>(kPosition);
  const double cos_max = std::cos(config.max_view_angle_rad);

  std::vector<Point2> predictions;
  predictions.reserve(static_cast<std::size_t>(map.size()));
  for (Eigen::Index i = 0; i < map.size(); ++i) {
    const Eigen::Vector3d d = map.points.row(i).transpose() - position;
    if (!faces_camera(map.normals.row(i).transpose(), d, cos_max)) continue;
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
