// Density models of the reliability-test vector r (D tests, D = 6 in the paper) and the KL
// divergences between them, on which the information metrics (information.h) are built.
//
// Models (samples are N x D matrices, one draw of r per row):
//   GaussianModel    N(r; mu, Sigma) with the sample mean and the unbiased (ddof = 1) sample
//                    covariance plus regularization * I: a test that is constant over every draw
//                    (r2 without a damaged sensor, say) still gives a proper density.
//   KernelDensity    (1/N) sum_i N(r; r_i, h^2 Sigma), Sigma the data covariance (ddof = 1,
//                    plus regularization * I), h Scott's factor N^(-1/(D+4)) by default. With
//                    regularization = 0 it is scipy.stats.gaussian_kde exactly.
//   GaussianMixture  sum_k w_k N(r; mu_k, Sigma_k); mixture_of() gives the equal weights of the
//                    paper's Remark 1, ED(r) ~ (1/K) sum_k N(r; mu_k, Sigma_k).
//
// KL divergences: Gaussian to Gaussian in closed form. Anything else by the plug-in estimator
// (1/N) sum_n [log p(x_n) - log q(x_n)] over draws x_n ~ p: for a Gaussian or a mixture p the
// draws come from the caller's generator; for a KDE p they are its own samples, and log p is
// the leave-one-out density, because a sample's own kernel would add log(1/N) K(0) to every
// term and bias the estimate upwards. Logs are natural (nats). Gaussian draws are OpenCV's
// ziggurat normals seeded from the caller's std::mt19937_64, so they repeat for a given seed.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <functional>
#include <random>
#include <vector>

namespace cffdi {

inline constexpr double kDefaultRegularization = 1e-6;

// A multivariate normal density, kept with the Cholesky factor of its covariance.
struct GaussianModel {
  Eigen::VectorXd mean;
  Eigen::MatrixXd covariance;
  Eigen::LLT<Eigen::MatrixXd> cholesky;  // of covariance
  double log_normalizer = 0.0;           // -0.5 (D log 2 pi + log det covariance)

  int dimension() const { return static_cast<int>(mean.size()); }
  double log_density(const Eigen::VectorXd& x) const;
  // One value per row of `points` (M x D).
  Eigen::VectorXd log_density(const Eigen::MatrixXd& points) const;
  // An Eigen expression: a column vector is one point, anything else rows of points (without
  // this the two overloads above are ambiguous for expressions such as Vector2d or Zero(M, D)).
  template <typename Derived>
  auto log_density(const Eigen::MatrixBase<Derived>& x) const {
    if constexpr (Derived::ColsAtCompileTime == 1) {
      return log_density(Eigen::VectorXd(x));
    } else {
      return log_density(Eigen::MatrixXd(x));
    }
  }
  // `count` draws (count x D).
  Eigen::MatrixXd sample(int count, std::mt19937_64& rng) const;
};

// From given parameters; a covariance that is not symmetric positive definite is the caller's
// error (InvalidArgument).
GaussianModel make_gaussian(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance);

// Sample mean and ddof = 1 covariance + regularization * I. N < 2, non-finite samples or a
// negative regularization: InvalidArgument. A covariance that is still singular to machine
// precision (regularization = 0 with a constant or collinear test, or regularization lost
// against a huge variance): Error.
GaussianModel fit_gaussian(const Eigen::MatrixXd& samples,
                           double regularization = kDefaultRegularization);

enum class BandwidthRule { Scott, Silverman };

double scott_factor(int count, int dimension);      // n^(-1/(d+4))
double silverman_factor(int count, int dimension);  // (n (d+2) / 4)^(-1/(d+4))

// A Gaussian kernel density estimate with a full kernel covariance (scipy's gaussian_kde).
struct KernelDensity {
  Eigen::MatrixXd samples;           // N x D
  double bandwidth_factor = 1.0;     // h
  Eigen::MatrixXd data_covariance;   // ddof = 1, + regularization * I
  Eigen::MatrixXd covariance;        // kernel covariance h^2 data_covariance
  Eigen::MatrixXd whitened;          // D x N: L^-1 samples^T, L the kernel's Cholesky factor
  Eigen::LLT<Eigen::MatrixXd> cholesky;  // of covariance
  double log_normalizer = 0.0;       // -0.5 (D log 2 pi + log det covariance)

  int dimension() const { return static_cast<int>(samples.cols()); }
  int count() const { return static_cast<int>(samples.rows()); }
  double log_density(const Eigen::VectorXd& x) const;
  Eigen::VectorXd log_density(const Eigen::MatrixXd& points) const;
  // An Eigen expression: a column vector is one point, anything else rows of points (without
  // this the two overloads above are ambiguous for expressions such as Vector2d or Zero(M, D)).
  template <typename Derived>
  auto log_density(const Eigen::MatrixBase<Derived>& x) const {
    if constexpr (Derived::ColsAtCompileTime == 1) {
      return log_density(Eigen::VectorXd(x));
    } else {
      return log_density(Eigen::MatrixXd(x));
    }
  }
  // log of (1/(N-1)) sum_{j != n} K(x_n - x_j) at every sample x_n (N values).
  Eigen::VectorXd log_density_leave_one_out() const;
};

KernelDensity fit_kde(const Eigen::MatrixXd& samples, BandwidthRule rule = BandwidthRule::Scott,
                      double regularization = kDefaultRegularization);
// A given factor h (> 0), e.g. from cross-validation (cffdi.density.select_bandwidth_factor).
KernelDensity fit_kde(const Eigen::MatrixXd& samples, double bandwidth_factor,
                      double regularization = kDefaultRegularization);

struct GaussianMixture {
  Eigen::VectorXd weights;                // non-negative, sum 1
  std::vector<GaussianModel> components;  // same dimension

  int dimension() const { return components.empty() ? 0 : components.front().dimension(); }
  double log_density(const Eigen::VectorXd& x) const;
  Eigen::VectorXd log_density(const Eigen::MatrixXd& points) const;
  // An Eigen expression: a column vector is one point, anything else rows of points (without
  // this the two overloads above are ambiguous for expressions such as Vector2d or Zero(M, D)).
  template <typename Derived>
  auto log_density(const Eigen::MatrixBase<Derived>& x) const {
    if constexpr (Derived::ColsAtCompileTime == 1) {
      return log_density(Eigen::VectorXd(x));
    } else {
      return log_density(Eigen::MatrixXd(x));
    }
  }
  Eigen::MatrixXd sample(int count, std::mt19937_64& rng) const;
};

// Weights >= 0 summing to 1 within 1e-9, one per component, components of one dimension.
GaussianMixture make_mixture(const Eigen::VectorXd& weights,
                             std::vector<GaussianModel> components);
// Equal weights (Remark 1).
GaussianMixture mixture_of(std::vector<GaussianModel> components);

// ---- KL divergences (nats) -------------------------------------------------------------

// Closed form; clamped at 0 against round-off. Mismatched dimensions: InvalidArgument.
double kl_gaussian(const GaussianModel& p, const GaussianModel& q);

// The plug-in estimate mean(log_p - log_q) from log densities at draws of p. +inf where
// log_q = -inf; NaN input or mismatched lengths: InvalidArgument.
double kl_estimate(const Eigen::VectorXd& log_p, const Eigen::VectorXd& log_q);

// Generic form: log densities are functions of an M x D matrix returning M values.
using LogDensityFn = std::function<Eigen::VectorXd(const Eigen::MatrixXd&)>;
double kl_estimate(const Eigen::MatrixXd& p_samples, const LogDensityFn& log_p,
                   const LogDensityFn& log_q);

// Monte Carlo with `draws` (>= 1) samples of the Gaussian p.
double kl(const GaussianModel& p, const GaussianMixture& q, int draws, std::mt19937_64& rng);
double kl(const GaussianModel& p, const KernelDensity& q, int draws, std::mt19937_64& rng);
double kl(const GaussianMixture& p, const GaussianMixture& q, int draws, std::mt19937_64& rng);
// Over p's own samples with the leave-one-out log p (no draws).
double kl(const KernelDensity& p, const KernelDensity& q);
double kl(const KernelDensity& p, const GaussianModel& q);
double kl(const KernelDensity& p, const GaussianMixture& q);

}  // namespace cffdi
