#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "cffdi/error.h"
#include "cffdi/pnp.h"

namespace cffdi {
namespace {

using Points = Eigen::Matrix<double, Eigen::Dynamic, 3>;
using Pixels = Eigen::Matrix<double, Eigen::Dynamic, 2>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

constexpr double kPi = 3.14159265358979323846;

// The camera of the default scenario.
PinholeCamera make_camera() { return PinholeCamera::from_fov(512, 512, 30.0 * kPi / 180.0, 0.05); }

// The PnP of the scenes with 0.5 px pixel noise: a RANSAC threshold of 6 sigma of that noise.
// The default (1 px) is 5 sigma of the scenarios' 0.2 px and would cut these scenes' tails.
PnpConfig half_pixel_pnp() {
  PnpConfig c;
  c.ransac_threshold_px = 3.0;
  return c;
}

struct Scene {
  Points points;
  Pixels pixels;
  Eigen::Vector3d position;
  Quaternion attitude;
};

Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector3d v(normal(rng), normal(rng), normal(rng));
  return v.normalized();
}

// The camera at `distance` from the centre, looking at it, with a pointing offset of a few degrees.
Quaternion look_at_centre(const Eigen::Vector3d& position, std::mt19937_64& rng) {
  const Eigen::Vector3d z = -position.normalized();
  Eigen::Vector3d helper = Eigen::Vector3d::UnitZ();
  if (std::abs(z.dot(helper)) > 0.9) helper = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d x = z.cross(helper).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r << x, y, z;  // columns: camera axes in A, R(q) body -> asteroid
  std::uniform_real_distribution<double> offset(-0.05, 0.05);
  const Quaternion tilt = quat_exp(Eigen::Vector3d(offset(rng), offset(rng), 3.0 * offset(rng)));
  return quat_multiply(rotation_to_quat(r), tilt);
}

// Up to n landmarks of a 340 m sphere-ish cloud (radius 170 m with 15 % relief) facing a camera
// 1 km away and inside its field of view; pixels with Gaussian noise.
Scene make_scene(std::mt19937_64& rng, int n, double noise_px, double distance = 1000.0) {
  const PinholeCamera camera = make_camera();
  Scene s;
  s.position = distance * random_unit(rng);
  s.attitude = look_at_centre(s.position, rng);
  std::uniform_real_distribution<double> relief(0.85, 1.15);
  std::normal_distribution<double> noise(0.0, noise_px);
  std::vector<Eigen::Vector3d> kept;
  for (int attempt = 0; attempt < 100 * n && static_cast<int>(kept.size()) < n; ++attempt) {
    const Eigen::Vector3d u = random_unit(rng);
    const Eigen::Vector3d p = 170.0 * relief(rng) * u;
    if (u.dot(s.position - p) <= 0.0) continue;
    const Eigen::Vector3d pc = quat_to_dcm(s.attitude) * (p - s.position);
    if (!camera.in_fov(pc)) continue;
    kept.push_back(p);
  }
  s.points.resize(static_cast<Eigen::Index>(kept.size()), 3);
  for (std::size_t i = 0; i < kept.size(); ++i) {
    s.points.row(static_cast<Eigen::Index>(i)) = kept[i].transpose();
  }
  s.pixels = camera.project_points(PinholeCamera::to_camera_frame(s.points, s.position, s.attitude));
  if (noise_px > 0.0) {
    for (Eigen::Index i = 0; i < s.pixels.rows(); ++i) {
      s.pixels(i, 0) += noise(rng);
      s.pixels(i, 1) += noise(rng);
    }
  }
  return s;
}

// Replaces a fraction of the pixels with uniform draws over the image; returns their indices.
std::vector<int> add_outliers(Scene* s, double fraction, std::mt19937_64& rng) {
  std::vector<int> idx(static_cast<std::size_t>(s->pixels.rows()));
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
  std::shuffle(idx.begin(), idx.end(), rng);
  idx.resize(static_cast<std::size_t>(std::lround(fraction * static_cast<double>(idx.size()))));
  std::uniform_real_distribution<double> u(0.0, 511.0);
  for (const int i : idx) s->pixels.row(i) << u(rng), u(rng);
  return idx;
}

double position_error(const PoseEstimate& e, const Scene& s) {
  return (e.position - s.position).norm();
}
double attitude_error(const PoseEstimate& e, const Scene& s) {
  return quat_angle_between(e.attitude, s.attitude);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
TEST(PnpStatus, NamesAreStable) {
  EXPECT_EQ(pose_status_name(PoseStatus::Ok), "ok");
  EXPECT_EQ(pose_status_name(PoseStatus::TooFewCorrespondences), "too_few_correspondences");
  EXPECT_EQ(pose_status_name(PoseStatus::RansacFailed), "ransac_failed");
  EXPECT_EQ(pose_status_name(PoseStatus::RefinementFailed), "refinement_failed");
  EXPECT_EQ(pose_status_name(PoseStatus::NonFinite), "non_finite");
}

TEST(Pnp, RecoversTheExactPoseWithoutNoise) {
  std::mt19937_64 rng(1);
  const PinholeCamera camera = make_camera();
  for (int trial = 0; trial < 20; ++trial) {
    const Scene s = make_scene(rng, 150, 0.0);
    ASSERT_GE(s.points.rows(), 100);
    const PoseEstimate e = estimate_pose(s.points, s.pixels, camera, PnpConfig{});
    ASSERT_TRUE(e.ok()) << pose_status_name(e.status);
    EXPECT_LT(position_error(e, s), 1e-6);
    EXPECT_LT(attitude_error(e, s), 1e-8);
    EXPECT_EQ(e.inliers.size(), static_cast<std::size_t>(s.points.rows()));
    EXPECT_LT(e.rms_reprojection_px, 1e-6);
    EXPECT_NEAR(e.attitude.norm(), 1.0, 1e-12);
  }
}

TEST(Pnp, IsAccurateWithHalfPixelNoise) {
  std::mt19937_64 rng(2);
  const PinholeCamera camera = make_camera();
  std::vector<double> dp, dq;
  for (int trial = 0; trial < 30; ++trial) {
    const Scene s = make_scene(rng, 150, 0.5);
    const PoseEstimate e = estimate_pose(s.points, s.pixels, camera, half_pixel_pnp());
    ASSERT_TRUE(e.ok()) << pose_status_name(e.status);
    dp.push_back(position_error(e, s));
    dq.push_back(attitude_error(e, s));
    // 2-D residuals of 0.5 px per axis: rms sqrt(2) 0.5 = 0.71 px, less the 6 fitted dof.
    EXPECT_GT(e.rms_reprojection_px, 0.55);
    EXPECT_LT(e.rms_reprojection_px, 0.85);
    EXPECT_GE(e.inliers.size(), static_cast<std::size_t>(s.points.rows()) - 2);
  }
  // The reported 1-sigma is ~0.6 m per axis and ~8e-4 rad about the image axes for 150 landmarks
  // at 1 km (translation across the view and rotation about the image axes are nearly
  // interchangeable in a 30 degree field of view, only the body's relief tells them apart).
  EXPECT_LT(median(dp), 2.0);
  EXPECT_LT(*std::max_element(dp.begin(), dp.end()), 5.0);
  EXPECT_LT(median(dq), 2.5e-3);
}

TEST(Pnp, RansacAndHuberBeatSolvePnpWith30PercentOutliers) {
  std::mt19937_64 rng(3);
  const PinholeCamera camera = make_camera();
  std::vector<double> ours_p, peer_p, ours_q, peer_q;
  for (int trial = 0; trial < 20; ++trial) {
    Scene s = make_scene(rng, 150, 0.5);
    const std::vector<int> outliers = add_outliers(&s, 0.3, rng);
    const PoseEstimate e = estimate_pose(s.points, s.pixels, camera, half_pixel_pnp());
    ASSERT_TRUE(e.ok()) << pose_status_name(e.status);
    ours_p.push_back(position_error(e, s));
    ours_q.push_back(attitude_error(e, s));
    // A uniform pixel lands within 3 px of its landmark's projection with probability ~1e-4.
    int flagged = 0;
    for (const int o : outliers) {
      flagged += std::count(e.inliers.begin(), e.inliers.end(), o) > 0 ? 1 : 0;
    }
    EXPECT_LE(flagged, 1);
    const PoseEstimate peer = estimate_pose_opencv_only(s.points, s.pixels, camera);
    peer_p.push_back(peer.ok() ? position_error(peer, s) : 1e9);
    peer_q.push_back(peer.ok() ? attitude_error(peer, s) : kPi);
  }
  EXPECT_LT(median(ours_p), 2.0);
  EXPECT_LT(median(ours_q), 2.5e-3);
  EXPECT_GT(median(peer_p), 10.0 * median(ours_p));
  EXPECT_GT(median(peer_q), 10.0 * median(ours_q));
}

TEST(Pnp, TooFewCorrespondencesIsAStatus) {
  std::mt19937_64 rng(4);
  const PinholeCamera camera = make_camera();
  const Scene s = make_scene(rng, 5, 0.0);
  ASSERT_EQ(s.points.rows(), 5);
  PnpConfig config;  // min_correspondences = 6
  EXPECT_EQ(estimate_pose(s.points, s.pixels, camera, config).status,
            PoseStatus::TooFewCorrespondences);
  const PoseEstimate empty = estimate_pose(Points(0, 3), Pixels(0, 2), camera, config);
  EXPECT_EQ(empty.status, PoseStatus::TooFewCorrespondences);
  EXPECT_FALSE(empty.ok());
  EXPECT_GT(empty.covariance.diagonal().minCoeff(), 1e6);
  // With the minimum lowered, OpenCV's direct five-point solve takes over.
  config.min_correspondences = 5;
  config.min_inliers = 5;
  const PoseEstimate five = estimate_pose(s.points, s.pixels, camera, config);
  ASSERT_TRUE(five.ok()) << pose_status_name(five.status);
  EXPECT_LT(position_error(five, s), 1e-6);
  EXPECT_EQ(estimate_pose_opencv_only(s.points, s.pixels, camera).status,
            PoseStatus::TooFewCorrespondences);
}

TEST(Pnp, FewerInliersThanTheMinimumIsRansacFailed) {
  std::mt19937_64 rng(5);
  const PinholeCamera camera = make_camera();
  Scene s = make_scene(rng, 40, 0.5);
  add_outliers(&s, 0.9, rng);
  const PoseEstimate e = estimate_pose(s.points, s.pixels, camera, half_pixel_pnp());
  EXPECT_EQ(e.status, PoseStatus::RansacFailed);
  EXPECT_TRUE(e.inliers.empty());
}

TEST(Pnp, CallerErrorsThrow) {
  std::mt19937_64 rng(6);
  const PinholeCamera camera = make_camera();
  const Scene s = make_scene(rng, 30, 0.0);
  EXPECT_THROW(estimate_pose(s.points, s.pixels.topRows(29), camera, PnpConfig{}),
               InvalidArgument);
  EXPECT_THROW(estimate_pose_opencv_only(s.points.topRows(10), s.pixels, camera),
               InvalidArgument);
  auto bad = [&](auto mutate) {
    PnpConfig c;
    mutate(c);
    EXPECT_THROW(estimate_pose(s.points, s.pixels, camera, c), InvalidArgument);
  };
  bad([](PnpConfig& c) { c.ransac_threshold_px = 0.0; });
  bad([](PnpConfig& c) { c.ransac_threshold_px = std::numeric_limits<double>::quiet_NaN(); });
  bad([](PnpConfig& c) { c.huber_scale_px = -1.0; });
  bad([](PnpConfig& c) { c.pixel_sigma_px = 0.0; });
  bad([](PnpConfig& c) { c.ransac_confidence = 1.0; });
  bad([](PnpConfig& c) { c.ransac_iterations = 0; });
  bad([](PnpConfig& c) { c.min_correspondences = 3; });
  bad([](PnpConfig& c) { c.min_inliers = 2; });
}

TEST(Pnp, NonFiniteRowsAreAStatus) {
  std::mt19937_64 rng(7);
  const PinholeCamera camera = make_camera();
  Scene s = make_scene(rng, 50, 0.0);
  Scene t = s;
  s.pixels(7, 1) = std::numeric_limits<double>::quiet_NaN();
  t.points(3, 0) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(estimate_pose(s.points, s.pixels, camera, PnpConfig{}).status, PoseStatus::NonFinite);
  EXPECT_EQ(estimate_pose(t.points, t.pixels, camera, PnpConfig{}).status, PoseStatus::NonFinite);
  EXPECT_EQ(estimate_pose_opencv_only(s.points, s.pixels, camera).status, PoseStatus::NonFinite);
}

TEST(Pnp, DegenerateConfigurationsAreNotOk) {
  std::mt19937_64 rng(8);
  const PinholeCamera camera = make_camera();
  Scene s = make_scene(rng, 60, 0.0);
  // All landmarks on one line through the body: rotation about the line is unobservable.
  Scene line = s;
  const Eigen::Vector3d a(-100.0, 20.0, 5.0), b(100.0, -30.0, 40.0);
  for (Eigen::Index i = 0; i < line.points.rows(); ++i) {
    const double t = static_cast<double>(i) / static_cast<double>(line.points.rows() - 1);
    line.points.row(i) = (a + t * (b - a)).transpose();
  }
  line.pixels = camera.project_points(
      PinholeCamera::to_camera_frame(line.points, line.position, line.attitude));
  EXPECT_FALSE(estimate_pose(line.points, line.pixels, camera, PnpConfig{}).ok());
  // Even seeded with the true pose, which explains every landmark, the pose is not determined.
  const State truth = make_state(line.position, Eigen::Vector3d::Zero(), line.attitude,
                                 Eigen::Vector3d::Zero());
  const PoseEstimate seeded = estimate_pose(line.points, line.pixels, camera, PnpConfig{}, &truth);
  EXPECT_FALSE(seeded.ok()) << "collinear landmarks gave an Ok pose";
  EXPECT_FALSE(estimate_pose_opencv_only(line.points, line.pixels, camera).ok());
  // Every landmark the same point.
  Scene same = s;
  for (Eigen::Index i = 0; i < same.points.rows(); ++i) {
    same.points.row(i) = s.points.row(0);
    same.pixels.row(i) = s.pixels.row(0);
  }
  EXPECT_FALSE(estimate_pose(same.points, same.pixels, camera, PnpConfig{}).ok());
  EXPECT_FALSE(estimate_pose_opencv_only(same.points, same.pixels, camera).ok());
}

TEST(Pnp, PriorRescuesAStarvedRansacAndCannotSpoilAGoodOne) {
  std::mt19937_64 rng(9);
  const PinholeCamera camera = make_camera();
  PnpConfig starved = half_pixel_pnp();
  starved.ransac_iterations = 1;
  int rescued = 0;
  for (int trial = 0; trial < 10; ++trial) {
    Scene s = make_scene(rng, 150, 0.5);
    add_outliers(&s, 0.6, rng);
    State prior = make_state(s.position + Eigen::Vector3d(2.0, -1.0, 1.0), Eigen::Vector3d::Zero(),
                             quat_multiply(s.attitude, quat_exp(Eigen::Vector3d(1e-3, 0, 0))),
                             Eigen::Vector3d::Zero());
    const PoseEstimate with = estimate_pose(s.points, s.pixels, camera, starved, &prior);
    ASSERT_TRUE(with.ok()) << pose_status_name(with.status);
    EXPECT_LT(position_error(with, s), 6.0);  // ~1 m per axis from the 60 clean landmarks
    const PoseEstimate without = estimate_pose(s.points, s.pixels, camera, starved);
    rescued += without.ok() ? 0 : 1;
  }
  EXPECT_GE(rescued, 8);  // one 5-point sample is all-inlier with probability 0.4^5 = 1 %

  // A prior 100 m and 5 degrees off changes nothing when RANSAC finds the consensus.
  Scene s = make_scene(rng, 150, 0.5);
  add_outliers(&s, 0.3, rng);
  const State wrong = make_state(s.position + Eigen::Vector3d(100.0, 0.0, 0.0),
                                 Eigen::Vector3d::Zero(),
                                 quat_multiply(s.attitude, quat_exp(Eigen::Vector3d(0, 0.09, 0))),
                                 Eigen::Vector3d::Zero());
  const PoseEstimate a = estimate_pose(s.points, s.pixels, camera, half_pixel_pnp());
  const PoseEstimate b = estimate_pose(s.points, s.pixels, camera, half_pixel_pnp(), &wrong);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a.inliers, b.inliers);
  EXPECT_LT((a.position - b.position).norm(), 1e-9);
}

TEST(Pnp, WithoutRefinementTheRansacPoseIsReturned) {
  std::mt19937_64 rng(10);
  const PinholeCamera camera = make_camera();
  PnpConfig raw = half_pixel_pnp();
  raw.refine = false;
  std::vector<double> raw_p, refined_p;
  for (int trial = 0; trial < 20; ++trial) {
    const Scene s = make_scene(rng, 150, 0.5);
    const PoseEstimate a = estimate_pose(s.points, s.pixels, camera, raw);
    const PoseEstimate b = estimate_pose(s.points, s.pixels, camera, half_pixel_pnp());
    ASSERT_TRUE(a.ok() && b.ok());
    raw_p.push_back(position_error(a, s));
    refined_p.push_back(position_error(b, s));
  }
  EXPECT_LT(median(raw_p), 5.0);
  EXPECT_LE(median(refined_p), median(raw_p) * 1.05);
}

TEST(Pnp, OpencvOnlyRecoversTheExactPoseWithoutNoise) {
  std::mt19937_64 rng(11);
  const PinholeCamera camera = make_camera();
  const Scene s = make_scene(rng, 150, 0.0);
  const PoseEstimate e = estimate_pose_opencv_only(s.points, s.pixels, camera);
  ASSERT_TRUE(e.ok());
  EXPECT_LT(position_error(e, s), 1e-4);
  EXPECT_LT(attitude_error(e, s), 1e-7);
  EXPECT_EQ(e.inliers.size(), static_cast<std::size_t>(s.points.rows()));
}

// NEES of [δp, δθ] over 200 noisy frames. For a consistent covariance each NEES is chi-square
// with 6 dof, so their mean is 6 with a standard deviation of sqrt(12 / 200) = 0.24; the test
// accepts [5.2, 6.8], the two-sided 0.999 interval of that mean.
// The sampler sums per-landmark terms over subsets: at unit weights they add up to the
// information itself, number for number.
TEST(Pnp, InformationIsTheSumOfItsTerms) {
  const PinholeCamera camera = make_camera();
  const Eigen::Matrix3d dcm = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1.0, 2.0, -1.0).normalized())
                                  .toRotationMatrix();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> lateral(-40.0, 40.0), depth(900.0, 1100.0);
  Points pc(12, 3);
  for (Eigen::Index i = 0; i < pc.rows(); ++i) pc.row(i) << lateral(rng), lateral(rng), depth(rng);
  Matrix6d sum = Matrix6d::Zero();
  for (Eigen::Index i = 0; i < pc.rows(); ++i) {
    sum += cffdi::pose_information_term(pc.row(i).transpose(), dcm, camera);
  }
  EXPECT_EQ(sum / (0.5 * 0.5), cffdi::pose_information(pc, dcm, camera, 0.5));
}

TEST(Pnp, CovarianceIsConsistent) {
  std::mt19937_64 rng(12);
  const PinholeCamera camera = make_camera();
  PnpConfig config = half_pixel_pnp();
  config.pixel_sigma_px = 0.5;
  double sum = 0.0;
  const int trials = 200;
  for (int trial = 0; trial < trials; ++trial) {
    const Scene s = make_scene(rng, 120, 0.5);
    const PoseEstimate e = estimate_pose(s.points, s.pixels, camera, config);
    ASSERT_TRUE(e.ok());
    Eigen::Matrix<double, 6, 1> err;
    err.head<3>() = s.position - e.position;
    err.tail<3>() = quat_log(quat_multiply(quat_conjugate(e.attitude), s.attitude));
    const Eigen::LLT<Matrix6d> llt(e.covariance);
    ASSERT_EQ(llt.info(), Eigen::Success);
    ASSERT_LT((e.covariance - e.covariance.transpose()).cwiseAbs().maxCoeff(), 1e-15);
    sum += err.dot(llt.solve(err));
  }
  const double mean_nees = sum / trials;
  RecordProperty("mean_nees", std::to_string(mean_nees));
  EXPECT_GT(mean_nees, 5.2);
  EXPECT_LT(mean_nees, 6.8);
}

}  // namespace
}  // namespace cffdi
