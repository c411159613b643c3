// The simulated geometric detection: the detected feature set Q(x, e) of the paper's eq.
// (detectfeature), which the truth simulation draws at its state and the counterfactual model
// (counterfactual.h) at the belief's draws.
//
// Landmark i is detected at state x when all of these hold:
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
#include <random>
#include <vector>

#include "cffdi/camera.h"
#include "cffdi/faults.h"
#include "cffdi/geometry.h"
#include "cffdi/landmarks.h"
#include "cffdi/raycast.h"

namespace cffdi {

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
  // The chance that motion blur spares each landmark, exp(-streak / blur_scale_px) with the
  // streak of `state`'s motion (1 without exposure): it does not depend on the fault, so
  // callers that detect one state under several faults pay its exponential once.
  Eigen::VectorXd blur_survival;
};
// Fills `out` (reusing its storage).
void project_landmarks(const LandmarkMap& map, const PinholeCamera& camera, const State& x,
                       const Eigen::Vector3d& sun_direction,
                       const GeometricDetectionConfig& config, ProjectedLandmarks& out,
                       const MeshVisibility& visibility = {});
// Moves `projected` to x, a state that differs from projected.state in its body rate alone:
// the geometry holds and the blur's survival odds follow the new rate, with the numbers of
// project_landmarks at x (the counterfactual sampler's spin at frame k-1). Throws
// InvalidArgument for a non-finite x or one that differs beyond the rate.
void set_projected_rate(ProjectedLandmarks& projected, const State& x,
                        const PinholeCamera& camera, const GeometricDetectionConfig& config);
// The landmarks the fault's selection kept before the blur drew its losses, and each one's
// chance of being lost to it (1 - blur_survival; 0 without exposure), in projected order: what
// the counterfactual model needs to weigh a feature count with its blur losses left random.
struct BlurExposed {
  std::vector<int> ids;
  std::vector<double> loss_probability;
};
// `exposed`, if given, is filled (reusing its storage) with the landmarks the selection kept.
Detections detect_projected(const ProjectedLandmarks& projected, const PinholeCamera& camera,
                            const GeometricDetectionConfig& config, const FaultScenario& fault,
                            std::mt19937_64& rng, BlurExposed* exposed = nullptr);

}  // namespace cffdi
