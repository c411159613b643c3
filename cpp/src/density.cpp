#include "cffdi/density.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

#include "cffdi/error.h"
#include "density_detail.h"

namespace cffdi {

using detail::check_samples;
using detail::check_regularization;
using detail::check_model;
using detail::check_mixture;
using detail::check_kde;
using detail::check_draws;
using detail::check_same_dimension;
using detail::standard_normal;
using detail::kl_gaussian_mixture_draws;

namespace detail {

void check_samples(const Eigen::MatrixXd& samples, const char* name) {
  CFFDI_CHECK(samples.rows() >= 2, name << ": needs at least 2 draws (rows), got "
                                        << samples.rows());
  CFFDI_CHECK(samples.cols() >= 1, name << ": needs at least 1 test (column), got 0");
  CFFDI_CHECK(samples.allFinite(), name << ": contains NaN or infinity");
}

void check_regularization(double regularization) {
  CFFDI_CHECK(std::isfinite(regularization) && regularization >= 0.0,
              "regularization must be finite and >= 0, got " << regularization);
}

void check_model(const GaussianModel& g, const char* name) {
  const Eigen::Index d = g.mean.size();
  CFFDI_CHECK(d >= 1 && g.covariance.rows() == d && g.covariance.cols() == d &&
                  g.cholesky.rows() == d,
              name << ": not a fitted Gaussian (use fit_gaussian or make_gaussian)");
}

void check_mixture(const GaussianMixture& m, const char* name) {
  CFFDI_CHECK(!m.components.empty() &&
                  m.weights.size() == static_cast<Eigen::Index>(m.components.size()),
              name << ": not a mixture (use make_mixture or mixture_of)");
  for (const auto& c : m.components) check_model(c, name);
}

void check_kde(const KernelDensity& k, const char* name) {
  CFFDI_CHECK(k.samples.rows() >= 2 && k.whitened.cols() == k.samples.rows() &&
                  k.cholesky.rows() == k.samples.cols(),
              name << ": not a fitted KernelDensity (use fit_kde)");
}

}  // namespace detail

namespace {

constexpr double kLog2Pi = 1.8378770664093454835606594728112;

void check_points(const Eigen::MatrixXd& points, Eigen::Index dimension, const char* name) {
  CFFDI_CHECK(points.cols() == dimension, name << ": expected " << dimension
                                               << " columns, got " << points.cols());
}

// Factorises `covariance`, rejecting one that is not positive definite to machine precision:
// Eigen's LLT only fails on a non-positive pivot, and round-off turns the exact zero pivot of a
// collinear covariance into a tiny positive one that would give a meaningless density.
// Returns the empty string on success, else why it failed.
std::string factorize(const Eigen::MatrixXd& covariance, Eigen::LLT<Eigen::MatrixXd>& llt) {
  llt.compute(covariance);
  const Eigen::Index d = covariance.rows();
  const double scale = covariance.diagonal().cwiseAbs().maxCoeff();
  if (llt.info() != Eigen::Success || !(scale > 0.0) || !std::isfinite(scale)) {
    return "covariance is singular or not positive definite";
  }
  const double min_pivot = llt.matrixLLT().diagonal().minCoeff();
  const double tolerance = static_cast<double>(d) * std::numeric_limits<double>::epsilon() * scale;
  if (!(min_pivot * min_pivot > tolerance)) {
    return "covariance is singular to machine precision";
  }
  return {};
}

double half_log_det(const Eigen::LLT<Eigen::MatrixXd>& llt) {
  return llt.matrixLLT().diagonal().array().log().sum();
}

Eigen::MatrixXd sample_covariance(const Eigen::MatrixXd& samples, Eigen::VectorXd* mean_out,
                                  double regularization) {
  const Eigen::VectorXd mean = samples.colwise().mean().transpose();
  const Eigen::MatrixXd centered = samples.rowwise() - mean.transpose();
  Eigen::MatrixXd cov =
      (centered.transpose() * centered) / static_cast<double>(samples.rows() - 1);
  cov.diagonal().array() += regularization;
  if (mean_out != nullptr) *mean_out = mean;
  return cov;
}

// log sum exp over `values`, skipping -inf; -inf when all are.
double log_sum_exp(const double* values, Eigen::Index count) {
  double top = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < count; ++i) top = std::max(top, values[i]);
  if (!std::isfinite(top)) return top;
  double sum = 0.0;
  for (Eigen::Index i = 0; i < count; ++i) sum += std::exp(values[i] - top);
  return top + std::log(sum);
}

}  // namespace

namespace detail {

// One batch of OpenCV's ziggurat normals seeded from the caller's generator: a fifth of the
// cost of std::normal_distribution, and the same numbers on every standard library.
Eigen::MatrixXd standard_normal(Eigen::Index rows, Eigen::Index cols, std::mt19937_64& rng) {
  Eigen::MatrixXd z(rows, cols);
  cv::RNG normal(rng());
  if (z.size() > 0) {
    cv::Mat view(1, static_cast<int>(z.size()), CV_64F, z.data());
    normal.fill(view, cv::RNG::NORMAL, 0.0, 1.0);
  }
  return z;
}

void check_draws(int draws) { CFFDI_CHECK(draws >= 1, "draws must be >= 1, got " << draws); }

void check_same_dimension(int p, int q) {
  CFFDI_CHECK(p == q, "p and q: dimensions differ (" << p << " vs " << q << ")");
}

}  // namespace detail

namespace {

// log N(x; mean, covariance) for the columns x of `columns` (D x M).
// Whitening by the explicit inverse factor: for D ~ 6 and hundreds of points one small GEMM
// is several times faster than Eigen's blocked triangular solve.
Eigen::ArrayXd gaussian_log_density_columns(const GaussianModel& g,
                                            const Eigen::MatrixXd& columns) {
  const Eigen::Index d = g.mean.size();
  Eigen::MatrixXd inverse = Eigen::MatrixXd::Identity(d, d);
  g.cholesky.matrixL().solveInPlace(inverse);
  const Eigen::MatrixXd y = inverse.triangularView<Eigen::Lower>() * (columns.colwise() - g.mean);
  return g.log_normalizer - 0.5 * y.colwise().squaredNorm().transpose().array();
}

// The mixture's log density at the columns (D x M), log-sum-exp over the positive weights,
// vectorised over the points: the planner evaluates the ED at every tree node.
Eigen::VectorXd mixture_log_density_columns(const GaussianMixture& mix,
                                            const Eigen::MatrixXd& columns) {
  const Eigen::Index m = columns.cols();
  Eigen::MatrixXd terms(m, static_cast<Eigen::Index>(mix.components.size()));
  Eigen::Index used = 0;
  for (std::size_t c = 0; c < mix.components.size(); ++c) {
    const double w = mix.weights(static_cast<Eigen::Index>(c));
    if (!(w > 0.0)) continue;
    terms.col(used++) = std::log(w) + gaussian_log_density_columns(mix.components[c], columns);
  }
  const auto active = terms.leftCols(used).array();
  const Eigen::ArrayXd top = active.rowwise().maxCoeff();
  return top + (active.colwise() - top).exp().rowwise().sum().log();
}

}  // namespace

namespace detail {

// KL(p || mixture) over the draws x = mean + L z for the columns of `z` (D x M): log p(x) is
// then log_normalizer - |z|^2 / 2, no solve.
double kl_gaussian_mixture_draws(const GaussianModel& p, const GaussianMixture& q,
                                 const Eigen::MatrixXd& z) {
  Eigen::MatrixXd x = p.cholesky.matrixL() * z;
  x.colwise() += p.mean;
  const Eigen::ArrayXd log_p = p.log_normalizer - 0.5 * z.colwise().squaredNorm().transpose().array();
  return kl_estimate(log_p.matrix(), mixture_log_density_columns(q, x));
}

}  // namespace detail

// ---- GaussianModel -----------------------------------------------------------------------

double GaussianModel::log_density(const Eigen::VectorXd& x) const {
  check_model(*this, "GaussianModel");
  CFFDI_CHECK(x.size() == mean.size(),
              "x: expected " << mean.size() << " values, got " << x.size());
  const Eigen::VectorXd z = cholesky.matrixL().solve(x - mean);
  return log_normalizer - 0.5 * z.squaredNorm();
}

Eigen::VectorXd GaussianModel::log_density(const Eigen::MatrixXd& points) const {
  check_model(*this, "GaussianModel");
  check_points(points, mean.size(), "points");
  Eigen::MatrixXd z = (points.rowwise() - mean.transpose()).transpose();
  cholesky.matrixL().solveInPlace(z);
  return (log_normalizer - 0.5 * z.colwise().squaredNorm().array()).transpose();
}

Eigen::MatrixXd GaussianModel::sample(int count, std::mt19937_64& rng) const {
  check_model(*this, "GaussianModel");
  CFFDI_CHECK(count >= 0, "count must be >= 0, got " << count);
  const Eigen::MatrixXd z = standard_normal(mean.size(), count, rng);
  return ((cholesky.matrixL() * z).colwise() + mean).transpose();
}

GaussianModel make_gaussian(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  const Eigen::Index d = mean.size();
  CFFDI_CHECK(d >= 1, "mean: needs at least 1 value");
  CFFDI_CHECK(covariance.rows() == d && covariance.cols() == d,
              "covariance: expected shape (" << d << ", " << d << "), got (" << covariance.rows()
                                             << ", " << covariance.cols() << ")");
  CFFDI_CHECK(mean.allFinite(), "mean: contains NaN or infinity");
  CFFDI_CHECK(covariance.allFinite(), "covariance: contains NaN or infinity");
  const double scale = covariance.cwiseAbs().maxCoeff();
  CFFDI_CHECK((covariance - covariance.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * scale,
              "covariance: not symmetric");
  GaussianModel g;
  g.mean = mean;
  g.covariance = 0.5 * (covariance + covariance.transpose());
  const std::string why = factorize(g.covariance, g.cholesky);
  CFFDI_CHECK(why.empty(), "covariance: " << why);
  g.log_normalizer = -0.5 * static_cast<double>(d) * kLog2Pi - half_log_det(g.cholesky);
  return g;
}

GaussianModel fit_gaussian(const Eigen::MatrixXd& samples, double regularization) {
  check_samples(samples, "samples");
  check_regularization(regularization);
  GaussianModel g;
  g.covariance = sample_covariance(samples, &g.mean, regularization);
  const std::string why = factorize(g.covariance, g.cholesky);
  if (!why.empty()) {
    std::ostringstream message;
    message << "fit_gaussian: the sample " << why << " after adding regularization * I ("
            << regularization << "); a test is constant or collinear over the draws: use "
            << "regularization > 0";
    throw Error(message.str());
  }
  g.log_normalizer =
      -0.5 * static_cast<double>(g.mean.size()) * kLog2Pi - half_log_det(g.cholesky);
  return g;
}

// ---- KernelDensity -----------------------------------------------------------------------

double scott_factor(int count, int dimension) {
  CFFDI_CHECK(count >= 1 && dimension >= 1,
              "count and dimension must be >= 1, got " << count << ", " << dimension);
  return std::pow(static_cast<double>(count), -1.0 / (dimension + 4.0));
}

double silverman_factor(int count, int dimension) {
  CFFDI_CHECK(count >= 1 && dimension >= 1,
              "count and dimension must be >= 1, got " << count << ", " << dimension);
  return std::pow(static_cast<double>(count) * (dimension + 2.0) / 4.0, -1.0 / (dimension + 4.0));
}

KernelDensity fit_kde(const Eigen::MatrixXd& samples, BandwidthRule rule, double regularization) {
  check_samples(samples, "samples");
  const int n = static_cast<int>(samples.rows());
  const int d = static_cast<int>(samples.cols());
  const double h = rule == BandwidthRule::Scott ? scott_factor(n, d) : silverman_factor(n, d);
  return fit_kde(samples, h, regularization);
}

KernelDensity fit_kde(const Eigen::MatrixXd& samples, double bandwidth_factor,
                      double regularization) {
  check_samples(samples, "samples");
  check_regularization(regularization);
  CFFDI_CHECK(std::isfinite(bandwidth_factor) && bandwidth_factor > 0.0,
              "bandwidth_factor must be finite and > 0, got " << bandwidth_factor);
  KernelDensity k;
  k.samples = samples;
  k.bandwidth_factor = bandwidth_factor;
  k.data_covariance = sample_covariance(samples, nullptr, regularization);
  k.covariance = k.data_covariance * (bandwidth_factor * bandwidth_factor);
  const std::string why = factorize(k.covariance, k.cholesky);
  if (!why.empty()) {
    std::ostringstream message;
    message << "fit_kde: the kernel " << why << " after adding regularization * I ("
            << regularization << "); a test is constant or collinear over the draws: use "
            << "regularization > 0";
    throw Error(message.str());
  }
  k.whitened = samples.transpose();
  k.cholesky.matrixL().solveInPlace(k.whitened);
  k.log_normalizer =
      -0.5 * static_cast<double>(samples.cols()) * kLog2Pi - half_log_det(k.cholesky);
  return k;
}

double KernelDensity::log_density(const Eigen::VectorXd& x) const {
  CFFDI_CHECK(x.size() == samples.cols(),
              "x: expected " << samples.cols() << " values, got " << x.size());
  return log_density(Eigen::MatrixXd(x.transpose()))(0);
}

Eigen::VectorXd KernelDensity::log_density(const Eigen::MatrixXd& points) const {
  check_kde(*this, "KernelDensity");
  check_points(points, samples.cols(), "points");
  Eigen::MatrixXd y = points.transpose();
  cholesky.matrixL().solveInPlace(y);
  const Eigen::Index n = whitened.cols();
  const double offset = log_normalizer - std::log(static_cast<double>(n));
  Eigen::VectorXd terms(n);
  Eigen::VectorXd out(points.rows());
  // Explicit differences rather than |a|^2 + |b|^2 - 2 a.b: the expansion cancels
  // catastrophically for a query near a sample, and that is where the density matters.
  for (Eigen::Index m = 0; m < y.cols(); ++m) {
    for (Eigen::Index i = 0; i < n; ++i) {
      terms(i) = -0.5 * (whitened.col(i) - y.col(m)).squaredNorm();
    }
    out(m) = offset + log_sum_exp(terms.data(), n);
  }
  return out;
}

Eigen::VectorXd KernelDensity::log_density_leave_one_out() const {
  check_kde(*this, "KernelDensity");
  const Eigen::Index n = whitened.cols();
  const double offset = log_normalizer - std::log(static_cast<double>(n - 1));
  Eigen::VectorXd terms(n - 1);
  Eigen::VectorXd out(n);
  for (Eigen::Index m = 0; m < n; ++m) {
    Eigen::Index k = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (i == m) continue;
      terms(k++) = -0.5 * (whitened.col(i) - whitened.col(m)).squaredNorm();
    }
    out(m) = offset + log_sum_exp(terms.data(), n - 1);
  }
  return out;
}

// ---- GaussianMixture ---------------------------------------------------------------------

double GaussianMixture::log_density(const Eigen::VectorXd& x) const {
  CFFDI_CHECK(x.size() == dimension(),
              "x: expected " << dimension() << " values, got " << x.size());
  return log_density(Eigen::MatrixXd(x.transpose()))(0);
}

Eigen::VectorXd GaussianMixture::log_density(const Eigen::MatrixXd& points) const {
  check_mixture(*this, "GaussianMixture");
  check_points(points, dimension(), "points");
  return mixture_log_density_columns(*this, points.transpose());
}

Eigen::MatrixXd GaussianMixture::sample(int count, std::mt19937_64& rng) const {
  check_mixture(*this, "GaussianMixture");
  CFFDI_CHECK(count >= 0, "count must be >= 0, got " << count);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const Eigen::Index d = dimension();
  const Eigen::MatrixXd normals = standard_normal(d, count, rng);
  Eigen::MatrixXd out(count, d);
  std::size_t last_positive = 0;
  for (std::size_t k = 0; k < components.size(); ++k) {
    if (weights(static_cast<Eigen::Index>(k)) > 0.0) last_positive = k;
  }
  for (int n = 0; n < count; ++n) {
    // Inverse CDF over the weights; round-off beyond the total goes to the last positive one.
    const double u = uniform(rng);
    std::size_t c = last_positive;
    double cumulative = 0.0;
    for (std::size_t k = 0; k < components.size(); ++k) {
      const double w = weights(static_cast<Eigen::Index>(k));
      cumulative += w;
      if (w > 0.0 && u < cumulative) {
        c = k;
        break;
      }
    }
    out.row(n) =
        (components[c].mean + components[c].cholesky.matrixL() * normals.col(n)).transpose();
  }
  return out;
}

GaussianMixture make_mixture(const Eigen::VectorXd& weights,
                             std::vector<GaussianModel> components) {
  CFFDI_CHECK(!components.empty(), "components: needs at least one component");
  CFFDI_CHECK(weights.size() == static_cast<Eigen::Index>(components.size()),
              "weights: expected " << components.size() << " values, got " << weights.size());
  CFFDI_CHECK(weights.allFinite() && (weights.array() >= 0.0).all(),
              "weights: must be finite and >= 0");
  CFFDI_CHECK(std::abs(weights.sum() - 1.0) <= 1e-9,
              "weights: must sum to 1 (within 1e-9), sum is " << weights.sum());
  const int d = components.front().dimension();
  for (std::size_t c = 0; c < components.size(); ++c) {
    check_model(components[c], "components");
    CFFDI_CHECK(components[c].dimension() == d, "components: component " << c << " has dimension "
                                                    << components[c].dimension() << ", component 0 has "
                                                    << d);
  }
  GaussianMixture m;
  m.weights = weights;
  m.components = std::move(components);
  return m;
}

GaussianMixture mixture_of(std::vector<GaussianModel> components) {
  CFFDI_CHECK(!components.empty(), "components: needs at least one component");
  const auto k = static_cast<Eigen::Index>(components.size());
  return make_mixture(Eigen::VectorXd::Constant(k, 1.0 / static_cast<double>(k)),
                      std::move(components));
}

// ---- KL divergences ----------------------------------------------------------------------

double kl_gaussian(const GaussianModel& p, const GaussianModel& q) {
  check_model(p, "p");
  check_model(q, "q");
  CFFDI_CHECK(p.dimension() == q.dimension(),
              "p and q: dimensions differ (" << p.dimension() << " vs " << q.dimension() << ")");
  const Eigen::Index d = p.mean.size();
  Eigen::MatrixXd a = p.cholesky.matrixL();
  q.cholesky.matrixL().solveInPlace(a);  // Lq^-1 Lp: tr(Sq^-1 Sp) = |Lq^-1 Lp|_F^2
  Eigen::VectorXd b = q.mean - p.mean;
  q.cholesky.matrixL().solveInPlace(b);
  const double value = 0.5 * (a.squaredNorm() + b.squaredNorm() - static_cast<double>(d)) +
                       half_log_det(q.cholesky) - half_log_det(p.cholesky);
  return std::max(0.0, value);
}

double kl_estimate(const Eigen::VectorXd& log_p, const Eigen::VectorXd& log_q) {
  CFFDI_CHECK(log_p.size() == log_q.size(), "log_p and log_q: lengths differ ("
                                                << log_p.size() << " vs " << log_q.size() << ")");
  CFFDI_CHECK(log_p.size() >= 1, "log_p: needs at least one value");
  CFFDI_CHECK(!log_p.array().isNaN().any(), "log_p: contains NaN");
  CFFDI_CHECK(!log_q.array().isNaN().any(), "log_q: contains NaN");
  CFFDI_CHECK((log_p.array() < std::numeric_limits<double>::infinity()).all() &&
                  (log_p.array() > -std::numeric_limits<double>::infinity()).all(),
              "log_p: must be finite at draws of p");
  CFFDI_CHECK((log_q.array() < std::numeric_limits<double>::infinity()).all(),
              "log_q: contains +infinity");
  return (log_p - log_q).mean();
}

double kl_estimate(const Eigen::MatrixXd& p_samples, const LogDensityFn& log_p,
                   const LogDensityFn& log_q) {
  CFFDI_CHECK(p_samples.rows() >= 1, "p_samples: needs at least one draw");
  CFFDI_CHECK(log_p && log_q, "log_p and log_q: must be callable");
  const Eigen::VectorXd lp = log_p(p_samples);
  const Eigen::VectorXd lq = log_q(p_samples);
  CFFDI_CHECK(lp.size() == p_samples.rows() && lq.size() == p_samples.rows(),
              "log_p and log_q: must return one value per row of p_samples");
  return kl_estimate(lp, lq);
}
double kl(const GaussianModel& p, const GaussianMixture& q, int draws, std::mt19937_64& rng) {
  check_model(p, "p");
  check_mixture(q, "q");
  check_same_dimension(p.dimension(), q.dimension());
  check_draws(draws);
  return kl_gaussian_mixture_draws(p, q, standard_normal(p.mean.size(), draws, rng));
}

double kl(const GaussianModel& p, const KernelDensity& q, int draws, std::mt19937_64& rng) {
  check_model(p, "p");
  check_kde(q, "q");
  check_same_dimension(p.dimension(), q.dimension());
  check_draws(draws);
  const Eigen::MatrixXd x = p.sample(draws, rng);
  return kl_estimate(p.log_density(x), q.log_density(x));
}

double kl(const GaussianMixture& p, const GaussianMixture& q, int draws, std::mt19937_64& rng) {
  check_mixture(p, "p");
  check_mixture(q, "q");
  check_same_dimension(p.dimension(), q.dimension());
  check_draws(draws);
  const Eigen::MatrixXd x = p.sample(draws, rng);
  return kl_estimate(p.log_density(x), q.log_density(x));
}

double kl(const KernelDensity& p, const KernelDensity& q) {
  check_kde(p, "p");
  check_kde(q, "q");
  check_same_dimension(p.dimension(), q.dimension());
  return kl_estimate(p.log_density_leave_one_out(), q.log_density(p.samples));
}

double kl(const KernelDensity& p, const GaussianModel& q) {
  check_kde(p, "p");
  check_model(q, "q");
  check_same_dimension(p.dimension(), q.dimension());
  return kl_estimate(p.log_density_leave_one_out(), q.log_density(p.samples));
}

double kl(const KernelDensity& p, const GaussianMixture& q) {
  check_kde(p, "p");
  check_mixture(q, "q");
  check_same_dimension(p.dimension(), q.dimension());
  return kl_estimate(p.log_density_leave_one_out(), q.log_density(p.samples));
}

}  // namespace cffdi
