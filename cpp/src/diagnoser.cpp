#include "cffdi/diagnoser.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <utility>

#include "cffdi/error.h"

namespace cffdi {

namespace {

constexpr double kLn2 = 0.693147180559945309417232121458176568;

// The Poisson-binomial distribution of the number of landmarks lost, each with its chance q_k.
void poisson_binomial(const std::vector<double>& q, std::vector<double>& pmf) {
  pmf.assign(q.size() + 1, 0.0);
  pmf[0] = 1.0;
  for (std::size_t k = 0; k < q.size(); ++k) {
    for (std::size_t m = k + 1; m > 0; --m) pmf[m] = pmf[m] * (1.0 - q[k]) + pmf[m - 1] * q[k];
    pmf[0] *= 1.0 - q[k];
  }
}

// numpy's logaddexp, branch for branch, so the port gives its numbers.
double log_add_exp(double x, double y) {
  if (x == y) return x + kLn2;
  const double d = x - y;
  if (d > 0.0) return x + std::log1p(std::exp(-d));
  if (d <= 0.0) return y + std::log1p(std::exp(d));
  return d;  // NaN
}

// Per-test mean and var(ddof = 1) + 1 (0 + 1 for one draw), in units of the noise. The sums run
// over the draws in order, so that the numbers do not depend on the build's vector width.
GaussianModel diagonal_gaussian(const Eigen::MatrixXd& samples) {
  const Eigen::Index n = samples.rows();
  const Eigen::Index d = samples.cols();
  Eigen::VectorXd mean(d);
  Eigen::VectorXd spread = Eigen::VectorXd::Ones(d);
  for (Eigen::Index c = 0; c < d; ++c) {
    double sum = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) sum += samples(i, c);
    mean[c] = sum / static_cast<double>(n);
    if (n > 1) {
      double squares = 0.0;
      for (Eigen::Index i = 0; i < n; ++i) {
        const double e = samples(i, c) - mean[c];
        squares += e * e;
      }
      spread[c] += squares / static_cast<double>(n - 1);
    }
  }
  return make_gaussian(mean, spread.asDiagonal());
}

// log p(x | draws) of the posterior predictive of a per-test Gaussian whose mean and variance
// are unknown and estimated from the N draws, with the tests' unit noise added: per test a
// Student t with N - 1 degrees of freedom and scale^2 = (1 + 1/N) var + 1, var the draws'
// ddof = 1 variance. A Gaussian with the sample moments plugged in treats 30 draws as the
// exact distribution and scores an observation past the draws' extremes as if the tails were
// known, which makes one frame's likelihood ratio swing by tens of nats.
double predictive_log_density(const GaussianModel& fitted, int draws,
                              const Eigen::VectorXd& x) {
  if (draws < 2) return fitted.log_density(x);
  const double nu = static_cast<double>(draws - 1);
  const double n = static_cast<double>(draws);
  const double constant = std::lgamma(0.5 * (nu + 1.0)) - std::lgamma(0.5 * nu) -
                          0.5 * std::log(nu * M_PI);
  double sum = 0.0;
  for (Eigen::Index d = 0; d < x.size(); ++d) {
    const double variance = fitted.covariance(d, d) - 1.0;
    const double scale2 = (1.0 + 1.0 / n) * variance + 1.0;
    const double z2 = (x[d] - fitted.mean[d]) * (x[d] - fitted.mean[d]) / scale2;
    sum += constant - 0.5 * std::log(scale2) - 0.5 * (nu + 1.0) * std::log1p(z2 / nu);
  }
  return sum;
}

void check_hypotheses(const std::vector<FaultKind>& hypotheses) {
  CFFDI_CHECK(hypotheses.size() >= 2,
              "hypotheses: needs delta_0 (FaultKind::None) first and at least one fault, got "
                  << hypotheses.size() << " entries");
  CFFDI_CHECK(hypotheses.front() == FaultKind::None,
              "hypotheses: the first must be delta_0 (FaultKind::None), got "
                  << fault_name(hypotheses.front()));
  for (std::size_t j = 0; j < hypotheses.size(); ++j) {
    const int kind = static_cast<int>(hypotheses[j]);
    CFFDI_CHECK(kind >= 0 && kind < kFaultKindCount,
                "hypotheses[" << j << "]: not a FaultKind (" << kind << ")");
    for (std::size_t i = 0; i < j; ++i) {
      CFFDI_CHECK(hypotheses[i] != hypotheses[j], "hypotheses[" << j << "]: "
                                                                << fault_name(hypotheses[j])
                                                                << " is already hypotheses["
                                                                << i << "]");
    }
  }
}

std::vector<FaultKind> checked(std::vector<FaultKind> hypotheses) {
  check_hypotheses(hypotheses);
  return hypotheses;
}

DiagnoserConfig validated(const DiagnoserConfig& config) {
  config.validate();
  return config;
}

// The passive FDI of M faults, after the checks whose messages name the Diagnoser's fields.
PassiveFdi make_passive(const DiagnoserConfig& config, int faults) {
  CFFDI_CHECK(static_cast<double>(faults) * config.weight_floor < 1.0,
              "weight_floor must be below 1 / " << faults << " (one per fault), got "
                                                << config.weight_floor);
  PassiveFdiConfig c;
  c.log_tau = std::log(config.tau);
  c.log_weight_floor = std::log(config.weight_floor);
  c.cumulative = config.cumulative;
  return PassiveFdi(faults, c);
}


}  // namespace

void DiagnoserConfig::validate() const {
  CFFDI_CHECK(std::isfinite(tau) && tau > 1.0, "tau must be finite and > 1, got " << tau);
  CFFDI_CHECK(std::isfinite(weight_floor) && weight_floor > 0.0 && weight_floor < 1.0,
              "weight_floor must lie in (0, 1), got " << weight_floor);
  CFFDI_CHECK(std::isfinite(outlier_weight) && outlier_weight > 0.0 && outlier_weight < 1.0,
              "outlier_weight must lie in (0, 1), got " << outlier_weight);
  CFFDI_CHECK(test_noise.size() >= 1, "test_noise must hold one value per test, got none");
  for (Eigen::Index d = 0; d < test_noise.size(); ++d) {
    CFFDI_CHECK(std::isfinite(test_noise[d]) && test_noise[d] > 0.0,
                "test_noise[" << d << "] must be finite and > 0, got " << test_noise[d]);
  }
  CFFDI_CHECK(density == DensityModel::Gaussian || density == DensityModel::Kde,
              "density must be Gaussian or Kde, got " << static_cast<int>(density));
  CFFDI_CHECK(kl_draws >= 1, "kl_draws must be >= 1, got " << kl_draws);
  for (Eigen::Index k = 0; k < admissible_torques.rows(); ++k) {
    CFFDI_CHECK(admissible_torques.row(k).allFinite(),
                "admissible_torques[" << k << "] must be finite");
  }
}

Diagnoser::Diagnoser(CounterfactualSampler sampler, std::vector<FaultKind> hypotheses,
                     const DiagnoserConfig& config)
    : sampler_(std::move(sampler)),
      hypotheses_(checked(std::move(hypotheses))),
      config_(validated(config)),
      passive_(make_passive(config_, static_cast<int>(hypotheses_.size()) - 1)) {
  const int tests = sampler_.registry().size();
  const int draws = sampler_.config().samples;
  CFFDI_CHECK(config_.test_noise.size() == tests,
              "test_noise has " << config_.test_noise.size() << " values, the sampler has "
                                << tests << " tests");
  CFFDI_CHECK(config_.density != DensityModel::Kde || draws >= 2,
              "a Kde density needs at least 2 draws per hypothesis, the sampler has " << draws);

  inverse_noise_ = config_.test_noise.array().inverse();
  log_inlier_ = std::log1p(-config_.outlier_weight);
  log_outlier_ = std::log(config_.outlier_weight);
  // A sum in index order, as numpy sums a short vector.
  double log_noise = 0.0;
  for (Eigen::Index d = 0; d < config_.test_noise.size(); ++d) {
    log_noise += std::log(config_.test_noise[d]);
  }
  log_outlier_ += log_noise;

  const double bandwidth = scott_factor(draws, tests);
  kde_config_.model = DensityModel::Kde;
  kde_config_.kl_draws = config_.kl_draws;
  kde_config_.regularization = 1.0 / (bandwidth * bandwidth);
  const auto controls = static_cast<int>(config_.admissible_torques.rows());

  const std::size_t h = hypotheses_.size();
  samples_.samples.reserve(h);
  models_.reserve(h);
  candidates_.resize(static_cast<std::size_t>(controls));
  candidate_models_.reserve(static_cast<std::size_t>(controls));
  log_likelihoods_.resize(static_cast<Eigen::Index>(h));
  posterior_.resize(h);
  severities_.resize(h);
  draw_weights_.resize(h);

  const std::vector<std::string> names = sampler_.registry().names();
  const std::string count_name = make_feature_count_test()->name();
  const std::string sharpness_name = make_sharpness_test()->name();
  const std::string flow_name = make_optical_flow_test()->name();
  for (std::size_t t = 0; t < names.size(); ++t) {
    const auto index = static_cast<Eigen::Index>(t);
    if (names[t] == count_name) features_test_ = index;
    if (names[t] == sharpness_name || names[t] == flow_name) per_feature_tests_.push_back(index);
  }
  if (config_.count_likelihood && config_.density == DensityModel::Gaussian &&
      features_test_ >= 0) {
    count_test_ = features_test_;
    count_scale_ = sampler_.registry().scales()[count_test_];
  }
  if (const auto stationary = sampler_.registry().stationary_pixels()) {
    if (stationary->tolerance_px > 0.0) {
      stationary_test_ = stationary->index;
      stationary_scale_ = sampler_.registry().scales()[stationary_test_];
    }
  }
}

void Diagnoser::scale(Eigen::MatrixXd& samples) const {
  samples.array().rowwise() *= inverse_noise_.transpose();
}

DiagnosisStep Diagnoser::step(const State& belief, const Eigen::Matrix<double, 12, 12>& covariance,
                              const Eigen::Vector3d& torque, const Eigen::VectorXd& observed,
                              const Eigen::Vector3d& sun, std::mt19937_64& rng,
                              const PipelineHistory& history,
                              std::optional<UpdateStatus> observed_update) {
  CFFDI_CHECK(observed.size() == config_.test_noise.size(),
              "observed: expected " << config_.test_noise.size() << " tests, got "
                                    << observed.size());
  CFFDI_CHECK(observed.allFinite(), "observed: contains NaN or infinity");
  if (observed_update.has_value()) {
    const int v = static_cast<int>(*observed_update);
    CFFDI_CHECK(v >= 0 && v <= 2, "observed_update: not an UpdateStatus (" << v << ")");
  }

  const std::mt19937_64 common = rng;
  sample_hypotheses(belief, covariance, torque, sun, rng, history);
  // Kept for the severity posterior before the candidates' sampler calls replace them.
  if (config_.severity_posterior) drawn_severities_ = sampler_.last_severities();
  const Eigen::VectorXd point = (observed.array() * inverse_noise_).matrix();
  std::optional<int> verdict;
  if (observed_update.has_value() && config_.weigh_update_status) {
    verdict = static_cast<int>(*observed_update);
  }
  weigh(point, verdict);
  for (Eigen::Index j = 0; j < log_likelihoods_.size(); ++j) {
    log_likelihoods_[j] = log_add_exp(log_inlier_ + log_likelihoods_[j], log_outlier_);
  }

  // After the verdicts are read: the candidates' sampler calls replace them.
  fit_effect_distribution(belief, covariance, sun, common, history);

  PassiveFdiResult result = passive_.step(log_likelihoods_);
  if (config_.severity_posterior) {
    learn_severities(log_likelihoods_.tail(fault_count()).array() - log_likelihoods_[0]);
  }
  // The weights restart; the cumulative test keeps the evidence of the frames since the
  // likeliest onset.
  if (!result.declared) passive_.reset_weights();

  DiagnosisStep out;
  out.fault_ei = fault_information(rng);
  out.declared = result.declared;
  out.isolated = result.isolated;
  out.max_log_likelihood_ratio = result.max_log_likelihood_ratio;
  out.ei = weighted_ei(out.fault_ei, result.weights);
  out.weights = std::move(result.weights);
  out.log_likelihoods = log_likelihoods_;
  return out;
}

ControlScore Diagnoser::score_control(const State& belief,
                                      const Eigen::Matrix<double, 12, 12>& covariance,
                                      const Eigen::Vector3d& torque, const Eigen::Vector3d& sun,
                                      std::mt19937_64& rng, const PipelineHistory& history,
                                      const std::optional<Eigen::VectorXd>& weights) {
  if (weights.has_value()) {
    CFFDI_CHECK(weights->size() == fault_count(),
                "weights: expected " << fault_count() << " values (one per fault), got "
                                     << weights->size());
  }
  const std::mt19937_64 common = rng;
  sample_hypotheses(belief, covariance, torque, sun, rng, history);
  fit_effect_distribution(belief, covariance, sun, common, history);
  ControlScore out;
  out.fault_ei = fault_information(rng);
  out.ei = weighted_ei(out.fault_ei, weights.has_value() ? *weights : passive_.weights());
  return out;
}

void Diagnoser::sample_hypotheses(const State& belief,
                                  const Eigen::Matrix<double, 12, 12>& covariance,
                                  const Eigen::Vector3d& torque, const Eigen::Vector3d& sun,
                                  std::mt19937_64& rng, const PipelineHistory& history) {
  if (config_.severity_posterior) draw_severities(rng);
  samples_.samples = sampler_.sample_all(belief, covariance, torque, hypotheses_, sun, rng,
                                         history, severities_);
  for (auto& s : samples_.samples) scale(s);
  if (config_.density == DensityModel::Gaussian) {
    models_.clear();
    for (const auto& s : samples_.samples) models_.push_back(diagonal_gaussian(s));
  }
}

Diagnoser::End Diagnoser::end_of(double scaled, Eigen::Index test) const {
  if (scaled == 0.0) return End::Lower;
  if (scaled == inverse_noise_[test]) return End::Upper;  // r = 1 scales exactly to 1 / eps_r
  return End::Inside;
}

void Diagnoser::weigh(const Eigen::VectorXd& observed, std::optional<int> verdict) {
  const Eigen::Index tests = observed.size();
  Outcome outcome;
  outcome.seen.resize(static_cast<std::size_t>(tests));
  for (Eigen::Index d = 0; d < tests; ++d) {
    outcome.seen[static_cast<std::size_t>(d)] = end_of(observed[d], d);
    if (outcome.seen[static_cast<std::size_t>(d)] == End::Inside) outcome.inside.push_back(d);
  }
  outcome.verdict = verdict;
  for (std::size_t j = 0; j < samples_.samples.size(); ++j) {
    const Eigen::MatrixXd& draws = samples_.samples[j];
    double l = outcome_log_likelihood(j, draws, &models_, observed, outcome);
    if (config_.severity_posterior && j > 0) weigh_draws(j, observed, outcome);
    if (stationary_test_ >= 0) {
      // One chance coincidence more than each draw threw, with the draws' mean odds.
      const double expected = sampler_.last_coincidence_chances()[j].mean();
      if (expected > 0.0) {
        shifted_ = draws;
        const Eigen::Index t = stationary_test_;
        const double unit = inverse_noise_[t];
        for (Eigen::Index i = 0; i < shifted_.rows(); ++i) {
          const double r = shifted_(i, t) / unit;
          if (!(r < 1.0)) continue;
          const double count = std::round(stationary_scale_ * std::atanh(r));
          shifted_(i, t) = std::tanh((count + 1.0) / stationary_scale_) * unit;
        }
        const double more = outcome_log_likelihood(j, shifted_, nullptr, observed, outcome);
        l = log_add_exp(-expected + l, std::log(-std::expm1(-expected)) + more);
      }
    }
    log_likelihoods_[static_cast<Eigen::Index>(j)] = l;
  }
}

double Diagnoser::outcome_log_likelihood(std::size_t j, const Eigen::MatrixXd& draws,
                                         const std::vector<GaussianModel>* fitted,
                                         const Eigen::VectorXd& observed,
                                         const Outcome& outcome) {
  const Eigen::Index tests = observed.size();
  const auto& statuses = sampler_.last_update_statuses();
  const auto count = static_cast<double>(draws.rows());
  std::vector<Eigen::Index>& same = same_rows_;
  same.clear();
  for (Eigen::Index i = 0; i < draws.rows(); ++i) {
    bool match = !outcome.verdict.has_value() || statuses[j][i] == *outcome.verdict;
    for (Eigen::Index d = 0; match && d < tests; ++d) {
      match = end_of(draws(i, d), d) == outcome.seen[static_cast<std::size_t>(d)];
    }
    if (match) same.push_back(i);
  }
  if (same.empty()) {
    // No draw has the outcome: every test by the density of all draws (but those an empty frame
    // sets to 0, see the header), and the verdict by its own count.
    all_rows_.resize(static_cast<std::size_t>(draws.rows()));
    std::iota(all_rows_.begin(), all_rows_.end(), Eigen::Index{0});
    all_tests_.clear();
    const bool featureless =
        features_test_ >= 0 &&
        outcome.seen[static_cast<std::size_t>(features_test_)] == End::Upper;
    for (Eigen::Index d = 0; d < tests; ++d) {
      const bool implied = featureless &&
                           outcome.seen[static_cast<std::size_t>(d)] == End::Lower &&
                           std::find(per_feature_tests_.begin(), per_feature_tests_.end(), d) !=
                               per_feature_tests_.end();
      if (!implied) all_tests_.push_back(d);
    }
    double l = 0.0;
    if (count_test_ < 0 && config_.density == DensityModel::Gaussian &&
        all_tests_.size() == static_cast<std::size_t>(tests)) {
      l = fitted != nullptr ? predictive_log_density((*fitted)[j], static_cast<int>(count), observed)
                            : predictive_log_density(diagonal_gaussian(draws),
                                                     static_cast<int>(count), observed);
    } else {
      l = tests_log_likelihood(j, draws, all_rows_, all_tests_, observed);
    }
    if (outcome.verdict.has_value()) {
      const auto hits = static_cast<double>((statuses[j].array() == *outcome.verdict).count());
      l += std::log((hits + 1.0) / (count + 3.0));
    }
    return l;
  }
  double l = std::log((static_cast<double>(same.size()) + 1.0) / (count + 2.0));
  if (!outcome.inside.empty()) {
    if (same.size() < 2) {
      all_rows_.resize(static_cast<std::size_t>(draws.rows()));
      std::iota(all_rows_.begin(), all_rows_.end(), Eigen::Index{0});
    }
    // A copy: the count likelihood's own bookkeeping must not see same_rows_ change under it.
    const std::vector<Eigen::Index> rows = same.size() >= 2 ? same : all_rows_;
    l += tests_log_likelihood(j, draws, rows, outcome.inside, observed);
  }
  return l;
}

double Diagnoser::feature_count(double scaled) const {
  // r1 = 1 - tanh(s1 / c1), in units of eps_r.
  return std::round(count_scale_ * std::atanh(1.0 - scaled * config_.test_noise[count_test_]));
}

Eigen::ArrayXd Diagnoser::kernel_weights(const Eigen::MatrixXd& draws,
                                         const std::vector<Eigen::Index>& rows,
                                         const std::vector<Eigen::Index>& tests,
                                         const Eigen::VectorXd& observed) const {
  const auto n = static_cast<int>(rows.size());
  const Eigen::MatrixXd fit = draws(rows, tests);
  Eigen::ArrayXd variance = Eigen::ArrayXd::Ones(fit.cols());
  if (n >= 2 && fit.cols() > 0) {
    const double h = scott_factor(n, static_cast<int>(fit.cols()));
    const Eigen::RowVectorXd mean = fit.colwise().mean();
    variance += h * h *
                ((fit.rowwise() - mean).array().square().colwise().sum() /
                 static_cast<double>(n - 1))
                    .transpose();
  }
  const Eigen::ArrayXd point = observed(tests).array();
  Eigen::ArrayXd kernel(n);
  for (int r = 0; r < n; ++r) {
    kernel[r] = -0.5 * ((point - fit.row(r).transpose().array()).square() / variance).sum();
  }
  return (kernel - kernel.maxCoeff()).exp();
}

void Diagnoser::weigh_draws(std::size_t j, const Eigen::VectorXd& observed,
                            const Outcome& outcome) {
  const Eigen::MatrixXd& draws = samples_.samples[j];
  Eigen::VectorXd& w = draw_weights_[j];
  w.setConstant(draws.rows(), 1.0 / static_cast<double>(draws.rows()));
  if (same_rows_.empty()) {
    // An outcome no draw has: its atoms say how far the draws are from it, not which of them is
    // likelier. But each draw's own chance of the observed feature count (its blur losses) does,
    // and so do the kernels of the other tests inside, over all draws.
    if (count_test_ < 0) return;
    const Eigen::Index t = count_test_;
    const double seen = feature_count(observed[t]);
    const auto& counts = sampler_.last_feature_counts()[j];
    Eigen::ArrayXd chance = Eigen::ArrayXd::Zero(draws.rows());
    for (Eigen::Index i = 0; i < draws.rows(); ++i) {
      const auto& count = counts[static_cast<std::size_t>(i)];
      const double own = feature_count(draws(i, t));
      if (count.loss_probability.empty()) {
        chance[i] = own == seen ? 1.0 : 0.0;
        continue;
      }
      poisson_binomial(count.loss_probability, loss_pmf_);
      const double losses = own + count.lost - seen;
      if (losses >= 0.0 && losses < static_cast<double>(loss_pmf_.size())) {
        chance[i] = loss_pmf_[static_cast<std::size_t>(losses)];
      }
    }
    std::vector<Eigen::Index> others;
    for (const Eigen::Index d : outcome.inside) {
      if (d != t) others.push_back(d);
    }
    all_rows_.resize(static_cast<std::size_t>(draws.rows()));
    std::iota(all_rows_.begin(), all_rows_.end(), Eigen::Index{0});
    const Eigen::ArrayXd likely = chance * kernel_weights(draws, all_rows_, others, observed);
    const double mean = likely.mean();
    if (mean > 0.0) w += (likely / mean).matrix();
    return;
  }
  Eigen::ArrayXd kernel = kernel_weights(draws, same_rows_, outcome.inside, observed);
  kernel /= kernel.mean();
  for (std::size_t r = 0; r < same_rows_.size(); ++r) {
    w[same_rows_[r]] += kernel[static_cast<Eigen::Index>(r)];
  }
}

void Diagnoser::learn_severities(const Eigen::VectorXd& step_ratios) {
  const Eigen::VectorXd& sums =
      config_.cumulative ? passive_.cumulative_log_likelihood_ratios() : step_ratios;
  const CounterfactualConfig& prior = sampler_.config();
  const int n = prior.samples;
  const double width = (prior.severity_high - prior.severity_low) / n;
  for (Eigen::Index f = 0; f < sums.size(); ++f) {
    const auto j = static_cast<std::size_t>(f + 1);
    Eigen::VectorXd& mass = posterior_[j];
    if (!(sums[f] > 0.0) || !(width > 0.0)) {
      mass.resize(0);
      continue;
    }
    if (mass.size() == 0) mass.setConstant(n, 1.0 / n);
    const Eigen::ArrayXd s = drawn_severities_[j].array();
    const Eigen::ArrayXd& w = draw_weights_[j].array();
    const double spread =
        s.size() >= 2 ? std::sqrt((s - s.mean()).square().sum() / static_cast<double>(s.size() - 1))
                      : 0.0;
    double bandwidth = 1.06 * spread * std::pow(static_cast<double>(s.size()), -0.2);
    if (!(bandwidth > 0.0)) bandwidth = width;
    for (int k = 0; k < n; ++k) {
      const double centre = prior.severity_low + (k + 0.5) * width;
      const Eigen::ArrayXd z2 = ((s - centre) / bandwidth).square();
      // Shifted by the nearest draw, so that a bin far from every draw takes their weights
      // rather than 0 / 0.
      const Eigen::ArrayXd kernel = (-0.5 * (z2 - z2.minCoeff())).exp();
      mass[k] *= (kernel * w).sum() / kernel.sum();
    }
    mass /= mass.sum();
  }
}

void Diagnoser::draw_severities(std::mt19937_64& rng) {
  const CounterfactualConfig& prior = sampler_.config();
  const int n = prior.samples;
  const double width = (prior.severity_high - prior.severity_low) / n;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (std::size_t j = 0; j < posterior_.size(); ++j) {
    const Eigen::VectorXd& mass = posterior_[j];
    Eigen::VectorXd& out = severities_[j];
    if (mass.size() == 0) {
      out.resize(0);
      continue;
    }
    // Stratified: draw i at the quantile (i + u_i) / N of the piecewise-uniform posterior, mixed
    // with the prior as one pseudo-draw in N, so that a posterior that a frame misled (a fault's
    // first frame that shows none of its signature) can return.
    const Eigen::VectorXd mixed = (1.0 - 1.0 / n) * mass.array() + 1.0 / (n * n);
    out.resize(n);
    int k = 0;
    double below = 0.0;  // the mixture's mass below bin k
    for (int i = 0; i < n; ++i) {
      const double q = (i + unit(rng)) / n;
      while (k + 1 < n && below + mixed[k] < q) below += mixed[k++];
      const double within = std::clamp((q - below) / mixed[k], 0.0, 1.0);
      out[i] = std::clamp(prior.severity_low + (k + within) * width, 0.0, 1.0);
    }
  }
}

double Diagnoser::density_log_likelihood(const Eigen::MatrixXd& draws,
                                         const Eigen::VectorXd& point) const {
  if (config_.density == DensityModel::Gaussian) {
    return predictive_log_density(diagonal_gaussian(draws), static_cast<int>(draws.rows()), point);
  }
  const double h = scott_factor(static_cast<int>(draws.rows()), static_cast<int>(draws.cols()));
  return fit_kde(draws, h, 1.0 / (h * h)).log_density(point.transpose())(0);
}

double Diagnoser::tests_log_likelihood(std::size_t j, const Eigen::MatrixXd& draws,
                                       const std::vector<Eigen::Index>& rows,
                                       const std::vector<Eigen::Index>& tests,
                                       const Eigen::VectorXd& observed) {
  const auto counted = std::find(tests.begin(), tests.end(), count_test_);
  if (count_test_ < 0 || counted == tests.end()) {
    return density_log_likelihood(draws(rows, tests), observed(tests));
  }
  std::vector<Eigen::Index> others(tests.begin(), counted);
  others.insert(others.end(), counted + 1, tests.end());
  const double rest =
      others.empty() ? 0.0 : density_log_likelihood(draws(rows, others), observed(others));
  return rest + count_log_likelihood(j, draws, rows, observed[count_test_]);
}

double Diagnoser::count_log_likelihood(std::size_t j, const Eigen::MatrixXd& draws,
                                       const std::vector<Eigen::Index>& rows, double observed) {
  const auto& counts = sampler_.last_feature_counts()[j];
  const Eigen::Index t = count_test_;
  const double eps = config_.test_noise[t];
  const double c = count_scale_;
  // Each draw's distribution of r1 (in units of eps_r): its own value, or s1 + lost - L over
  // the Poisson-binomial L of its blur losses; and each draw's mean.
  count_values_.clear();
  count_masses_.clear();
  count_means_.clear();
  for (const Eigen::Index i : rows) {
    const auto& count = counts[static_cast<std::size_t>(i)];
    const double own = draws(i, t);
    double mean = own;
    if (!count.loss_probability.empty()) {
      const double full = feature_count(own) + count.lost;
      const auto& q = count.loss_probability;
      poisson_binomial(q, loss_pmf_);
      double weighted = 0.0;
      double mass = 0.0;
      for (std::size_t m = 0; m < loss_pmf_.size() && static_cast<double>(m) <= full; ++m) {
        if (!(loss_pmf_[m] > 0.0)) continue;
        const double value = (1.0 - std::tanh((full - static_cast<double>(m)) / c)) / eps;
        count_values_.push_back(value);
        count_masses_.push_back(loss_pmf_[m]);
        weighted += loss_pmf_[m] * value;
        mass += loss_pmf_[m];
      }
      mean = weighted / mass;
    } else {
      count_values_.push_back(own);
      count_masses_.push_back(1.0);
    }
    count_means_.push_back(mean);
  }
  // The draws' own spread (of their means) is what 30 draws sample of the hypothesis' causes;
  // it is smoothed by Scott's factor, as a kernel density of the means would be, and the test's
  // noise is added.
  const double n = static_cast<double>(rows.size());
  double spread = 0.0;
  if (rows.size() >= 2) {
    double centre = 0.0;
    for (const double m : count_means_) centre += m;
    centre /= n;
    for (const double m : count_means_) spread += (m - centre) * (m - centre);
    spread /= n - 1.0;
  }
  const double h = scott_factor(static_cast<int>(rows.size()), 1);
  const double variance = 1.0 + h * h * spread;
  const double log_norm = -0.5 * std::log(2.0 * M_PI * variance);
  double log_mix = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < count_values_.size(); ++k) {
    const double z = observed - count_values_[k];
    log_mix = log_add_exp(log_mix, std::log(count_masses_[k]) + log_norm - 0.5 * z * z / variance);
  }
  log_mix -= std::log(n);
  const Eigen::MatrixXd column = draws(rows, std::vector<Eigen::Index>{t});
  const Eigen::VectorXd point = Eigen::VectorXd::Constant(1, observed);
  const double smooth = density_log_likelihood(column, point);
  return log_add_exp(std::log(n) + log_mix, smooth) - std::log(n + 1.0);
}

Eigen::VectorXd Diagnoser::fault_information(std::mt19937_64& rng) {
  return config_.density == DensityModel::Gaussian
             ? information_metrics(models_, ed_.mixture, config_.kl_draws, rng).ei
             : information_metrics(samples_, ed_, kde_config_, rng).ei;
}

void Diagnoser::fit_effect_distribution(const State& belief,
                                        const Eigen::Matrix<double, 12, 12>& covariance,
                                        const Eigen::Vector3d& sun,
                                        const std::mt19937_64& common,
                                        const PipelineHistory& history) {
  const Eigen::Matrix<double, Eigen::Dynamic, 3>& torques = config_.admissible_torques;
  const Eigen::Index controls = torques.rows();
  if (controls == 0) {
    if (config_.density == DensityModel::Gaussian) {
      ed_.model = DensityModel::Gaussian;
      ed_.mixture = mixture_of({models_.front()});
    } else {
      ed_ = cffdi::effect_distribution({samples_.samples.front()}, kde_config_);
    }
    return;
  }
  candidates_.resize(static_cast<std::size_t>(controls));
  for (Eigen::Index k = 0; k < controls; ++k) {
    std::mt19937_64 restart = common;
    const Eigen::Vector3d u = torques.row(k).transpose();
    Eigen::MatrixXd& draws = candidates_[static_cast<std::size_t>(k)];
    draws = sampler_.sample(belief, covariance, u, FaultKind::None, sun, restart, history);
    scale(draws);
  }
  if (config_.density == DensityModel::Gaussian) {
    candidate_models_.clear();
    for (const auto& draws : candidates_) candidate_models_.push_back(diagonal_gaussian(draws));
    ed_.model = DensityModel::Gaussian;
    ed_.mixture = mixture_of(candidate_models_);
  } else {
    // Kernels h_KN² Σ + I for the K N pooled draws, so they carry the unit noise as the
    // hypotheses' kernels do.
    InformationConfig pooled = kde_config_;
    const double h = scott_factor(static_cast<int>(controls) * sampler_.config().samples,
                                  sampler_.registry().size());
    pooled.regularization = 1.0 / (h * h);
    ed_ = cffdi::effect_distribution(candidates_, pooled);
  }
}

}  // namespace cffdi
