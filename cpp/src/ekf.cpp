#include "cffdi/ekf.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

#include "cffdi/error.h"

namespace cffdi {

std::string update_status_name(UpdateStatus status) {
  switch (status) {
    case UpdateStatus::Accepted:
      return "accepted";
    case UpdateStatus::Rejected:
      return "rejected";
    case UpdateStatus::Skipped:
      return "skipped";
  }
  return "unknown";
}

void EkfConfig::validate() const {
  CFFDI_CHECK(process_noise_density.allFinite() && (process_noise_density.array() >= 0.0).all(),
              "process_noise_density must be finite and >= 0");
  CFFDI_CHECK(std::isfinite(gate_chi2) && gate_chi2 > 0.0,
              "gate_chi2 must be positive, got " << gate_chi2);
}

namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

// Left-multiplication matrix: a ⊗ b = L(a) b.
Eigen::Matrix4d quat_left(const Quaternion& a) {
  Eigen::Matrix4d l;
  l(0, 0) = a[0];
  l.block<1, 3>(0, 1) = -a.tail<3>().transpose();
  l.block<3, 1>(1, 0) = a.tail<3>();
  l.block<3, 3>(1, 1) = a[0] * Eigen::Matrix3d::Identity() + skew(a.tail<3>());
  return l;
}

// Right Jacobian of SO(3): Exp(φ + ε) ≈ Exp(φ) Exp(J_r(φ) ε).
Eigen::Matrix3d right_jacobian(const Eigen::Vector3d& phi) {
  const double angle = phi.norm();
  const Eigen::Matrix3d s = skew(phi);
  if (angle < 1e-6) return Eigen::Matrix3d::Identity() - 0.5 * s + s * s / 6.0;
  const double a2 = angle * angle;
  return Eigen::Matrix3d::Identity() - (1.0 - std::cos(angle)) / a2 * s +
         (angle - std::sin(angle)) / (a2 * angle) * s * s;
}

bool symmetric_positive_definite(const Eigen::Matrix<double, 12, 12>& p) {
  if (!p.allFinite()) return false;
  const double asym = (p - p.transpose()).cwiseAbs().maxCoeff();
  if (asym > 1e-9 * std::max(1.0, p.cwiseAbs().maxCoeff())) return false;
  const Eigen::LLT<Eigen::Matrix<double, 12, 12>> llt(p);
  return llt.info() == Eigen::Success;
}

// Rows/columns of the measured blocks [δp, δθ] in the error state.
constexpr int kMeasured[6] = {kTangentPosition,     kTangentPosition + 1, kTangentPosition + 2,
                              kTangentAttitude,     kTangentAttitude + 1, kTangentAttitude + 2};

}  // namespace

Ekf::Ekf(const Dynamics& dynamics, const EkfConfig& config) : dynamics_(dynamics), config_(config) {
  config.validate();
}

void Ekf::initialize(const State& x, const Eigen::Matrix<double, 12, 12>& covariance) {
  initialize(x, covariance, covariance);
}

void Ekf::initialize(const State& x, const Eigen::Matrix<double, 12, 12>& covariance,
                     const Eigen::Matrix<double, 12, 12>& error_covariance) {
  CFFDI_CHECK(x.allFinite(), "EKF initial state must be finite");
  // Round-off (a float32 round trip) is normalised away; anything further is a caller's bug.
  const double qn = x.segment<4>(kAttitude).norm();
  CFFDI_CHECK(std::abs(qn - 1.0) < 1e-4,
              "EKF initial attitude must be a unit quaternion, norm " << qn);
  CFFDI_CHECK(symmetric_positive_definite(covariance),
              "EKF initial covariance must be finite, symmetric and positive definite");
  CFFDI_CHECK(symmetric_positive_definite(error_covariance),
              "EKF initial error covariance must be finite, symmetric and positive definite");
  x_ = x;
  x_.segment<4>(kAttitude) /= qn;
  p_ = 0.5 * (covariance + covariance.transpose());
  error_p_ = 0.5 * (error_covariance + error_covariance.transpose());
  initialized_ = true;
  last_chi2_ = std::numeric_limits<double>::quiet_NaN();
}

void Ekf::predict(const Eigen::Vector3d& torque, double dt) {
  CFFDI_CHECK(initialized_, "initialize the EKF before predict");
  CFFDI_CHECK(std::isfinite(dt) && dt > 0.0, "dt must be positive, got " << dt);
  CFFDI_CHECK(torque.allFinite(), "torque must be finite");
  // The filter propagates exactly what the truth integrator does with this torque (saturation
  // included), so the Jacobian is taken at the saturated torque.
  const Eigen::Vector3d u = dynamics_.saturate(torque);
  const State x1 = dynamics_.step(x_, u, dt);
  const StepJacobians j = dynamics_.jacobians(x_, u, dt);

  // Φ = d(step(x̂ ⊕ δ) ⊖ step(x̂))/dδ at δ = 0, chained exactly: d(x̂ ⊕ δ)/dδ, the raw step
  // Jacobian F, and d(y ⊖ ŷ)/dy at y = ŷ. For the quaternion, x̂ ⊕ δ moves q̂ by ½ L(q̂) [0; δθ]
  // and log(ŷ^* ⊗ y) ≈ 2 vec(L(ŷ^*) y) near y = ŷ.
  Eigen::Matrix<double, 13, 12> plus = Eigen::Matrix<double, 13, 12>::Zero();
  plus.block<3, 3>(kPosition, kTangentPosition).setIdentity();
  plus.block<3, 3>(kVelocity, kTangentVelocity).setIdentity();
  plus.block<4, 3>(kAttitude, kTangentAttitude) =
      0.5 * quat_left(x_.segment<4>(kAttitude)).rightCols<3>();
  plus.block<3, 3>(kRate, kTangentRate).setIdentity();
  Eigen::Matrix<double, 12, 13> minus = Eigen::Matrix<double, 12, 13>::Zero();
  minus.block<3, 3>(kTangentPosition, kPosition).setIdentity();
  minus.block<3, 3>(kTangentVelocity, kVelocity).setIdentity();
  minus.block<3, 4>(kTangentAttitude, kAttitude) =
      2.0 * quat_left(quat_conjugate(x1.segment<4>(kAttitude))).bottomRows<3>();
  minus.block<3, 3>(kTangentRate, kRate).setIdentity();
  const Eigen::Matrix<double, 12, 12> phi = minus * j.state * plus;

  const Eigen::Matrix<double, 12, 1> q =
      config_.process_noise_density.cwiseProduct(config_.process_noise_density) * dt;
  Eigen::Matrix<double, 12, 12> p = phi * p_ * phi.transpose();
  p.diagonal() += q;
  p = 0.5 * (p + p.transpose()).eval();
  Eigen::Matrix<double, 12, 12> e = phi * error_p_ * phi.transpose();
  e.diagonal() += q;
  e = 0.5 * (e + e.transpose()).eval();
  if (!x1.allFinite() || !p.allFinite() || !e.allFinite()) {
    throw Error("EKF predict produced a non-finite state or covariance");
  }
  x_ = x1;
  p_ = p;
  error_p_ = e;
}

namespace {

// The pose innovation of the prior (x, P) and the gate's verdict on it: Accepted means the
// correction may be applied (status, residual, P H^T and the factor of S are then set).
struct Innovation {
  UpdateStatus status = UpdateStatus::Skipped;
  double chi2 = std::numeric_limits<double>::quiet_NaN();
  Eigen::Matrix<double, 6, 1> residual = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 12, 6> pht = Eigen::Matrix<double, 12, 6>::Zero();
  Matrix6d meas_cov = Matrix6d::Zero();
  Eigen::LLT<Matrix6d> llt;
};

Innovation pose_innovation(const State& x, const Eigen::Matrix<double, 12, 12>& p,
                           const PoseEstimate& pose, double gate_chi2) {
  Innovation out;
  if (!pose.ok()) return out;
  // A measurement that carries no usable information (non-finite, or a covariance that is not
  // positive definite) is skipped like a failed PnP: the hot loop never throws on data.
  const double qn = pose.attitude.norm();
  if (!pose.position.allFinite() || !pose.attitude.allFinite() || !pose.covariance.allFinite() ||
      !(qn > 0.5 && qn < 2.0)) {
    return out;
  }
  const Quaternion q_meas = pose.attitude / qn;
  const Quaternion& q_hat = x.segment<4>(kAttitude);
  out.residual.head<3>() = pose.position - x.segment<3>(kPosition);
  out.residual.tail<3>() = quat_log(quat_multiply(quat_conjugate(q_hat), q_meas));

  // H selects [δp, δθ]: H P H^T and P H^T are sub-blocks of P.
  for (int k = 0; k < 6; ++k) out.pht.col(k) = p.col(kMeasured[k]);
  Matrix6d hph;
  for (int k = 0; k < 6; ++k) hph.row(k) = out.pht.row(kMeasured[k]);
  out.meas_cov = 0.5 * (pose.covariance + pose.covariance.transpose());
  // S = H P H^T + R can be positive definite while R is not (a large prior variance hides a
  // negative measurement variance), and such an R would drive the Joseph form indefinite.
  if (Eigen::LLT<Matrix6d>(out.meas_cov).info() != Eigen::Success) return out;
  out.llt.compute(hph + out.meas_cov);
  if (out.llt.info() != Eigen::Success) return out;
  const double chi2 = out.residual.dot(out.llt.solve(out.residual));
  if (!std::isfinite(chi2)) return out;
  out.chi2 = chi2;
  out.status = chi2 > gate_chi2 ? UpdateStatus::Rejected : UpdateStatus::Accepted;
  return out;
}

// K = P H^T S^-1, from S K^T = H P.
Eigen::Matrix<double, 12, 6> kalman_gain(const Innovation& innovation) {
  return innovation.llt.solve(innovation.pht.transpose()).transpose();
}

}  // namespace

PoseCorrection correct_with_pose(const State& prior, const Eigen::Matrix<double, 12, 12>& covariance,
                                 const PoseEstimate& pose, double gate_chi2) {
  const Innovation innovation = pose_innovation(prior, covariance, pose, gate_chi2);
  PoseCorrection out;
  out.status = innovation.status;
  out.chi2 = innovation.chi2;
  out.state = prior;
  if (innovation.status != UpdateStatus::Accepted) return out;
  const State x = state_plus(prior, kalman_gain(innovation) * innovation.residual);
  if (!x.allFinite()) {
    out.status = UpdateStatus::Skipped;
    out.chi2 = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  out.state = x;
  return out;
}

UpdateStatus Ekf::update_pose(const PoseEstimate& pose) {
  CFFDI_CHECK(initialized_, "initialize the EKF before update_pose");
  const Innovation innovation = pose_innovation(x_, p_, pose, config_.gate_chi2);
  last_chi2_ = innovation.chi2;
  if (innovation.status != UpdateStatus::Accepted) return innovation.status;

  const Eigen::Matrix<double, 12, 6> k = kalman_gain(innovation);
  const StateTangent dx = k * innovation.residual;
  Eigen::Matrix<double, 12, 12> ikh = Eigen::Matrix<double, 12, 12>::Identity();
  for (int c = 0; c < 6; ++c) ikh.col(kMeasured[c]) -= k.col(c);
  // Joseph form: stays positive semi-definite even with the round-off of a near-singular gain.
  Eigen::Matrix<double, 12, 12> p =
      ikh * p_ * ikh.transpose() + k * innovation.meas_cov * k.transpose();

  // Injecting δθ̂ moves the reference of the attitude error: with q̂' = q̂ ⊗ exp(δθ̂) the error
  // becomes log(exp(-δθ̂) exp(δθ)) ≈ J_r(δθ̂) (δθ - δθ̂), so the covariance is mapped by the reset
  // Jacobian G = diag(I, I, J_r(δθ̂), I). It is I - [δθ̂]x / 2 to first order: negligible for
  // small corrections, but exact costs nothing.
  const Eigen::Matrix3d g = right_jacobian(dx.segment<3>(kTangentAttitude));
  Eigen::Matrix<double, 12, 12> e =
      ikh * error_p_ * ikh.transpose() + k * innovation.meas_cov * k.transpose();
  for (Eigen::Matrix<double, 12, 12>* m : {&p, &e}) {
    m->block<3, 12>(kTangentAttitude, 0) = g * m->block<3, 12>(kTangentAttitude, 0);
    m->block<12, 3>(0, kTangentAttitude) = m->block<12, 3>(0, kTangentAttitude) * g.transpose();
    *m = 0.5 * (*m + m->transpose()).eval();
  }

  const State x = state_plus(x_, dx);
  if (!x.allFinite() || !p.allFinite() || !e.allFinite()) {
    last_chi2_ = std::numeric_limits<double>::quiet_NaN();
    return UpdateStatus::Skipped;
  }
  x_ = x;
  p_ = p;
  error_p_ = e;
  return UpdateStatus::Accepted;
}

}  // namespace cffdi
