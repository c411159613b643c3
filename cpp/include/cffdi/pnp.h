// The pose from 2D-3D correspondences: OpenCV's solvePnPRansac, then a Ceres refinement with a
// robust loss, and the pose's Fisher information and covariance.
//
// Frames and quaternions: geometry.h. A pose is the camera's position p in the asteroid frame
// and its attitude q (camera to asteroid); OpenCV's (rvec, tvec) are the asteroid-to-camera
// transform, R_cv = T(q) and t_cv = -T(q) p.
//
// Nothing here throws on bad data from the camera: too few correspondences, a degenerate
// configuration or a non-finite result come back as a status (a degenerate PnP is a
// reliability signal, not an abort). Programming errors (mismatched array sizes, a
// non-positive threshold) throw InvalidArgument.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "cffdi/camera.h"
#include "cffdi/geometry.h"

namespace cffdi {

enum class PoseStatus {
  Ok = 0,
  TooFewCorrespondences = 1,
  RansacFailed = 2,
  RefinementFailed = 3,
  NonFinite = 4,
};
std::string pose_status_name(PoseStatus status);

// Upper bound of PnpConfig::ransac_iterations. RANSAC stops early only once its confidence is
// reached, which a frame without a consensus never does, so the bound is the frame's cost:
// 25 us an iteration on 100 correspondences (measured), 2.5 s a frame at the bound.
inline constexpr int kMaxRansacIterations = 100000;

struct PnpConfig {
  int min_correspondences = 6;
  int ransac_iterations = 100;
  // Reprojection error of an inlier: 5 sigma of the 0.2 px keypoint noise. Wider, the broken
  // lens's spurious features next to a lost landmark's prediction pass as inliers and bias the
  // pose by metres.
  double ransac_threshold_px = 1.0;
  double ransac_confidence = 0.999;
  int min_inliers = 6;
  bool refine = true;          // Ceres refinement of the RANSAC pose over its inliers
  double huber_scale_px = 1.0;  // robust loss of the refinement
  double pixel_sigma_px = 0.5;  // scales the covariance of the refined pose
  // Throws InvalidArgument naming the field that is out of range: min_correspondences >= 4,
  // ransac_iterations in [1, kMaxRansacIterations], min_inliers >= 3,
  // positive finite threshold, Huber scale, pixel sigma and position bound, confidence in (0, 1).
  void validate() const;
};

struct PoseEstimate {
  PoseStatus status = PoseStatus::TooFewCorrespondences;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Quaternion attitude = Quaternion(1.0, 0.0, 0.0, 0.0);
  // Covariance of [δp (m), δθ (rad, body frame)] from the refinement's Jacobian; a large
  // diagonal when the status is not Ok.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity() * 1e12;
  std::vector<int> inliers;  // indices into the correspondences
  double rms_reprojection_px = 0.0;
  bool ok() const { return status == PoseStatus::Ok; }
};

// Pose from N correspondences (landmark points N x 3 in A, pixels N x 2). `prior` (a state, e.g.
// the EKF prediction) is optional: its pose competes with RANSAC's model and is refined instead
// only when it explains strictly more correspondences, so a wrong prior cannot bias the estimate.
PoseEstimate estimate_pose(const Eigen::Matrix<double, Eigen::Dynamic, 3>& points,
                           const Eigen::Matrix<double, Eigen::Dynamic, 2>& pixels,
                           const PinholeCamera& camera, const PnpConfig& config,
                           const State* prior = nullptr);

// The pose from OpenCV's solvePnP alone (iterative, all points, no RANSAC, no refinement): the
// peer of estimate_pose in the accuracy benchmark.
PoseEstimate estimate_pose_opencv_only(const Eigen::Matrix<double, Eigen::Dynamic, 3>& points,
                                       const Eigen::Matrix<double, Eigen::Dynamic, 2>& pixels,
                                       const PinholeCamera& camera);

// The Fisher information of a pose's [δp, δθ] (the parametrisation of PoseEstimate::covariance)
// from landmarks at camera-frame points p_C,i (rows), pixel noise sigma_px and optional weights:
// Σ w_i J_i^T J_i / σ², J_i = J_π(p_C,i) [-T, [p_C,i]x], T = dcm the asteroid-to-camera
// rotation (p_C = T (q_i - p) gives d p_C / dδp = -T and d p_C / dδθ = [p_C]x).
// estimate_pose's covariance is its inverse at the refined pose with the refinement's Huber
// weights; the counterfactual sampler uses it as the noise model of the pose it predicts.
Eigen::Matrix<double, 6, 6> pose_information(
    const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3>>& camera_points,
    const Eigen::Matrix3d& dcm, const PinholeCamera& camera, double sigma_px,
    const Eigen::VectorXd* weights = nullptr);
// One landmark's term J_i^T J_i of pose_information (unit weight and pixel noise): at unit
// weights pose_information is the sum of the terms over the points, divided by σ², with the
// same numbers. For callers that score many subsets of one set of points (the counterfactual
// sampler, whose hypotheses detect different landmarks at one state).
Eigen::Matrix<double, 6, 6> pose_information_term(const Eigen::Vector3d& camera_point,
                                                  const Eigen::Matrix3d& dcm,
                                                  const PinholeCamera& camera);
// Its inverse into `covariance`, or false (covariance untouched) when a direction of the pose is
// unobserved (Cholesky's estimate of the reciprocal condition number of the information, with
// the position scaled by the mean depth of the points, below 1e-12) or the points are empty.
bool pose_covariance(const Eigen::Matrix<double, 6, 6>& information,
                     const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3>>& camera_points,
                     Eigen::Matrix<double, 6, 6>& covariance);

}  // namespace cffdi
