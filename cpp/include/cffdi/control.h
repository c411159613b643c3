// The nominal attitude controller: nadir pointing by quaternion feedback.
//
// The desired camera frame D keeps the optical axis on the asteroid's centre, with its y axis
// against the orbit normal n = p × v / |p × v| (so the image's rows run along the orbit normal
// and its columns along the track):
//   z_D = -p / |p|,  y_D = -n,  x_D = y_D × z_D.
// The law is a PD on the attitude error with gyroscopic compensation,
//   u = J (-k_p e - k_d (ω - ω_d)) + ω × J ω,   k_p = ω_n^2,  k_d = 2 ζ ω_n,
// where e = log(q_D^* ⊗ q) is the rotation vector of the body relative to D (body frame) and
// ω_d is the rate of D (the line-of-sight rate p × v / |p|^2, brought into the body frame).
// The output is saturated by Dynamics::saturate. Frames and quaternions: see geometry.h.
#pragma once

#include <Eigen/Core>

#include "cffdi/dynamics.h"
#include "cffdi/geometry.h"

namespace cffdi {

struct AttitudeGains {
  double natural_frequency_rad_s = 0.8;
  double damping_ratio = 0.9;

  // Throws InvalidArgument for non-positive or non-finite gains.
  void validate() const;
};

class NadirPointingController {
 public:
  // Throws InvalidArgument for non-positive gains.
  NadirPointingController(const Dynamics& dynamics, const AttitudeGains& gains);

  const AttitudeGains& gains() const { return gains_; }
  // The dynamics whose wheel limits saturate the torque.
  const Dynamics& dynamics() const { return dynamics_; }
  // Attitude of the desired frame D for a spacecraft at p with velocity v (both in A).
  Quaternion desired_attitude(const Eigen::Vector3d& position,
                              const Eigen::Vector3d& velocity) const;
  // Angular rate of D, expressed in D.
  Eigen::Vector3d desired_rate(const Eigen::Vector3d& position,
                               const Eigen::Vector3d& velocity) const;
  // The commanded body torque (saturated) for state x.
  Eigen::Vector3d torque(const State& x) const;
  // The reference state for x: same p and v, attitude D, rate ω_d (in the body frame of D).
  State reference(const State& x) const;
  // Angle between the optical axis and the direction to the asteroid's centre (rad).
  static double pointing_error(const State& x);

 private:
  Dynamics dynamics_;
  AttitudeGains gains_;
};

}  // namespace cffdi
