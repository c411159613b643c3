#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "cffdi/control.h"
#include "cffdi/detection.h"
#include "cffdi/error.h"
#include "cffdi/pipeline.h"

namespace cffdi {
namespace {

constexpr double kGm = 3.5;

// A spherical body of radius 170 m with landmarks on a Fibonacci lattice, lit from +x.
LandmarkMap sphere_map(int n) {
  Eigen::Matrix<double, Eigen::Dynamic, 3> points(n, 3), normals(n, 3);
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n;
    const double r = std::sqrt(1.0 - z * z);
    const Eigen::Vector3d u(r * std::cos(golden * i), r * std::sin(golden * i), z);
    normals.row(i) = u.transpose();
    points.row(i) = 170.0 * u.transpose();
  }
  return LandmarkMap(points, normals, Eigen::VectorXd::Constant(n, 0.45));
}

struct World {
  LandmarkMap map = sphere_map(800);
  PinholeCamera camera = PinholeCamera::from_fov(512, 512, 30.0 * M_PI / 180.0, 0.04);
  Dynamics dynamics;
  NadirPointingController controller;
  Eigen::Vector3d sun = Eigen::Vector3d(1.0, 0.0, 0.0);
  World()
      : dynamics(SpacecraftParams{}, [] {
          Environment e;
          e.gm_m3_s2 = kGm;
          return e;
        }()),
        controller(dynamics, AttitudeGains{}) {}
  State start() const {
    const double r = 1000.0;
    // Sun-terminator geometry tilted a little towards the sun so most of the disc is lit.
    const Eigen::Vector3d p(300.0, std::sqrt(r * r - 300.0 * 300.0), 0.0);
    const Eigen::Vector3d v(0.0, 0.0, std::sqrt(kGm / r));
    return controller.reference(make_state(p, v, quat_identity(), Eigen::Vector3d::Zero()));
  }
};

PerceptionPipeline make_pipeline(const World& w) {
  return PerceptionPipeline(w.map, w.camera, w.dynamics, PipelineConfig{},
                            ReliabilityRegistry::paper());
}

TEST(Pipeline, ClosedLoopOnTheEstimateTracksTheTruth) {
  const World w;
  PerceptionPipeline pipeline = make_pipeline(w);
  State x = w.start();
  Eigen::Matrix<double, 12, 12> p0 = Eigen::Matrix<double, 12, 12>::Identity() * 1e-6;
  p0.topLeftCorner<3, 3>() *= 1e6;  // 1 m
  StateTangent offset = StateTangent::Zero();
  offset.head<3>() = Eigen::Vector3d(0.7, -0.5, 0.3);
  pipeline.initialize(state_plus(x, offset), p0);

  std::mt19937_64 rng(7);
  const FaultScenario healthy;
  double worst_position = 0.0, worst_attitude = 0.0;
  int ok = 0;
  const int frames = 60;
  for (int k = 0; k < frames; ++k) {
    const Detections d =
        detect_geometric(w.map, w.camera, x, w.sun, GeometricDetectionConfig{}, healthy, rng);
    const FrameResult r = pipeline.process(d.pixels, 0.1 * k);
    ok += r.pose.ok() ? 1 : 0;
    EXPECT_EQ(r.detections, d.pixels.rows());
    if (k >= 1) {
      ASSERT_EQ(r.reliability.size(), 6);
      EXPECT_TRUE(r.reliability.allFinite());
    } else {
      EXPECT_EQ(r.reliability.size(), 0);  // the window of W = 2 is not full yet
    }
    if (k >= 10) {
      worst_position = std::max(worst_position,
                                (r.estimate.head<3>() - x.head<3>()).norm());
      worst_attitude = std::max(worst_attitude, quat_angle_between(r.estimate.segment<4>(kAttitude),
                                                                   x.segment<4>(kAttitude)));
    }
    for (int s = 0; s < 5; ++s) {
      const Eigen::Vector3d u = w.controller.torque(pipeline.estimate());
      x = w.dynamics.step(x, u, 0.02);
      pipeline.predict(u, 0.02);
    }
  }
  EXPECT_EQ(ok, frames);
  EXPECT_LT(worst_position, 5.0);              // 0.5 % of the range
  EXPECT_LT(worst_attitude, 0.05 * M_PI / 180);  // 0.05 degree
}

TEST(Pipeline, TooFewDetectionsIsAStatusNotACrash) {
  const World w;
  PerceptionPipeline pipeline = make_pipeline(w);
  pipeline.initialize(w.start(), Eigen::Matrix<double, 12, 12>::Identity() * 1e-4);
  const State before = pipeline.estimate();
  for (int n : {0, 1, 3}) {
    Eigen::Matrix<double, Eigen::Dynamic, 2> pixels = Eigen::MatrixXd::Constant(n, 2, 256.0);
    const FrameResult r = pipeline.process(pixels, 0.0);
    EXPECT_EQ(r.pose.status, PoseStatus::TooFewCorrespondences);
    EXPECT_EQ(r.update, UpdateStatus::Skipped);
    EXPECT_TRUE(r.estimate.isApprox(before));
  }
}

// The counterfactual model reads how long the filter has only predicted (PipelineHistory): the
// count rises with every frame that no pose corrects and returns to 0 with an accepted update.
TEST(Pipeline, FramesSinceCorrectionCountsTheFramesWithoutAPose) {
  const World w;
  PerceptionPipeline pipeline = make_pipeline(w);
  const State x = w.start();
  pipeline.initialize(x, Eigen::Matrix<double, 12, 12>::Identity() * 1e-6);
  EXPECT_EQ(pipeline.frames_since_correction(), 0);
  const Eigen::Matrix<double, Eigen::Dynamic, 2> none(0, 2);
  for (int k = 1; k <= 3; ++k) {
    pipeline.process(none, 0.1 * k);
    EXPECT_EQ(pipeline.frames_since_correction(), k);
    EXPECT_EQ(pipeline.history().frames_since_correction, k);
  }
  std::mt19937_64 rng(2);
  const Detections seen =
      detect_geometric(w.map, w.camera, x, w.sun, PipelineConfig{}.detection, FaultScenario{}, rng);
  const FrameResult r = pipeline.process(seen.pixels, 0.4);
  ASSERT_EQ(r.update, UpdateStatus::Accepted);
  EXPECT_EQ(pipeline.frames_since_correction(), 0);
  pipeline.process(none, 0.5);
  EXPECT_EQ(pipeline.frames_since_correction(), 1);
  pipeline.initialize(x, Eigen::Matrix<double, 12, 12>::Identity() * 1e-6);
  EXPECT_EQ(pipeline.frames_since_correction(), 0);
}

TEST(Pipeline, ARestartInflatesTheFiltersRateSigmaButNotTheErrorCovariance) {
  // A filter 4 m off a truth it is certain of rejects the true poses, and the second rejection
  // restarts it at the pose. The reset rate sigma lets it learn a new motion; the rate it kept
  // is as close to the truth's as before, which the error covariance keeps.
  const World w;
  PerceptionPipeline pipeline = make_pipeline(w);
  const State x = w.start();
  const Eigen::Matrix<double, 12, 12> certain = Eigen::Matrix<double, 12, 12>::Identity() * 1e-8;
  pipeline.initialize(state_plus(x, (StateTangent() << 4.0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0)
                                        .finished()),
                      certain);
  EXPECT_EQ(pipeline.error_covariance(), pipeline.covariance());
  std::mt19937_64 rng(4);
  const PipelineConfig config;
  FrameResult r;
  for (int k = 1; k <= config.recovery.max_rejections; ++k) {
    const Detections seen =
        detect_geometric(w.map, w.camera, x, w.sun, config.detection, FaultScenario{}, rng);
    r = pipeline.process(seen.pixels, 0.1 * k);
    ASSERT_EQ(r.update, UpdateStatus::Rejected) << "frame " << k;
  }
  ASSERT_TRUE(r.filter_reset);
  const double s = config.recovery.reset_rate_sigma;
  const auto rate = [](const Eigen::Matrix<double, 12, 12>& p) {
    return p.block<3, 3>(kTangentRate, kTangentRate);
  };
  EXPECT_EQ(rate(pipeline.covariance()), Eigen::Matrix3d::Identity() * s * s);
  EXPECT_LT(rate(pipeline.error_covariance()).maxCoeff(), 1e-7);
  EXPECT_EQ(r.error_covariance, pipeline.error_covariance());
  ASSERT_TRUE(pipeline.history().error_covariance.has_value());
  EXPECT_EQ(*pipeline.history().error_covariance, pipeline.error_covariance());
  // The pose blocks are the pose's own in both.
  const auto pose_blocks = [](const Eigen::Matrix<double, 12, 12>& p) {
    return std::make_pair(Eigen::Matrix3d(p.topLeftCorner<3, 3>()),
                          Eigen::Matrix3d(p.block<3, 3>(kTangentAttitude, kTangentAttitude)));
  };
  EXPECT_EQ(pose_blocks(pipeline.covariance()), pose_blocks(pipeline.error_covariance()));
}

TEST(Pipeline, BlankImagesGiveNoFeaturesAndNoPose) {
  const World w;
  PerceptionPipeline pipeline = make_pipeline(w);
  pipeline.initialize(w.start(), Eigen::Matrix<double, 12, 12>::Identity() * 1e-4);
  for (std::uint8_t value : {std::uint8_t{0}, std::uint8_t{255}}) {
    std::vector<std::uint8_t> image(512 * 512, value);
    const FrameResult r = pipeline.process_image(image.data(), 512, 512, 0.0);
    EXPECT_EQ(r.detections, 0);
    EXPECT_FALSE(r.pose.ok());
    EXPECT_EQ(r.update, UpdateStatus::Skipped);
  }
  std::vector<std::uint8_t> small(64 * 64, 0);
  EXPECT_THROW(pipeline.process_image(small.data(), 64, 64, 0.0), InvalidArgument);
}

TEST(Pipeline, NeedsInitialisation) {
  const World w;
  PerceptionPipeline pipeline = make_pipeline(w);
  EXPECT_THROW(pipeline.predict(Eigen::Vector3d::Zero(), 0.1), InvalidArgument);
  EXPECT_THROW(pipeline.process(Eigen::Matrix<double, Eigen::Dynamic, 2>(0, 2), 0.0),
               InvalidArgument);
}

}  // namespace
}  // namespace cffdi

namespace {

TEST(PipelineSupport, AMinorityConsensusOfTheAssociationsIsNoPose) {
  EXPECT_FALSE(cffdi::supported_by_associations(7, 33));  // image mode at 128 px
  EXPECT_FALSE(cffdi::supported_by_associations(6, 35));  // image mode under severe δ3
  EXPECT_TRUE(cffdi::supported_by_associations(15, 34));  // image mode under severe δ2
  EXPECT_TRUE(cffdi::supported_by_associations(6, 6));
  EXPECT_TRUE(cffdi::supported_by_associations(0, 0));
}

}  // namespace
