#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "cffdi/error.h"
#include "cffdi/reliability.h"

namespace {

using cffdi::FrameRecord;
using cffdi::LandmarkMap;
using cffdi::PinholeCamera;
using cffdi::ReliabilityContext;
using cffdi::ReliabilityRegistry;
using cffdi::State;
using Points = Eigen::Matrix<double, Eigen::Dynamic, 3>;
using Pixels = Eigen::Matrix<double, Eigen::Dynamic, 2>;
using Window = std::vector<const FrameRecord*>;

PinholeCamera test_camera() { return PinholeCamera::from_fov(512, 512, 30.0 * M_PI / 180.0, 0.04); }

LandmarkMap test_map() {
  Points p(5, 3);
  p << 10, 20, 1000,  //
      -30, 5, 800,    //
      50, -40, 1200,  //
      0, 0, -500,     // behind a camera at the origin looking along +z
      100, 100, 900;
  Points n = Points::Zero(5, 3);
  n.col(2).setConstant(-1.0);
  return LandmarkMap(p, n, Eigen::VectorXd::Constant(5, 0.5));
}

// Rotation matrices R(q) (body to asteroid) written out, independent of the library's maths.
Eigen::Matrix3d rot_y(double a) {
  Eigen::Matrix3d r;
  r << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return r;
}
Eigen::Matrix3d rot_z(double a) {
  Eigen::Matrix3d r;
  r << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return r;
}

FrameRecord frame(const State& estimate, std::vector<int> landmarks, double t = 0.0) {
  FrameRecord f;
  f.time_s = t;
  f.estimate = estimate;
  f.landmarks = std::move(landmarks);
  f.pixels = Pixels::Zero(static_cast<Eigen::Index>(f.landmarks.size()), 2);
  return f;
}

State state(const Eigen::Vector3d& p, const Eigen::Vector3d& v, const Eigen::Vector3d& rotvec,
            const Eigen::Vector3d& w) {
  return cffdi::make_state(p, v, cffdi::quat_exp(rotvec), w);
}

const State kRest = state({0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0});

class ReliabilityTests : public ::testing::Test {
 protected:
  LandmarkMap map = test_map();
  PinholeCamera camera = test_camera();
  ReliabilityContext context{&map, &camera};
};

TEST_F(ReliabilityTests, FeatureCountCountsDistinctAssociatedLandmarks) {
  const auto test = cffdi::make_feature_count_test();
  EXPECT_EQ(test->name(), "feature_count");
  EXPECT_TRUE(test->higher_is_healthy());
  const FrameRecord a = frame(kRest, {0, 2, -1, 4, -1});
  const FrameRecord b = frame(kRest, {0, 0, 2});
  const FrameRecord none = frame(kRest, {-1, -1});
  EXPECT_EQ(test->statistic({&none, &a}, context), 3.0);
  EXPECT_EQ(test->statistic({&a, &b}, context), 2.0);
  EXPECT_EQ(test->statistic({&a, &none}, context), 0.0);
}

TEST_F(ReliabilityTests, StationaryPixelsCountsDetectionsThatDidNotMove) {
  const auto test = cffdi::make_stationary_pixels_test(0.05);
  EXPECT_FALSE(test->higher_is_healthy());
  FrameRecord before = frame(kRest, {-1, -1, -1, -1, -1});
  before.pixels << 10, 10, 20, 20, 30.04, 30, 50, 50, 50.02, 50;
  FrameRecord now = frame(kRest, {-1, -1, -1, -1, -1, -1});
  now.pixels << 10.02, 10.0,  // 0.02 px: stationary
      20.1, 20.0,             // 0.1 px: moved
      30.0, 30.0,             // 0.04 px: stationary
      100, 100,               // new
      50.0, 50.049,           // 0.049 px from (50, 50): stationary, counted once
      20.0, 20.06;            // 0.06 px: moved
  EXPECT_EQ(test->statistic({&before, &now}, context), 3.0);
  EXPECT_EQ(test->statistic({&now, &now}, context), 6.0);
  const FrameRecord empty = frame(kRest, {});
  EXPECT_EQ(test->statistic({&empty, &now}, context), 0.0);
  EXPECT_EQ(test->statistic({&now, &empty}, context), 0.0);
  EXPECT_THROW(cffdi::make_stationary_pixels_test(-0.1), cffdi::InvalidArgument);
}

TEST_F(ReliabilityTests, StationaryPixelsMatchesTheQuadraticCount) {
  // Many detections in a narrow column, so that the sorted sweep has long bands to walk.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(100.0, 100.5), v(0.0, 20.0);
  FrameRecord before = frame(kRest, std::vector<int>(300, -1));
  FrameRecord now = frame(kRest, std::vector<int>(300, -1));
  for (int i = 0; i < 300; ++i) {
    before.pixels.row(i) << u(rng), v(rng);
    now.pixels.row(i) << u(rng), v(rng);
  }
  int expected = 0;
  for (int i = 0; i < 300; ++i) {
    for (int j = 0; j < 300; ++j) {
      if ((now.pixels.row(i) - before.pixels.row(j)).norm() <= 0.05) {
        ++expected;
        break;
      }
    }
  }
  ASSERT_GT(expected, 10);
  EXPECT_EQ(cffdi::make_stationary_pixels_test(0.05)->statistic({&before, &now}, context),
            expected);
}

TEST_F(ReliabilityTests, EgoMotion) {
  const FrameRecord old = frame(kRest, {});
  const FrameRecord now = frame(state({5, 5, 5}, {1, 2, 2}, {0.1, 0, 0}, {0.001, 0, 0.002}), {});
  EXPECT_NEAR(cffdi::make_ego_motion_test()->statistic({&old, &now}, context),
              3.0 + std::sqrt(2.0) * 512.0 * std::sqrt(5e-6), 1e-12);
}

// The blur streak of a camera-frame point moving at pc_dot: t_exp |d(u, v)/dt|.
double streak(const Eigen::Vector3d& pc, const Eigen::Vector3d& pc_dot, double f, double t) {
  const double du = f * (pc_dot.x() * pc.z() - pc.x() * pc_dot.z()) / (pc.z() * pc.z());
  const double dv = f * (pc_dot.y() * pc.z() - pc.y() * pc_dot.z()) / (pc.z() * pc.z());
  return t * std::hypot(du, dv);
}

TEST_F(ReliabilityTests, SharpnessIsTheMeanBlurStreak) {
  const Eigen::Vector3d p(1, 2, 3), v(0.5, -0.2, 0.1), w(0.01, -0.02, 0.1);
  const double angle = 0.3;
  const FrameRecord old = frame(kRest, {});
  // Landmarks 0 and 1 in view; 3 is behind (adds no streak but counts in s1); -1 is ignored.
  const FrameRecord now = frame(state(p, v, {0, angle, 0}, w), {0, 1, 3, -1});
  const Eigen::Matrix3d t = rot_y(angle).transpose();
  double sum = 0.0;
  for (const int id : {0, 1}) {
    const Eigen::Vector3d pc = t * (map.points.row(id).transpose() - p);
    ASSERT_GT(pc.z(), 0.0);
    // The landmark is fixed in A: d/dt T (q - p) = -ω × T (q - p) - T v.
    const Eigen::Vector3d pc_dot = -w.cross(pc) - t * v;
    sum += streak(pc, pc_dot, camera.fx(), camera.exposure_s());
  }
  const Eigen::Vector3d behind = t * (map.points.row(3).transpose() - p);
  ASSERT_LT(behind.z(), 0.0);
  EXPECT_NEAR(cffdi::make_sharpness_test()->statistic({&old, &now}, context), sum / 3.0, 1e-12);
  const FrameRecord empty = frame(state(p, v, {0, angle, 0}, w), {-1});
  EXPECT_EQ(cffdi::make_sharpness_test()->statistic({&old, &empty}, context), 0.0);
}

TEST_F(ReliabilityTests, OpticalFlowIsTheMeanDisplacementOverTheCommonLandmarks) {
  const Eigen::Vector3d p_old(0, 0, 0), p_now(2, -1, 0);
  const double yaw = 0.01;
  const FrameRecord old = frame(state(p_old, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}), {0, 1, 2});
  const FrameRecord now = frame(state(p_now, {0, 0, 0}, {0, 0, yaw}, {0, 0, 0}), {1, 2, 4, -1});
  const auto pixel = [this](const Eigen::Vector3d& pc) {
    return Eigen::Vector2d(camera.fx() * pc.x() / pc.z() + camera.cx(),
                           camera.fy() * pc.y() / pc.z() + camera.cy());
  };
  double sum = 0.0;
  for (const int id : {1, 2}) {
    const Eigen::Vector3d q = map.points.row(id).transpose();
    sum += (pixel(rot_z(yaw).transpose() * (q - p_now)) - pixel(q - p_old)).norm();
  }
  // s1 = |Q_k| = 3 (landmarks 1, 2, 4) divides, not the size of the intersection.
  EXPECT_NEAR(cffdi::make_optical_flow_test()->statistic({&old, &now}, context), sum / 3.0, 1e-12);
  const FrameRecord disjoint = frame(kRest, {3, 4});
  EXPECT_EQ(cffdi::make_optical_flow_test()->statistic({&old, &disjoint}, context), 0.0);
  const FrameRecord empty = frame(kRest, {});
  EXPECT_EQ(cffdi::make_optical_flow_test()->statistic({&old, &empty}, context), 0.0);
}

TEST_F(ReliabilityTests, InterframeIsTheNormOfTheStateDifference) {
  const FrameRecord old = frame(state({0, 0, 0}, {0.1, 0, 0}, {0, 0, 0}, {0, 0, 0.01}), {});
  const FrameRecord now = frame(state({3, 4, 0}, {0.1, 0.1, 0}, {0.2, 0, 0}, {0, 0, 0.03}), {});
  EXPECT_NEAR(cffdi::make_interframe_test()->statistic({&old, &now}, context),
              std::sqrt(9.0 + 16.0 + 0.01 + 0.04 + 0.0004), 1e-12);
  EXPECT_EQ(cffdi::make_interframe_test()->statistic({&now, &now}, context), 0.0);
}

TEST_F(ReliabilityTests, InterframeWeightsTheTangentBlocks) {
  const FrameRecord old = frame(state({0, 0, 0}, {0.1, 0, 0}, {0, 0, 0}, {0, 0, 0.01}), {});
  const FrameRecord now = frame(state({3, 4, 0}, {0.1, 0.1, 0}, {0.2, 0, 0}, {0, 0, 0.03}), {});
  const auto weighted = cffdi::make_interframe_test(Eigen::Vector4d(0.02, 1.0, 1.0, 0.1));
  EXPECT_NEAR(weighted->statistic({&old, &now}, context),
              std::sqrt(0.02 * 0.02 * 25.0 + 0.01 + 0.04 + 0.01 * 0.0004), 1e-12);
  EXPECT_THROW(cffdi::make_interframe_test(Eigen::Vector4d::Zero()), cffdi::InvalidArgument);
  EXPECT_THROW(cffdi::make_interframe_test(Eigen::Vector4d(-1, 1, 1, 1)), cffdi::InvalidArgument);
}

TEST_F(ReliabilityTests, TwoFrameTestsNeedTwoFrames) {
  const FrameRecord f = frame(kRest, {0});
  for (const auto& test : {cffdi::make_stationary_pixels_test(0.05), cffdi::make_optical_flow_test(),
                           cffdi::make_interframe_test()}) {
    EXPECT_THROW(test->statistic({&f}, context), cffdi::InvalidArgument) << test->name();
  }
  EXPECT_EQ(cffdi::make_feature_count_test()->statistic({&f}, context), 1.0);
}

TEST_F(ReliabilityTests, FramesAreChecked) {
  FrameRecord mismatched = frame(kRest, {0, 1});
  mismatched.pixels.resize(3, 2);
  const FrameRecord out_of_range = frame(kRest, {0, 5});
  const FrameRecord ok = frame(kRest, {0});
  for (const auto& test : {cffdi::make_feature_count_test(), cffdi::make_sharpness_test(),
                           cffdi::make_optical_flow_test()}) {
    EXPECT_THROW(test->statistic({&ok, &mismatched}, context), cffdi::InvalidArgument);
    EXPECT_THROW(test->statistic({&ok, &out_of_range}, context), cffdi::InvalidArgument);
  }
  const ReliabilityContext no_map{nullptr, &camera};
  EXPECT_THROW(cffdi::make_sharpness_test()->statistic({&ok, &ok}, no_map), cffdi::InvalidArgument);
  const ReliabilityContext no_camera{&map, nullptr};
  EXPECT_THROW(cffdi::make_ego_motion_test()->statistic({&ok, &ok}, no_camera),
               cffdi::InvalidArgument);
}

TEST_F(ReliabilityTests, PaperRegistryNormalisesEveryTest) {
  const ReliabilityRegistry registry = ReliabilityRegistry::paper();
  EXPECT_EQ(registry.window(), 2);
  EXPECT_EQ(registry.size(), 6);
  EXPECT_EQ(registry.names(),
            (std::vector<std::string>{"feature_count", "stationary_pixels", "ego_motion",
                                      "sharpness", "optical_flow", "interframe"}));
  const cffdi::ReliabilityConfig config;
  EXPECT_EQ(registry.scales(), Eigen::VectorXd(config.scales));

  FrameRecord old = frame(state({0, 0, 0}, {0.1, 0, 0}, {0, 0, 0}, {0, 0, 0.01}), {0, 1, 2, -1});
  old.pixels << 300, 200, 250, 260, 270, 240, 100, 100;
  FrameRecord now = frame(state({1, 0, 0}, {0.1, 0, 0}, {0, 0, 0.001}, {0, 0, 0.01}), {0, 1, -1});
  now.pixels << 299, 200, 250, 259, 100.0, 100;  // the last one stuck
  const Eigen::VectorXd s = registry.statistics({&old, &now}, context);
  ASSERT_EQ(s.size(), 6);
  const std::vector<std::shared_ptr<cffdi::ReliabilityTest>> tests = {
      cffdi::make_feature_count_test(),
      cffdi::make_stationary_pixels_test(cffdi::ReliabilityConfig{}.stationary_tolerance_px),
      cffdi::make_ego_motion_test(),    cffdi::make_sharpness_test(),
      cffdi::make_optical_flow_test(),
      cffdi::make_interframe_test(cffdi::ReliabilityConfig{}.interframe_weights)};
  for (int j = 0; j < 6; ++j) {
    EXPECT_EQ(s[j], tests[static_cast<std::size_t>(j)]->statistic({&old, &now}, context)) << j;
  }
  EXPECT_EQ(s[0], 2.0);
  EXPECT_EQ(s[1], 1.0);

  const Eigen::VectorXd r = registry.evaluate({&old, &now}, context);
  EXPECT_NEAR(r[0], 1.0 - std::tanh(s[0] / 15.0), 1e-15);
  const double c[] = {15.0, 5.0, 20.0, 1.0, 2.0, 0.02};
  for (int j = 1; j < 6; ++j) EXPECT_NEAR(r[j], std::tanh(s[j] / c[j]), 1e-15) << j;
  EXPECT_EQ(r, registry.normalise(s));
}

TEST_F(ReliabilityTests, NormaliseMapsHealthyToZero) {
  const ReliabilityRegistry registry = ReliabilityRegistry::paper();
  Eigen::VectorXd healthy(6);
  healthy << 1e6, 0, 0, 0, 0, 0;
  EXPECT_NEAR(registry.normalise(healthy).norm(), 0.0, 1e-15);
  Eigen::VectorXd broken(6);
  broken << 0, 1e6, 1e6, 1e6, 1e6, 1e6;
  EXPECT_NEAR((registry.normalise(broken) - Eigen::VectorXd::Ones(6)).norm(), 0.0, 1e-15);
  Eigen::VectorXd at_scale(6);
  at_scale << 15.0, 5.0, 20.0, 1.0, 2.0, 0.02;
  const Eigen::VectorXd r = registry.normalise(at_scale);
  EXPECT_NEAR(r[0], 1.0 - std::tanh(1.0), 1e-15);
  for (int j = 1; j < 6; ++j) EXPECT_NEAR(r[j], std::tanh(1.0), 1e-15);
  EXPECT_THROW(registry.normalise(Eigen::VectorXd::Zero(5)), cffdi::InvalidArgument);

  cffdi::ReliabilityConfig config;
  config.scales << 10, 1, 1, 1, 1, 1;
  EXPECT_NEAR(ReliabilityRegistry::paper(config).normalise(at_scale)[0], 1.0 - std::tanh(1.5),
              1e-15);
}

class TimeSpanTest : public cffdi::ReliabilityTest {
 public:
  std::string name() const override { return "time_span"; }
  double statistic(const Window& window, const ReliabilityContext&) const override {
    return window.back()->time_s - window.front()->time_s;
  }
};

TEST_F(ReliabilityTests, RegistryTakesUserTests) {
  ReliabilityRegistry registry = ReliabilityRegistry::paper();
  registry.add(std::make_shared<TimeSpanTest>(), 0.5);
  EXPECT_EQ(registry.size(), 7);
  EXPECT_EQ(registry.names().back(), "time_span");
  EXPECT_EQ(registry.scales()[6], 0.5);
  const FrameRecord old = frame(kRest, {0}, 1.0);
  const FrameRecord now = frame(kRest, {0}, 1.1);
  const Eigen::VectorXd r = registry.evaluate({&old, &now}, context);
  EXPECT_NEAR(r[6], std::tanh(0.1 / 0.5), 1e-12);

  ReliabilityRegistry three(3);
  three.add(std::make_shared<TimeSpanTest>(), 1.0);
  const FrameRecord later = frame(kRest, {0}, 1.5);
  EXPECT_NEAR(three.statistics({&old, &now, &later}, context)[0], 0.5, 1e-15);
}

TEST_F(ReliabilityTests, RegistryErrors) {
  EXPECT_THROW(ReliabilityRegistry(0), cffdi::InvalidArgument);
  ReliabilityRegistry registry = ReliabilityRegistry::paper();
  EXPECT_THROW(registry.add(nullptr, 1.0), cffdi::InvalidArgument);
  for (const double bad : {0.0, -1.0, std::nan(""), HUGE_VAL}) {
    EXPECT_THROW(registry.add(std::make_shared<TimeSpanTest>(), bad), cffdi::InvalidArgument);
  }
  EXPECT_THROW(registry.add(cffdi::make_feature_count_test(), 1.0), cffdi::InvalidArgument);
  EXPECT_EQ(registry.size(), 6);  // nothing half-added

  cffdi::ReliabilityConfig bad_config;
  bad_config.scales[3] = 0.0;
  EXPECT_THROW(ReliabilityRegistry::paper(bad_config), cffdi::InvalidArgument);

  const FrameRecord f = frame(kRest, {0});
  EXPECT_THROW(registry.statistics({&f}, context), cffdi::InvalidArgument);
  EXPECT_THROW(registry.statistics({&f, &f, &f}, context), cffdi::InvalidArgument);
  EXPECT_THROW(registry.statistics({&f, nullptr}, context), cffdi::InvalidArgument);
  EXPECT_THROW(registry.evaluate({&f, &f}, {nullptr, &camera}), cffdi::InvalidArgument);
  EXPECT_THROW(registry.evaluate({&f, &f}, {&map, nullptr}), cffdi::InvalidArgument);
  EXPECT_NO_THROW(registry.evaluate({&f, &f}, context));
}

}  // namespace

namespace {

class NanTest : public cffdi::ReliabilityTest {
 public:
  std::string name() const override { return "nan"; }
  double statistic(const std::vector<const cffdi::FrameRecord*>&,
                   const cffdi::ReliabilityContext&) const override {
    return std::nan("");
  }
};

TEST(ReliabilityOutputs, NegativeOrNanStatisticsAreRefused) {
  const cffdi::ReliabilityRegistry paper = cffdi::ReliabilityRegistry::paper();
  EXPECT_THROW(paper.normalise(-Eigen::VectorXd::Ones(6)), cffdi::InvalidArgument);
  const Eigen::VectorXd r = paper.normalise(Eigen::VectorXd::Ones(6));
  EXPECT_TRUE((r.array() >= 0.0).all() && (r.array() <= 1.0).all());

  cffdi::ReliabilityRegistry registry(1);
  registry.add(std::make_shared<NanTest>(), 1.0);
  const cffdi::PinholeCamera camera = cffdi::PinholeCamera::from_fov(64, 64, 1.0, 0.01);
  const cffdi::LandmarkMap map(Eigen::Matrix<double, 1, 3>::Zero(),
                               Eigen::Matrix<double, 1, 3>(0.0, 0.0, 1.0), Eigen::VectorXd::Ones(1));
  const cffdi::FrameRecord frame;
  EXPECT_THROW(registry.evaluate({&frame}, {&map, &camera}), cffdi::Error);
}

TEST(ReliabilityValidate, ConfigAndFrameRecord) {
  EXPECT_NO_THROW(cffdi::ReliabilityConfig{}.validate());
  cffdi::ReliabilityConfig c;
  c.interframe_weights.setZero();
  EXPECT_THROW(c.validate(), cffdi::InvalidArgument);
  EXPECT_THROW(cffdi::ReliabilityRegistry::paper(c), cffdi::InvalidArgument);
  cffdi::FrameRecord f;
  f.pixels.resize(3, 2);
  f.pixels.setZero();
  f.landmarks = {0, 1, 2, 3, 4};
  EXPECT_THROW(f.validate(), cffdi::InvalidArgument);
}

}  // namespace
