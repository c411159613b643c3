#include <gtest/gtest.h>

#include <cmath>

#include "cffdi/control.h"
#include "cffdi/error.h"

namespace cffdi {
namespace {

constexpr double kGm = 3.5;
constexpr double kDeg = M_PI / 180.0;

struct Loop {
  Dynamics dynamics;
  NadirPointingController controller;
};

Loop make_loop() {
  Environment env;
  env.gm_m3_s2 = kGm;
  const Dynamics d(SpacecraftParams{}, env);
  return {d, NadirPointingController(d, AttitudeGains{})};
}

State orbit_state() {
  const double r = 1000.0;
  return make_state({0, r, 0}, {0, 0, std::sqrt(kGm / r)}, quat_identity(), Eigen::Vector3d::Zero());
}

TEST(Control, DesiredFramePointsTheCameraAtTheCentre) {
  const Loop loop = make_loop();
  State x = loop.controller.reference(orbit_state());
  EXPECT_LT(NadirPointingController::pointing_error(x), 1e-12);
  // y_D is against the orbit normal p × v (+x here).
  const Eigen::Vector3d y = quat_rotate(x.segment<4>(kAttitude), Eigen::Vector3d::UnitY());
  EXPECT_TRUE(y.isApprox(-Eigen::Vector3d::UnitX(), 1e-12));
  // Its rate is the orbital rate about -y_D ... i.e. about the orbit normal.
  const double n = std::sqrt(kGm / 1e9);
  EXPECT_NEAR(x.segment<3>(kRate).norm(), n, 1e-12);
}

TEST(Control, SettlesATenDegreePointingErrorWithinTenSeconds) {
  const Loop loop = make_loop();
  for (const Eigen::Vector3d& axis : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0),
                                     Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1, -1, 1)}) {
    State x = loop.controller.reference(orbit_state());
    x = state_plus(x, (StateTangent() << Eigen::VectorXd::Zero(6), 10.0 * kDeg * axis.normalized(),
                       Eigen::Vector3d::Zero()).finished());
    const double dt = 0.02;
    double settled_at = -1.0;
    double worst_after = 0.0;
    for (int k = 0; k < 2000; ++k) {  // 40 s
      x = loop.dynamics.step(x, loop.controller.torque(x), dt);
      const double err = quat_angle_between(x.segment<4>(kAttitude),
                                            loop.controller.reference(x).segment<4>(kAttitude));
      if (settled_at < 0.0 && err < 0.1 * kDeg) settled_at = (k + 1) * dt;
      if (settled_at >= 0.0) worst_after = std::max(worst_after, err);
    }
    EXPECT_GT(settled_at, 0.0) << axis.transpose();
    EXPECT_LT(settled_at, 10.0) << axis.transpose();
    EXPECT_LT(worst_after, 0.1 * kDeg) << axis.transpose();  // no overshoot back out
  }
}

TEST(Control, TorqueRespectsTheWheelLimits) {
  const Loop loop = make_loop();
  State x = orbit_state();  // far from nadir: the law asks for much more than the wheels give
  const Eigen::Vector3d u = loop.controller.torque(x);
  EXPECT_LE(u.cwiseAbs().maxCoeff(), 0.01 + 1e-15);
  EXPECT_GT(u.norm(), 0.0);
}

TEST(Control, RejectsBadGains) {
  const Loop loop = make_loop();
  AttitudeGains g;
  g.damping_ratio = 0.0;
  EXPECT_THROW(NadirPointingController(loop.dynamics, g), InvalidArgument);
}

}  // namespace
}  // namespace cffdi
