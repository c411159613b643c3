// Truth dynamics of the spacecraft relative to the asteroid, in the control-affine form of the
// paper's eq. (sys), x(t+1) = f(x) + g(x) u + w.
//
// Continuous time, in the asteroid frame A of geometry.h (treated as inertial):
//   dp/dt = v
//   dv/dt = -GM p / |p|^3 + a_srp,  a_srp = -(P_1AU / d^2) C_r (A / m) s  (s: unit vector to the sun)
//   dq/dt = 1/2 q ⊗ [0, ω]
//   dω/dt = J^-1 (u - ω × J ω)
// The torque u enters affinely: dx/dt = f_c(x) + g_c(x) u with g_c = [0; 0; 0; J^-1]. One step
// of fixed-step RK4 over dt (torque held constant) gives the discrete map; its f(x) is the step
// with u = 0 and g(x) its exact derivative in u at u = 0 (by automatic differentiation), so the
// affine form is exact to first order in u, while `step` integrates the full model.
// Torques are in the body frame, N m; the reaction wheels saturate each axis at max_torque_nm.
#pragma once

#include <Eigen/Core>
#include <random>

#include "cffdi/geometry.h"

namespace cffdi {

// Solar flux at 1 au over the speed of light (1361 W m^-2 / c).
inline constexpr double kSolarPressureAt1AU = 4.5398e-6;  // N m^-2

struct SpacecraftParams {
  double mass_kg = 20.0;
  Eigen::Matrix3d inertia_kg_m2 = Eigen::Vector3d(0.40, 0.50, 0.30).asDiagonal();
  Eigen::Vector3d max_torque_nm = Eigen::Vector3d::Constant(0.01);
  double srp_area_m2 = 0.3;
  double srp_reflectivity = 1.3;  // C_r: 1 absorbs everything, 2 mirrors everything

  // Throws InvalidArgument for a non-positive mass, a non-symmetric or non-positive-definite
  // inertia, non-positive torque limits, a negative SRP area or C_r outside [0, 2].
  void validate() const;
};

struct Environment {
  double gm_m3_s2 = 0.0;  // G M of the asteroid
  Eigen::Vector3d sun_direction = Eigen::Vector3d::UnitX();  // unit, in A, towards the sun
  double solar_distance_au = 1.0;
  bool solar_radiation_pressure = true;

  // Throws InvalidArgument for GM <= 0, a zero or non-finite sun direction or a non-positive
  // solar distance.
  void validate() const;
};

// The Jacobians of one RK4 step: x' ≈ step(x0, u0) + F (x - x0) + G (u - u0), in the raw
// 13-value state coordinates (the quaternion block of F is the derivative of the normalised
// quaternion).
struct StepJacobians {
  Eigen::Matrix<double, 13, 13> state;
  Eigen::Matrix<double, 13, 3> input;
};

class Dynamics {
 public:
  // Throws InvalidArgument for a non-positive mass, a non-symmetric or non-positive-definite
  // inertia, non-positive torque limits, GM <= 0 or a zero sun direction.
  Dynamics(const SpacecraftParams& spacecraft, const Environment& environment);

  const SpacecraftParams& spacecraft() const { return spacecraft_; }
  const Environment& environment() const { return environment_; }

  // The continuous-time right-hand side, torque applied as given (no saturation).
  State derivative(const State& x, const Eigen::Vector3d& torque) const;
  // Clips the commanded torque to the wheels' limits, scaling the whole vector so that its
  // direction is kept.
  Eigen::Vector3d saturate(const Eigen::Vector3d& torque) const;
  // One RK4 step of dt with the saturated torque held constant; the quaternion is renormalised.
  State step(const State& x, const Eigen::Vector3d& torque, double dt) const;
  // The same step followed by process noise w applied in the tangent space: x' = step ⊕ w.
  State step(const State& x, const Eigen::Vector3d& torque, double dt,
             const StateTangent& process_noise) const;
  // The same with an external disturbance torque (body frame, N m) that the wheels do not
  // limit, e.g. the dynamic-scene fault of faults.h: torque + disturbance drive the body.
  State step(const State& x, const Eigen::Vector3d& torque, double dt,
             const StateTangent& process_noise, const Eigen::Vector3d& disturbance) const;
  // f(x) and g(x) of the control-affine discrete form.
  State drift(const State& x, double dt) const;
  Eigen::Matrix<double, 13, 3> input_matrix(const State& x, double dt) const;
  // Exact Jacobians of `step` (unsaturated torque) at (x, torque).
  StepJacobians jacobians(const State& x, const Eigen::Vector3d& torque, double dt) const;
  // Rows 0..N of the trajectory from x0 under N torques (N x 3), one RK4 step of dt each.
  Eigen::Matrix<double, Eigen::Dynamic, 13> propagate(
      const State& x0, const Eigen::Matrix<double, Eigen::Dynamic, 3>& torques, double dt) const;

  // Invariants for tests and monitoring.
  double rotational_energy(const State& x) const;              // 1/2 ω^T J ω
  Eigen::Vector3d angular_momentum(const State& x) const;      // R(q) J ω, in A
  double orbital_energy(const State& x) const;                 // v^2/2 - GM/|p|
  Eigen::Vector3d solar_radiation_acceleration() const;        // a_srp, in A

 private:
  SpacecraftParams spacecraft_;
  Environment environment_;
  Eigen::Matrix3d inertia_inverse_;
  Eigen::Vector3d srp_acceleration_;
};

// Draws tangent-space process noise w ~ N(0, diag(sigma^2)) from a generator the caller owns.
StateTangent sample_process_noise(const StateTangent& sigma, std::mt19937_64& rng);

}  // namespace cffdi
