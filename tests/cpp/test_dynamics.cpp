#include <gtest/gtest.h>

#include <cmath>

#include "cffdi/dynamics.h"
#include "cffdi/error.h"

namespace cffdi {
namespace {

// The default body of the scenarios: about 3.5 m^3 s^-2 for a 340 m Apophis at 2.6 g/cm^3.
constexpr double kGm = 3.5;

Dynamics make_dynamics(bool srp = true) {
  Environment env;
  env.gm_m3_s2 = kGm;
  env.solar_radiation_pressure = srp;
  return Dynamics(SpacecraftParams{}, env);
}

State circular_state(double radius, const Eigen::Vector3d& rate) {
  const double speed = std::sqrt(kGm / radius);
  return make_state({0, radius, 0}, {0, 0, speed}, quat_exp(Eigen::Vector3d(0.2, -0.4, 0.1)), rate);
}

TEST(Dynamics, TorqueFreeBodyKeepsMomentumAndEnergyOver1e4Steps) {
  const Dynamics d = make_dynamics();
  State x = circular_state(1000.0, {0.3, -0.2, 0.25});  // tumbling about no principal axis
  const Eigen::Vector3d h0 = d.angular_momentum(x);
  const double e0 = d.rotational_energy(x);
  for (int k = 0; k < 10000; ++k) x = d.step(x, Eigen::Vector3d::Zero(), 0.01);
  // RK4's local error at |ω| dt ~ 5e-3 is ~1e-13 per step; 1e-9 relative leaves room for
  // round-off accumulated over the 10^4 steps and the quaternion renormalisation.
  EXPECT_LT((d.angular_momentum(x) - h0).norm() / h0.norm(), 1e-9);
  EXPECT_LT(std::abs(d.rotational_energy(x) - e0) / e0, 1e-9);
}

TEST(Dynamics, KeplerOrbitKeepsItsEnergyWithoutSrp) {
  const Dynamics d = make_dynamics(false);
  State x = circular_state(1000.0, Eigen::Vector3d::Zero());
  const double e0 = d.orbital_energy(x);
  for (int k = 0; k < 10000; ++k) x = d.step(x, Eigen::Vector3d::Zero(), 1.0);
  EXPECT_LT(std::abs(d.orbital_energy(x) - e0) / std::abs(e0), 1e-10);
  EXPECT_NEAR(x.segment<3>(kPosition).norm(), 1000.0, 1e-6);
}

TEST(Dynamics, Rk4ErrorFallsAtFourthOrder) {
  const Dynamics d = make_dynamics();
  const State x0 = circular_state(400.0, {0.8, -0.5, 0.6});
  const Eigen::Vector3d torque(0.004, -0.003, 0.002);
  const double horizon = 8.0;
  auto integrate = [&](int steps) {
    State x = x0;
    for (int k = 0; k < steps; ++k) x = d.step(x, torque, horizon / steps);
    return x;
  };
  const State reference = integrate(3200);
  double previous = 0.0;
  for (int steps : {50, 100, 200}) {
    const double error = state_difference(integrate(steps), reference).norm();
    if (previous > 0.0) {
      const double order = std::log2(previous / error);
      EXPECT_GT(order, 3.7) << steps << " steps";
      EXPECT_LT(order, 4.3) << steps << " steps";
    }
    previous = error;
  }
}

TEST(Dynamics, JacobiansMatchCentralDifferences) {
  const Dynamics d = make_dynamics();
  const State x = circular_state(800.0, {0.1, 0.2, -0.3});
  const Eigen::Vector3d u(0.002, -0.001, 0.003);
  const double dt = 0.05;
  const StepJacobians j = d.jacobians(x, u, dt);
  for (int i = 0; i < 13; ++i) {
    State dx = State::Zero();
    const double h = 1e-6 * std::max(1.0, std::abs(x[i]));
    dx[i] = h;
    State plus = x + dx, minus = x - dx;
    // step() checks unit quaternions; perturbing a quaternion entry is checked through the
    // input Jacobian instead, whose perturbations stay on the manifold.
    if (i >= kAttitude && i < kAttitude + 4) continue;
    const State numeric = (d.step(plus, u, dt) - d.step(minus, u, dt)) / (2 * h);
    EXPECT_LT((numeric - j.state.col(i)).norm(), 1e-6 * std::max(1.0, numeric.norm())) << i;
  }
  // Quaternion columns: along on-manifold perturbations x ⊕ (±ε e_i), F maps the raw change.
  for (int i = 0; i < 3; ++i) {
    StateTangent e = StateTangent::Zero();
    e[kTangentAttitude + i] = 1e-6;
    const State plus = state_plus(x, e), minus = state_plus(x, -e);
    const State numeric = d.step(plus, u, dt) - d.step(minus, u, dt);
    const State predicted = j.state * (plus - minus);
    EXPECT_LT((numeric - predicted).norm(), 1e-12) << i;
  }
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector3d du = Eigen::Vector3d::Zero();
    du[i] = 1e-6;
    const State numeric = (d.step(x, u + du, dt) - d.step(x, u - du, dt)) / 2e-6;
    EXPECT_LT((numeric - j.input.col(i)).norm(), 1e-7) << i;
  }
}

TEST(Dynamics, ControlAffineFormIsExactToFirstOrder) {
  const Dynamics d = make_dynamics();
  const State x = circular_state(1000.0, {0.05, -0.02, 0.01});
  const double dt = 0.1;
  const State f = d.drift(x, dt);
  const Eigen::Matrix<double, 13, 3> g = d.input_matrix(x, dt);
  double previous = 0.0;
  for (double scale : {4e-3, 2e-3, 1e-3}) {
    const Eigen::Vector3d u = scale * Eigen::Vector3d(1.0, -0.5, 0.8);
    const double residual = (d.step(x, u, dt) - (f + g * u)).norm();
    if (previous > 0.0) {
      EXPECT_GT(previous / residual, 3.5);  // O(|u|^2): halving u quarters it
    }
    previous = residual;
  }
  // The torque drives only the rate and, through it, the attitude.
  EXPECT_LT(g.topRows<6>().norm(), 1e-15);
  EXPECT_NEAR(g(kRate + 1, 1), dt / 0.5, 1e-3 * dt / 0.5);
}

TEST(Dynamics, SaturationKeepsTheDirection) {
  const Dynamics d = make_dynamics();
  const Eigen::Vector3d u(0.05, -0.02, 0.0);
  const Eigen::Vector3d s = d.saturate(u);
  EXPECT_NEAR(s.cwiseAbs().maxCoeff(), 0.01, 1e-15);
  EXPECT_NEAR(s.normalized().dot(u.normalized()), 1.0, 1e-15);
  EXPECT_TRUE(d.saturate(Eigen::Vector3d(0.001, 0, 0)).isApprox(Eigen::Vector3d(0.001, 0, 0)));
}

TEST(Dynamics, DisturbanceTorqueBypassesTheWheelLimits) {
  const Dynamics d = make_dynamics();
  const State x = circular_state(1000.0, Eigen::Vector3d::Zero());
  const Eigen::Vector3d big(0.0, 0.0, 0.05);  // five times the wheels' limit
  const State wheels_only = d.step(x, big, 0.1);
  const State disturbed = d.step(x, Eigen::Vector3d::Zero(), 0.1, StateTangent::Zero(), big);
  EXPECT_NEAR(wheels_only[kRate + 2], 0.01 / 0.3 * 0.1, 1e-9);
  EXPECT_NEAR(disturbed[kRate + 2], 0.05 / 0.3 * 0.1, 1e-9);
  // Wheel torque and disturbance add.
  const State both = d.step(x, big, 0.1, StateTangent::Zero(), big);
  EXPECT_NEAR(both[kRate + 2], 0.06 / 0.3 * 0.1, 1e-9);
}

TEST(Dynamics, SrpPushesAwayFromTheSun) {
  const Dynamics d = make_dynamics();
  const Eigen::Vector3d a = d.solar_radiation_acceleration();
  EXPECT_LT(a.x(), 0.0);
  EXPECT_NEAR(a.norm(), kSolarPressureAt1AU * 1.3 * 0.3 / 20.0, 1e-18);
}

TEST(Dynamics, ProcessNoiseIsSeededAndScaled) {
  StateTangent sigma = StateTangent::Constant(2.0);
  std::mt19937_64 a(42), b(42);
  EXPECT_TRUE(sample_process_noise(sigma, a).isApprox(sample_process_noise(sigma, b)));
  EXPECT_THROW(sample_process_noise(-sigma, a), InvalidArgument);
}

TEST(Dynamics, RejectsBadParametersAndStates) {
  Environment env;
  env.gm_m3_s2 = kGm;
  SpacecraftParams bad_mass;
  bad_mass.mass_kg = 0.0;
  EXPECT_THROW(Dynamics(bad_mass, env), InvalidArgument);
  SpacecraftParams bad_inertia;
  bad_inertia.inertia_kg_m2(0, 0) = -1.0;
  EXPECT_THROW(Dynamics(bad_inertia, env), InvalidArgument);
  EXPECT_THROW(Dynamics(SpacecraftParams{}, Environment{}), InvalidArgument);  // GM = 0
  const Dynamics d = make_dynamics();
  State x = circular_state(1000.0, Eigen::Vector3d::Zero());
  EXPECT_THROW(d.step(x, Eigen::Vector3d::Zero(), 0.0), InvalidArgument);
  x[kAttitude] = 3.0;
  EXPECT_THROW(d.step(x, Eigen::Vector3d::Zero(), 0.1), InvalidArgument);
  x = circular_state(1000.0, Eigen::Vector3d::Zero());
  x[0] = std::nan("");
  EXPECT_THROW(d.step(x, Eigen::Vector3d::Zero(), 0.1), InvalidArgument);
}

}  // namespace
}  // namespace cffdi
