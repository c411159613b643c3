// The association of detections with the map landmarks through the EKF's predicted pose, as the
// flight pipeline runs it on the geometric model's detections and on image corners alike.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <vector>

#include "cffdi/camera.h"
#include "cffdi/geometry.h"
#include "cffdi/landmarks.h"

namespace cffdi {

struct AssociationConfig {
  double gate_px = 6.0;  // a detection further than this from a predicted landmark is unmatched
  // Landmarks seen further than this off their normal are not predicted: the detector does not
  // see them either (GeometricDetectionConfig's facing test in the geometric mode).
  double max_view_angle_rad = kDefaultMaxViewAngleRad;

  // Throws InvalidArgument for a gate that is not positive and finite, or a view angle outside
  // (0, π].
  void validate() const;
};

// The landmarks the association predicts at one state, sorted for the matching: each landmark
// that is in the field of view and faces the camera (within config.max_view_angle_rad) at the
// prediction, projected. Built once, it pairs any number of detection sets, so the pipeline's
// normal and recovery gates share one projection of the map, and the counterfactual model
// (counterfactual.h) associates every draw's detections with the filter's one prediction.
class PredictedLandmarks {
 public:
  PredictedLandmarks() = default;
  PredictedLandmarks(const LandmarkMap& map, const PinholeCamera& camera, const State& predicted,
                     const AssociationConfig& config);

  // Per detection, the landmark index or -1: detections and predictions are paired mutually
  // nearest within gate_px (of equidistant candidates the lower index wins). `out` is resized.
  void associate(const Eigen::Matrix<double, Eigen::Dynamic, 2>& pixels, double gate_px,
                 std::vector<int>& out) const;
  // The same answer without the search, for detections whose landmarks are known (`own`, one
  // index per row, increasing over the rows that have one; -1 for a detection of no landmark):
  // each detection is paired with its own landmark's prediction when the geometry proves that
  // this is what associate() returns, that is when every detection of a landmark lies within
  // the gate of its own prediction and, with d its offset and d_max the frame's largest, d +
  // d_max is less than its prediction's distance to the nearest other prediction (then no
  // other prediction or detection of a landmark can be nearer), and no detection of no
  // landmark lies within the gate of any prediction (then it matches nothing and is nobody's
  // nearest). Returns false, leaving `out` unspecified, when it cannot prove it (a detection of
  // no landmark near a prediction, one whose landmark is not predicted, crowded predictions):
  // call associate() then. A proof at one gate holds at a wider one only without detections
  // of no landmark.
  bool associate_own(const Eigen::Matrix<double, Eigen::Dynamic, 2>& pixels,
                     const std::vector<int>& own, double gate_px, std::vector<int>& out) const;

 struct Point {
    double u, v;
    int id;  // landmark index (predictions) or detection row (detections)
  };
  // The predictions, sorted by u then id.
  const std::vector<Point>& predictions() const { return by_u_; }
  // Landmark `id`'s predicted pixel; NaN when it is not predicted.
  Eigen::Vector2d pixel(int id) const {
    return id >= 0 && static_cast<std::size_t>(id) < pixel_by_id_.size()
               ? pixel_by_id_[static_cast<std::size_t>(id)]
               : Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  }

 private:
  std::vector<Point> by_u_;
  // Per landmark index: its predicted pixel (NaN when it is not predicted), and the distance to
  // the nearest other prediction, capped (an under-estimate keeps associate_own's proof valid).
  std::vector<Eigen::Vector2d> pixel_by_id_;
  std::vector<double> spacing_by_id_;
};

// PredictedLandmarks(map, camera, predicted, config).associate(pixels, config.gate_px, ...).
std::vector<int> associate(const Eigen::Matrix<double, Eigen::Dynamic, 2>& pixels,
                           const LandmarkMap& map, const PinholeCamera& camera,
                           const State& predicted, const AssociationConfig& config);

}  // namespace cffdi
