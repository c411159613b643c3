#include <gtest/gtest.h>

#include <algorithm>
#include <iterator>

#include <cmath>
#include <Eigen/Cholesky>
#include <memory>
#include <random>
#include <tuple>
#include <vector>

#include "cffdi/counterfactual.h"
#include "cffdi/error.h"
#include "cffdi/raycast.h"
#include "support.h"

namespace {

using cffdi::CounterfactualConfig;
using cffdi::CounterfactualSampler;
using cffdi::FaultKind;
using cffdi::State;
using Covariance = Eigen::Matrix<double, 12, 12>;
using Points = Eigen::Matrix<double, Eigen::Dynamic, 3>;

constexpr double kRadius = 250.0;
constexpr double kGm = 8.7;  // a 250 m body of density 2000 kg/m^3

Covariance belief_covariance() {
  Eigen::Matrix<double, 12, 1> sigma;
  sigma << Eigen::Vector3d::Constant(5.0), Eigen::Vector3d::Constant(0.01),
      Eigen::Vector3d::Constant(0.02), Eigen::Vector3d::Constant(0.01);
  return sigma.array().square().matrix().asDiagonal();
}

class CounterfactualTests : public ::testing::Test {
 protected:
  CounterfactualSampler make(const CounterfactualConfig& config = {},
                             std::shared_ptr<const cffdi::MeshRayCaster> caster = nullptr) const {
    return CounterfactualSampler(map, camera, dynamics, pipeline,
                                 cffdi::ReliabilityRegistry::paper(), cffdi::IlluminationWindow{},
                                 config, std::move(caster));
  }

  // The pipeline's association of the detections through the predicted state on the full map:
  // the normal gate, or the recovery gate when the normal one leaves PnP without a supported
  // pose (counterfactual.h, "Association"); and whether the pose is supported.
  std::pair<std::vector<int>, bool> associate_as_pipeline(const cffdi::Detections& detections,
                                                          const State& predicted) const {
    const auto supported = [&](const std::vector<int>& associated) {
      int matched = 0, correct = 0;
      for (std::size_t j = 0; j < associated.size(); ++j) {
        if (associated[j] < 0) continue;
        ++matched;
        correct += associated[j] == detections.truth_landmark[j] ? 1 : 0;
      }
      return correct >= pipeline.pnp.min_inliers &&
             cffdi::supported_by_associations(correct, matched);
    };
    cffdi::AssociationConfig gate = pipeline.association;
    std::vector<int> normal = cffdi::associate(detections.pixels, map, camera, predicted, gate);
    if (supported(normal)) return {normal, true};
    gate.gate_px = pipeline.recovery.gate_px;
    std::vector<int> wide = cffdi::associate(detections.pixels, map, camera, predicted, gate);
    if (supported(wide)) return {wide, true};
    return {normal, false};
  }

  cffdi::LandmarkMap map = cffdi::testing::fibonacci_sphere_map(600, kRadius);
  cffdi::PipelineConfig pipeline;
  cffdi::PinholeCamera camera = cffdi::PinholeCamera::from_fov(512, 512, 30.0 * M_PI / 180.0, 0.04);
  cffdi::Dynamics dynamics = cffdi::testing::small_body_dynamics(kGm);
  Eigen::Vector3d sun = dynamics.environment().sun_direction;
  State x = cffdi::testing::nadir_state_on_x(1000.0, kGm);
  Covariance point = Covariance::Zero();
  Covariance wide = belief_covariance();
  Eigen::Vector3d no_torque = Eigen::Vector3d::Zero();
};

Eigen::VectorXd column_means(const Eigen::MatrixXd& m) { return m.colwise().mean().transpose(); }

// The q-quantile of every column (nearest rank).
Eigen::VectorXd column_quantiles(const Eigen::MatrixXd& m, double q) {
  Eigen::VectorXd out(m.cols());
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    std::vector<double> v(m.col(j).data(), m.col(j).data() + m.rows());
    const auto rank = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(rank), v.end());
    out[j] = v[rank];
  }
  return out;
}

Eigen::VectorXd column_std(const Eigen::MatrixXd& m) {
  const Eigen::MatrixXd centred = m.rowwise() - m.colwise().mean();
  return (centred.colwise().squaredNorm() / static_cast<double>(m.rows() - 1)).cwiseSqrt().transpose();
}

TEST_F(CounterfactualTests, ShapesAndFiniteness) {
  CounterfactualConfig config;
  config.samples = 12;
  auto sampler = make(config);
  std::mt19937_64 rng(1);
  for (int k = 0; k < cffdi::kFaultKindCount; ++k) {
    const Eigen::MatrixXd r = sampler.sample(x, wide, no_torque, static_cast<FaultKind>(k), sun, rng);
    ASSERT_EQ(r.rows(), 12);
    ASSERT_EQ(r.cols(), 6);
    EXPECT_TRUE(r.allFinite());
    EXPECT_GE(r.minCoeff(), 0.0);
    EXPECT_LE(r.maxCoeff(), 1.0);
  }
  const std::vector<FaultKind> all = {FaultKind::None, FaultKind::DynamicScene,
                                      FaultKind::SensorDamage, FaultKind::VisuallyDeprived};
  const auto draws = sampler.sample_all(x, wide, no_torque, all, sun, rng);
  ASSERT_EQ(draws.size(), 4u);
  for (const auto& d : draws) {
    EXPECT_EQ(d.rows(), 12);
    EXPECT_EQ(d.cols(), 6);
    EXPECT_TRUE(d.allFinite());
  }
  EXPECT_DOUBLE_EQ(sampler.frame_dt(), 0.1);
}

TEST_F(CounterfactualTests, DeterministicFromTheSeed) {
  auto a = make();
  auto b = make();
  std::mt19937_64 r1(42), r2(42), r3(43);
  const Eigen::MatrixXd s1 = a.sample(x, wide, no_torque, FaultKind::SensorDamage, sun, r1);
  const Eigen::MatrixXd s2 = b.sample(x, wide, no_torque, FaultKind::SensorDamage, sun, r2);
  const Eigen::MatrixXd s3 = a.sample(x, wide, no_torque, FaultKind::SensorDamage, sun, r3);
  EXPECT_EQ(s1, s2);
  EXPECT_NE(s1, s3);
  // The generators advanced identically, and reusing a sampler's buffers changes nothing.
  EXPECT_EQ(r1, r2);
  std::mt19937_64 r4(42);
  EXPECT_EQ(a.sample(x, wide, no_torque, FaultKind::SensorDamage, sun, r4), s1);
}

TEST_F(CounterfactualTests, HealthySamplesAreNearZero) {
  auto sampler = make();
  std::mt19937_64 rng(5);
  const Eigen::VectorXd m =
      column_means(sampler.sample(x, point, no_torque, FaultKind::None, sun, rng));
  // A slow orbit (0.09 m/s), no rotation, many features, no stuck pixels: every test healthy.
  EXPECT_LT(m[0], 0.01);  // r1: tens of features
  EXPECT_LT(m[1], 0.05);  // r2: noisy detections (almost) never coincide to 1e-3 px
  EXPECT_LT(m[2], 0.01);
  EXPECT_LT(m[3], 0.05);
  EXPECT_LT(m[4], 0.05);
  EXPECT_LT(m[5], 0.05);
}

// The pipeline matches image clutter to the landmarks it predicts but does not detect: with
// clutter at every predicted landmark, the feature count is every landmark in view and facing,
// detected or not; without clutter the draws are the ones of a call without a history.
TEST_F(CounterfactualTests, AssociationClutterMatchesThePredictedUndetectedLandmarks) {
  const auto feature_counts = [](const Eigen::MatrixXd& r) {
    return Eigen::VectorXd((1.0 - r.col(0).array()).atanh() *
                           cffdi::ReliabilityConfig{}.scales[0]);
  };
  auto sampler = make();
  std::mt19937_64 r1(11), r2(11), r3(11);
  const Eigen::MatrixXd plain = sampler.sample(x, point, no_torque, FaultKind::None, sun, r1);
  const Eigen::MatrixXd none =
      sampler.sample(x, point, no_torque, FaultKind::None, sun, r2, cffdi::PipelineHistory{});
  EXPECT_EQ(plain, none);
  const Eigen::MatrixXd cluttered = sampler.sample(x, point, no_torque, FaultKind::None, sun, r3,
                                                   cffdi::PipelineHistory{0, 1.0});
  const double cos_max = std::cos(pipeline.detection.max_view_angle_rad);
  const Eigen::Matrix3d dcm = cffdi::quat_to_dcm(x.segment<4>(cffdi::kAttitude));
  int in_view = 0;
  for (Eigen::Index i = 0; i < map.size(); ++i) {
    const Eigen::Vector3d d = map.points.row(i).transpose() - x.segment<3>(cffdi::kPosition);
    if (-map.normals.row(i).dot(d) / d.norm() <= cos_max) continue;
    const Eigen::Vector3d p = dcm * d;
    if (p.z() > 0.0 && camera.in_image(camera.project(p))) ++in_view;
  }
  const Eigen::VectorXd detected = feature_counts(plain);
  const Eigen::VectorXd matched = feature_counts(cluttered);
  EXPECT_GT(in_view, detected.maxCoeff() + 10.0);  // the window leaves many undetected
  // Within a landmark or two of the view's edge as the camera moves over the frame.
  EXPECT_NEAR(matched.minCoeff(), in_view, 2.5);
  EXPECT_NEAR(matched.maxCoeff(), in_view, 2.5);
  EXPECT_THROW(sampler.sample(x, point, no_torque, FaultKind::None, sun, r3,
                              cffdi::PipelineHistory{0, -1.0}),
               cffdi::InvalidArgument);
}

// The share of frame k-1's associated landmarks that frame k associates too.
class KeptAssociations : public cffdi::ReliabilityTest {
 public:
  std::string name() const override { return "kept_associations"; }
  double statistic(const std::vector<const cffdi::FrameRecord*>& window,
                   const cffdi::ReliabilityContext&) const override {
    std::vector<int> before, after;
    for (const int id : window[0]->landmarks) {
      if (id >= 0) before.push_back(id);
    }
    for (const int id : window[1]->landmarks) {
      if (id >= 0) after.push_back(id);
    }
    std::sort(before.begin(), before.end());
    std::sort(after.begin(), after.end());
    std::vector<int> both;
    std::set_intersection(before.begin(), before.end(), after.begin(), after.end(),
                          std::back_inserter(both));
    return before.empty() ? 1.0 : static_cast<double>(both.size()) / before.size();
  }
};

// A clutter corner is a point of the scene: while the filter follows the truth, the corner that
// matched an undetected landmark at k-1 still matches it at k (drawn again in each frame, only
// about half would at a clutter chance of one half), which is what the optical-flow test counts.
TEST_F(CounterfactualTests, AssociationClutterStaysWithTheScene) {
  auto registry = cffdi::ReliabilityRegistry(2);
  registry.add(std::make_shared<KeptAssociations>(), 1.0);
  CounterfactualConfig config;
  config.samples = 50;
  config.severity_low = 1.0;
  CounterfactualSampler sampler(map, camera, dynamics, pipeline, registry,
                                cffdi::IlluminationWindow{}, config);
  // A clutter chance of one half at the 6 px gate.
  const double density = std::log(2.0) / (M_PI * 36.0);
  std::mt19937_64 rng(17);
  const Eigen::MatrixXd r = sampler.sample(x, point, no_torque, FaultKind::VisuallyDeprived, sun,
                                           rng, cffdi::PipelineHistory{0, density});
  // r = tanh(share); the view's edge takes a landmark or two between the frames.
  const Eigen::ArrayXd share = r.col(0).array().atanh();
  EXPECT_GT(share.minCoeff(), 0.9) << share.transpose();
}

TEST_F(CounterfactualTests, EachFaultMovesItsTests) {
  CounterfactualConfig severe;
  severe.severity_low = 1.0;
  auto sampler = make(severe);
  std::mt19937_64 rng(7);
  const std::vector<FaultKind> all = {FaultKind::None, FaultKind::DynamicScene,
                                      FaultKind::SensorDamage, FaultKind::VisuallyDeprived};
  const auto draws = sampler.sample_all(x, point, no_torque, all, sun, rng);
  const Eigen::VectorXd h = column_means(draws[0]);
  const Eigen::VectorXd d1 = column_means(draws[1]);
  const Eigen::VectorXd d2 = column_means(draws[2]);
  const Eigen::VectorXd d3 = column_means(draws[3]);
  // δ1 at a point belief: the EKF expects no spin, so its gate rejects every spinning pose and
  // the estimate is the prediction (the motion tests stay healthy); the blur still takes
  // features. At the pipeline's second rejection in a row the filter restarts at the pose, and
  // the inter-frame transformation shows the spin.
  EXPECT_NEAR(d1[5], h[5], 0.05);
  std::mt19937_64 again(7);
  const auto restarted =
      sampler.sample_all(x, point, no_torque, all, sun, again,
                         cffdi::PipelineHistory{pipeline.recovery.max_rejections - 1, 0.0});
  EXPECT_GT(column_quantiles(restarted[1], 0.75)[5], h[5] + 0.3);
  // The feature count does not depend on the estimate: every draw loses features to the blur.
  EXPECT_GT(d1[0], h[0] + 0.05);
  // δ2: stationary pixels.
  EXPECT_GT(d2[1], h[1] + 0.5);
  // δ3: fewer features, the motion tests left healthy (the estimate moves only with the
  // pose's noise from fewer landmarks).
  EXPECT_GT(d3[0], h[0] + 0.02);
  EXPECT_NEAR(d3[2], h[2], 0.01);
  EXPECT_NEAR(d3[5], h[5], 0.01);
  EXPECT_LT(d3[1], 0.05);
}

TEST_F(CounterfactualTests, BeliefCovarianceWidensTheSpread) {
  auto sampler = make();
  std::mt19937_64 r1(9), r2(9);
  const Eigen::VectorXd narrow =
      column_std(sampler.sample(x, point, no_torque, FaultKind::None, sun, r1));
  const Eigen::VectorXd spread =
      column_std(sampler.sample(x, wide, no_torque, FaultKind::None, sun, r2));
  // At a point belief the estimate at k varies only with the pose's measurement noise; a wide
  // belief moves the true state, which the filter's update follows.
  EXPECT_GT(narrow[5], 0.0);
  EXPECT_GT(spread[5], 3.0 * narrow[5]);
  EXPECT_GT(spread[0], narrow[0]);
}

TEST_F(CounterfactualTests, EstimateFollowsThePoseThroughTheFilter) {
  // Without pixel noise the measured pose is the true one: at a point belief the estimate is the
  // filter's update towards it, so the prediction of the inter-frame transformation collapses to
  // one value, the same under δ0 and δ3 (which lose features but not the pose).
  pipeline.detection.pixel_noise_px = 0.0;
  auto sampler = make();
  std::mt19937_64 rng(4);
  const std::vector<FaultKind> pair = {FaultKind::None, FaultKind::VisuallyDeprived};
  const auto draws = sampler.sample_all(x, point, no_torque, pair, sun, rng);
  EXPECT_LT(column_std(draws[0])[5], 1e-9);
  EXPECT_NEAR(draws[0](0, 5), draws[1](0, 5), 1e-9);
}

TEST_F(CounterfactualTests, WheelTorqueAboutTheOpticalAxisIsPowerlessUnderDynamicScene) {
  auto sampler = make();
  const Eigen::Vector3d uz(0.0, 0.0, 0.01);
  std::mt19937_64 r1(3), r2(3), r3(3), r4(3);
  const Eigen::MatrixXd free = sampler.sample(x, point, no_torque, FaultKind::DynamicScene, sun, r1);
  const Eigen::MatrixXd pushed = sampler.sample(x, point, uz, FaultKind::DynamicScene, sun, r2);
  // The disturbance cancels u_z, so the spinning truth under δ1 ignores it (up to round-off)
  // and so does the feature count its blur decides; the estimates may follow u_z, as the EKF
  // predicts with the torque it commanded.
  EXPECT_LT((free - pushed).cwiseAbs().col(0).maxCoeff(), 1e-9);
  EXPECT_GT(free.col(0).maxCoeff(), 0.05);
  // ...while the healthy prediction does spin up.
  const Eigen::MatrixXd h0 = sampler.sample(x, point, no_torque, FaultKind::None, sun, r3);
  const Eigen::MatrixXd h1 = sampler.sample(x, point, uz, FaultKind::None, sun, r4);
  EXPECT_GT(h1.col(2).mean(), h0.col(2).mean() + 1e-3);
}

TEST_F(CounterfactualTests, SampleAllSharesTheBeliefDraws) {
  // Without pixel noise, with a still camera and a belief uncertain in position only (no motion
  // to blur), δ0
  // draws nothing of its own, so two δ0 hypotheses of one call see the same true states and
  // agree draw by draw, while a second call draws other states.
  pipeline.detection.pixel_noise_px = 0.0;
  auto sampler = make();
  Covariance positional = Covariance::Zero();
  positional.diagonal().head<3>().setConstant(25.0);
  State still = x;
  still.segment<3>(cffdi::kVelocity).setZero();
  std::mt19937_64 rng(13);
  const std::vector<FaultKind> twice = {FaultKind::None, FaultKind::None};
  const auto draws = sampler.sample_all(still, positional, no_torque, twice, sun, rng);
  EXPECT_LT((draws[0] - draws[1]).cwiseAbs().maxCoeff(), 1e-12);
  const auto other = sampler.sample_all(still, positional, no_torque, twice, sun, rng);
  EXPECT_GT((draws[0] - other[0]).cwiseAbs().maxCoeff(), 1e-3);
}

TEST_F(CounterfactualTests, SeverityPriorSpreadsTheSpin) {
  // A fixed severe prior loses more features to the blur than a fixed mild one.
  CounterfactualConfig mild, severe;
  mild.severity_low = mild.severity_high = cffdi::kMildSeverity;
  severe.severity_low = severe.severity_high = 1.0;
  std::mt19937_64 r1(8), r2(8);
  auto a = make(mild);
  auto b = make(severe);
  const double r1_mild = column_means(a.sample(x, point, no_torque, FaultKind::DynamicScene, sun, r1))[0];
  const double r1_severe =
      column_means(b.sample(x, point, no_torque, FaultKind::DynamicScene, sun, r2))[0];
  EXPECT_GT(r1_severe, r1_mild + 0.02);
}

TEST_F(CounterfactualTests, SemiDefiniteCovarianceIsAccepted) {
  auto sampler = make();
  Covariance p = Covariance::Zero();
  p(cffdi::kTangentRate + 2, cffdi::kTangentRate + 2) = 1e-4;
  std::mt19937_64 rng(2);
  const Eigen::MatrixXd r = sampler.sample(x, p, no_torque, FaultKind::None, sun, rng);
  EXPECT_TRUE(r.allFinite());
  EXPECT_GT(column_std(r)[2], 1e-3);
}

// The prediction written out on the full map from the library's public pieces, drawing from the
// generator in the sampler's order (belief draws first, then per draw the severity, the
// scenario, the spin-up, the two detections and the pose's noise): the candidate map must change
// nothing.
TEST_F(CounterfactualTests, CandidateMapGivesTheFullMapNumbers) {
  CounterfactualConfig config;
  config.samples = 10;
  auto sampler = make(config);
  const auto registry = cffdi::ReliabilityRegistry::paper();
  const cffdi::ReliabilityContext context{&map, &camera};
  const Eigen::Vector3d u(0.001, -0.002, 0.0);
  const std::vector<FaultKind> all = {FaultKind::None, FaultKind::DynamicScene,
                                      FaultKind::SensorDamage, FaultKind::VisuallyDeprived};
  for (const Covariance& p : {point, wide}) {
    // The filter's prediction for frame k.
    cffdi::Ekf filter(dynamics, pipeline.ekf);
    Covariance p0 = p;
    if (p.isZero()) p0.diagonal().array() += 1e-12;
    filter.initialize(x, p0);
    for (int k = 0; k < 5; ++k) filter.predict(u, 0.02);
    for (FaultKind kind : all) {
      std::mt19937_64 rng(21), ref(21);
      const Eigen::MatrixXd r = sampler.sample(x, p, u, kind, sun, rng);
      const Covariance root = p.llt().matrixL();
      const bool point_belief = p.isZero();
      std::normal_distribution<double> normal(0.0, 1.0);
      std::vector<State> x0(10);
      for (auto& s : x0) {
        cffdi::StateTangent xi;
        for (int d = 0; d < 12; ++d) xi[d] = normal(ref);
        s = cffdi::state_plus(x, point_belief ? cffdi::StateTangent::Zero().eval()
                                              : (root * xi).eval());
      }
      for (int i = 0; i < 10; ++i) {
        // Stratified: draw i of 10 in the i-th tenth of the prior.
        const double severity =
            kind == FaultKind::None
                ? 0.0
                : config.severity_low +
                      (config.severity_high - config.severity_low) *
                          (i + std::uniform_real_distribution<double>(0.0, 1.0)(ref)) / 10.0;
        const auto fault = cffdi::sample_fault_scenario(kind, severity, camera, {}, ref);
        State a = x0[static_cast<std::size_t>(i)];
        State b = a;
        for (int k = 0; k < 5; ++k) b = dynamics.step(b, u, 0.02);
        if (kind == FaultKind::DynamicScene) {
          // Header: either the filter has learned the spin (the disturbance holds the believed
          // rate), or the rate has gone a fraction h towards ω_s at k-1 and is driven to ω_s.
          std::uniform_real_distribution<double> unit(0.0, 1.0);
          const double believed = a[cffdi::kRate + 2];
          auto drive = fault;
          // The spins the fault can drive over the whole severity prior; a believed rate beyond
          // the slowest turns the way the spin does.
          const double slowest =
              cffdi::kSlowestSpinFraction * config.severity_low * cffdi::kSevereSpinRate;
          if (std::abs(believed) >= slowest) {
            drive.spin_rate_rad_s = std::copysign(drive.spin_rate_rad_s, believed);
          }
          if (std::abs(believed) >= slowest &&
              std::abs(believed) <= config.severity_high * cffdi::kSevereSpinRate &&
              unit(ref) < cffdi::kSpinLearnedProbability) {
            drive.spin_rate_rad_s = believed;
          } else {
            a[cffdi::kRate + 2] = believed + unit(ref) * (drive.spin_rate_rad_s - believed);
          }
          b = a;
          for (int k = 0; k < 5; ++k) {
            const Eigen::Vector3d tau = cffdi::dynamic_scene_torque(
                drive, b.segment<3>(cffdi::kRate), dynamics.saturate(u),
                dynamics.spacecraft().inertia_kg_m2);
            b = dynamics.step(b, dynamics.saturate(u), 0.02, cffdi::StateTangent::Zero(), tau);
          }
        }
        const auto det0 = cffdi::detect_geometric(map, camera, a, sun, pipeline.detection, fault, ref);
        const auto det1 = cffdi::detect_geometric(map, camera, b, sun, pipeline.detection, fault, ref);
        // The pipeline's association at the filter's states, and its estimate at k: the
        // filter's update with the pose of det1's correctly associated landmarks.
        const auto [associated0, pose0] = associate_as_pipeline(det0, x);
        const auto [associated1, pose_ok] = associate_as_pipeline(det1, filter.state());
        State estimate = filter.state();
        Points pc(0, 3);
        const Eigen::Matrix3d dcm = cffdi::quat_to_dcm(b.segment<4>(cffdi::kAttitude));
        for (std::size_t j = 0; j < det1.truth_landmark.size(); ++j) {
          const int id = det1.truth_landmark[j];
          if (id < 0 || associated1[j] != id) continue;
          pc.conservativeResize(pc.rows() + 1, 3);
          pc.row(pc.rows() - 1) =
              (dcm * (map.points.row(id).transpose() - b.segment<3>(cffdi::kPosition))).transpose();
        }
        cffdi::PoseEstimate pose;
        if (pose_ok && pc.rows() >= pipeline.pnp.min_inliers &&
            cffdi::pose_covariance(
                cffdi::pose_information(pc, dcm, camera, pipeline.pnp.pixel_sigma_px), pc,
                pose.covariance)) {
          std::normal_distribution<double> eta_normal(0.0, 1.0);
          Eigen::Matrix<double, 6, 1> eta;
          for (int d = 0; d < 6; ++d) eta[d] = eta_normal(ref);
          const Eigen::Matrix<double, 6, 1> e =
              (pipeline.detection.pixel_noise_px / pipeline.pnp.pixel_sigma_px) *
              Eigen::Matrix<double, 6, 1>(pose.covariance.llt().matrixL() * eta);
          pose.status = cffdi::PoseStatus::Ok;
          pose.position = b.segment<3>(cffdi::kPosition) + e.head<3>();
          pose.attitude = cffdi::quat_multiply(b.segment<4>(cffdi::kAttitude), cffdi::quat_exp(e.tail<3>()));
          estimate = cffdi::correct_with_pose(filter.state(), filter.covariance(), pose,
                                              pipeline.ekf.gate_chi2)
                         .state;
        }
        cffdi::FrameRecord f0, f1;
        f0.time_s = 0.0;
        f0.estimate = x;
        f0.pixels = det0.pixels;
        f0.landmarks = associated0;
        f1.time_s = 0.1;
        f1.estimate = estimate;
        f1.pixels = det1.pixels;
        f1.landmarks = associated1;
        const Eigen::VectorXd expected = registry.evaluate({&f0, &f1}, context);
        EXPECT_LT((r.row(i).transpose() - expected).cwiseAbs().maxCoeff(), 1e-9)
            << cffdi::fault_name(kind) << " draw " << i;
      }
      EXPECT_EQ(rng, ref) << cffdi::fault_name(kind);
    }
  }
}

// The landmark sphere's body, a little inside it (the facets are chords), and optionally a
// blocker between the body and the camera on +x.
std::shared_ptr<const cffdi::MeshRayCaster> sphere_caster(bool blocker) {
  cffdi::testing::Mesh mesh = cffdi::testing::uv_sphere(kRadius, 48, 96);
  if (blocker) {
    cffdi::testing::add_box(mesh, Eigen::Vector3d(500, -60, -60), Eigen::Vector3d(520, 60, 60));
  }
  return std::make_shared<const cffdi::MeshRayCaster>(mesh.vertices, mesh.faces);
}

// The filter believes a spin and no pose has corrected it for a while: under δ1 the truth has
// turned away from the estimate, and its detections leave the association's gates, so fewer of
// them count as features (r1 rises) than when the filter was corrected at k-1. A hypothesis whose
// truth keeps the filter's own model (δ0) reads nothing of the history.
TEST_F(CounterfactualTests, AfterARestartTheTruthSpreadsByTheEstimatesErrorNotTheResetSigma) {
  // A restart leaves the filter's rate sigma at recovery.reset_rate_sigma (0.3 rad/s, 1.7° of
  // attitude a frame), so that it can learn a new motion; the truth's rate is as close to the
  // kept one as before. Drawn from the filter's covariance, the truth turns out of the gate and
  // the features are lost; drawn from the estimate's error covariance, they stay as at a point
  // belief, while the filter's own covariance still sets its gain and gate.
  CounterfactualConfig config;
  config.samples = 100;
  auto sampler = make(config);
  Covariance reset = point;
  reset.diagonal().segment<3>(cffdi::kTangentRate).setConstant(
      pipeline.recovery.reset_rate_sigma * pipeline.recovery.reset_rate_sigma);
  Covariance error = point;
  error.diagonal().segment<3>(cffdi::kTangentRate).setConstant(1e-4 * 1e-4);
  cffdi::PipelineHistory history;
  history.error_covariance = error;
  std::mt19937_64 a(6), b(6), c(6);
  const double kept = column_means(sampler.sample(x, error, no_torque, FaultKind::None, sun, a))[0];
  const double honest =
      column_means(sampler.sample(x, reset, no_torque, FaultKind::None, sun, b, history))[0];
  const double inflated =
      column_means(sampler.sample(x, reset, no_torque, FaultKind::None, sun, c))[0];
  EXPECT_NEAR(honest, kept, 0.02) << "r1 with the error covariance " << honest;
  EXPECT_GT(inflated, kept + 0.2) << "r1 drawn from the reset covariance " << inflated;
  history.error_covariance->operator()(0, 1) = 1.0;
  std::mt19937_64 d(6);
  EXPECT_THROW(sampler.sample(x, reset, no_torque, FaultKind::None, sun, d, history),
               cffdi::InvalidArgument);
}

TEST_F(CounterfactualTests, DriftSinceTheLastCorrectionLosesFeatures) {
  CounterfactualConfig config;
  config.samples = 200;
  auto sampler = make(config);
  State spinning = x;
  spinning[cffdi::kRate + 2] = -0.2;
  Covariance p = point;
  p.diagonal().segment<3>(cffdi::kTangentRate).setConstant(1e-4 * 1e-4);
  std::mt19937_64 a(3), b(3);
  const Eigen::MatrixXd corrected =
      sampler.sample(spinning, p, no_torque, FaultKind::DynamicScene, sun, a);
  const Eigen::MatrixXd drifted = sampler.sample(spinning, p, no_torque, FaultKind::DynamicScene,
                                                 sun, b, cffdi::PipelineHistory{0, 0.0, 8});
  const double se = std::sqrt((column_std(corrected)[0] * column_std(corrected)[0] +
                               column_std(drifted)[0] * column_std(drifted)[0]) /
                              config.samples);
  EXPECT_GT(column_means(drifted)[0] - column_means(corrected)[0], 4.0 * se)
      << column_means(drifted)[0] << " vs " << column_means(corrected)[0] << ", se " << se;
  std::mt19937_64 c(5), d(5);
  EXPECT_EQ(sampler.sample(spinning, p, no_torque, FaultKind::None, sun, c),
            sampler.sample(spinning, p, no_torque, FaultKind::None, sun, d,
                           cffdi::PipelineHistory{0, 0.0, 8}));
  std::mt19937_64 e(5);
  EXPECT_THROW(sampler.sample(spinning, p, no_torque, FaultKind::None, sun, e,
                              cffdi::PipelineHistory{0, 0.0, -1}),
               cffdi::InvalidArgument);
}

// A filter that never learned the spin (its rate is not one the fault drives) says nothing of
// the onset, but frames without a correction say the truth turned away since the last one: the
// spin-up that reached the draw's rate, over its part after that correction.
TEST_F(CounterfactualTests, AnUnlearnedSpinDriftsOverTheFramesWithoutCorrection) {
  CounterfactualConfig config;
  config.samples = 1000;
  auto sampler = make(config);
  State still = x;
  still[cffdi::kRate + 2] = 0.0;
  Covariance p = point;
  p.diagonal().segment<3>(cffdi::kTangentRate).setConstant(1e-4 * 1e-4);
  std::mt19937_64 a(3);
  const Eigen::MatrixXd corrected =
      sampler.sample(still, p, no_torque, FaultKind::DynamicScene, sun, a);
  for (const int frames : {1, 8}) {
    std::mt19937_64 b(3);
    const Eigen::MatrixXd drifted = sampler.sample(still, p, no_torque, FaultKind::DynamicScene,
                                                   sun, b, cffdi::PipelineHistory{0, 0.0, frames});
    const double se = std::sqrt((column_std(corrected)[0] * column_std(corrected)[0] +
                                 column_std(drifted)[0] * column_std(drifted)[0]) /
                                config.samples);
    EXPECT_GT(column_means(drifted)[0] - column_means(corrected)[0], 4.0 * se)
        << frames << " frames: " << column_means(drifted)[0] << " vs "
        << column_means(corrected)[0] << ", se " << se;
  }
}

// On a convex body the facing test already rejects every landmark the mesh hides, and a cast
// shadow falls only where the sun does not shine: the mesh changes no number, whatever the
// belief's spread.
TEST_F(CounterfactualTests, ConvexBodyMeshChangesNoNumber) {
  CounterfactualConfig config;
  config.samples = 10;
  auto plain = make(config);
  auto meshed = make(config, sphere_caster(false));
  EXPECT_NE(meshed.caster(), nullptr);
  const std::vector<FaultKind> all = {FaultKind::None, FaultKind::DynamicScene,
                                      FaultKind::SensorDamage, FaultKind::VisuallyDeprived};
  for (const Covariance& p : {point, wide}) {
    std::mt19937_64 a(4), b(4);
    const auto expected = plain.sample_all(x, p, no_torque, all, sun, a);
    const auto got = meshed.sample_all(x, p, no_torque, all, sun, b);
    for (std::size_t h = 0; h < all.size(); ++h) {
      EXPECT_EQ(got[h], expected[h]) << cffdi::fault_name(all[h]);
    }
    EXPECT_EQ(a, b);
  }
}

// A blocker in front of the body hides landmarks from the prediction exactly as from a detection
// that is given the mesh's answers at the same state.
TEST_F(CounterfactualTests, BlockerHidesLandmarksFromThePrediction) {
  const auto caster = sphere_caster(true);
  CounterfactualConfig config;
  config.samples = 5;
  auto sampler = make(config, caster);
  // A still camera, whose image does not blur, so that visibility alone decides the count.
  State still = x;
  still.segment<3>(cffdi::kVelocity).setZero();
  std::mt19937_64 rng(9);
  const Eigen::MatrixXd r = sampler.sample(still, point, no_torque, FaultKind::None, sun, rng);
  State next = still;
  for (int k = 0; k < config.steps_per_frame; ++k) next = dynamics.step(next, no_torque, config.dt);
  const auto fault = cffdi::sample_fault_scenario(FaultKind::None, 1.0, camera, {}, rng);
  const cffdi::MeshVisibility seen = caster->landmark_visibility(
      map.points, map.normals, next.segment<3>(cffdi::kPosition), sun);
  const auto visible = cffdi::detectable_landmarks(map, camera, next, sun, pipeline.detection, fault, seen);
  const auto facing = cffdi::detectable_landmarks(map, camera, next, sun, pipeline.detection, fault);
  ASSERT_GT(facing.size(), visible.size() + 5);
  const double c1 = cffdi::ReliabilityConfig{}.scales[0];
  const double r1 = 1.0 - std::tanh(static_cast<double>(visible.size()) / c1);
  for (Eigen::Index i = 0; i < r.rows(); ++i) EXPECT_NEAR(r(i, 0), r1, 1e-12) << "draw " << i;
}

TEST_F(CounterfactualTests, CopiesSampleOnTheirOwn) {
  CounterfactualConfig config;
  config.samples = 6;
  std::mt19937_64 ref_rng(3);
  const Eigen::MatrixXd expected =
      make(config).sample(x, wide, no_torque, FaultKind::SensorDamage, sun, ref_rng);
  std::vector<CounterfactualSampler> samplers;
  {
    const auto original = make(config);
    samplers.push_back(original);
    samplers.push_back(original);
  }
  for (auto& s : samplers) {
    std::mt19937_64 rng(3);
    EXPECT_EQ(s.sample(x, wide, no_torque, FaultKind::SensorDamage, sun, rng), expected);
  }
}

TEST_F(CounterfactualTests, BadArgumentsThrow) {
  CounterfactualConfig bad;
  bad.samples = 0;
  EXPECT_THROW(make(bad), cffdi::InvalidArgument);
  bad = {};
  bad.dt = 0.0;
  EXPECT_THROW(make(bad), cffdi::InvalidArgument);
  bad = {};
  bad.steps_per_frame = 0;
  EXPECT_THROW(make(bad), cffdi::InvalidArgument);
  bad = {};
  bad.severity_high = 1.5;
  EXPECT_THROW(make(bad), cffdi::InvalidArgument);
  bad = {};
  bad.severity_low = 0.8;
  bad.severity_high = 0.5;
  EXPECT_THROW(make(bad), cffdi::InvalidArgument);
  bad = {};
  bad.severity_low = bad.severity_high = 0.0;
  EXPECT_THROW(make(bad), cffdi::InvalidArgument);
  EXPECT_THROW(CounterfactualSampler(map, camera, dynamics, pipeline, cffdi::ReliabilityRegistry(3),
                                     {}, {}),
               cffdi::InvalidArgument);
  EXPECT_THROW(CounterfactualSampler(map, camera, dynamics, pipeline, cffdi::ReliabilityRegistry(2),
                                     {}, {}),
               cffdi::InvalidArgument);

  auto sampler = make();
  std::mt19937_64 rng(1);
  State nan_state = x;
  nan_state[0] = std::nan("");
  EXPECT_THROW(sampler.sample(nan_state, point, no_torque, FaultKind::None, sun, rng),
               cffdi::InvalidArgument);
  Covariance asym = wide;
  asym(0, 1) = 1.0;
  EXPECT_THROW(sampler.sample(x, asym, no_torque, FaultKind::None, sun, rng),
               cffdi::InvalidArgument);
  Covariance negative = wide;
  negative(3, 3) = -1.0;
  EXPECT_THROW(sampler.sample(x, negative, no_torque, FaultKind::None, sun, rng),
               cffdi::InvalidArgument);
  EXPECT_THROW(sampler.sample(x, point, no_torque, FaultKind::None, Eigen::Vector3d::Zero(), rng),
               cffdi::InvalidArgument);
  EXPECT_THROW(sampler.sample(x, point, Eigen::Vector3d(std::nan(""), 0, 0), FaultKind::None, sun,
                              rng),
               cffdi::InvalidArgument);
  EXPECT_THROW(sampler.sample_all(x, point, no_torque, {}, sun, rng), cffdi::InvalidArgument);
  EXPECT_THROW(sampler.sample(x, point, no_torque, FaultKind::None, sun, rng, cffdi::PipelineHistory{-1, 0.0}),
               cffdi::InvalidArgument);
}

}  // namespace
