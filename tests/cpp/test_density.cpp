#include "cffdi/density.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "cffdi/error.h"

namespace cffdi {
namespace {

constexpr double kPi = 3.14159265358979323846;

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

TEST(Density, GaussianFitAndLogDensity1d) {
  const GaussianModel g = fit_gaussian(three_points(2.0, 0.5), 0.0);
  EXPECT_NEAR(g.mean(0), 2.0, 1e-15);
  EXPECT_NEAR(g.covariance(0, 0), 0.25, 1e-15);
  const double x = 2.7;
  const double expected = -0.5 * std::log(2.0 * kPi * 0.25) - 0.5 * (0.7 * 0.7) / 0.25;
  EXPECT_NEAR(g.log_density(Eigen::VectorXd::Constant(1, x)), expected, 1e-12);
  Eigen::MatrixXd pts(2, 1);
  pts << x, 2.0;
  const Eigen::VectorXd v = g.log_density(pts);
  EXPECT_NEAR(v(0), expected, 1e-12);
  EXPECT_NEAR(v(1), -0.5 * std::log(2.0 * kPi * 0.25), 1e-12);
}

TEST(Density, GaussianSampleMatchesMoments) {
  std::mt19937_64 rng(3);
  Eigen::MatrixXd cov(2, 2);
  cov << 1.0, 0.6, 0.6, 2.0;
  const Eigen::MatrixXd x = normal_draws(40000, Eigen::Vector2d(1.0, -1.0), cov, rng);
  const GaussianModel g = fit_gaussian(x, 0.0);
  EXPECT_NEAR(g.mean(0), 1.0, 0.03);
  EXPECT_NEAR(g.mean(1), -1.0, 0.03);
  EXPECT_LT((g.covariance - cov).cwiseAbs().maxCoeff(), 0.06);
}

TEST(Density, KlGaussianClosedForm) {
  const GaussianModel p = fit_gaussian(three_points(0.0, 1.0), 0.0);
  const GaussianModel q = fit_gaussian(three_points(1.5, 2.0), 0.0);
  EXPECT_NEAR(kl_gaussian(p, q), kl_1d(0.0, 1.0, 1.5, 4.0), 1e-14);
  EXPECT_NEAR(kl_gaussian(p, p), 0.0, 1e-15);
  EXPECT_GE(kl_gaussian(q, q), 0.0);
}

TEST(Density, ConstantTestIsFiniteWithRegularization) {
  std::mt19937_64 rng(5);
  Eigen::MatrixXd s = normal_draws(30, Eigen::VectorXd::Zero(6), Eigen::MatrixXd::Identity(6, 6), rng);
  s.col(1).setConstant(0.0);  // a stationary-pixel test that never fires
  const GaussianModel g = fit_gaussian(s);
  EXPECT_TRUE(std::isfinite(g.log_density(Eigen::VectorXd(s.row(0).transpose()))));
  EXPECT_TRUE(g.log_density(s).allFinite());
  const KernelDensity k = fit_kde(s);
  EXPECT_TRUE(k.log_density(s).allFinite());
  EXPECT_TRUE(k.log_density_leave_one_out().allFinite());
  Eigen::MatrixXd t = s;
  t.col(0).array() += 1.0;
  const GaussianModel h = fit_gaussian(t);
  EXPECT_TRUE(std::isfinite(kl_gaussian(g, h)));
  EXPECT_TRUE(std::isfinite(kl(fit_kde(s), fit_kde(t))));
}

TEST(Density, SingularWithoutRegularizationIsError) {
  Eigen::MatrixXd s(4, 2);
  s << 1, 0, 2, 0, 3, 0, 4, 0;
  EXPECT_THROW(fit_gaussian(s, 0.0), Error);
  EXPECT_THROW(fit_kde(s, BandwidthRule::Scott, 0.0), Error);
  Eigen::MatrixXd collinear(4, 2);
  collinear << 1, 2, 2, 4, 3, 6, 5, 10;
  EXPECT_THROW(fit_gaussian(collinear, 0.0), Error);
  EXPECT_NO_THROW(fit_gaussian(collinear, 1e-6));
}

TEST(Density, BadInputIsInvalidArgument) {
  EXPECT_THROW(fit_gaussian(Eigen::MatrixXd::Zero(1, 3)), InvalidArgument);
  Eigen::MatrixXd nan = Eigen::MatrixXd::Ones(4, 2);
  nan(2, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(fit_gaussian(nan), InvalidArgument);
  EXPECT_THROW(fit_kde(nan), InvalidArgument);
  EXPECT_THROW(fit_gaussian(Eigen::MatrixXd::Random(5, 2), -1.0), InvalidArgument);
  EXPECT_THROW(fit_kde(Eigen::MatrixXd::Random(5, 2), 0.0), InvalidArgument);
  Eigen::MatrixXd not_pd(2, 2);
  not_pd << 1, 2, 2, 1;
  EXPECT_THROW(make_gaussian(Eigen::Vector2d::Zero(), not_pd), InvalidArgument);
  const GaussianModel g2 = fit_gaussian(Eigen::MatrixXd::Random(5, 2));
  const GaussianModel g3 = fit_gaussian(Eigen::MatrixXd::Random(5, 3));
  EXPECT_THROW(kl_gaussian(g2, g3), InvalidArgument);
  EXPECT_THROW(g2.log_density(Eigen::MatrixXd::Zero(2, 3)), InvalidArgument);
  EXPECT_THROW(make_mixture(Eigen::Vector2d(0.5, 0.6), {g2, g2}), InvalidArgument);
  EXPECT_THROW(make_mixture(Eigen::Vector2d(1.5, -0.5), {g2, g2}), InvalidArgument);
  EXPECT_THROW(mixture_of({g2, g3}), InvalidArgument);
  EXPECT_THROW(mixture_of({}), InvalidArgument);
  EXPECT_THROW(kl_gaussian(GaussianModel{}, g2), InvalidArgument);
}

TEST(Density, KdeMatchesDirectSum) {
  std::mt19937_64 rng(11);
  Eigen::MatrixXd cov(2, 2);
  cov << 1.0, 0.3, 0.3, 0.5;
  const Eigen::MatrixXd s = normal_draws(50, Eigen::Vector2d(0.2, 0.1), cov, rng);
  const KernelDensity k = fit_kde(s, BandwidthRule::Scott, 0.0);
  EXPECT_NEAR(k.bandwidth_factor, std::pow(50.0, -1.0 / 6.0), 1e-15);
  const GaussianModel data = fit_gaussian(s, 0.0);
  const Eigen::MatrixXd kernel_cov = data.covariance * k.bandwidth_factor * k.bandwidth_factor;
  const Eigen::Vector2d x(0.5, -0.4);
  double sum = 0.0;
  for (int i = 0; i < s.rows(); ++i) {
    sum += std::exp(make_gaussian(s.row(i).transpose(), kernel_cov).log_density(x));
  }
  EXPECT_NEAR(k.log_density(x), std::log(sum / 50.0), 1e-12);
  // Leave-one-out at sample 0.
  double loo = 0.0;
  for (int i = 1; i < s.rows(); ++i) {
    loo += std::exp(make_gaussian(s.row(i).transpose(), kernel_cov)
                        .log_density(Eigen::VectorXd(s.row(0).transpose())));
  }
  EXPECT_NEAR(k.log_density_leave_one_out()(0), std::log(loo / 49.0), 1e-12);
  EXPECT_NEAR(fit_kde(s, BandwidthRule::Silverman, 0.0).bandwidth_factor,
              std::pow(50.0 * 4.0 / 4.0, -1.0 / 6.0), 1e-15);
}

TEST(Density, KdeFarFromSamplesIsFinite) {
  Eigen::MatrixXd s(3, 1);
  s << 0.0, 0.1, 0.2;
  const KernelDensity k = fit_kde(s);
  const double far = k.log_density(Eigen::VectorXd::Constant(1, 1e3));
  EXPECT_TRUE(std::isfinite(far));
  EXPECT_LT(far, -1e6);
}

TEST(Density, MixtureLogDensityAndSample) {
  const GaussianModel a = fit_gaussian(three_points(-2.0, 0.5), 0.0);
  const GaussianModel b = fit_gaussian(three_points(3.0, 1.0), 0.0);
  const GaussianMixture mix = make_mixture(Eigen::Vector2d(0.25, 0.75), {a, b});
  const Eigen::VectorXd x = Eigen::VectorXd::Constant(1, 0.4);
  const double expected =
      std::log(0.25 * std::exp(a.log_density(x)) + 0.75 * std::exp(b.log_density(x)));
  EXPECT_NEAR(mix.log_density(x), expected, 1e-12);
  std::mt19937_64 rng(2);
  const Eigen::MatrixXd draws = mix.sample(20000, rng);
  const double right = (draws.col(0).array() > 0.5).cast<double>().mean();
  EXPECT_NEAR(right, 0.75, 0.015);
  // A zero weight is never drawn and does not poison the density.
  const GaussianMixture one = make_mixture(Eigen::Vector2d(0.0, 1.0), {a, b});
  EXPECT_NEAR(one.log_density(x), b.log_density(x), 1e-12);
  EXPECT_TRUE(((one.sample(500, rng).col(0).array()) > -0.5).all());
}

TEST(Density, MonteCarloKlMatchesClosedForm) {
  const GaussianModel p = fit_gaussian(three_points(0.0, 1.0), 0.0);
  const GaussianModel q = fit_gaussian(three_points(1.0, 1.5), 0.0);
  std::mt19937_64 rng(8);
  const double mc = kl(p, mixture_of({q}), 20000, rng);
  EXPECT_NEAR(mc, kl_gaussian(p, q), 0.02);
  // The generic estimator with callables.
  const Eigen::MatrixXd x = p.sample(20000, rng);
  const double generic = kl_estimate(
      x, [&](const Eigen::MatrixXd& pts) { return p.log_density(pts); },
      [&](const Eigen::MatrixXd& pts) { return q.log_density(pts); });
  EXPECT_NEAR(generic, kl_gaussian(p, q), 0.02);
}

TEST(Density, KdeKlConvergesToClosedForm) {
  Eigen::MatrixXd cp(2, 2), cq(2, 2);
  cp << 1.0, 0.3, 0.3, 0.8;
  cq << 1.5, -0.2, -0.2, 1.0;
  const Eigen::Vector2d mp(0.0, 0.0), mq(1.0, -0.5);
  const double exact = kl_gaussian(make_gaussian(mp, cp), make_gaussian(mq, cq));
  std::vector<double> errors;
  for (const int n : {100, 1000, 5000}) {
    double sum = 0.0;
    const int reps = n == 100 ? 8 : 2;  // average away the small-N scatter
    for (int r = 0; r < reps; ++r) {
      std::mt19937_64 rng(100 + r);
      const KernelDensity p = fit_kde(normal_draws(n, mp, cp, rng));
      const KernelDensity q = fit_kde(normal_draws(n, mq, cq, rng));
      sum += kl(p, q);
    }
    errors.push_back(std::abs(sum / reps - exact));
  }
  EXPECT_GT(errors[0], errors[2]);
  EXPECT_LT(errors[2], 0.08 * exact);
}

}  // namespace
}  // namespace cffdi
