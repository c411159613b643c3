#include "cffdi/dynamics.h"

#include <ceres/jet.h>

#include <Eigen/Eigenvalues>

#include <cmath>

#include "cffdi/error.h"

namespace cffdi {
namespace {

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Vec13 = Eigen::Matrix<T, 13, 1>;

// The right-hand side written once over the scalar type, so that the same code serves the
// simulation (double) and its exact Jacobians (ceres::Jet).
template <typename T>
Vec13<T> rhs(const Vec13<T>& x, const Vec3<T>& torque, double gm, const Eigen::Vector3d& a_srp,
             const Eigen::Matrix3d& inertia, const Eigen::Matrix3d& inertia_inverse) {
  using std::sqrt;
  const Vec3<T> p = x.template segment<3>(kPosition);
  const Vec3<T> v = x.template segment<3>(kVelocity);
  const T qw = x[kAttitude], qx = x[kAttitude + 1], qy = x[kAttitude + 2], qz = x[kAttitude + 3];
  const Vec3<T> w = x.template segment<3>(kRate);

  const T r2 = p.squaredNorm();
  const T r = sqrt(r2);
  Vec13<T> dx;
  dx.template segment<3>(kPosition) = v;
  dx.template segment<3>(kVelocity) = -gm / (r2 * r) * p + a_srp.template cast<T>();
  // 1/2 q ⊗ [0, ω]
  dx[kAttitude] = T(-0.5) * (qx * w[0] + qy * w[1] + qz * w[2]);
  dx[kAttitude + 1] = T(0.5) * (qw * w[0] + qy * w[2] - qz * w[1]);
  dx[kAttitude + 2] = T(0.5) * (qw * w[1] + qz * w[0] - qx * w[2]);
  dx[kAttitude + 3] = T(0.5) * (qw * w[2] + qx * w[1] - qy * w[0]);
  const Vec3<T> jw = inertia.template cast<T>() * w;
  dx.template segment<3>(kRate) = inertia_inverse.template cast<T>() * (torque - w.cross(jw));
  return dx;
}

template <typename T>
Vec13<T> rk4(const Vec13<T>& x, const Vec3<T>& torque, double dt, double gm,
             const Eigen::Vector3d& a_srp, const Eigen::Matrix3d& inertia,
             const Eigen::Matrix3d& inertia_inverse) {
  const T h(dt);
  const Vec13<T> k1 = rhs<T>(x, torque, gm, a_srp, inertia, inertia_inverse);
  const Vec13<T> k2 = rhs<T>(x + T(0.5) * h * k1, torque, gm, a_srp, inertia, inertia_inverse);
  const Vec13<T> k3 = rhs<T>(x + T(0.5) * h * k2, torque, gm, a_srp, inertia, inertia_inverse);
  const Vec13<T> k4 = rhs<T>(x + h * k3, torque, gm, a_srp, inertia, inertia_inverse);
  Vec13<T> out = x + h / T(6.0) * (k1 + T(2.0) * k2 + T(2.0) * k3 + k4);
  using std::sqrt;
  const T qn = sqrt(out.template segment<4>(kAttitude).squaredNorm());
  out.template segment<4>(kAttitude) /= qn;
  return out;
}

void check_state(const State& x) {
  CFFDI_CHECK(x.allFinite(), "state must be finite");
  CFFDI_CHECK(x.segment<3>(kPosition).norm() > 0.0, "state position must be non-zero");
  CFFDI_CHECK(std::abs(x.segment<4>(kAttitude).norm() - 1.0) < 1e-6,
              "state quaternion must have unit norm, got " << x.segment<4>(kAttitude).norm());
}

void check_dt(double dt) {
  CFFDI_CHECK(std::isfinite(dt) && dt > 0.0, "dt must be positive and finite, got " << dt);
}

}  // namespace

void SpacecraftParams::validate() const {
  CFFDI_CHECK(std::isfinite(mass_kg) && mass_kg > 0.0, "mass_kg must be positive, got " << mass_kg);
  const Eigen::Matrix3d& j = inertia_kg_m2;
  CFFDI_CHECK(j.allFinite() && (j - j.transpose()).norm() <= 1e-12 * j.norm(),
              "inertia_kg_m2 must be finite and symmetric");
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(j);
  CFFDI_CHECK(eig.eigenvalues().minCoeff() > 0.0, "inertia_kg_m2 must be positive definite");
  CFFDI_CHECK(max_torque_nm.allFinite() && max_torque_nm.minCoeff() > 0.0,
              "max_torque_nm must be positive on every axis");
  CFFDI_CHECK(std::isfinite(srp_area_m2) && srp_area_m2 >= 0.0,
              "srp_area_m2 must be finite and non-negative, got " << srp_area_m2);
  CFFDI_CHECK(std::isfinite(srp_reflectivity) && srp_reflectivity >= 0.0 && srp_reflectivity <= 2.0,
              "srp_reflectivity must lie in [0, 2], got " << srp_reflectivity);
}

void Environment::validate() const {
  CFFDI_CHECK(std::isfinite(gm_m3_s2) && gm_m3_s2 > 0.0, "gm_m3_s2 must be positive, got " << gm_m3_s2);
  CFFDI_CHECK(sun_direction.allFinite() && sun_direction.norm() > 1e-12,
              "sun_direction must be a non-zero vector");
  CFFDI_CHECK(std::isfinite(solar_distance_au) && solar_distance_au > 0.0,
              "solar_distance_au must be positive, got " << solar_distance_au);
}

Dynamics::Dynamics(const SpacecraftParams& spacecraft, const Environment& environment)
    : spacecraft_(spacecraft), environment_(environment) {
  spacecraft_.validate();
  environment_.validate();
  environment_.sun_direction.normalize();
  inertia_inverse_ = spacecraft_.inertia_kg_m2.inverse();
  srp_acceleration_.setZero();
  if (environment.solar_radiation_pressure) {
    const double d = environment.solar_distance_au;
    srp_acceleration_ = -(kSolarPressureAt1AU / (d * d)) * spacecraft.srp_reflectivity *
                        spacecraft.srp_area_m2 / spacecraft.mass_kg * environment_.sun_direction;
  }
}

State Dynamics::derivative(const State& x, const Eigen::Vector3d& torque) const {
  check_state(x);
  return rhs<double>(x, torque, environment_.gm_m3_s2, srp_acceleration_,
                     spacecraft_.inertia_kg_m2, inertia_inverse_);
}

Eigen::Vector3d Dynamics::saturate(const Eigen::Vector3d& torque) const {
  CFFDI_CHECK(torque.allFinite(), "torque must be finite");
  const double ratio = (torque.cwiseAbs().array() / spacecraft_.max_torque_nm.array()).maxCoeff();
  return ratio > 1.0 ? Eigen::Vector3d(torque / ratio) : torque;
}

State Dynamics::step(const State& x, const Eigen::Vector3d& torque, double dt) const {
  check_state(x);
  check_dt(dt);
  return rk4<double>(x, saturate(torque), dt, environment_.gm_m3_s2, srp_acceleration_,
                     spacecraft_.inertia_kg_m2, inertia_inverse_);
}

State Dynamics::step(const State& x, const Eigen::Vector3d& torque, double dt,
                     const StateTangent& process_noise) const {
  CFFDI_CHECK(process_noise.allFinite(), "process_noise must be finite");
  return state_plus(step(x, torque, dt), process_noise);
}

State Dynamics::step(const State& x, const Eigen::Vector3d& torque, double dt,
                     const StateTangent& process_noise, const Eigen::Vector3d& disturbance) const {
  check_state(x);
  check_dt(dt);
  CFFDI_CHECK(process_noise.allFinite(), "process_noise must be finite");
  CFFDI_CHECK(disturbance.allFinite(), "disturbance must be finite");
  const Eigen::Vector3d total = saturate(torque) + disturbance;
  return state_plus(rk4<double>(x, total, dt, environment_.gm_m3_s2, srp_acceleration_,
                                spacecraft_.inertia_kg_m2, inertia_inverse_),
                    process_noise);
}

State Dynamics::drift(const State& x, double dt) const {
  return step(x, Eigen::Vector3d::Zero(), dt);
}

Eigen::Matrix<double, 13, 3> Dynamics::input_matrix(const State& x, double dt) const {
  return jacobians(x, Eigen::Vector3d::Zero(), dt).input;
}

StepJacobians Dynamics::jacobians(const State& x, const Eigen::Vector3d& torque, double dt) const {
  check_state(x);
  check_dt(dt);
  CFFDI_CHECK(torque.allFinite(), "torque must be finite");
  using Jet = ceres::Jet<double, 16>;
  Vec13<Jet> xj;
  Vec3<Jet> uj;
  for (int i = 0; i < 13; ++i) xj[i] = Jet(x[i], i);
  for (int i = 0; i < 3; ++i) uj[i] = Jet(torque[i], 13 + i);
  const Vec13<Jet> out = rk4<Jet>(xj, uj, dt, environment_.gm_m3_s2, srp_acceleration_,
                                  spacecraft_.inertia_kg_m2, inertia_inverse_);
  StepJacobians jac;
  for (int i = 0; i < 13; ++i) {
    jac.state.row(i) = out[i].v.head<13>().transpose();
    jac.input.row(i) = out[i].v.tail<3>().transpose();
  }
  return jac;
}

Eigen::Matrix<double, Eigen::Dynamic, 13> Dynamics::propagate(
    const State& x0, const Eigen::Matrix<double, Eigen::Dynamic, 3>& torques, double dt) const {
  Eigen::Matrix<double, Eigen::Dynamic, 13> out(torques.rows() + 1, 13);
  State x = x0;
  out.row(0) = x.transpose();
  for (Eigen::Index k = 0; k < torques.rows(); ++k) {
    x = step(x, torques.row(k).transpose(), dt);
    out.row(k + 1) = x.transpose();
  }
  return out;
}

double Dynamics::rotational_energy(const State& x) const {
  const Eigen::Vector3d w = x.segment<3>(kRate);
  return 0.5 * w.dot(spacecraft_.inertia_kg_m2 * w);
}

Eigen::Vector3d Dynamics::angular_momentum(const State& x) const {
  return quat_to_rotation(x.segment<4>(kAttitude)) *
         (spacecraft_.inertia_kg_m2 * x.segment<3>(kRate));
}

double Dynamics::orbital_energy(const State& x) const {
  return 0.5 * x.segment<3>(kVelocity).squaredNorm() -
         environment_.gm_m3_s2 / x.segment<3>(kPosition).norm();
}

Eigen::Vector3d Dynamics::solar_radiation_acceleration() const { return srp_acceleration_; }

StateTangent sample_process_noise(const StateTangent& sigma, std::mt19937_64& rng) {
  CFFDI_CHECK(sigma.allFinite() && sigma.minCoeff() >= 0.0,
              "process noise sigma must be finite and non-negative");
  std::normal_distribution<double> normal(0.0, 1.0);
  StateTangent w;
  for (int i = 0; i < 12; ++i) w[i] = sigma[i] * normal(rng);
  return w;
}

}  // namespace cffdi
