// The perception back-end: the pose from 2D-3D correspondences (OpenCV's solvePnPRansac, then
// a Ceres refinement with a robust loss) and an EKF on Eigen over x = [p, v, q, ω] with a
// multiplicative attitude error, fusing the poses with the dynamics and the commanded torque.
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
#include "cffdi/dynamics.h"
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
// Its inverse into `covariance`, or false (covariance untouched) when a direction of the pose is
// unobserved (Cholesky's estimate of the reciprocal condition number of the information, with
// the position scaled by the mean depth of the points, below 1e-12) or the points are empty.
bool pose_covariance(const Eigen::Matrix<double, 6, 6>& information,
                     const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3>>& camera_points,
                     Eigen::Matrix<double, 6, 6>& covariance);

struct EkfConfig {
  // Per-second process noise densities of the tangent blocks [p, v, θ, ω]: Q = diag(σ^2) dt.
  // The rate's is the truth's (1e-5 rad/s per 0.02 s step), which makes the filter consistent:
  // the rate block's fault-free NEES is about 3 for its 3 dimensions, where 5e-3 gave 0.5 and
  // counterfactual draws of so wide a rate blurred and moved more than the pipeline's. Velocity
  // and attitude: twice the position's, the values the scenarios were run and measured with.
  Eigen::Matrix<double, 12, 1> process_noise_density =
      (Eigen::Matrix<double, 12, 1>() << Eigen::Vector3d::Constant(1e-4),
       Eigen::Vector3d::Constant(2e-4), Eigen::Vector3d::Constant(2e-4),
       Eigen::Vector3d::Constant(7e-5))
          .finished();
  // Measurements whose squared Mahalanobis distance exceeds this (chi-square, 6 dof) are
  // rejected: 22.46 is the 0.999 quantile.
  double gate_chi2 = 22.46;

  // Throws InvalidArgument for a negative or non-finite density or a non-positive gate.
  void validate() const;
};

enum class UpdateStatus { Accepted = 0, Rejected = 1, Skipped = 2 };
std::string update_status_name(UpdateStatus status);

// The EKF's pose update of a prior (x, P) without its covariance: the gate's verdict and the
// corrected state (the prior itself unless Accepted). Ekf::update_pose runs exactly this test
// and correction before it updates P; the counterfactual sampler calls it once per draw.
struct PoseCorrection {
  UpdateStatus status = UpdateStatus::Skipped;
  double chi2 = 0.0;  // squared Mahalanobis distance of the innovation, NaN when skipped
  State state = State::Zero();
};
PoseCorrection correct_with_pose(const State& prior, const Eigen::Matrix<double, 12, 12>& covariance,
                                 const PoseEstimate& pose, double gate_chi2);

// Extended Kalman filter with the error state [δp, δv, δθ, δω] (12), the attitude error
// multiplicative in the body frame: q = q̂ ⊗ exp(δθ). The propagation uses Dynamics::step with
// the commanded torque; the error-state transition is the step's Jacobian in the tangent space.
// The covariance is kept symmetric positive definite (Joseph form, symmetrised).
class Ekf {
 public:
  Ekf(const Dynamics& dynamics, const EkfConfig& config);

  // Throws InvalidArgument for a non-finite state or a covariance that is not SPD.
  void initialize(const State& x, const Eigen::Matrix<double, 12, 12>& covariance);
  void predict(const Eigen::Vector3d& torque, double dt);
  UpdateStatus update_pose(const PoseEstimate& pose);

  const State& state() const { return x_; }
  const Eigen::Matrix<double, 12, 12>& covariance() const { return p_; }
  bool initialized() const { return initialized_; }
  // Squared Mahalanobis distance of the last pose update's innovation (NaN when that update was
  // skipped, and before the first one).
  double last_innovation_chi2() const { return last_chi2_; }

 private:
  Dynamics dynamics_;
  EkfConfig config_;
  State x_ = State::Zero();
  Eigen::Matrix<double, 12, 12> p_ = Eigen::Matrix<double, 12, 12>::Identity();
  bool initialized_ = false;
  double last_chi2_ = 0.0;
};

}  // namespace cffdi
