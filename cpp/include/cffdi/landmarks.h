// The landmark map M, the detections a frame yields of it, and the parameters of the geometric
// model by which a landmark becomes a detection. The truth's detection (detection.h) and the
// flight perception (association.h, reliability.h, pipeline.h) both read these, so they live
// apart from either: flight code includes this header and never the truth's.
//
// The detection model's parameters are here because the pipeline's settings carry them
// (PipelineConfig::detection) for the counterfactual model (counterfactual.h), which predicts
// the pipeline's detections with the sensor model the truth uses; the pipeline itself reads none
// of them (its association has its own view angle, AssociationConfig in association.h).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

namespace cffdi {

// The known keypoints M of the paper: surface points with outward normals and the albedo of
// their mark, in the asteroid frame. Throws InvalidArgument for mismatched sizes or bad values.
struct LandmarkMap {
  LandmarkMap() = default;
  LandmarkMap(Eigen::Matrix<double, Eigen::Dynamic, 3> points,
              Eigen::Matrix<double, Eigen::Dynamic, 3> normals, Eigen::VectorXd albedo);
  Eigen::Index size() const { return points.rows(); }

  Eigen::Matrix<double, Eigen::Dynamic, 3> points;
  Eigen::Matrix<double, Eigen::Dynamic, 3> normals;
  Eigen::VectorXd albedo;
};

// How far off its normal a landmark's mark is still recognised: 69 degrees, the value the
// scenarios' runs and measurements were made with (exactly the scenario's 69 deg in radians, so
// a scenario run equals a default-built one). The default of both the detection model's facing
// test and the association's, which must predict the landmarks the detector can see.
inline constexpr double kDefaultMaxViewAngleRad = 69.0 * M_PI / 180.0;

// True when a landmark with unit outward normal `normal` faces the camera within the view
// angle whose cosine is cos_max; `d` = q_i - p, the ray from the camera. The detection and the
// association both test with it, so the landmarks the association predicts are those the
// detector can see. n · (p - q) / |p - q| > cos(max) is written without the division.
inline bool faces_camera(const Eigen::Vector3d& normal, const Eigen::Vector3d& d, double cos_max) {
  const double dist = d.norm();
  return dist > 0.0 && -normal.dot(d) > cos_max * dist;
}

struct GeometricDetectionConfig {
  double pixel_noise_px = 0.2;
  double max_view_angle_rad = kDefaultMaxViewAngleRad;
  double gain = 550.0;         // the renderer's gain, for the brightness b_i
  double blur_scale_px = 1.0;  // δ1: loss probability 1 - exp(-streak / blur_scale_px)
  // A detector whose window of detectable brightness [low, high] clips the image (δ3, and the
  // healthy window's ends) localises every feature worse: the clipped regions are flat, and
  // their edges enter the corner refiner's windows. The per-axis noise grows with the share of
  // the brightness range clipped, pixel_noise_px + clipped_noise_px · (1 - (high - low)).
  // 0 for the geometric truth, which has no such effect; the image scenarios carry the
  // rendered corners' measured value (docs/counterfactual.md).
  double clipped_noise_px = 0.0;

  // The per-axis localisation noise of a detection through the window [low, high].
  double localisation_noise_px(double window_low, double window_high) const;

  // Throws InvalidArgument for a negative noise, a view angle outside (0, π], or a non-positive
  // gain or blur scale (any of them not finite).
  void validate() const;
};

// Throws InvalidArgument, naming `name`, unless `ids` holds one landmark id >= -1 (-1: none)
// per pixel row.
void check_landmark_ids(const std::vector<int>& ids, Eigen::Index rows, const char* name);

struct Detections {
  Eigen::Matrix<double, Eigen::Dynamic, 2> pixels;
  // Truth only, for diagnostics and tests; the pipeline never reads it.
  std::vector<int> truth_landmark;

  // Throws InvalidArgument unless there is one truth id (>= -1) per finite pixel row.
  void validate() const;
};

}  // namespace cffdi
