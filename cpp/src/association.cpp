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

template <typename Point>
bool by_u(const Point& a, const Point& b) {
  return a.u < b.u || (a.u == b.u && a.id < b.id);
}

// The position in `to` (sorted by u) of p's nearest neighbour within the gate, or -1. Sweeps
// the band |u_to - u_p| <= gate found by binary search: a handful of points when features are
// spread over the image. Strict: of equidistant candidates the first in sweep order (lower id)
// wins.
template <typename Point>
int nearest_within(const Point& p, const std::vector<Point>& to, double gate) {
  const double gate2 = gate * gate;
  auto it = std::lower_bound(to.begin(), to.end(), p.u - gate,
                             [](const Point& q, double u) { return q.u < u; });
  double best_d2 = std::numeric_limits<double>::infinity();
  int best = -1;
  for (; it != to.end() && it->u <= p.u + gate; ++it) {
    const double du = it->u - p.u;
    const double dv = it->v - p.v;
    const double d2 = du * du + dv * dv;
    if (d2 <= gate2 && d2 < best_d2) {
      best_d2 = d2;
      best = static_cast<int>(it - to.begin());
    }
  }
  return best;
}

}  // namespace

PredictedLandmarks::PredictedLandmarks(const LandmarkMap& map, const PinholeCamera& camera,
                                       const State& predicted, const AssociationConfig& config) {
  config.validate();
  CFFDI_CHECK(predicted.allFinite(), "predicted state contains NaN or infinity");
  const Eigen::Matrix3d dcm = quat_to_dcm(quat_normalize(predicted.segment<4>(kAttitude)));
  const Eigen::Vector3d position = predicted.segment<3>(kPosition);
  const double cos_max = std::cos(config.max_view_angle_rad);
  for (Eigen::Index i = 0; i < map.size(); ++i) {
    const Eigen::Vector3d d = map.points.row(i).transpose() - position;
    if (!faces_camera(map.normals.row(i).transpose(), d, cos_max)) continue;
    const Eigen::Vector3d p_camera = dcm * d;
    if (!camera.in_fov(p_camera)) continue;
    const Eigen::Vector2d px = camera.project(p_camera);
    by_u_.push_back({px.x(), px.y(), static_cast<int>(i)});
  }
  std::sort(by_u_.begin(), by_u_.end(), by_u<Point>);
  // Spacings beyond a few gates never decide associate_own's proof: the offsets it accepts are
  // within one gate.
  const double cap = 4.0 * config.gate_px;
  pixel_by_id_.assign(static_cast<std::size_t>(map.size()),
                      Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN()));
  spacing_by_id_.assign(static_cast<std::size_t>(map.size()), 0.0);
  for (std::size_t k = 0; k < by_u_.size(); ++k) {
    const Point& p = by_u_[k];
    double nearest2 = cap * cap;
    auto it = std::lower_bound(by_u_.begin(), by_u_.end(), p.u - cap,
                               [](const Point& q, double u) { return q.u < u; });
    for (; it != by_u_.end() && it->u <= p.u + cap; ++it) {
      if (it - by_u_.begin() == static_cast<std::ptrdiff_t>(k)) continue;
      const double du = it->u - p.u;
      const double dv = it->v - p.v;
      nearest2 = std::min(nearest2, du * du + dv * dv);
    }
    const auto id = static_cast<std::size_t>(p.id);
    pixel_by_id_[id] = Eigen::Vector2d(p.u, p.v);
    spacing_by_id_[id] = std::sqrt(nearest2);
  }
}

bool PredictedLandmarks::associate_own(const Eigen::Matrix<double, Eigen::Dynamic, 2>& pixels,
                                       const std::vector<int>& own, double gate_px,
                                       std::vector<int>& out) const {
  CFFDI_CHECK(static_cast<Eigen::Index>(own.size()) == pixels.rows(),
              "own has " << own.size() << " landmark ids for " << pixels.rows() << " detections");
  const auto offset = [&](std::size_t j) {
    return (pixels.row(static_cast<Eigen::Index>(j)).transpose() -
            pixel_by_id_[static_cast<std::size_t>(own[j])])
        .norm();
  };
  double largest = 0.0;
  int previous = -1;
  for (std::size_t j = 0; j < own.size(); ++j) {
    const int id = own[j];
    if (id == -1) {
      // A detection of no landmark with no prediction within the gate matches nothing, and no
      // prediction can prefer it: one within the gate of a prediction needs the search.
      const Eigen::Index row = static_cast<Eigen::Index>(j);
      const Point p{pixels(row, 0), pixels(row, 1), -1};
      if (!std::isfinite(p.u) || !std::isfinite(p.v) || nearest_within(p, by_u_, gate_px) >= 0) {
        return false;
      }
      continue;
    }
    if (id <= previous || id >= static_cast<int>(pixel_by_id_.size())) return false;
    previous = id;
    const double d = offset(j);
    // NaN (a landmark not predicted, a non-finite pixel) fails here too.
    if (!(d <= gate_px)) return false;
    largest = std::max(largest, d);
  }
  for (std::size_t j = 0; j < own.size(); ++j) {
    if (own[j] == -1) continue;
    if (!(offset(j) + largest < spacing_by_id_[static_cast<std::size_t>(own[j])])) return false;
  }
  out = own;
  return true;
}

void PredictedLandmarks::associate(const Eigen::Matrix<double, Eigen::Dynamic, 2>& pixels,
                                   double gate_px, std::vector<int>& out) const {
  CFFDI_CHECK(std::isfinite(gate_px) && gate_px > 0.0,
              "gate_px must be positive and finite, got " << gate_px);
  std::vector<Point> detections;
  detections.reserve(static_cast<std::size_t>(pixels.rows()));
  for (Eigen::Index j = 0; j < pixels.rows(); ++j) {
    // A non-finite detection matches nothing (it would poison the sort order).
    if (std::isfinite(pixels(j, 0)) && std::isfinite(pixels(j, 1))) {
      detections.push_back({pixels(j, 0), pixels(j, 1), static_cast<int>(j)});
    }
  }
  std::sort(detections.begin(), detections.end(), by_u<Point>);
  out.assign(static_cast<std::size_t>(pixels.rows()), -1);
  // Mutual: a detection's nearest prediction must have that detection as its own nearest. Only
  // the predictions some detection chose are asked, so the cost follows the detections.
  for (std::size_t a = 0; a < detections.size(); ++a) {
    const int k = nearest_within(detections[a], by_u_, gate_px);
    if (k < 0) continue;
    const Point& prediction = by_u_[static_cast<std::size_t>(k)];
    if (nearest_within(prediction, detections, gate_px) == static_cast<int>(a)) {
      out[static_cast<std::size_t>(detections[a].id)] = prediction.id;
    }
  }
}

std::vector<int> associate(const Eigen::Matrix<double, Eigen::Dynamic, 2>& pixels,
                           const LandmarkMap& map, const PinholeCamera& camera,
                           const State& predicted, const AssociationConfig& config) {
  std::vector<int> out;
  PredictedLandmarks(map, camera, predicted, config).associate(pixels, config.gate_px, out);
  return out;
}

}  // namespace cffdi
