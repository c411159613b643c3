// The perception front-end: the detected feature set Q(x, e) of the paper's eq.
// (detectfeature) in the geometric mode, and the association of detections with the map
// landmarks through the predicted pose (both modes).
//
// Geometric mode. Landmark i is detected at state x when all of these hold:
//   - in the field of view (PinholeCamera::in_fov of its camera-frame position);
//   - facing the camera: n_i · (p - q_i) / |p - q_i| > cos(max_view_angle);
//   - not occluded: the caller passes the mesh's answer, a ray cast per landmark
//     (raycast.h), the truth simulation at its state and the counterfactual model at the
//     belief's mean (counterfactual.h); without it, the fast approximation "facing the camera
//     implies visible" (exact for a convex body, wrong behind concavities);
//   - selected by the illumination C(e): its brightness b_i = gain albedo_i max(0, n_i · s) / 255
//     lies in the fault scenario's window [low, high], and the mesh, when given, says it is not
//     in a cast shadow (without the mesh no landmark is);
//   - not lost to motion blur (δ1) or to the broken lens region (δ2), see faults.h.
// A detected landmark's pixel is its projection plus N(0, pixel_noise_px^2) per axis. δ2 adds
// spurious and stuck detections, which carry no landmark (truth id -1).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <random>
#include <vector>

#include "cffdi/camera.h"
#include "cffdi/faults.h"
#include "cffdi/geometry.h"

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

struct GeometricDetectionConfig {
  double pixel_noise_px = 0.2;
  // 69 degrees off the normal, the value the scenarios' runs and measurements were made with
  // (exactly the scenario's 69 deg in radians, so a scenario run equals a default-built one).
  double max_view_angle_rad = 69.0 * M_PI / 180.0;
  double gain = 550.0;         // the renderer's gain, for the brightness b_i
  double blur_scale_px = 1.0;  // δ1: loss probability 1 - exp(-streak / blur_scale_px)

  // Throws InvalidArgument for a negative noise, a view angle outside (0, π], or a non-positive
  // gain or blur scale (any of them not finite).
  void validate() const;
};

// Per-landmark answers of the mesh (raycast.h); empty vectors mean "use the fast approximation"
// (see above).
struct MeshVisibility {
  std::vector<bool> occluded;  // line of sight from the camera blocked
  std::vector<bool> shadowed;  // in a cast shadow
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

// Noise-free part of the detection model: indices of the landmarks in Q(x, e) before the
// random effects (blur loss, pixel noise, spurious features), in increasing order.
std::vector<int> detectable_landmarks(const LandmarkMap& map, const PinholeCamera& camera,
                                      const State& x, const Eigen::Vector3d& sun_direction,
                                      const GeometricDetectionConfig& config,
                                      const FaultScenario& fault,
                                      const MeshVisibility& visibility = {});

// The full geometric detection at the truth state x, drawing from the caller's generator.
Detections detect_geometric(const LandmarkMap& map, const PinholeCamera& camera, const State& x,
                            const Eigen::Vector3d& sun_direction,
                            const GeometricDetectionConfig& config, const FaultScenario& fault,
                            std::mt19937_64& rng, const MeshVisibility& visibility = {});

// The geometric detection in two halves, for callers that detect at one state under several
// faults (the counterfactual sampler): the fault-independent geometry once, then the fault's
// selection and random effects per fault. detect_projected(project_landmarks(...), ...) gives
// exactly detect_geometric's numbers and draws.
struct ProjectedLandmarks {
  State state = State::Zero();               // where the camera was
  std::vector<int> ids;                      // landmarks in view, facing, visible; increasing
  Eigen::Matrix<double, Eigen::Dynamic, 3> camera_points;  // one row per id
  Eigen::Matrix<double, Eigen::Dynamic, 2> pixels;         // their noise-free projections
  Eigen::VectorXd brightness;                              // b_i, for the window of C(e)
  // In view and facing, but occluded or in a cast shadow by the mesh's answers: never detected,
  // yet the association (below) still predicts them, so that a corner of the image near one of
  // their projections is matched to them (the counterfactual model's association clutter).
  std::vector<int> hidden_ids;
  Eigen::Matrix<double, Eigen::Dynamic, 2> hidden_pixels;  // one row per hidden id
};
// Fills `out` (reusing its storage).
void project_landmarks(const LandmarkMap& map, const PinholeCamera& camera, const State& x,
                       const Eigen::Vector3d& sun_direction,
                       const GeometricDetectionConfig& config, ProjectedLandmarks& out,
                       const MeshVisibility& visibility = {});
Detections detect_projected(const ProjectedLandmarks& projected, const PinholeCamera& camera,
                            const GeometricDetectionConfig& config, const FaultScenario& fault,
                            std::mt19937_64& rng);

struct AssociationConfig {
  double gate_px = 6.0;  // a detection further than this from a predicted landmark is unmatched

  // Throws InvalidArgument for a non-positive or non-finite gate.
  void validate() const;
};

// Matches detections to landmarks through the predicted state: each landmark that is in the
// field of view and faces the camera at the prediction is projected, and detections and
// predictions are paired mutually nearest within the gate. Returns, per detection, the landmark
// index or -1.
std::vector<int> associate(const Eigen::Matrix<double, Eigen::Dynamic, 2>& pixels,
                           const LandmarkMap& map, const PinholeCamera& camera,
                           const State& predicted, const GeometricDetectionConfig& detection,
                           const AssociationConfig& config);

}  // namespace cffdi
