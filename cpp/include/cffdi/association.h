// The association of detections with the map landmarks through the EKF's predicted pose, as the
// flight pipeline runs it on the geometric model's detections and on image corners alike.
#pragma once

#include <Eigen/Core>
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

// Matches detections to landmarks through the predicted state: each landmark that is in the
// field of view and faces the camera (within config.max_view_angle_rad) at the prediction is
// projected, and detections and predictions are paired mutually nearest within the gate.
// Returns, per detection, the landmark index or -1.
std::vector<int> associate(const Eigen::Matrix<double, Eigen::Dynamic, 2>& pixels,
                           const LandmarkMap& map, const PinholeCamera& camera,
                           const State& predicted, const AssociationConfig& config);

}  // namespace cffdi
