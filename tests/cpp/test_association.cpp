#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>

#include "cffdi/association.h"
#include "cffdi/detection.h"
#include "cffdi/error.h"
#include "support.h"

// Detections come from the geometric detection model, the association's input in the pipeline.
namespace {

using cffdi::AssociationConfig;
using cffdi::Detections;
using cffdi::FaultScenario;
using cffdi::GeometricDetectionConfig;
using cffdi::LandmarkMap;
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

// Brute-force mutual nearest neighbours, the reference for the sweep in associate.
std::vector<int> brute_force_associate(const Pixels& pixels, const Pixels& predicted,
                                       const std::vector<int>& ids, double gate) {
  const auto nearest = [gate](const Eigen::Vector2d& p, const Pixels& set) {
    int best = -1;
    double best_d = gate;
    for (Eigen::Index k = 0; k < set.rows(); ++k) {
      const double d = (set.row(k).transpose() - p).norm();
      if (d <= best_d && (best < 0 || d < best_d)) {
        best = static_cast<int>(k);
        best_d = d;
      }
    }
    return best;
  };
  std::vector<int> out(static_cast<std::size_t>(pixels.rows()), -1);
  for (Eigen::Index j = 0; j < pixels.rows(); ++j) {
    const int k = nearest(pixels.row(j).transpose(), predicted);
    if (k >= 0 && nearest(predicted.row(k).transpose(), pixels) == j) {
      out[static_cast<std::size_t>(j)] = ids[static_cast<std::size_t>(k)];
    }
  }
  return out;
}

// n landmarks scattered over a 500 m square facing a camera 1000 m away on -z (origin_state).
LandmarkMap random_cloud(int n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> xy(-250.0, 250.0);
  Points p(n, 3), normals(n, 3);
  for (int i = 0; i < n; ++i) {
    p.row(i) << xy(rng), xy(rng), 1000.0;
    normals.row(i) << 0.0, 0.0, -1.0;
  }
  return LandmarkMap(p, normals, Eigen::VectorXd::Constant(n, 0.3));
}

TEST(Association, RecoversTheTruthAtTheTruthState) {
  const auto cam = test_camera();
  const auto map = wall(20, 250.0);  // neighbours 25 px apart
  GeometricDetectionConfig c;
  c.pixel_noise_px = 0.5;
  std::mt19937_64 rng(19);
  const FaultScenario damage = damage_scenario(cam, 25.0);
  std::size_t total = 0, correct = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const State x = cffdi::make_state({5.0 * trial, -3.0 * trial, 0.0}, {0.0, 0.0, 0.0},
                                      cffdi::quat_exp(Eigen::Vector3d(0.0, 0.0, 0.05 * trial)),
                                      Eigen::Vector3d::Zero());
    const Detections d = cffdi::detect_geometric(map, cam, x, kSun, c, damage, rng);
    const auto ids = cffdi::associate(d.pixels, map, cam, x, {});
    ASSERT_EQ(ids.size(), d.truth_landmark.size());
    for (std::size_t k = 0; k < ids.size(); ++k) {
      if (d.truth_landmark[k] >= 0) {
        ++total;
        correct += ids[k] == d.truth_landmark[k];
      }
    }
  }
  ASSERT_GT(total, 4000u);
  // Spurious and stuck features (in the lens disc) may take the hidden landmarks there, but
  // never a true detection's own landmark, which is nearer than any of them.
  EXPECT_GE(static_cast<double>(correct), 0.99 * static_cast<double>(total));
}

TEST(Association, RejectsBeyondTheGate) {
  const auto cam = test_camera();
  const auto map = wall(20, 250.0);
  const State x = origin_state();
  std::mt19937_64 rng(20);
  const Detections d = cffdi::detect_geometric(map, cam, x, kSun, noiseless(), {}, rng);
  cffdi::AssociationConfig gate;
  gate.gate_px = 6.0;
  Pixels near = d.pixels;
  near.col(0).array() += 5.0;
  Pixels far = d.pixels;
  far.col(0).array() += 4.0;
  far.col(1).array() += 4.6;  // 6.09 px away, neighbours 25 px apart
  const auto ids_near = cffdi::associate(near, map, cam, x, gate);
  const auto ids_far = cffdi::associate(far, map, cam, x, gate);
  EXPECT_EQ(ids_near, d.truth_landmark);
  for (const int id : ids_far) EXPECT_EQ(id, -1);
  gate.gate_px = 0.0;
  EXPECT_THROW(cffdi::associate(near, map, cam, x, gate), cffdi::InvalidArgument);
}

// The pixels of the map's landmarks in the field of view at origin_state (the camera at the
// origin), with their indices in `ids`: the predictions the association makes there.
Pixels projected_in_view(const LandmarkMap& map, const cffdi::PinholeCamera& cam,
                         std::vector<int>& ids) {
  Pixels predicted(0, 2);
  ids.clear();
  for (int i = 0; i < map.size(); ++i) {
    const Eigen::Vector3d pc = map.points.row(i).transpose();
    if (!cam.in_fov(pc)) continue;
    predicted.conservativeResize(predicted.rows() + 1, 2);
    predicted.row(predicted.rows() - 1) = cam.project(pc).transpose();
    ids.push_back(i);
  }
  return predicted;
}

// n detections uniform over the test camera's 512 x 512 image.
Pixels uniform_pixels(int n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-0.5, 511.5);
  Pixels pixels(n, 2);
  for (int j = 0; j < n; ++j) pixels.row(j) << u(rng), u(rng);
  return pixels;
}

TEST(Association, MatchesBruteForceMutualNearestNeighbours) {
  const auto cam = test_camera();
  // A random cloud: dense, so that many detections compete for one prediction.
  std::mt19937_64 rng(21);
  const LandmarkMap map = random_cloud(600, rng);
  const State x = origin_state();
  std::vector<int> ids;
  const Pixels predicted = projected_in_view(map, cam, ids);
  const Pixels pixels = uniform_pixels(500, rng);
  const auto got = cffdi::associate(pixels, map, cam, x, {});
  EXPECT_EQ(got, brute_force_associate(pixels, predicted, ids, 6.0));
  EXPECT_GT(std::count_if(got.begin(), got.end(), [](int id) { return id >= 0; }), 50);
  // A landmark is matched at most once.
  std::set<int> used;
  for (const int id : got) {
    if (id >= 0) {
      EXPECT_TRUE(used.insert(id).second);
    }
  }
}

// One projection of the map serves the pipeline's normal and recovery gates: at any gate, wider
// or narrower than the config's, the answer is the brute force's.
TEST(Association, MatchesBruteForceAtGatesOtherThanTheConfigs) {
  const auto cam = test_camera();
  std::mt19937_64 rng(22);
  const LandmarkMap map = random_cloud(600, rng);
  const State x = origin_state();
  std::vector<int> ids;
  const Pixels predicted = projected_in_view(map, cam, ids);
  const Pixels pixels = uniform_pixels(400, rng);
  const cffdi::PredictedLandmarks landmarks(map, cam, x, AssociationConfig{});
  for (const double gate : {0.5, 6.0, 25.0}) {
    std::vector<int> got;
    landmarks.associate(pixels, gate, got);
    EXPECT_EQ(got, brute_force_associate(pixels, predicted, ids, gate)) << "gate " << gate << " px";
  }
}

// The counterfactual model knows its detections' landmarks: associate_own answers without the
// search when the geometry proves the answer, and whenever it answers it is the search's.
TEST(Association, OwnLandmarksShortcutGivesTheSearchsAnswer) {
  const auto cam = test_camera();
  std::mt19937_64 rng(8);
  const LandmarkMap map = random_cloud(400, rng);
  const State x = origin_state();
  const AssociationConfig config;
  const cffdi::PredictedLandmarks predicted(map, cam, x, config);
  std::bernoulli_distribution keep(0.3);
  int proved = 0;
  int proved_with_spurious = 0;
  int trials = 0;
  for (const double sigma : {0.2, 1.0, 3.0, 6.0}) {
    std::normal_distribution<double> noise(0.0, sigma);
    for (int trial = 0; trial < 50; ++trial) {
      Pixels pixels(0, 2);
      std::vector<int> own;
      for (int i = 0; i < map.size(); ++i) {
        const Eigen::Vector3d pc = map.points.row(i).transpose();
        if (!cam.in_fov(pc) || !keep(rng)) continue;
        pixels.conservativeResize(pixels.rows() + 1, 2);
        pixels.row(pixels.rows() - 1) =
            (cam.project(pc) + Eigen::Vector2d(noise(rng), noise(rng))).transpose();
        own.push_back(i);
      }
      // Detections of no landmark (a damaged sensor's spurious pixels) anywhere in the image.
      for (int k = 0; k < trial % 4; ++k) {
        std::uniform_real_distribution<double> u(0.0, cam.width()), v(0.0, cam.height());
        pixels.conservativeResize(pixels.rows() + 1, 2);
        pixels.row(pixels.rows() - 1) << u(rng), v(rng);
        own.push_back(-1);
      }
      std::vector<int> fast, searched;
      predicted.associate(pixels, config.gate_px, searched);
      ++trials;
      if (predicted.associate_own(pixels, own, config.gate_px, fast)) {
        ++proved;
        if (trial % 4 > 0) ++proved_with_spurious;
        EXPECT_EQ(fast, searched) << "sigma " << sigma << " trial " << trial;
      }
    }
  }
  // The cloud is crowded (a tenth of the frames are proved, at the lowest noise), so both
  // answers are compared on proved frames and the crowded ones are refused.
  EXPECT_GT(proved, 10);
  EXPECT_GT(proved_with_spurious, 5);
  EXPECT_LT(proved, trials);
  // A detection of no landmark within the gate of a prediction, or ids out of order, are not
  // proved.
  Pixels two(2, 2);
  two << 100.0, 100.0, 200.0, 200.0;
  std::vector<int> out;
  EXPECT_FALSE(predicted.associate_own(two, {-1, 3}, config.gate_px, out));
  EXPECT_FALSE(predicted.associate_own(two, {5, 3}, config.gate_px, out));
  EXPECT_THROW(predicted.associate_own(two, {3}, config.gate_px, out), cffdi::InvalidArgument);
}

// The wall's neighbours are 25 px apart: at the detector's noise every frame is proved, as the
// counterfactual model's healthy frames are.
TEST(Association, OwnLandmarksShortcutAnswersSparseFrames) {
  const auto cam = test_camera();
  const auto map = wall(20, 250.0);
  const State x = origin_state();
  const AssociationConfig config;
  const cffdi::PredictedLandmarks predicted(map, cam, x, config);
  GeometricDetectionConfig c;
  std::mt19937_64 rng(4);
  const Detections d = cffdi::detect_geometric(map, cam, x, kSun, c, FaultScenario{}, rng);
  ASSERT_GT(d.pixels.rows(), 10);
  std::vector<int> fast, searched;
  predicted.associate(d.pixels, config.gate_px, searched);
  ASSERT_TRUE(predicted.associate_own(d.pixels, d.truth_landmark, config.gate_px, fast));
  EXPECT_EQ(fast, searched);
  EXPECT_EQ(fast, d.truth_landmark);

  // A detection of no landmark halfway between two neighbours (12.5 px from each) matches
  // nothing: still proved. One on a prediction could be its match: the search decides.
  const auto& predictions = predicted.predictions();
  ASSERT_GE(predictions.size(), 2u);
  Pixels with(d.pixels.rows() + 1, 2);
  with.topRows(d.pixels.rows()) = d.pixels;
  std::vector<int> own = d.truth_landmark;
  own.push_back(-1);
  const Eigen::Vector2d first = predicted.pixel(predictions[0].id);
  double nearest = std::numeric_limits<double>::infinity();
  Eigen::Vector2d between = first;
  for (const auto& q : predictions) {
    const Eigen::Vector2d other(q.u, q.v);
    const double distance = (other - first).norm();
    if (q.id != predictions[0].id && distance < nearest) {
      nearest = distance;
      between = 0.5 * (first + other);
    }
  }
  ASSERT_GT(nearest, 2.0 * config.gate_px);
  with.row(with.rows() - 1) = between.transpose();
  predicted.associate(with, config.gate_px, searched);
  ASSERT_TRUE(predicted.associate_own(with, own, config.gate_px, fast));
  EXPECT_EQ(fast, searched);
  EXPECT_EQ(fast.back(), -1);
  with.row(with.rows() - 1) = (first + Eigen::Vector2d(1.0, 0.0)).transpose();
  EXPECT_FALSE(predicted.associate_own(with, own, config.gate_px, fast));
}

TEST(Association, IgnoresLandmarksFacingAwayAtThePrediction) {
  const auto cam = test_camera();
  const auto map = single({0.0, 0.0, 1000.0}, {0.0, 0.0, 1.0}, 0.3);
  Pixels pixels(1, 2);
  pixels << cam.cx(), cam.cy();
  EXPECT_EQ(cffdi::associate(pixels, map, cam, origin_state(), {}),
            std::vector<int>{-1});
  const auto facing = single({0.0, 0.0, 1000.0}, {0.0, 0.0, -1.0}, 0.3);
  EXPECT_EQ(cffdi::associate(pixels, facing, cam, origin_state(), {}),
            std::vector<int>{0});
  // A NaN detection matches nothing and disturbs nothing.
  Pixels with_nan(2, 2);
  with_nan << std::nan(""), 3.0, cam.cx(), cam.cy();
  EXPECT_EQ(cffdi::associate(with_nan, facing, cam, origin_state(), {}),
            (std::vector<int>{-1, 0}));
}

TEST(Association, ViewAngleIsTheConfigs) {
  const auto cam = test_camera();
  // Seen 60 degrees off its normal: within the default 69 degrees, outside 50.
  const double off = 60.0 * M_PI / 180.0;
  const Eigen::Vector3d point(0.0, 0.0, 1000.0);
  const auto map = single(point, {0.0, -std::sin(off), -std::cos(off)}, 0.3);
  const Eigen::Vector2d pixel = cam.project(point);
  const Pixels pixels = pixel.transpose();
  AssociationConfig config;
  EXPECT_EQ(config.max_view_angle_rad, GeometricDetectionConfig{}.max_view_angle_rad);
  EXPECT_EQ(cffdi::associate(pixels, map, cam, origin_state(), config), std::vector<int>{0});
  config.max_view_angle_rad = 50.0 * M_PI / 180.0;
  EXPECT_EQ(cffdi::associate(pixels, map, cam, origin_state(), config), std::vector<int>{-1});
  for (const double bad : {0.0, M_PI + 1e-9, std::nan("")}) {
    config.max_view_angle_rad = bad;
    EXPECT_THROW(config.validate(), cffdi::InvalidArgument) << bad;
  }
}

}  // namespace
