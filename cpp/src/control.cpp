#include "cffdi/control.h"

#include <algorithm>
#include <cmath>

#include "cffdi/error.h"

namespace cffdi {

void AttitudeGains::validate() const {
  CFFDI_CHECK(std::isfinite(natural_frequency_rad_s) && natural_frequency_rad_s > 0.0,
              "natural_frequency_rad_s must be positive, got " << natural_frequency_rad_s);
  CFFDI_CHECK(std::isfinite(damping_ratio) && damping_ratio > 0.0,
              "damping_ratio must be positive, got " << damping_ratio);
}

NadirPointingController::NadirPointingController(const Dynamics& dynamics,
                                                 const AttitudeGains& gains)
    : dynamics_(dynamics), gains_(gains) {
  gains.validate();
}

Quaternion NadirPointingController::desired_attitude(const Eigen::Vector3d& position,
                                                     const Eigen::Vector3d& velocity) const {
  CFFDI_CHECK(position.allFinite() && position.norm() > 0.0, "position must be finite, non-zero");
  CFFDI_CHECK(velocity.allFinite(), "velocity must be finite");
  const Eigen::Vector3d z = -position.normalized();
  Eigen::Vector3d normal = position.cross(velocity);
  if (normal.norm() < 1e-9 * position.norm() * std::max(velocity.norm(), 1e-12)) {
    // Radial or zero velocity leaves the orbit normal undefined: take the asteroid axis
    // least aligned with the line of sight so the frame stays well conditioned.
    Eigen::Index axis = 0;
    z.cwiseAbs().minCoeff(&axis);
    normal = z.cross(Eigen::Vector3d::Unit(axis));
  }
  const Eigen::Vector3d y = -(normal - normal.dot(z) * z).normalized();
  const Eigen::Vector3d x = y.cross(z);
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  return rotation_to_quat(r);
}

Eigen::Vector3d NadirPointingController::desired_rate(const Eigen::Vector3d& position,
                                                      const Eigen::Vector3d& velocity) const {
  const Eigen::Vector3d rate_asteroid = position.cross(velocity) / position.squaredNorm();
  return quat_to_dcm(desired_attitude(position, velocity)) * rate_asteroid;
}

State NadirPointingController::reference(const State& x) const {
  const Eigen::Vector3d p = x.segment<3>(kPosition);
  const Eigen::Vector3d v = x.segment<3>(kVelocity);
  return make_state(p, v, desired_attitude(p, v), desired_rate(p, v));
}

Eigen::Vector3d NadirPointingController::torque(const State& x) const {
  CFFDI_CHECK(x.allFinite(), "state must be finite");
  const Eigen::Vector3d p = x.segment<3>(kPosition);
  const Eigen::Vector3d v = x.segment<3>(kVelocity);
  const Quaternion q = quat_normalize(x.segment<4>(kAttitude));
  const Eigen::Vector3d w = x.segment<3>(kRate);
  const Quaternion q_desired = desired_attitude(p, v);
  const Quaternion q_error = quat_multiply(quat_conjugate(q_desired), q);
  const Eigen::Vector3d e = quat_log(q_error);
  // ω_d lives in D; the body sees it through the error rotation.
  const Eigen::Vector3d w_desired = quat_to_dcm(q_error) * desired_rate(p, v);
  const double wn = gains_.natural_frequency_rad_s;
  const double kp = wn * wn;
  const double kd = 2.0 * gains_.damping_ratio * wn;
  const Eigen::Matrix3d& j = dynamics_.spacecraft().inertia_kg_m2;
  const Eigen::Vector3d u = j * (-kp * e - kd * (w - w_desired)) + w.cross(j * w);
  return dynamics_.saturate(u);
}

double NadirPointingController::pointing_error(const State& x) {
  const Eigen::Vector3d boresight = quat_rotate(quat_normalize(x.segment<4>(kAttitude)),
                                                Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d to_centre = -x.segment<3>(kPosition).normalized();
  return std::atan2(boresight.cross(to_centre).norm(), boresight.dot(to_centre));
}

}  // namespace cffdi
