// The EKF on Eigen over x = [p, v, q, ω] with a multiplicative attitude error, fusing the poses
// of pnp.h with the dynamics and the commanded torque.
//
// Frames and quaternions: geometry.h. A pose that the PnP reports as failed is skipped, not an
// error; programming errors (a non-finite state, a covariance that is not SPD) throw
// InvalidArgument.
#pragma once

#include <Eigen/Core>
#include <string>

#include "cffdi/dynamics.h"
#include "cffdi/geometry.h"
#include "cffdi/pnp.h"

namespace cffdi {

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

  // Throws InvalidArgument for a non-finite state or a covariance that is not SPD. The error
  // covariance starts as `covariance`, or as `error_covariance` when one is given (a restart
  // whose covariance is a deliberate inflation, see error_covariance()).
  void initialize(const State& x, const Eigen::Matrix<double, 12, 12>& covariance);
  void initialize(const State& x, const Eigen::Matrix<double, 12, 12>& covariance,
                  const Eigen::Matrix<double, 12, 12>& error_covariance);
  void predict(const Eigen::Vector3d& torque, double dt);
  UpdateStatus update_pose(const PoseEstimate& pose);

  const State& state() const { return x_; }
  const Eigen::Matrix<double, 12, 12>& covariance() const { return p_; }
  // The covariance of the estimate's actual error under the filter's own model: propagated and
  // updated with the filter's transitions and gains (Joseph form), like covariance(), but
  // started from the error covariance given to initialize. The two differ only after a
  // restart that inflates the filter's covariance on purpose (the pipeline's reset rate sigma,
  // which lets the filter learn a new motion): the gains follow the inflated one, the truth's
  // distribution about the estimate this one.
  const Eigen::Matrix<double, 12, 12>& error_covariance() const { return error_p_; }
  bool initialized() const { return initialized_; }
  // Squared Mahalanobis distance of the last pose update's innovation (NaN when that update was
  // skipped, and before the first one).
  double last_innovation_chi2() const { return last_chi2_; }

 private:
  Dynamics dynamics_;
  EkfConfig config_;
  State x_ = State::Zero();
  Eigen::Matrix<double, 12, 12> p_ = Eigen::Matrix<double, 12, 12>::Identity();
  Eigen::Matrix<double, 12, 12> error_p_ = Eigen::Matrix<double, 12, 12>::Identity();
  bool initialized_ = false;
  double last_chi2_ = 0.0;
};

}  // namespace cffdi
