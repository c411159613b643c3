#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cffdi/detection.h"
#include "cffdi/error.h"
#include "support.h"

namespace {

using cffdi::Detections;
using cffdi::FaultKind;
using cffdi::FaultScenario;
using cffdi::GeometricDetectionConfig;
using cffdi::LandmarkMap;
using cffdi::PinholeCamera;
using cffdi::State;
using Points = Eigen::Matrix<double, Eigen::Dynamic, 3>;
using Pixels = Eigen::Matrix<double, Eigen::Dynamic, 2>;
using cffdi::testing::damage_scenario;
using cffdi::testing::kSun;
using cffdi::testing::noiseless;
using cffdi::testing::origin_state;
using cffdi::testing::single;
using cffdi::testing::test_camera;
using cffdi::testing::wall;

std::vector<int> detect(const LandmarkMap& map, const State& x, const FaultScenario& fault = {},
                        const cffdi::MeshVisibility& vis = {},
                        const Eigen::Vector3d& sun = kSun) {
  return cffdi::detectable_landmarks(map, test_camera(), x, sun, noiseless(), fault, vis);
}

TEST(DetectionDetectable, VisibleLandmarkIsDetected) {
  const auto map = single({10.0, -20.0, 1000.0}, {0.0, 0.0, -1.0}, 0.3);
  EXPECT_EQ(detect(map, origin_state()), std::vector<int>{0});
}

TEST(DetectionDetectable, BehindTheCameraIsNotDetected) {
  // Facing the camera (its normal points at it) and lit, but behind it.
  const auto map = single({0.0, 0.0, -1000.0}, {0.0, 0.0, 1.0}, 0.3);
  const Eigen::Vector3d sun(0.0, 0.0, 1.0);
  EXPECT_TRUE(detect(map, origin_state(), {}, {}, sun).empty());
  // The same landmark mirrored in front of the camera is detected.
  const auto front = single({0.0, 0.0, 1000.0}, {0.0, 0.0, -1.0}, 0.3);
  EXPECT_EQ(detect(front, origin_state()).size(), 1u);
}

TEST(DetectionDetectable, OutsideTheFieldOfViewIsNotDetected) {
  // Half field of view 15 degrees: tan(15°) 1000 = 268 m.
  const auto map = single({300.0, 0.0, 1000.0}, {0.0, 0.0, -1.0}, 0.3);
  EXPECT_TRUE(detect(map, origin_state()).empty());
  const auto inside = single({260.0, 0.0, 1000.0}, {0.0, 0.0, -1.0}, 0.3);
  EXPECT_EQ(detect(inside, origin_state()).size(), 1u);
}

TEST(DetectionDetectable, FacingAwayIsNotDetected) {
  const auto away = single({0.0, 0.0, 1000.0}, {0.0, 0.0, 1.0}, 0.3);
  EXPECT_TRUE(detect(away, origin_state()).empty());
  // 80 degrees off the line of sight exceeds the default max_view_angle_rad (69 degrees).
  const double a = 80.0 * M_PI / 180.0;
  const auto grazing = single({0.0, 0.0, 1000.0}, {std::sin(a), 0.0, -std::cos(a)}, 0.9);
  cffdi::FaultScenario wide;
  wide.window = {0.0, 10.0};  // brightness is not what this test is about
  EXPECT_TRUE(detect(grazing, origin_state(), wide).empty());
  const double b = 60.0 * M_PI / 180.0;
  const auto oblique = single({0.0, 0.0, 1000.0}, {std::sin(b), 0.0, -std::cos(b)}, 0.9);
  EXPECT_EQ(detect(oblique, origin_state(), wide).size(), 1u);
}

TEST(DetectionDetectable, OutsideTheBrightnessWindowIsNotDetected) {
  const Eigen::Vector3d q(0.0, 0.0, 1000.0), n(0.0, 0.0, -1.0);
  // b = 550 albedo / 255: 0.0216 (dark), 2.16 (saturated), 0.647 (in [0.08, 0.97]).
  EXPECT_TRUE(detect(single(q, n, 0.01), origin_state()).empty());
  EXPECT_TRUE(detect(single(q, n, 1.0), origin_state()).empty());
  EXPECT_EQ(detect(single(q, n, 0.3), origin_state()).size(), 1u);
  // Night side: n · s < 0 gives b = 0.
  const auto night = cffdi::detectable_landmarks(single(q, n, 0.3), test_camera(), origin_state(),
                                                 -kSun, noiseless(), {});
  EXPECT_TRUE(night.empty());
  // The window is the fault scenario's: a narrower one removes the landmark.
  FaultScenario deprived;
  deprived.kind = FaultKind::VisuallyDeprived;
  deprived.severity = 1.0;
  deprived.window = {0.7, 0.9};
  EXPECT_TRUE(detect(single(q, n, 0.3), origin_state(), deprived).empty());
}

TEST(DetectionDetectable, InTheLensRegionIsNotDetected) {
  const auto map = single({0.0, 0.0, 1000.0}, {0.0, 0.0, -1.0}, 0.3);
  const auto cam = test_camera();
  FaultScenario damage;
  damage.kind = FaultKind::SensorDamage;
  damage.severity = 1.0;
  damage.lens_centre_px = Eigen::Vector2d(cam.cx() + 5.0, cam.cy());
  damage.lens_radius_px = 10.0;
  EXPECT_TRUE(detect(map, origin_state(), damage).empty());
  damage.lens_centre_px = Eigen::Vector2d(cam.cx() + 15.0, cam.cy());
  EXPECT_EQ(detect(map, origin_state(), damage).size(), 1u);
}

TEST(DetectionDetectable, MeshVisibilityIsHonoured) {
  const auto map = wall(3, 100.0);
  EXPECT_EQ(detect(map, origin_state()).size(), 9u);
  cffdi::MeshVisibility vis;
  vis.occluded.assign(9, false);
  vis.occluded[4] = true;
  vis.shadowed.assign(9, false);
  vis.shadowed[0] = true;
  EXPECT_EQ(detect(map, origin_state(), {}, vis), (std::vector<int>{1, 2, 3, 5, 6, 7, 8}));
  cffdi::MeshVisibility wrong;
  wrong.occluded.assign(8, false);
  EXPECT_THROW(detect(map, origin_state(), {}, wrong), cffdi::InvalidArgument);
}

TEST(DetectionDetectable, RejectsBadInput) {
  const auto map = wall(3, 100.0);
  const auto cam = test_camera();
  State x = origin_state();
  x[0] = std::nan("");
  EXPECT_THROW(cffdi::detectable_landmarks(map, cam, x, kSun, {}, {}), cffdi::InvalidArgument);
  EXPECT_THROW(cffdi::detectable_landmarks(map, cam, origin_state(), Eigen::Vector3d::Zero(), {}, {}),
               cffdi::InvalidArgument);
  GeometricDetectionConfig c;
  c.blur_scale_px = 0.0;
  EXPECT_THROW(cffdi::detectable_landmarks(map, cam, origin_state(), kSun, c, {}),
               cffdi::InvalidArgument);
  c = {};
  c.pixel_noise_px = -1.0;
  std::mt19937_64 rng(0);
  EXPECT_THROW(cffdi::detect_geometric(map, cam, origin_state(), kSun, c, {}, rng),
               cffdi::InvalidArgument);
}

TEST(DetectionGeometric, NoiselessDetectionIsTheProjectionOfTheDetectableSet) {
  const auto map = wall(20, 250.0);
  const auto cam = test_camera();
  // A tilted attitude and an offset position, so that the frames are not trivially aligned; a
  // still camera, whose image does not blur.
  const State x = cffdi::make_state({20.0, -10.0, 50.0}, {0.0, 0.0, 0.0},
                                    cffdi::quat_exp(Eigen::Vector3d(0.02, -0.03, 0.3)),
                                    {0.0, 0.0, 0.0});
  const auto ids = cffdi::detectable_landmarks(map, cam, x, kSun, noiseless(), {});
  ASSERT_GT(ids.size(), 100u);
  EXPECT_TRUE(std::is_sorted(ids.begin(), ids.end()));
  std::mt19937_64 rng(1);
  const Detections d = cffdi::detect_geometric(map, cam, x, kSun, noiseless(), {}, rng);
  ASSERT_EQ(d.truth_landmark, ids);
  ASSERT_EQ(d.pixels.rows(), static_cast<Eigen::Index>(ids.size()));
  const Points pc = PinholeCamera::to_camera_frame(map.points, x.segment<3>(0), x.segment<4>(6));
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const Eigen::Vector2d expected = cam.project(pc.row(ids[k]).transpose());
    EXPECT_NEAR((d.pixels.row(static_cast<Eigen::Index>(k)).transpose() - expected).norm(), 0.0,
                1e-9);
  }
}

// The per-axis mean and standard deviation of one landmark's detected pixel about its
// projection, over n frames.
void expect_pixel_noise(const GeometricDetectionConfig& c, const FaultScenario& fault,
                        double sigma, std::uint64_t seed) {
  const auto map = single({10.0, 20.0, 1000.0}, {0.0, 0.0, -1.0}, 0.3);
  const auto cam = test_camera();
  const Eigen::Vector2d truth = cam.project(Eigen::Vector3d(10.0, 20.0, 1000.0));
  std::mt19937_64 rng(seed);
  const int n = 20000;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero(), sum2 = Eigen::Vector2d::Zero();
  for (int i = 0; i < n; ++i) {
    const Detections d = cffdi::detect_geometric(map, cam, origin_state(), kSun, c, fault, rng);
    ASSERT_EQ(d.pixels.rows(), 1);
    const Eigen::Vector2d e = d.pixels.row(0).transpose() - truth;
    sum += e;
    sum2 += e.cwiseProduct(e);
  }
  const Eigen::Vector2d mean = sum / n;
  const Eigen::Vector2d sd = (sum2 / n - mean.cwiseProduct(mean)).cwiseSqrt();
  for (int a = 0; a < 2; ++a) {
    EXPECT_NEAR(mean[a], 0.0, 5.0 * sigma / std::sqrt(n));
    EXPECT_NEAR(sd[a], sigma, 0.05 * sigma);
  }
}

TEST(DetectionGeometric, PixelNoiseHasTheConfiguredStandardDeviation) {
  GeometricDetectionConfig c;
  c.pixel_noise_px = 0.5;
  expect_pixel_noise(c, {}, 0.5, 11);
}

TEST(DetectionGeometric, ClippedNoiseGrowsWithTheClippedShareOfTheBrightnessRange) {
  GeometricDetectionConfig c;
  c.pixel_noise_px = 0.2;
  c.clipped_noise_px = 0.5;
  // The healthy default window [0.08, 0.97] clips 11 % of the range; a window of width 0.2
  // around the landmark's brightness clips 80 %.
  cffdi::ProjectedLandmarks projected;
  cffdi::project_landmarks(single({10.0, 20.0, 1000.0}, {0.0, 0.0, -1.0}, 0.3), test_camera(),
                           origin_state(), kSun, c, projected);
  ASSERT_EQ(projected.brightness.size(), 1);
  const double b = projected.brightness[0];
  FaultScenario narrow;
  narrow.window = {b - 0.1, b + 0.1};
  EXPECT_NEAR(c.localisation_noise_px(narrow.window.low, narrow.window.high), 0.2 + 0.5 * 0.8,
              1e-12);
  expect_pixel_noise(c, narrow, 0.6, 12);
  expect_pixel_noise(c, {}, 0.2 + 0.5 * (1.0 - (0.97 - 0.08)), 13);
  // Without it the window leaves the noise alone.
  c.clipped_noise_px = 0.0;
  expect_pixel_noise(c, narrow, 0.2, 14);
  c.clipped_noise_px = -0.1;
  EXPECT_THROW(c.validate(), cffdi::InvalidArgument);
}

TEST(DetectionGeometric, BlurLossFollowsTheStreakModel) {
  // One landmark off the axis, a spin about z: its streak is t_exp fx ω r / z exactly.
  const Eigen::Vector3d q(200.0, 0.0, 1000.0);
  const auto map = single(q, {0.0, 0.0, -1.0}, 0.3);
  const auto cam = test_camera();
  const double omega = 0.3;
  const Eigen::Vector3d v_app = -Eigen::Vector3d(0.0, 0.0, omega).cross(q);
  const double streak = (cam.blur_matrix(q) * v_app).norm();
  EXPECT_NEAR(streak, cam.exposure_s() * cam.fx() * omega * 200.0 / 1000.0, 1e-12);
  FaultScenario spin;
  spin.kind = FaultKind::DynamicScene;
  spin.severity = 1.0;
  spin.spin_rate_rad_s = omega;
  const State x = origin_state(Eigen::Vector3d::Zero(), {0.0, 0.0, omega});
  const double p_lost = 1.0 - std::exp(-streak / GeometricDetectionConfig{}.blur_scale_px);
  std::mt19937_64 rng(12);
  const int n = 20000;
  int lost = 0;
  for (int i = 0; i < n; ++i) {
    lost += cffdi::detect_geometric(map, cam, x, kSun, noiseless(), spin, rng).pixels.rows() == 0;
  }
  const double tolerance = 5.0 * std::sqrt(p_lost * (1 - p_lost) / n);
  EXPECT_NEAR(static_cast<double>(lost) / n, p_lost, tolerance);
  // The blur follows the motion, not the fault's label: the same rate blurs a healthy camera
  // alike, and a still one loses nothing.
  int lost_healthy = 0;
  for (int i = 0; i < n; ++i) {
    lost_healthy += cffdi::detect_geometric(map, cam, x, kSun, noiseless(), {}, rng).pixels.rows() == 0;
  }
  EXPECT_NEAR(static_cast<double>(lost_healthy) / n, p_lost, tolerance);
  for (int i = 0; i < 100; ++i) {
    EXPECT_EQ(cffdi::detect_geometric(map, cam, origin_state(), kSun, noiseless(), spin, rng)
                  .pixels.rows(),
              1);
  }
}

TEST(DetectionGeometric, BlurLossGrowsWithSpin) {
  const auto map = wall(20, 250.0);
  const auto cam = test_camera();
  FaultScenario spin;
  spin.kind = FaultKind::DynamicScene;
  spin.severity = 1.0;
  std::mt19937_64 rng(13);
  double previous = 1e9;
  for (const double omega : {0.0, 0.05, 0.15, 0.3, 0.6}) {
    const State x = origin_state(Eigen::Vector3d::Zero(), {0.0, 0.0, omega});
    double total = 0.0;
    for (int i = 0; i < 50; ++i) {
      total += static_cast<double>(
          cffdi::detect_geometric(map, cam, x, kSun, noiseless(), spin, rng).pixels.rows());
    }
    const double mean = total / 50.0;
    if (omega == 0.0) {
      EXPECT_EQ(mean, 400.0);  // no motion, no streak, nothing lost
    } else {
      EXPECT_LT(mean, previous) << omega;
    }
    previous = mean;
  }
  EXPECT_LT(previous, 200.0);
}

// A projection moved to another body rate is the projection at that rate, blur included, and
// only the rate may differ.
TEST(DetectionGeometric, SetProjectedRateGivesTheProjectionAtTheRate) {
  const auto map = wall(20, 250.0);
  const auto cam = test_camera();
  const State x = origin_state(Eigen::Vector3d(0.1, 0.0, 0.0), {0.0, 0.0, 0.05});
  State spun = x;
  spun[cffdi::kRate + 2] = 0.3;
  cffdi::ProjectedLandmarks moved, fresh;
  cffdi::project_landmarks(map, cam, x, kSun, noiseless(), moved);
  cffdi::set_projected_rate(moved, spun, cam, noiseless());
  cffdi::project_landmarks(map, cam, spun, kSun, noiseless(), fresh);
  EXPECT_EQ(moved.state, fresh.state);
  EXPECT_EQ(moved.ids, fresh.ids);
  const auto n = static_cast<Eigen::Index>(fresh.ids.size());
  ASSERT_GT(n, 0);
  EXPECT_EQ(moved.blur_survival.head(n), fresh.blur_survival.head(n));
  EXPECT_LT(fresh.blur_survival.head(n).maxCoeff(), 1.0);
  State moved_away = spun;
  moved_away[cffdi::kVelocity] += 1.0;
  EXPECT_THROW(cffdi::set_projected_rate(moved, moved_away, cam, noiseless()),
               cffdi::InvalidArgument);
}

TEST(DetectionGeometric, SpuriousCountHasThePoissonMean) {
  const auto cam = test_camera();
  const LandmarkMap empty(Points(0, 3), Points(0, 3), Eigen::VectorXd(0));
  const FaultScenario f = damage_scenario(cam, 12.5);
  std::mt19937_64 rng(14);
  const int n = 4000;
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const Detections d = cffdi::detect_geometric(empty, cam, origin_state(), kSun, {}, f, rng);
    const double spurious = static_cast<double>(d.pixels.rows() - 3);
    sum += spurious;
    sum2 += spurious * spurious;
    for (Eigen::Index k = 0; k < d.pixels.rows(); ++k) {
      EXPECT_EQ(d.truth_landmark[static_cast<std::size_t>(k)], -1);
      EXPECT_TRUE(f.in_lens(d.pixels.row(k).transpose()));
    }
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, 12.5, 5.0 * std::sqrt(12.5 / n));
  EXPECT_NEAR(sum2 / n - mean * mean, 12.5, 0.1 * 12.5);  // Poisson: variance = mean
}

TEST(DetectionGeometric, StuckPixelsAreIdenticalAcrossFrames) {
  const auto cam = test_camera();
  const auto map = wall(20, 250.0);
  const FaultScenario f = damage_scenario(cam, 5.0);
  std::mt19937_64 rng(15);
  for (int frame = 0; frame < 20; ++frame) {
    const State x = origin_state({0.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
    const Detections d = cffdi::detect_geometric(map, cam, x, kSun, {}, f, rng);
    for (Eigen::Index s = 0; s < 3; ++s) {
      int found = 0;
      for (Eigen::Index k = 0; k < d.pixels.rows(); ++k) {
        if (d.pixels.row(k) == f.stuck_pixels.row(s)) {
          ++found;
          EXPECT_EQ(d.truth_landmark[static_cast<std::size_t>(k)], -1);
        }
      }
      EXPECT_EQ(found, 1) << "frame " << frame << " stuck pixel " << s;
    }
    // No true landmark inside the disc survives.
    for (Eigen::Index k = 0; k < d.pixels.rows(); ++k) {
      const int id = d.truth_landmark[static_cast<std::size_t>(k)];
      if (id >= 0) {
        EXPECT_FALSE(f.in_lens(cam.project(map.points.row(id).transpose()))) << id;
      }
    }
  }
}

TEST(DetectionGeometric, SeverityZeroScenariosDetectLikeTheHealthyOne) {
  const auto cam = test_camera();
  const auto map = wall(20, 250.0);
  const State x = origin_state({0.5, 0.0, 0.0}, {0.0, 0.01, 0.3});
  for (int k = 0; k < cffdi::kFaultKindCount; ++k) {
    std::mt19937_64 draw(16);
    const FaultScenario f =
        cffdi::sample_fault_scenario(static_cast<FaultKind>(k), 0.0, cam, {}, draw);
    std::mt19937_64 a(17), b(17);
    const Detections healthy = cffdi::detect_geometric(map, cam, x, kSun, {}, {}, a);
    const Detections faulty = cffdi::detect_geometric(map, cam, x, kSun, {}, f, b);
    EXPECT_EQ(healthy.truth_landmark, faulty.truth_landmark) << k;
    EXPECT_EQ(healthy.pixels, faulty.pixels) << k;
  }
}

TEST(DetectionGeometric, VisuallyDeprivedNarrowsTheSet) {
  const auto cam = test_camera();
  // Albedo spread over (0, 1]: brightness 0.02 .. 2.2 across the wall.
  LandmarkMap map = wall(20, 250.0);
  for (Eigen::Index i = 0; i < map.size(); ++i) map.albedo[i] = 0.0025 * static_cast<double>(i + 1);
  const auto healthy = detect(map, origin_state());
  std::mt19937_64 rng(18);
  for (int i = 0; i < 20; ++i) {
    const FaultScenario f =
        cffdi::sample_fault_scenario(FaultKind::VisuallyDeprived, 1.0, cam, {}, rng);
    const auto deprived = detect(map, origin_state(), f);
    EXPECT_LT(deprived.size(), healthy.size());
    EXPECT_TRUE(std::includes(healthy.begin(), healthy.end(), deprived.begin(), deprived.end()));
  }
}

}  // namespace
