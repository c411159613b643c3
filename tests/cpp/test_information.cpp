#include "cffdi/information.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "cffdi/density.h"
#include "cffdi/error.h"

namespace cffdi {
namespace {

// KL(N(m1, v1) || N(m2, v2)) in one dimension.
double kl_1d(double m1, double v1, double m2, double v2) {
  return 0.5 * std::log(v2 / v1) + (v1 + (m1 - m2) * (m1 - m2)) / (2.0 * v2) - 0.5;
}

// Three draws m - a, m, m + a: sample mean m, ddof = 1 variance a^2, exactly.
Eigen::MatrixXd three_points(double m, double a) {
  Eigen::MatrixXd s(3, 1);
  s << m - a, m, m + a;
  return s;
}

Eigen::MatrixXd normal_draws(int n, const Eigen::VectorXd& mean, const Eigen::MatrixXd& cov,
                             std::mt19937_64& rng) {
  return make_gaussian(mean, cov).sample(n, rng);
}

TEST(Information, MetricsClosedForm1d) {
  // One admissible control: ED = p(r | delta_0), so every term is a closed-form KL.
  HypothesisSamples h;
  h.samples = {three_points(0.0, 0.5), three_points(1.0, 0.7), three_points(-0.5, 1.2)};
  InformationConfig config;
  config.regularization = 0.0;
  std::mt19937_64 rng(1);
  const InformationMetrics got = information_metrics(h, config, rng);
  const double d1 = kl_1d(1.0, 0.49, 0.0, 0.25);
  const double d2 = kl_1d(-0.5, 1.44, 0.0, 0.25);
  const double i1 = kl_1d(1.0, 0.49, -0.5, 1.44);
  const double i2 = kl_1d(-0.5, 1.44, 1.0, 0.49);
  ASSERT_EQ(got.ei.size(), 2);
  EXPECT_NEAR(got.detect(0), d1, 1e-12);
  EXPECT_NEAR(got.detect(1), d2, 1e-12);
  EXPECT_NEAR(got.isolate(0), i1, 1e-12);
  EXPECT_NEAR(got.isolate(1), i2, 1e-12);
  EXPECT_NEAR(got.ei(0), d1 + i1, 1e-12);
  EXPECT_NEAR(got.ei(1), d2 + i2, 1e-12);
  const EffectDistribution ed = effect_distribution({h.samples[0]}, config);
  const Eigen::VectorXd ei = effective_information(h, ed, config, rng);
  EXPECT_NEAR((ei - got.ei).cwiseAbs().maxCoeff(), 0.0, 1e-12);
  EXPECT_NEAR(weighted_ei(ei, Eigen::Vector2d(0.3, 0.7)), 0.3 * ei(0) + 0.7 * ei(1), 1e-12);
  // Model-level functions agree.
  std::vector<GaussianModel> models;
  for (const auto& s : h.samples) models.push_back(fit_gaussian(s, 0.0));
  EXPECT_NEAR(isolability(1, models), i1, 1e-12);
  EXPECT_NEAR(detectability(models[2], ed_mixture({models[0]}), 10, rng), d2, 1e-12);
}

TEST(Information, MetricsMultiControlEdByMonteCarlo) {
  // ED = 0.5 N(0, 0.25) + 0.5 N(2, 0.25); D_detect by quadrature on a fine grid.
  HypothesisSamples h;
  h.samples = {three_points(0.0, 0.5), three_points(1.0, 0.7)};
  const std::vector<Eigen::MatrixXd> healthy = {three_points(0.0, 0.5), three_points(2.0, 0.5)};
  InformationConfig config;
  config.regularization = 0.0;
  config.kl_draws = 40000;
  const EffectDistribution ed = effect_distribution(healthy, config);
  const GaussianModel p = fit_gaussian(h.samples[1], 0.0);
  double quad = 0.0;
  const double dx = 1e-3;
  for (double x = -8.0; x < 10.0; x += dx) {
    const Eigen::VectorXd v = Eigen::VectorXd::Constant(1, x);
    const double lp = p.log_density(v);
    quad += std::exp(lp) * (lp - ed.mixture.log_density(v)) * dx;
  }
  std::mt19937_64 rng(4);
  const InformationMetrics got = information_metrics(h, ed, config, rng);
  EXPECT_NEAR(got.detect(0), quad, 0.02);
  EXPECT_EQ(got.isolate(0), 0.0);  // M = 1: nothing to isolate from
}

TEST(Information, MetricsKdeModel) {
  std::mt19937_64 rng(21);
  const Eigen::MatrixXd i2 = Eigen::MatrixXd::Identity(2, 2);
  HypothesisSamples h;
  h.samples = {normal_draws(400, Eigen::Vector2d(0, 0), i2, rng),
               normal_draws(400, Eigen::Vector2d(1, 0), i2, rng),
               normal_draws(400, Eigen::Vector2d(0, 1), i2, rng)};
  InformationConfig config;
  config.model = DensityModel::Kde;
  const InformationMetrics got = information_metrics(h, config, rng);
  // Exact KLs |dmu|^2 / 2: 0.5 for detection, 1 for isolation. (Far apart hypotheses are
  // overestimated: beyond q's samples a KDE's tail falls with the kernel width, not sigma.)
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(got.detect(i), 0.5, 0.15);
    EXPECT_NEAR(got.isolate(i), 1.0, 0.3);
  }
}

TEST(Information, Errors) {
  std::mt19937_64 rng(1);
  InformationConfig config;
  HypothesisSamples empty;
  EXPECT_THROW(information_metrics(empty, config, rng), InvalidArgument);
  HypothesisSamples only_healthy;
  only_healthy.samples = {three_points(0.0, 1.0)};
  EXPECT_THROW(information_metrics(only_healthy, config, rng), InvalidArgument);
  HypothesisSamples mismatched;
  mismatched.samples = {three_points(0.0, 1.0), Eigen::MatrixXd::Random(4, 2)};
  EXPECT_THROW(information_metrics(mismatched, config, rng), InvalidArgument);
  HypothesisSamples ok;
  ok.samples = {three_points(0.0, 1.0), three_points(1.0, 1.0)};
  const EffectDistribution ed2 =
      effect_distribution({Eigen::MatrixXd::Random(5, 2)}, config);
  EXPECT_THROW(information_metrics(ok, ed2, config, rng), InvalidArgument);
  EXPECT_THROW(effect_distribution({}, config), InvalidArgument);
  InformationConfig bad = config;
  bad.kl_draws = 0;
  EXPECT_THROW(information_metrics(ok, bad, rng), InvalidArgument);
  const Eigen::Vector2d ei(1.0, 2.0);
  EXPECT_THROW(weighted_ei(ei, Eigen::Vector2d(0.5, 0.6)), InvalidArgument);
  EXPECT_THROW(weighted_ei(ei, Eigen::Vector2d(1.2, -0.2)), InvalidArgument);
  EXPECT_THROW(weighted_ei(ei, Eigen::Vector3d(0.2, 0.3, 0.5)), InvalidArgument);
  EXPECT_NO_THROW(weighted_ei(ei, Eigen::Vector2d(0.5, 0.5 + 1e-12)));
  std::vector<GaussianModel> models = {fit_gaussian(three_points(0.0, 1.0))};
  EXPECT_THROW(isolability(1, models), InvalidArgument);
  models.push_back(fit_gaussian(three_points(1.0, 1.0)));
  EXPECT_THROW(isolability(0, models), InvalidArgument);
  EXPECT_THROW(isolability(2, models), InvalidArgument);
}

TEST(Information, SameSeedSameNumbers) {
  std::mt19937_64 a(9), b(9);
  HypothesisSamples h;
  h.samples = {normal_draws(30, Eigen::VectorXd::Zero(6), Eigen::MatrixXd::Identity(6, 6), a),
               normal_draws(30, Eigen::VectorXd::Ones(6), Eigen::MatrixXd::Identity(6, 6), a)};
  const std::vector<Eigen::MatrixXd> healthy = {h.samples[0], h.samples[0].array() + 0.5};
  InformationConfig config;
  const EffectDistribution ed = effect_distribution(healthy, config);
  std::mt19937_64 r1(4), r2(4);
  EXPECT_EQ(effective_information(h, ed, config, r1), effective_information(h, ed, config, r2));
  (void)b;
}

}  // namespace
}  // namespace cffdi
