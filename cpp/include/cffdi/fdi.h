// Passive fault detection and isolation (the paper's Sec. "Passive Fault Detection and
// Isolation" with the Bayes weight update of eq. (weight)), and the threshold baseline FB of its
// "FDI Performance Analysis".
//
// Passive FDI. At every FDI step the caller evaluates the log-likelihoods
// ℓ_j = log p(r' | do(u), do(δ_j)) of the observed tests r' under δ0 (index 0) and the fault
// hypotheses δ1..δM (indices 1..M), e.g. by a density fitted to the counterfactual samples.
//   detection  the log likelihood ratios λ_j = ℓ_j - ℓ_0 (j = 1..M), and j* = argmax_j λ_j.
//              λ_j = -inf whenever ℓ_j = -inf (δ_j cannot explain r', whatever δ0 does), and
//              λ_j = +inf when only ℓ_0 = -inf. The paper's test fires when one step's
//              max_j λ_j > log τ. Cumulative (the default), it is Page's CUSUM on each λ_j:
//              S_j <- max(0, S_j + λ_j), firing when max_j S_j > log τ. The frames since the
//              fault's likeliest onset then add their evidence, so that a fault which favours
//              δ_j by a few nats in every frame is declared within a few frames, while a
//              healthy flight, whose steps lie well below 0 between its rare positive ones,
//              keeps S_j at 0 and fires when a single step would.
//   isolation  weights w_1..w_M over the faults, kept as log weights:
//              log w_j <- log w_j + ℓ_j - logsumexp_i(log w_i + ℓ_i)   (eq. (weight)),
//              then floored at log_weight_floor and renormalised, so that no weight reaches zero
//              and a belief can recover when the evidence flips. A step where every ℓ_j = -inf
//              (j >= 1) carries no information among the faults and leaves the weights as they
//              were. The isolated fault is argmax_j w_j (1..M).
// The weights update at every step, before and after detection: the update is Bayes' rule
// whether or not a fault has been declared, and keeping it running means that the belief is
// already formed when the test fires (the paper's detection "triggers" the isolation; here it
// triggers the report of it). A fault is declared at the first step whose test fires; the
// declaration latches (the paper monitors the test at every step but never says a declaration
// ends) unless clear_after > 0, in which case clear_after consecutive steps below τ clear it.
// `isolated` is 0 (healthy) while no fault is declared.
//
// Threshold baseline FB (the paper's rule, strict inequalities as written there):
//   δ1 if r6 > 0.3; else δ2 if r2 > 0.5; else δ3 if r1 > 0.02; else δ0.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "cffdi/faults.h"

namespace cffdi {

struct PassiveFdiConfig {
  // log τ, τ the likelihood-ratio threshold. τ = 100: a single step must favour a fault a
  // hundredfold over the healthy model ("decisive" evidence on Jeffreys' scale); the KDEs of
  // 30 samples in 6 dimensions are too rough for ratios near 1 to mean anything.
  double log_tau = std::log(100.0);
  // The floor of every weight, in log space (must satisfy M · floor < 1).
  double log_weight_floor = std::log(1e-6);
  // Consecutive steps below τ that clear a declared fault; 0 latches the declaration.
  int clear_after = 0;
  // The test on the cumulative sums S_j (CUSUM) rather than on one step's λ_j.
  bool cumulative = true;

  // Throws InvalidArgument for a non-finite log τ or floor, a floor >= 0 (a weight of 1 or more)
  // or clear_after < 0. M · floor < 1 depends on M and is PassiveFdi's check.
  void validate() const;
};

struct PassiveFdiResult {
  bool detected = false;      // this step's test: max_j λ_j > log τ
  bool declared = false;      // a fault is declared (latched, see clear_after)
  int best = 0;               // j* = argmax_j λ_j, in 1..M
  double max_log_likelihood_ratio = 0.0;
  Eigen::VectorXd log_likelihood_ratios;  // λ_1..λ_M (size M)
  // What the test compared with log τ: max_j S_j, or this step's max_j λ_j when not cumulative.
  double detection_statistic = 0.0;
  Eigen::VectorXd weights;                // w_1..w_M after this step's update, summing to 1
  int isolated = 0;                       // argmax_j w_j (1..M) when declared, else 0
};

class PassiveFdi {
 public:
  // Throws InvalidArgument for fault_count < 1, a non-finite log_tau (τ must lie in (0, ∞)), a
  // non-finite or infeasible floor (M · floor >= 1) or clear_after < 0.
  explicit PassiveFdi(int fault_count = 3, const PassiveFdiConfig& config = {});

  // One FDI step. log_likelihoods has M + 1 entries (index 0 = δ0); -inf is allowed, NaN and
  // +inf throw InvalidArgument, as does a wrong size.
  PassiveFdiResult step(const Eigen::VectorXd& log_likelihoods);

  // Back to uniform weights, the sums S_j at 0, nothing declared.
  void reset();
  // Back to uniform weights alone: the sums S_j, the declaration and the step count stay.
  void reset_weights();
  // Replaces the weights (size M, each > 0 and finite; normalised and floored here).
  void set_weights(const Eigen::VectorXd& weights);

  int fault_count() const { return static_cast<int>(log_weights_.size()); }
  const PassiveFdiConfig& config() const { return config_; }
  const Eigen::VectorXd& log_weights() const { return log_weights_; }
  // S_1..S_M after the last step (zeros when not cumulative).
  const Eigen::VectorXd& cumulative_log_likelihood_ratios() const { return cumulative_; }
  Eigen::VectorXd weights() const;
  bool declared() const { return declared_; }
  int steps() const { return steps_; }
  // argmax_j w_j in 1..M, regardless of the declaration.
  int most_likely() const;

 private:
  void floor_and_normalise();

  PassiveFdiConfig config_;
  Eigen::VectorXd log_weights_;
  Eigen::VectorXd cumulative_;
  bool declared_ = false;
  int quiet_steps_ = 0;
  int steps_ = 0;
};

struct ThresholdBaselineConfig {
  double r6 = 0.3;   // δ1 above
  double r2 = 0.5;   // δ2 above
  double r1 = 0.02;  // δ3 above

  // Throws InvalidArgument for a non-finite threshold.
  void validate() const;
};

// FB on r = [r1..r6] (size 6, finite; throws InvalidArgument otherwise).
FaultKind threshold_baseline(const Eigen::VectorXd& r, const ThresholdBaselineConfig& config = {});

}  // namespace cffdi
