#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "cffdi/error.h"
#include "cffdi/fdi.h"

namespace {

using cffdi::FaultKind;
using cffdi::PassiveFdi;
using cffdi::PassiveFdiConfig;
using cffdi::threshold_baseline;

constexpr double kInf = std::numeric_limits<double>::infinity();

Eigen::VectorXd vec(std::initializer_list<double> v) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) out[i++] = x;
  return out;
}

TEST(PassiveFdi, StartsUniformAndHealthy) {
  PassiveFdi fdi(3);
  EXPECT_EQ(fdi.fault_count(), 3);
  EXPECT_TRUE(fdi.weights().isApprox(Eigen::Vector3d::Constant(1.0 / 3.0), 1e-15));
  EXPECT_FALSE(fdi.declared());
  EXPECT_EQ(fdi.steps(), 0);
}

TEST(PassiveFdi, LogSpaceUpdateEqualsTheProductFormula) {
  // Likelihoods moderate enough that no weight reaches the floor.
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-3.0, 1.0);
  PassiveFdi fdi(3);
  Eigen::Vector3d direct = Eigen::Vector3d::Constant(1.0 / 3.0);
  for (int t = 0; t < 6; ++t) {
    const Eigen::VectorXd l = vec({u(rng), u(rng), u(rng), u(rng)});
    const auto res = fdi.step(l);
    // eq. (weight): w_i(t+1) = w_i(t) p_i / Σ_j w_j(t) p_j.
    for (int i = 0; i < 3; ++i) direct[i] *= std::exp(l[i + 1]);
    direct /= direct.sum();
    EXPECT_TRUE(res.weights.isApprox(direct, 1e-12)) << "step " << t;
    EXPECT_NEAR(res.weights.sum(), 1.0, 1e-12);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(res.log_likelihood_ratios[i], l[i + 1] - l[0], 1e-15);
  }
  EXPECT_EQ(fdi.steps(), 6);
}

TEST(PassiveFdi, HandComputedTwoFaultCase) {
  PassiveFdi fdi(2);
  // p = (δ0 0.1, δ1 0.2, δ2 0.6): w = (0.2, 0.6) / 0.8 = (0.25, 0.75).
  const auto res = fdi.step(vec({std::log(0.1), std::log(0.2), std::log(0.6)}));
  EXPECT_NEAR(res.weights[0], 0.25, 1e-14);
  EXPECT_NEAR(res.weights[1], 0.75, 1e-14);
  EXPECT_EQ(res.best, 2);
  EXPECT_NEAR(res.max_log_likelihood_ratio, std::log(6.0), 1e-14);
  EXPECT_FALSE(res.detected);  // 6 < 100
  EXPECT_EQ(res.isolated, 0);
  EXPECT_EQ(fdi.most_likely(), 2);
}

PassiveFdiConfig one_step_test() {
  PassiveFdiConfig config;
  config.cumulative = false;
  return config;
}

TEST(PassiveFdi, DetectionThresholdIsStrict) {
  for (const bool cumulative : {false, true}) {
    PassiveFdiConfig config;
    config.cumulative = cumulative;
    PassiveFdi fdi(3, config);
    const double log_tau = fdi.config().log_tau;
    auto res = fdi.step(vec({0.0, log_tau, 0.0, -1.0}));
    EXPECT_FALSE(res.detected) << cumulative;
    EXPECT_FALSE(res.declared);
    EXPECT_EQ(res.isolated, 0);
    // δ1's sum is still log τ: another step at 0 does not pass it.
    res = fdi.step(vec({0.0, 0.0, log_tau + 1e-9, -1.0}));
    EXPECT_TRUE(res.detected) << cumulative;
    EXPECT_TRUE(res.declared);
    EXPECT_EQ(res.best, 2);
    EXPECT_EQ(res.isolated, fdi.most_likely());
  }
}

TEST(PassiveFdi, CumulativeTestDeclaresEvidenceThatNoSingleStepCarries) {
  // 3 nats a step for δ1 against log τ = log 100 = 4.6: the second step's sum passes it.
  const Eigen::VectorXd modest = vec({0.0, 3.0, -1.0, -2.0});
  PassiveFdi cusum(3);
  EXPECT_FALSE(cusum.step(modest).detected);
  const auto res = cusum.step(modest);
  EXPECT_TRUE(res.detected);
  EXPECT_NEAR(res.detection_statistic, 6.0, 1e-12);
  EXPECT_NEAR(res.max_log_likelihood_ratio, 3.0, 1e-12);
  EXPECT_EQ(res.isolated, 1);
  EXPECT_TRUE(cusum.cumulative_log_likelihood_ratios().isApprox(Eigen::Vector3d(6.0, 0.0, 0.0)));
  PassiveFdi one_step(3, one_step_test());
  for (int i = 0; i < 20; ++i) EXPECT_FALSE(one_step.step(modest).detected);
  EXPECT_TRUE(one_step.cumulative_log_likelihood_ratios().isZero());
}

TEST(PassiveFdi, CumulativeSumsRestartAtZero) {
  // A healthy flight's rare positive steps between negative ones never add up.
  PassiveFdi fdi(3);
  for (int i = 0; i < 20; ++i) {
    auto res = fdi.step(vec({0.0, 4.0, -1.0, -1.0}));
    EXPECT_FALSE(res.detected);
    EXPECT_NEAR(res.detection_statistic, 4.0, 1e-12);
    res = fdi.step(vec({0.0, -5.0, -1.0, -1.0}));
    EXPECT_FALSE(res.detected);
    EXPECT_EQ(res.detection_statistic, 0.0);
  }
  // Only δ1 explains one frame (+inf), and then cannot explain the next (-inf): its sum starts
  // again from 0, not NaN.
  EXPECT_TRUE(fdi.step(vec({-kInf, -1.0, -kInf, -kInf})).detected);
  EXPECT_EQ(fdi.cumulative_log_likelihood_ratios()[0], kInf);
  const auto res = fdi.step(vec({0.0, -kInf, -1.0, -1.0}));
  EXPECT_TRUE(fdi.cumulative_log_likelihood_ratios().allFinite());
  EXPECT_FALSE(res.detected);
  EXPECT_TRUE(res.declared);  // latched
  fdi.reset_weights();
  EXPECT_TRUE(fdi.declared());
  EXPECT_EQ(fdi.cumulative_log_likelihood_ratios()[1], 0.0);
  EXPECT_NEAR(fdi.cumulative_log_likelihood_ratios()[2], 0.0, 1e-12);
  EXPECT_TRUE(fdi.weights().isApprox(Eigen::Vector3d::Constant(1.0 / 3.0), 1e-15));
  fdi.reset();
  EXPECT_TRUE(fdi.cumulative_log_likelihood_ratios().isZero());
}

TEST(PassiveFdi, ResetWeightsKeepsTheCumulativeEvidence) {
  PassiveFdi fdi(3);
  fdi.step(vec({0.0, -1.0, 3.0, -2.0}));
  fdi.reset_weights();
  EXPECT_TRUE(fdi.cumulative_log_likelihood_ratios().isApprox(Eigen::Vector3d(0.0, 3.0, 0.0)));
  EXPECT_TRUE(fdi.weights().isApprox(Eigen::Vector3d::Constant(1.0 / 3.0), 1e-15));
  EXPECT_EQ(fdi.steps(), 1);
  EXPECT_TRUE(fdi.step(vec({0.0, -1.0, 3.0, -2.0})).detected);
}

TEST(PassiveFdi, DeclarationLatchesOrClears) {
  const Eigen::VectorXd fault = vec({0.0, 10.0, 0.0, 0.0});
  const Eigen::VectorXd quiet = vec({0.0, 0.0, 0.0, 0.0});
  PassiveFdi latch(3, one_step_test());
  latch.step(fault);
  for (int i = 0; i < 5; ++i) {
    const auto res = latch.step(quiet);
    EXPECT_FALSE(res.detected);
    EXPECT_TRUE(res.declared);
    EXPECT_EQ(res.isolated, 1);
  }
  PassiveFdiConfig config = one_step_test();
  config.clear_after = 2;
  PassiveFdi clears(3, config);
  EXPECT_TRUE(clears.step(fault).declared);
  EXPECT_TRUE(clears.step(quiet).declared);
  const auto res = clears.step(quiet);
  EXPECT_FALSE(res.declared);
  EXPECT_EQ(res.isolated, 0);
  clears.reset();
  EXPECT_EQ(clears.steps(), 0);
  EXPECT_TRUE(clears.weights().isApprox(Eigen::Vector3d::Constant(1.0 / 3.0)));

  // Cumulative, the steps that clear are those whose sum has fallen below τ again: 10, 7, 4, 1.
  PassiveFdiConfig cumulative;
  cumulative.clear_after = 2;
  PassiveFdi sums(3, cumulative);
  const Eigen::VectorXd against = vec({0.0, -3.0, -3.0, -3.0});
  EXPECT_TRUE(sums.step(fault).detected);
  EXPECT_TRUE(sums.step(against).detected);
  EXPECT_TRUE(sums.step(against).declared);
  EXPECT_FALSE(sums.step(against).declared);
}

TEST(PassiveFdi, FloorKeepsWeightsPositiveSoTheBeliefRecovers) {
  PassiveFdi fdi(3);
  for (int i = 0; i < 50; ++i) fdi.step(vec({0.0, 10.0, -40.0, -40.0}));
  const Eigen::VectorXd w = fdi.weights();
  EXPECT_GT(w.minCoeff(), 0.0);
  EXPECT_NEAR(w[1], 1e-6, 1e-8);  // at the floor, not at exp(-2500)
  EXPECT_EQ(fdi.most_likely(), 1);
  // The evidence flips to δ2: one step of a 1e7 ratio overturns a floored weight.
  int steps = 0;
  while (fdi.most_likely() != 2 && steps < 10) {
    fdi.step(vec({0.0, -40.0, -24.0, -40.0}));
    ++steps;
  }
  EXPECT_EQ(fdi.most_likely(), 2);
  EXPECT_LE(steps, 2);
}

TEST(PassiveFdi, InfiniteLogLikelihoodsAreHandled) {
  PassiveFdi fdi(3);
  // δ0 cannot explain r': a fault is declared, with an infinite ratio for the others.
  auto res = fdi.step(vec({-kInf, -1.0, -2.0, -kInf}));
  EXPECT_TRUE(res.detected);
  EXPECT_EQ(res.max_log_likelihood_ratio, kInf);
  EXPECT_EQ(res.log_likelihood_ratios[2], -kInf);
  EXPECT_GT(res.weights.minCoeff(), 0.0);  // the impossible δ3 sits at the floor
  EXPECT_TRUE(res.weights.allFinite());
  EXPECT_EQ(res.isolated, 1);
  // No fault can explain r': the weights carry over unchanged, nothing new is detected.
  const Eigen::VectorXd before = fdi.weights();
  res = fdi.step(vec({0.0, -kInf, -kInf, -kInf}));
  EXPECT_FALSE(res.detected);
  EXPECT_EQ(res.max_log_likelihood_ratio, -kInf);
  EXPECT_TRUE(res.weights.isApprox(before, 1e-15));
  // All four impossible: the same.
  res = fdi.step(vec({-kInf, -kInf, -kInf, -kInf}));
  EXPECT_FALSE(res.detected);
  EXPECT_TRUE(res.weights.isApprox(before, 1e-15));
}

TEST(PassiveFdi, SetWeightsNormalises) {
  PassiveFdi fdi(2);
  fdi.set_weights(vec({1.0, 3.0}));
  EXPECT_NEAR(fdi.weights()[1], 0.75, 1e-15);
  EXPECT_THROW(fdi.set_weights(vec({1.0})), cffdi::InvalidArgument);
  EXPECT_THROW(fdi.set_weights(vec({0.0, 1.0})), cffdi::InvalidArgument);
  EXPECT_THROW(fdi.set_weights(vec({std::nan(""), 1.0})), cffdi::InvalidArgument);
}

TEST(PassiveFdi, BadArgumentsThrow) {
  EXPECT_THROW(PassiveFdi(0), cffdi::InvalidArgument);
  PassiveFdiConfig c;
  c.log_tau = -kInf;  // tau = 0
  EXPECT_THROW(PassiveFdi(3, c), cffdi::InvalidArgument);
  c.log_tau = std::nan("");
  EXPECT_THROW(PassiveFdi(3, c), cffdi::InvalidArgument);
  c = {};
  c.log_weight_floor = std::log(0.5);  // 3 x 0.5 > 1
  EXPECT_THROW(PassiveFdi(3, c), cffdi::InvalidArgument);
  c = {};
  c.clear_after = -1;
  EXPECT_THROW(PassiveFdi(3, c), cffdi::InvalidArgument);

  PassiveFdi fdi(3);
  EXPECT_THROW(fdi.step(vec({0.0, 0.0, 0.0})), cffdi::InvalidArgument);
  EXPECT_THROW(fdi.step(vec({0.0, 0.0, 0.0, 0.0, 0.0})), cffdi::InvalidArgument);
  EXPECT_THROW(fdi.step(vec({0.0, std::nan(""), 0.0, 0.0})), cffdi::InvalidArgument);
  EXPECT_THROW(fdi.step(vec({0.0, kInf, 0.0, 0.0})), cffdi::InvalidArgument);
  EXPECT_EQ(fdi.steps(), 0);  // a rejected step changes nothing
}

TEST(ThresholdBaseline, PaperRuleAtTheBoundaries) {
  const Eigen::VectorXd healthy = Eigen::VectorXd::Zero(6);
  EXPECT_EQ(threshold_baseline(healthy), FaultKind::None);
  Eigen::VectorXd r = healthy;
  r[5] = 0.3;  // not above
  EXPECT_EQ(threshold_baseline(r), FaultKind::None);
  r[5] = 0.3000001;
  EXPECT_EQ(threshold_baseline(r), FaultKind::DynamicScene);
  r = healthy;
  r[1] = 0.5;
  EXPECT_EQ(threshold_baseline(r), FaultKind::None);
  r[1] = 0.5000001;
  EXPECT_EQ(threshold_baseline(r), FaultKind::SensorDamage);
  r = healthy;
  r[0] = 0.02;
  EXPECT_EQ(threshold_baseline(r), FaultKind::None);
  r[0] = 0.0200001;
  EXPECT_EQ(threshold_baseline(r), FaultKind::VisuallyDeprived);
  // Precedence: r6 over r2 over r1; r3..r5 never decide.
  EXPECT_EQ(threshold_baseline(vec({0.9, 0.9, 0.0, 0.0, 0.0, 0.9})), FaultKind::DynamicScene);
  EXPECT_EQ(threshold_baseline(vec({0.9, 0.9, 0.0, 0.0, 0.0, 0.3})), FaultKind::SensorDamage);
  EXPECT_EQ(threshold_baseline(vec({0.9, 0.5, 1.0, 1.0, 1.0, 0.3})), FaultKind::VisuallyDeprived);
  EXPECT_EQ(threshold_baseline(vec({0.0, 0.0, 1.0, 1.0, 1.0, 0.0})), FaultKind::None);
  cffdi::ThresholdBaselineConfig c;
  c.r1 = 0.5;
  EXPECT_EQ(threshold_baseline(vec({0.4, 0.0, 0.0, 0.0, 0.0, 0.0}), c), FaultKind::None);
}

TEST(ThresholdBaseline, BadArgumentsThrow) {
  EXPECT_THROW(threshold_baseline(Eigen::VectorXd::Zero(5)), cffdi::InvalidArgument);
  EXPECT_THROW(threshold_baseline(vec({0, 0, 0, 0, 0, std::nan("")})), cffdi::InvalidArgument);
}

}  // namespace
