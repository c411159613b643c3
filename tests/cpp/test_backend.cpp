#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "cffdi/backend.h"
#include "cffdi/error.h"

namespace cffdi {
namespace {

using Points = Eigen::Matrix<double, Eigen::Dynamic, 3>;
using Pixels = Eigen::Matrix<double, Eigen::Dynamic, 2>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix12d = Eigen::Matrix<double, 12, 12>;

constexpr double kPi = 3.14159265358979323846;
constexpr double kGm = 3.5;  // the default 340 m body at 2.6 g/cm^3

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

TEST(BackendStatus, NamesAreStable) {
  EXPECT_EQ(pose_status_name(PoseStatus::Ok), "ok");
  EXPECT_EQ(pose_status_name(PoseStatus::TooFewCorrespondences), "too_few_correspondences");
  EXPECT_EQ(pose_status_name(PoseStatus::RansacFailed), "ransac_failed");
  EXPECT_EQ(pose_status_name(PoseStatus::RefinementFailed), "refinement_failed");
  EXPECT_EQ(pose_status_name(PoseStatus::NonFinite), "non_finite");
  EXPECT_EQ(update_status_name(UpdateStatus::Accepted), "accepted");
  EXPECT_EQ(update_status_name(UpdateStatus::Rejected), "rejected");
  EXPECT_EQ(update_status_name(UpdateStatus::Skipped), "skipped");
}

TEST(BackendPnp, RecoversTheExactPoseWithoutNoise) {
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

TEST(BackendPnp, IsAccurateWithHalfPixelNoise) {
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

TEST(BackendPnp, RansacAndHuberBeatSolvePnpWith30PercentOutliers) {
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

TEST(BackendPnp, TooFewCorrespondencesIsAStatus) {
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

TEST(BackendPnp, FewerInliersThanTheMinimumIsRansacFailed) {
  std::mt19937_64 rng(5);
  const PinholeCamera camera = make_camera();
  Scene s = make_scene(rng, 40, 0.5);
  add_outliers(&s, 0.9, rng);
  const PoseEstimate e = estimate_pose(s.points, s.pixels, camera, half_pixel_pnp());
  EXPECT_EQ(e.status, PoseStatus::RansacFailed);
  EXPECT_TRUE(e.inliers.empty());
}

TEST(BackendPnp, CallerErrorsThrow) {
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

TEST(BackendPnp, NonFiniteRowsAreAStatus) {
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

TEST(BackendPnp, DegenerateConfigurationsAreNotOk) {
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

TEST(BackendPnp, PriorRescuesAStarvedRansacAndCannotSpoilAGoodOne) {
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

TEST(BackendPnp, WithoutRefinementTheRansacPoseIsReturned) {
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

TEST(BackendPnp, OpencvOnlyRecoversTheExactPoseWithoutNoise) {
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
TEST(BackendPnp, CovarianceIsConsistent) {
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

// --- EKF ---------------------------------------------------------------------------------------

Dynamics make_dynamics() {
  Environment env;
  env.gm_m3_s2 = kGm;
  return Dynamics(SpacecraftParams{}, env);
}

State orbit_state() {
  const double r = 1000.0;
  return make_state({r, 0.0, 0.0}, {0.0, std::sqrt(kGm / r), 0.0},
                    quat_exp(Eigen::Vector3d(0.3, -1.2, 0.4)), {0.002, -0.001, 0.003});
}

Eigen::Vector3d torque_at(double t) {
  return {2e-4 * std::sin(0.3 * t), -1e-4 * std::cos(0.2 * t), 1.5e-4 * std::sin(0.1 * t + 1.0)};
}

PoseEstimate measure(const State& truth, double sigma_p, double sigma_q, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  PoseEstimate m;
  m.status = PoseStatus::Ok;
  m.position = truth.segment<3>(kPosition) + sigma_p * Eigen::Vector3d(n(rng), n(rng), n(rng));
  m.attitude = quat_multiply(truth.segment<4>(kAttitude),
                             quat_exp(sigma_q * Eigen::Vector3d(n(rng), n(rng), n(rng))));
  m.covariance.setZero();
  m.covariance.diagonal() << Eigen::Vector3d::Constant(sigma_p * sigma_p),
      Eigen::Vector3d::Constant(sigma_q * sigma_q);
  return m;
}

Matrix12d initial_covariance() {
  Eigen::Matrix<double, 12, 1> sd;
  sd << Eigen::Vector3d::Constant(30.0), Eigen::Vector3d::Constant(0.05),
      Eigen::Vector3d::Constant(0.05), Eigen::Vector3d::Constant(0.01);
  return sd.cwiseProduct(sd).asDiagonal();
}

State perturbed(const State& x, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  StateTangent d;
  for (int i = 0; i < 12; ++i) d[i] = n(rng);
  d.segment<3>(kTangentPosition) *= 20.0;
  d.segment<3>(kTangentVelocity) *= 0.03;
  d.segment<3>(kTangentAttitude) *= 0.03;
  d.segment<3>(kTangentRate) *= 0.005;
  return state_plus(x, d);
}

bool spd(const Matrix12d& p) {
  if (!p.allFinite() || (p - p.transpose()).cwiseAbs().maxCoeff() != 0.0) return false;
  const Eigen::SelfAdjointEigenSolver<Matrix12d> eig(p);
  return eig.eigenvalues().minCoeff() > 0.0;
}

TEST(BackendEkf, TransitionIsTheTangentJacobianOfTheStep) {
  const Dynamics d = make_dynamics();
  EkfConfig config;
  config.process_noise_density.setZero();
  Ekf ekf(d, config);
  const State x = orbit_state();
  const Eigen::Vector3d u = torque_at(3.0);
  const double dt = 0.1;
  ekf.initialize(x, Matrix12d::Identity());
  ekf.predict(u, dt);
  // Central differences of step(x ⊕ δ) ⊖ step(x) with steps scaled to each block.
  const State y = d.step(x, u, dt);
  Matrix12d phi;
  for (int k = 0; k < 12; ++k) {
    const double h = k < 3 ? 1e-2 : (k < 6 ? 1e-5 : 1e-6);
    StateTangent e = StateTangent::Zero();
    e[k] = h;
    phi.col(k) = (state_difference(d.step(state_plus(x, e), u, dt), y) -
                  state_difference(d.step(state_plus(x, -e), u, dt), y)) /
                 (2.0 * h);
  }
  const Matrix12d expected = phi * phi.transpose();
  EXPECT_LT((ekf.covariance() - expected).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((ekf.state() - y).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(BackendEkf, ConvergesOnAnOrbitWithNoisyPoses) {
  const Dynamics d = make_dynamics();
  Ekf ekf(d, EkfConfig{});
  std::mt19937_64 rng(20);
  State truth = orbit_state();
  ekf.initialize(perturbed(truth, rng), initial_covariance());
  const double sigma_p = 2.0, sigma_q = 2e-3, dt = 0.02;
  double sum_p = 0.0, sum_q = 0.0;
  int counted = 0, accepted = 0;
  const int frames = 600;  // 60 s at 10 Hz
  for (int frame = 0; frame < frames; ++frame) {
    for (int k = 0; k < 5; ++k) {
      const Eigen::Vector3d u = torque_at((frame * 5 + k) * dt);
      truth = d.step(truth, u, dt);
      ekf.predict(u, dt);
    }
    accepted += ekf.update_pose(measure(truth, sigma_p, sigma_q, rng)) == UpdateStatus::Accepted;
    if (frame >= frames - 200) {
      const StateTangent e = state_difference(ekf.state(), truth);
      sum_p += e.segment<3>(kTangentPosition).squaredNorm();
      sum_q += e.segment<3>(kTangentAttitude).squaredNorm();
      ++counted;
    }
  }
  EXPECT_GE(accepted, frames - 5);  // a 0.999 gate rejects about one good measurement in 1000
  const double rms_p = std::sqrt(sum_p / counted);
  const double rms_q = std::sqrt(sum_q / counted);
  // The measurement's own 3-D error is sqrt(3) sigma = 3.5 m and 3.5e-3 rad.
  EXPECT_LT(rms_p, sigma_p);
  EXPECT_LT(rms_q, sigma_q);
  EXPECT_LT((ekf.state().segment<3>(kVelocity) - truth.segment<3>(kVelocity)).norm(), 0.05);
}

TEST(BackendEkf, CovarianceStaysSymmetricPositiveDefiniteOver2000Frames) {
  const Dynamics d = make_dynamics();
  Ekf ekf(d, EkfConfig{});
  std::mt19937_64 rng(21);
  State truth = orbit_state();
  ekf.initialize(perturbed(truth, rng), initial_covariance());
  int rejected = 0, skipped = 0, accepted = 0;
  for (int frame = 0; frame < 2000; ++frame) {
    for (int k = 0; k < 5; ++k) {
      const Eigen::Vector3d u = torque_at((frame * 5 + k) * 0.02);
      truth = d.step(truth, u, 0.02);
      ekf.predict(u, 0.02);
    }
    PoseEstimate m = measure(truth, 1.0, 1e-3, rng);
    if (frame % 13 == 6) m = measure(truth, 1e-3, 1e-6, rng);  // near-singular innovation
    if (frame % 17 == 8) m.covariance *= 1e4;                  // nearly uninformative
    // A 100 m jump is consistent with a 100 m sigma, so the weak frames carry no outlier.
    const bool outlier = frame % 7 == 3 && frame % 17 != 8;
    if (outlier) m.position += Eigen::Vector3d(100.0, -50.0, 30.0);
    bool bad = false;
    if (frame % 11 == 5) m.status = PoseStatus::RansacFailed, bad = true;
    if (frame % 19 == 9) m.covariance(0, 0) = -1.0, bad = true;  // not positive definite
    if (frame % 23 == 10) m.position.x() = std::numeric_limits<double>::quiet_NaN(), bad = true;
    const UpdateStatus status = ekf.update_pose(m);
    if (bad) {
      ASSERT_EQ(status, UpdateStatus::Skipped) << "frame " << frame;
      ++skipped;
    } else if (outlier) {
      ASSERT_EQ(status, UpdateStatus::Rejected) << "frame " << frame;
      ++rejected;
    } else {
      accepted += status == UpdateStatus::Accepted ? 1 : 0;
    }
    ASSERT_TRUE(spd(ekf.covariance())) << "frame " << frame;
    ASSERT_TRUE(ekf.state().allFinite());
  }
  EXPECT_GT(rejected, 200);
  EXPECT_GT(skipped, 250);
  EXPECT_GT(accepted, 1200);  // of ~1300 good measurements; the 0.999 gate drops a few
  EXPECT_LT(state_difference(ekf.state(), truth).segment<3>(kTangentPosition).norm(), 3.0);
}

TEST(BackendEkf, GateRejectsA100mJumpAndLeavesTheState) {
  const Dynamics d = make_dynamics();
  Ekf ekf(d, EkfConfig{});
  std::mt19937_64 rng(22);
  State truth = orbit_state();
  ekf.initialize(perturbed(truth, rng), initial_covariance());
  for (int frame = 0; frame < 100; ++frame) {
    truth = d.step(truth, Eigen::Vector3d::Zero(), 0.1);
    ekf.predict(Eigen::Vector3d::Zero(), 0.1);
    ekf.update_pose(measure(truth, 1.0, 1e-3, rng));
  }
  truth = d.step(truth, Eigen::Vector3d::Zero(), 0.1);
  ekf.predict(Eigen::Vector3d::Zero(), 0.1);
  const State before = ekf.state();
  const Matrix12d p_before = ekf.covariance();
  PoseEstimate jump = measure(truth, 1.0, 1e-3, rng);
  jump.position += Eigen::Vector3d(0.0, 100.0, 0.0);
  EXPECT_EQ(ekf.update_pose(jump), UpdateStatus::Rejected);
  EXPECT_GT(ekf.last_innovation_chi2(), EkfConfig{}.gate_chi2);
  EXPECT_EQ(ekf.state(), before);
  EXPECT_EQ(ekf.covariance(), p_before);
  // The same measurement without the jump passes.
  jump.position -= Eigen::Vector3d(0.0, 100.0, 0.0);
  EXPECT_EQ(ekf.update_pose(jump), UpdateStatus::Accepted);
  EXPECT_LT(ekf.last_innovation_chi2(), EkfConfig{}.gate_chi2);
}

TEST(BackendEkf, SkippedLeavesTheStateAsPredicted) {
  const Dynamics d = make_dynamics();
  Ekf ekf(d, EkfConfig{});
  std::mt19937_64 rng(23);
  const State truth = orbit_state();
  ekf.initialize(truth, initial_covariance());
  ekf.predict(torque_at(0.0), 0.1);
  const State predicted = ekf.state();
  const Matrix12d p = ekf.covariance();
  for (const PoseStatus status : {PoseStatus::TooFewCorrespondences, PoseStatus::RansacFailed,
                                  PoseStatus::RefinementFailed, PoseStatus::NonFinite}) {
    PoseEstimate m = measure(truth, 1.0, 1e-3, rng);
    m.status = status;
    EXPECT_EQ(ekf.update_pose(m), UpdateStatus::Skipped);
    EXPECT_EQ(ekf.state(), predicted);
    EXPECT_EQ(ekf.covariance(), p);
    EXPECT_TRUE(std::isnan(ekf.last_innovation_chi2()));
  }
}

TEST(BackendEkf, UpdateMovesTowardsTheMeasurementByTheGain) {
  const Dynamics d = make_dynamics();
  Ekf ekf(d, EkfConfig{});
  const State x = orbit_state();
  Matrix12d p0 = Matrix12d::Identity() * 1e-2;
  p0.block<3, 3>(0, 0) = Eigen::Matrix3d::Identity() * 4.0;
  ekf.initialize(x, p0);
  PoseEstimate m;
  m.status = PoseStatus::Ok;
  m.position = x.segment<3>(kPosition) + Eigen::Vector3d(3.0, 0.0, 0.0);
  m.attitude = quat_multiply(x.segment<4>(kAttitude), quat_exp(Eigen::Vector3d(0.0, 0.1, 0.0)));
  m.covariance = Matrix6d::Identity() * 1e-2;
  m.covariance.block<3, 3>(0, 0) = Eigen::Matrix3d::Identity() * 4.0;
  ASSERT_EQ(ekf.update_pose(m), UpdateStatus::Accepted);
  // Equal prior and measurement variances, no cross terms: the estimate goes half way.
  const StateTangent e = state_difference(ekf.state(), x);
  EXPECT_NEAR(e[0], 1.5, 1e-12);
  EXPECT_NEAR(e[kTangentAttitude + 1], 0.05, 1e-12);
  EXPECT_NEAR(ekf.covariance()(0, 0), 2.0, 1e-12);
  // The attitude block, halved, then rotated by the reset Jacobian (which keeps the variance
  // along the correction and mixes the other two by a rotation of about 0.05 rad).
  EXPECT_NEAR(ekf.covariance()(kTangentAttitude + 1, kTangentAttitude + 1), 5e-3, 1e-12);
  const Eigen::Matrix3d p_att = ekf.covariance().block<3, 3>(kTangentAttitude, kTangentAttitude);
  EXPECT_NEAR(p_att.trace(), 1.5e-2, 1e-5);
  EXPECT_NEAR(ekf.last_innovation_chi2(), 9.0 / 8.0 + 0.01 / 0.02, 1e-9);
}

TEST(BackendEkf, CallerErrorsThrow) {
  const Dynamics d = make_dynamics();
  Ekf ekf(d, EkfConfig{});
  EXPECT_FALSE(ekf.initialized());
  EXPECT_THROW(ekf.predict(Eigen::Vector3d::Zero(), 0.1), InvalidArgument);
  EXPECT_THROW(ekf.update_pose(PoseEstimate{}), InvalidArgument);
  State x = orbit_state();
  Matrix12d not_spd = Matrix12d::Identity();
  not_spd(3, 3) = -1.0;
  EXPECT_THROW(ekf.initialize(x, not_spd), InvalidArgument);
  Matrix12d asym = Matrix12d::Identity();
  asym(0, 1) = 0.5;
  EXPECT_THROW(ekf.initialize(x, asym), InvalidArgument);
  State nan = x;
  nan[4] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(ekf.initialize(nan, Matrix12d::Identity()), InvalidArgument);
  ekf.initialize(x, Matrix12d::Identity());
  EXPECT_TRUE(ekf.initialized());
  EXPECT_THROW(ekf.predict(Eigen::Vector3d::Zero(), 0.0), InvalidArgument);
  EXPECT_THROW(ekf.predict(Eigen::Vector3d::Constant(std::nan("")), 0.1), InvalidArgument);
  EkfConfig bad;
  bad.gate_chi2 = 0.0;
  EXPECT_THROW(Ekf(d, bad), InvalidArgument);
  bad = EkfConfig{};
  bad.process_noise_density[2] = -1.0;
  EXPECT_THROW(Ekf(d, bad), InvalidArgument);
}

}  // namespace
}  // namespace cffdi
