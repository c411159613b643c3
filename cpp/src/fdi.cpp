#include "cffdi/fdi.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cffdi/error.h"

namespace cffdi {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// log Σ exp(v) without overflow; -inf for an all -inf vector.
double log_sum_exp(const Eigen::VectorXd& v) {
  const double m = v.maxCoeff();
  if (m == -kInf) return -kInf;
  return m + std::log((v.array() - m).exp().sum());
}

int argmax_one_based(const Eigen::VectorXd& v) {
  Eigen::Index j = 0;
  v.maxCoeff(&j);
  return static_cast<int>(j) + 1;
}

}  // namespace

void PassiveFdiConfig::validate() const {
  CFFDI_CHECK(std::isfinite(log_tau),
              "log_tau must be finite (the threshold tau must lie in (0, inf)), got " << log_tau);
  CFFDI_CHECK(std::isfinite(log_weight_floor) && log_weight_floor < 0.0,
              "log_weight_floor must be finite and < 0 (weight_floor in (0, 1)), got "
                  << log_weight_floor);
  CFFDI_CHECK(clear_after >= 0, "clear_after must be >= 0, got " << clear_after);
}

void ThresholdBaselineConfig::validate() const {
  CFFDI_CHECK(std::isfinite(r1) && std::isfinite(r2) && std::isfinite(r6),
              "threshold baseline thresholds r6, r2, r1 must be finite");
}

PassiveFdi::PassiveFdi(int fault_count, const PassiveFdiConfig& config) : config_(config) {
  CFFDI_CHECK(fault_count >= 1, "fault_count must be >= 1, got " << fault_count);
  config_.validate();
  CFFDI_CHECK(config_.log_weight_floor < -std::log(static_cast<double>(fault_count)),
              "log_weight_floor must be finite and below log(1 / fault_count) = "
                  << -std::log(static_cast<double>(fault_count)) << ", got "
                  << config_.log_weight_floor);
  log_weights_.resize(fault_count);
  cumulative_.resize(fault_count);
  reset();
}

void PassiveFdi::reset() {
  reset_weights();
  cumulative_.setZero();
  declared_ = false;
  quiet_steps_ = 0;
  steps_ = 0;
}

void PassiveFdi::reset_weights() {
  log_weights_.setConstant(-std::log(static_cast<double>(log_weights_.size())));
}

void PassiveFdi::floor_and_normalise() {
  log_weights_ = log_weights_.cwiseMax(config_.log_weight_floor);
  log_weights_.array() -= log_sum_exp(log_weights_);
}

void PassiveFdi::set_weights(const Eigen::VectorXd& weights) {
  CFFDI_CHECK(weights.size() == log_weights_.size(),
              "weights must have " << log_weights_.size() << " entries (one per fault), got "
                                   << weights.size());
  CFFDI_CHECK(weights.allFinite() && (weights.array() > 0.0).all(),
              "weights must be finite and > 0");
  log_weights_ = weights.array().log().matrix();
  log_weights_.array() -= log_sum_exp(log_weights_);
  floor_and_normalise();
}

Eigen::VectorXd PassiveFdi::weights() const { return log_weights_.array().exp().matrix(); }

int PassiveFdi::most_likely() const { return argmax_one_based(log_weights_); }

PassiveFdiResult PassiveFdi::step(const Eigen::VectorXd& log_likelihoods) {
  const Eigen::Index m = log_weights_.size();
  CFFDI_CHECK(log_likelihoods.size() == m + 1,
              "log_likelihoods must have " << m + 1 << " entries (delta_0 and " << m
                                           << " faults), got " << log_likelihoods.size());
  for (Eigen::Index j = 0; j <= m; ++j) {
    const double l = log_likelihoods[j];
    CFFDI_CHECK(!std::isnan(l) && l != kInf,
                "log_likelihoods[" << j << "] must be a number < +inf (-inf is allowed), got "
                                   << l);
  }
  const double l0 = log_likelihoods[0];
  const Eigen::VectorXd faults = log_likelihoods.tail(m);

  PassiveFdiResult out;
  out.log_likelihood_ratios.resize(m);
  for (Eigen::Index j = 0; j < m; ++j) {
    // -inf - (-inf) would be NaN: a hypothesis that cannot explain r' gets no credit.
    out.log_likelihood_ratios[j] = faults[j] == -kInf ? -kInf : faults[j] - l0;
  }
  Eigen::Index best = 0;
  out.max_log_likelihood_ratio = out.log_likelihood_ratios.maxCoeff(&best);
  out.best = static_cast<int>(best) + 1;
  if (config_.cumulative) {
    for (Eigen::Index j = 0; j < m; ++j) {
      const double lambda = out.log_likelihood_ratios[j];
      // A hypothesis that cannot explain this frame starts again from 0, even after a frame
      // that only it explained (S = +inf, where S + λ would be NaN).
      cumulative_[j] = lambda == -kInf ? 0.0 : std::max(0.0, cumulative_[j] + lambda);
    }
    out.detection_statistic = cumulative_.maxCoeff();
  } else {
    out.detection_statistic = out.max_log_likelihood_ratio;
  }
  out.detected = out.detection_statistic > config_.log_tau;

  // eq. (weight) in log space; the evidence is the normaliser, so all -inf carries none.
  const Eigen::VectorXd joint = log_weights_ + faults;
  const double evidence = log_sum_exp(joint);
  if (evidence > -kInf) {
    log_weights_ = joint.array() - evidence;
    floor_and_normalise();
  }

  if (out.detected) {
    declared_ = true;
    quiet_steps_ = 0;
  } else if (declared_ && config_.clear_after > 0 && ++quiet_steps_ >= config_.clear_after) {
    declared_ = false;
    quiet_steps_ = 0;
  }
  ++steps_;
  out.declared = declared_;
  out.weights = weights();
  out.isolated = declared_ ? most_likely() : 0;
  return out;
}

FaultKind threshold_baseline(const Eigen::VectorXd& r, const ThresholdBaselineConfig& config) {
  CFFDI_CHECK(r.size() == 6, "r must hold the 6 tests r1..r6, got " << r.size() << " entries");
  CFFDI_CHECK(r.allFinite(), "r contains NaN or infinity");
  config.validate();
  if (r[5] > config.r6) return FaultKind::DynamicScene;
  if (r[1] > config.r2) return FaultKind::SensorDamage;
  if (r[0] > config.r1) return FaultKind::VisuallyDeprived;
  return FaultKind::None;
}

}  // namespace cffdi
