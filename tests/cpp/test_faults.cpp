#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cffdi/error.h"
#include "cffdi/faults.h"

namespace {

using cffdi::FaultKind;
using cffdi::FaultScenario;
using cffdi::IlluminationWindow;
using cffdi::PinholeCamera;

PinholeCamera test_camera() { return PinholeCamera::from_fov(640, 480, 0.5, 0.04); }

TEST(FaultsNames, RoundTripAndSummaryNames) {
  EXPECT_EQ(cffdi::fault_name(FaultKind::None), "none");
  EXPECT_EQ(cffdi::fault_name(FaultKind::DynamicScene), "dynamic_scene");
  EXPECT_EQ(cffdi::fault_name(FaultKind::SensorDamage), "sensor_damage");
  EXPECT_EQ(cffdi::fault_name(FaultKind::VisuallyDeprived), "visually_deprived");
  for (int k = 0; k < cffdi::kFaultKindCount; ++k) {
    const auto kind = static_cast<FaultKind>(k);
    EXPECT_EQ(cffdi::fault_from_name(cffdi::fault_name(kind)), kind);
  }
  EXPECT_THROW(cffdi::fault_from_name("broken_lens"), cffdi::InvalidArgument);
  EXPECT_THROW(cffdi::fault_from_name(""), cffdi::InvalidArgument);
}

TEST(FaultsSample, RejectsSeverityOutsideUnitInterval) {
  std::mt19937_64 rng(1);
  const auto cam = test_camera();
  for (const double s : {-0.01, 1.01, std::nan(""), HUGE_VAL}) {
    EXPECT_THROW(cffdi::sample_fault_scenario(FaultKind::SensorDamage, s, cam, {}, rng),
                 cffdi::InvalidArgument)
        << s;
  }
  IlluminationWindow inverted{0.9, 0.1};
  EXPECT_THROW(cffdi::sample_fault_scenario(FaultKind::VisuallyDeprived, 0.5, cam, inverted, rng),
               cffdi::InvalidArgument);
}

TEST(FaultsSample, NoneIsTheHealthyScenario) {
  std::mt19937_64 rng(2);
  const IlluminationWindow healthy{0.1, 0.9};
  const FaultScenario f =
      cffdi::sample_fault_scenario(FaultKind::None, 0.7, test_camera(), healthy, rng);
  EXPECT_EQ(f.kind, FaultKind::None);
  EXPECT_EQ(f.severity, 0.0);
  EXPECT_EQ(f.spin_rate_rad_s, 0.0);
  EXPECT_EQ(f.lens_radius_px, 0.0);
  EXPECT_EQ(f.spurious_rate, 0.0);
  EXPECT_EQ(f.stuck_pixels.rows(), 0);
  EXPECT_EQ(f.window.low, healthy.low);
  EXPECT_EQ(f.window.high, healthy.high);
  EXPECT_FALSE(f.in_lens(Eigen::Vector2d(320, 240)));
}

TEST(FaultsSample, SeverityZeroHasNoEffect) {
  const auto cam = test_camera();
  const IlluminationWindow healthy{0.08, 0.97};
  for (int k = 1; k < cffdi::kFaultKindCount; ++k) {
    std::mt19937_64 rng(3);
    const auto kind = static_cast<FaultKind>(k);
    const FaultScenario f = cffdi::sample_fault_scenario(kind, 0.0, cam, healthy, rng);
    EXPECT_EQ(f.kind, kind);
    EXPECT_EQ(f.spin_rate_rad_s, 0.0);
    EXPECT_EQ(f.lens_radius_px, 0.0);
    EXPECT_EQ(f.spurious_rate, 0.0);
    EXPECT_EQ(f.stuck_pixels.rows(), 0);
    EXPECT_EQ(f.window.low, healthy.low);
    EXPECT_EQ(f.window.high, healthy.high);
    EXPECT_FALSE(f.in_lens(f.lens_centre_px));
    const Eigen::Vector3d tau = cffdi::dynamic_scene_torque(
        f, Eigen::Vector3d(0.01, 0.02, 0.03), Eigen::Vector3d(0.0, 0.0, 0.005),
        Eigen::Vector3d(0.4, 0.5, 0.3).asDiagonal());
    EXPECT_EQ(tau, Eigen::Vector3d::Zero());
  }
}

TEST(FaultsSample, SameSeedSameDraw) {
  const auto cam = test_camera();
  for (int k = 0; k < cffdi::kFaultKindCount; ++k) {
    const auto kind = static_cast<FaultKind>(k);
    std::mt19937_64 a(42);
    std::mt19937_64 b(42);
    const FaultScenario fa = cffdi::sample_fault_scenario(kind, 0.8, cam, {}, a);
    const FaultScenario fb = cffdi::sample_fault_scenario(kind, 0.8, cam, {}, b);
    EXPECT_EQ(fa.spin_rate_rad_s, fb.spin_rate_rad_s);
    EXPECT_EQ(fa.lens_centre_px, fb.lens_centre_px);
    EXPECT_EQ(fa.lens_radius_px, fb.lens_radius_px);
    EXPECT_EQ(fa.stuck_pixels, fb.stuck_pixels);
    EXPECT_EQ(fa.window.low, fb.window.low);
    EXPECT_EQ(fa.window.high, fb.window.high);
    EXPECT_EQ(a(), b());  // the generators advanced alike
  }
  std::mt19937_64 a(1);
  std::mt19937_64 b(2);
  EXPECT_NE(cffdi::sample_fault_scenario(FaultKind::DynamicScene, 1.0, cam, {}, a).spin_rate_rad_s,
            cffdi::sample_fault_scenario(FaultKind::DynamicScene, 1.0, cam, {}, b).spin_rate_rad_s);
}

class FaultsRanges : public ::testing::TestWithParam<double> {};

TEST_P(FaultsRanges, DynamicSceneSpinRate) {
  const double s = GetParam();
  std::mt19937_64 rng(5);
  int positive = 0;
  double lo = HUGE_VAL, hi = 0.0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const auto f =
        cffdi::sample_fault_scenario(FaultKind::DynamicScene, s, test_camera(), {}, rng);
    const double m = std::abs(f.spin_rate_rad_s);
    EXPECT_GE(m, 0.25 * s * cffdi::kSevereSpinRate);
    EXPECT_LE(m, 1.0 * s * cffdi::kSevereSpinRate);
    lo = std::min(lo, m);
    hi = std::max(hi, m);
    positive += f.spin_rate_rad_s > 0.0;
  }
  // Both signs with equal odds (binomial, 5 sigma) and the whole range covered.
  EXPECT_NEAR(positive, n / 2, 5.0 * std::sqrt(n / 4.0));
  EXPECT_LT(lo, 0.26 * s * cffdi::kSevereSpinRate);
  EXPECT_GT(hi, 0.99 * s * cffdi::kSevereSpinRate);
}

TEST_P(FaultsRanges, SensorDamageDisc) {
  const double s = GetParam();
  const auto cam = test_camera();
  std::mt19937_64 rng(6);
  const double min_side = std::min(cam.width(), cam.height());
  for (int i = 0; i < 2000; ++i) {
    const auto f = cffdi::sample_fault_scenario(FaultKind::SensorDamage, s, cam, {}, rng);
    const double rho = f.lens_radius_px;
    EXPECT_GE(rho, 0.15 * s * min_side);
    EXPECT_LE(rho, 0.30 * s * min_side);
    EXPECT_GE(f.lens_centre_px.x(), -0.5 + rho);
    EXPECT_LE(f.lens_centre_px.x(), cam.width() - 0.5 - rho);
    EXPECT_GE(f.lens_centre_px.y(), -0.5 + rho);
    EXPECT_LE(f.lens_centre_px.y(), cam.height() - 0.5 - rho);
    EXPECT_DOUBLE_EQ(f.spurious_rate, s * cffdi::kSevereSpuriousRate);
    const double n_stuck = static_cast<double>(f.stuck_pixels.rows());
    EXPECT_GE(n_stuck, std::round(s * cffdi::kSevereStuckCount * 0.5));
    EXPECT_LE(n_stuck, std::round(s * cffdi::kSevereStuckCount * 1.0));
    for (Eigen::Index j = 0; j < f.stuck_pixels.rows(); ++j) {
      const Eigen::Vector2d p = f.stuck_pixels.row(j).transpose();
      EXPECT_TRUE(f.in_lens(p)) << p.transpose();
      EXPECT_TRUE(cam.in_image(p));
      EXPECT_EQ(p, Eigen::Vector2d(p.array().round()));  // whole pixels
    }
  }
}

TEST_P(FaultsRanges, VisuallyDeprivedWindow) {
  const double s = GetParam();
  const IlluminationWindow healthy{0.08, 0.97};
  std::mt19937_64 rng(7);
  for (int i = 0; i < 2000; ++i) {
    const auto f =
        cffdi::sample_fault_scenario(FaultKind::VisuallyDeprived, s, test_camera(), healthy, rng);
    EXPECT_GE(f.window.low, healthy.low + 0.25 * s - 1e-12);
    EXPECT_LE(f.window.low, healthy.low + 0.40 * s + 1e-12);
    EXPECT_GE(f.window.high, f.window.low + 0.05 - 1e-12);
    // Either the narrowed upper bound or the clamp at low + 0.05.
    const bool narrowed = f.window.high >= healthy.high - 0.40 * s - 1e-12 &&
                          f.window.high <= healthy.high - 0.25 * s + 1e-12;
    const bool clamped = std::abs(f.window.high - (f.window.low + 0.05)) < 1e-12;
    EXPECT_TRUE(narrowed || clamped) << f.window.low << " " << f.window.high;
  }
}

INSTANTIATE_TEST_SUITE_P(Severities, FaultsRanges,
                         ::testing::Values(0.1, cffdi::kMildSeverity, 0.7, 1.0));

TEST(FaultsSample, VisuallyDeprivedClampsTheUpperBound) {
  // A healthy window so narrow that the narrowed one would invert: high = low + 0.05.
  const IlluminationWindow healthy{0.4, 0.6};
  std::mt19937_64 rng(8);
  const auto f =
      cffdi::sample_fault_scenario(FaultKind::VisuallyDeprived, 1.0, test_camera(), healthy, rng);
  EXPECT_NEAR(f.window.high, f.window.low + 0.05, 1e-15);
}

TEST(FaultsLens, InLensIsTheClosedDisc) {
  FaultScenario f;
  f.kind = FaultKind::SensorDamage;
  f.lens_centre_px = Eigen::Vector2d(100.0, 50.0);
  f.lens_radius_px = 10.0;
  EXPECT_TRUE(f.in_lens(Eigen::Vector2d(100.0, 50.0)));
  EXPECT_TRUE(f.in_lens(Eigen::Vector2d(110.0, 50.0)));
  EXPECT_TRUE(f.in_lens(Eigen::Vector2d(106.0, 58.0)));
  EXPECT_FALSE(f.in_lens(Eigen::Vector2d(106.1, 58.1)));
  EXPECT_FALSE(f.in_lens(Eigen::Vector2d(0.0, 0.0)));
}

TEST(FaultsTorque, DynamicSceneDrivesTheSpinAboutZ) {
  FaultScenario f;
  f.kind = FaultKind::DynamicScene;
  f.severity = 1.0;
  f.spin_rate_rad_s = -0.2;
  const Eigen::Matrix3d inertia = Eigen::Vector3d(0.4, 0.5, 0.3).asDiagonal();
  const Eigen::Vector3d rate(0.01, -0.02, 0.05);
  const Eigen::Vector3d wheels(0.001, 0.002, 0.004);
  const Eigen::Vector3d tau = cffdi::dynamic_scene_torque(f, rate, wheels, inertia);
  EXPECT_EQ(tau.x(), 0.0);
  EXPECT_EQ(tau.y(), 0.0);
  EXPECT_NEAR(tau.z(), -0.004 + 0.3 * (-0.2 - 0.05) / cffdi::kSpinTimeConstant, 1e-15);
  // At the spin rate the disturbance only cancels the wheels.
  const Eigen::Vector3d at_spin(0.0, 0.0, -0.2);
  EXPECT_NEAR(cffdi::dynamic_scene_torque(f, at_spin, wheels, inertia).z(), -0.004, 1e-15);

  for (const FaultKind other :
       {FaultKind::None, FaultKind::SensorDamage, FaultKind::VisuallyDeprived}) {
    f.kind = other;
    EXPECT_EQ(cffdi::dynamic_scene_torque(f, rate, wheels, inertia), Eigen::Vector3d::Zero());
  }
}

}  // namespace

namespace {

TEST(FaultsValidate, SpuriousRateIsBoundedAndWindowsMustBeOpen) {
  FaultScenario f;
  EXPECT_NO_THROW(f.validate());
  f.spurious_rate = cffdi::kMaxSpuriousRate;
  EXPECT_NO_THROW(f.validate());
  f.spurious_rate = 1e9;  // took a minute a frame
  EXPECT_THROW(f.validate(), cffdi::InvalidArgument);
  f.spurious_rate = 0.0;
  f.kind = static_cast<FaultKind>(99);
  EXPECT_THROW(f.validate(), cffdi::InvalidArgument);
  f.kind = FaultKind::None;
  f.window.low = 0.99;  // above high: detects nothing, silently
  EXPECT_THROW(f.validate(), cffdi::InvalidArgument);
  EXPECT_THROW((IlluminationWindow{0.5, 0.5}.validate()), cffdi::InvalidArgument);
  EXPECT_NO_THROW(IlluminationWindow{}.validate());
  std::mt19937_64 rng(1);
  for (int k = 0; k < cffdi::kFaultKindCount; ++k) {
    EXPECT_NO_THROW(cffdi::sample_fault_scenario(static_cast<FaultKind>(k), 1.0, test_camera(),
                                                 IlluminationWindow{}, rng)
                        .validate());
  }
}

}  // namespace
