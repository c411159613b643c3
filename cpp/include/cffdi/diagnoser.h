// The FDI step of passive fault detection and isolation (PF), as flight software runs it: the
// paper's "Passive Fault Detection and Isolation", its Bayes weight update (eq. (weight)), the
// effect distribution of eq. (ED) with Remark 1, and the weighted EI of eq. (EI_weighted) of
// the applied control.
//
// One step, from the EKF belief N(x̂_{k-1}, P) at frame k-1, the torque u applied since (body
// frame, N m) and the tests r' the pipeline observed at frame k:
//   prediction  N draws of r per hypothesis δ_0..δ_M from the counterfactual sampler's
//               sample_all (counterfactual.h), with common belief draws;
//   densities   fitted in units of each test's noise eps_r (a draw r becomes r / eps_r), where
//               the tests' own noise is the identity:
//                 Gaussian  diagonal, mean and var(ddof = 1) + 1 per test (0 + 1 for N = 1);
//                           the tests' correlations are left out on purpose: 30 draws in six
//                           dimensions estimate them poorly, and a wrongly narrow direction
//                           makes the likelihood overconfident. The likelihood is this
//                           Gaussian's posterior predictive: per test a Student t with N - 1
//                           degrees of freedom and scale² (1 + 1/N) var + 1, because the mean
//                           and variance are estimates from N draws (the plug-in Gaussian scores
//                           an observation beyond the draws' extremes as if their tails were
//                           known, and one frame then moves the weights by tens of nats); the EI
//                           keeps the Gaussian, whose KLs are closed-form;
//                 Kde       kernels h² Σ + I, h Scott's factor for the draws and tests it is
//                           fitted to (the regularization 1/h² that fit_kde adds to Σ before
//                           scaling by h², density.h);
//   the outcome every test r_d lies in [0, 1] and has its ends as atoms: r1 = 1 and r4 = r5 = 0
//               when no feature is associated, r2 = 0 without a stationary detection, r3 or r6
//               = 1 once tanh saturates. A density over draws that sit on an atom scores the
//               observation on it by the noise floor, 1e-3 wide, and a hypothesis whose draws
//               all sit there gains ~6 nats per such test over one whose draws only mostly do:
//               a lost track (every feature gone, no pose) then went to whichever hypothesis
//               lost its features most uniformly, not most often. So the frame's outcome, each
//               test at 0, at 1 or inside, with the verdict the EKF's gate gave the frame's
//               pose (accepted, rejected, skipped) when given and weigh_update_status is on,
//               weighs by its count when n_j >= 1 draws of δ_j share it: log((n_j + 1) / (N +
//               2)) (Laplace's rule), and the density covers the tests inside only, fitted to
//               those n_j draws (to all N when only one does):
//               ℓ_j = log P(outcome | δ_j) + log p(r'_inside / eps_r | outcome, δ_j).
//               When no draw shares it, the density of every test over all draws scores it, and
//               the verdict adds log((v_j + 1) / (N + 3)), v_j the draws with that verdict: an
//               outcome the model never reaches (r2 = 0 under δ2, whose draws all see stuck
//               pixels) keeps the density's verdict on how far the draws are from it, which a
//               count of 30 caps at log 32 = 3.5 nats. A frame without an associated feature
//               (the feature-count test at r1 = 1) has the sharpness and optical-flow tests at 0
//               by their definitions (reliability.h): there the count says how likely the empty
//               frame is, and those two tests at 0 are left out, instead of scoring the same
//               event again by how far the draws' blur and flow lie from 0 (tens of nats that
//               hung on whether one draw of 30 lost every feature, in a lost track);
//   the count   with the Gaussian density, the feature-count test of the registry
//               ("feature_count", r1 = 1 - tanh(s1 / c1)) is weighed by the draws' counts with
//               their blur losses left random (counterfactual.h, last_feature_counts): over the
//               draws D that score the tests inside, p(r1) = (|D| m + t) / (|D| + 1), m the
//               mean over D of each draw's count distribution (its Poisson-binomial blur losses,
//               or its own count) convolved with N(0, 1 + h² s²), s² the variance of the draws'
//               mean r1 and h Scott's factor for |D| draws in one dimension (a kernel density of
//               what the draws' causes spread, a window or a severity, with the blur's chance
//               exact within each draw), t the Student t above fitted to D, the defensive part
//               of a Dirichlet-process predictive whose base is the smooth fit (one pseudo-draw
//               against |D|). The t alone scored a count by the spread of 30 throws of each
//               draw's losses: a healthy frame that loses three features to a 1 % chance each
//               (the pitted body, P = 0.4 %) lay beyond every δ0 draw, and δ3 took it by up to
//               12 nats, as a false alarm (count_likelihood; docs/counterfactual.md);
//   coincidences when the registry holds a stationary-pixels test with a tolerance, the frame is
//               also weighed as one with a chance coincidence more than each draw threw
//               (counterfactual.h, last_coincidence_chances): with λ_j the mean over δ_j's draws
//               of their expected coincidences, ℓ_j <- logaddexp(-λ_j + ℓ_j, log(1 - e^-λ_j) +
//               ℓ'_j), ℓ'_j the same weighing of the draws with s2 one higher (r2 = tanh((s2 + 1)
//               / c2)). A healthy frame whose detector put one feature within 0.001 px of its
//               place a frame before (about 6e-6 a feature at 0.2 px) lay beyond every δ0 draw,
//               at r2 = 0, and δ2 took it as a false alarm (docs/counterfactual.md); with it, δ0
//               pays log λ_0, about 8 nats. The draws' mean odds stand in for each draw's own
//               (under one hypothesis they share the belief's motion);
//   the severity (severity_posterior) a fault's severity does not change from frame to frame,
//               while each step's draws take theirs from the prior afresh: a truth at the
//               prior's severe edge (a window that leaves 4 of 31 features) was explained by 1
//               draw in 30 at every frame, and δ1, whose draws reach it as rarely, took the
//               pitted body's Case 3 on 3 of 20 flights (with the prior [0.9, 1]: none). So while
//               the evidence since the likeliest onset favours δ_j (Page's sum S_j > 0, or this
//               step's ratio without `cumulative`), δ_j keeps a posterior over its severity, as
//               masses of N equal bins of the prior, multiplied each step by the likelihood of
//               each bin: the draws' weights at the observation smoothed over their severities by
//               a Gaussian kernel of Silverman's bandwidth 1.06 σ_s N^(-1/5) (σ_s their spread).
//               A draw that shares the frame's outcome weighs its kernel of the tests inside, a
//               diagonal Gaussian of variance h² σ²_t + 1 (σ²_t the outcome's draws' variance, h
//               Scott's factor: the Kde's kernels) against their mean, and every draw Laplace's
//               pseudo-count 1 / N (the outcome's count (n + 1) / (N + 2) spread over the draws);
//               an outcome no draw shares weighs each draw by its own chance of the observed
//               feature count (its blur losses' Poisson-binomial, or its own count) times its
//               kernel of the other tests inside over all draws, against their mean, with the
//               count test in the registry, and leaves the posterior as it is otherwise. Its
//               atoms say how far the draws are from the outcome, not which is likelier (a sensor
//               damage's first frame, which shows no stuck pixel yet, sent δ2's posterior to the
//               mild end), while a lost track that no draw of δ1 reproduces left δ1's severity
//               where the track was lost. The next step's draws take their severities
//               stratified from the posterior mixed with the prior as one pseudo-draw in N (one
//               uniform per draw from the caller's generator, before sample_all); the fault's
//               other parameters (the window's shape, the spin's rate within its severity, the
//               stuck pixels) stay fresh. When S_j returns to 0 the onset is behind the
//               evidence, and the prior returns. Carrying the draws' whole scenarios instead,
//               resampled by single draws' weights, collapsed onto one scenario within two frames
//               (docs/counterfactual.md);
//   outliers    every density is mixed with a uniform component over [0, 1]^D in units of r,
//               ℓ_j <- logaddexp(log(1 - ε) + ℓ_j, log ε + Σ_d log eps_r,d), ε = outlier_weight,
//               so that a frame no hypothesis explains (the one after a filter restart, whose
//               belief is too wide for any model) carries little evidence between them;
//   detection and isolation: PassiveFdi (fdi.h) on ℓ_0..ℓ_M. While no fault is declared its
//               weights go back to uniform after the step (the cumulative test's sums carry
//               on): the paper's declaration triggers the isolation by weight updates, so the
//               weights start from uniform at the first declared step instead of carrying the
//               fault-free evidence gathered before it;
//   EI          ED(r) = E_{u ~ U} p(r | do(u), do(δ_0)) over the admissible torques U
//               (admissible_torques, K rows), Remark 1: the equal-weight mixture of the δ_0
//               Gaussians at each admissible torque (Gaussian), or one KDE of their pooled
//               draws with kernels h_KN² Σ + I (Kde, h_KN Scott's factor for K N draws, so the
//               kernels carry the unit noise as the hypotheses' do). Every candidate torque is
//               sampled from a copy of the caller's generator taken before sample_all, so every
//               candidate sees the same belief draws as the hypotheses (common random numbers)
//               and the caller's generator advances as without candidates. With no admissible
//               torques the ED is δ_0 at the applied torque. The ED is fitted once per step;
//               EI_w(u) = Σ_i w_i (D_detect^i + D_isolate^i) of the applied torque is measured
//               against it with this step's weights (information.h's information_metrics).
// Scoring a control without a step (score_control): the EI a step at that belief and torque
// would report, with the current weights (or given ones): the same draws, the ED fitted at that
// belief as the step fits it (δ_0 at the scored torque, or the admissible mixture), the same
// information metrics. The MCTS planner (planner.h) scores every tree edge so. An ED fitted
// once at another belief is no baseline for it: at a belief a few frames ahead every
// hypothesis' draws, δ_0's included, have moved from that ED by the motion the control made, so
// D_detect rewarded the largest slews (a fault-free state: +7 % EI for the wheels' full torque
// held five frames against the plan's root ED, within ±0.5 % against its own; docs/active.md).
// Random draws, in order: one uniform per draw of each fault with a severity posterior, then
// sample_all, then the detection KLs' draws against a Gaussian ED of more than one component
// (information_metrics); the candidates' draws come from copies.
//
// Cost. One sample_all over the M + 1 hypotheses, K further δ_0 calls of the sampler (each
// redraws and propagates the belief and casts the mesh once), M + 1 small fits (a D-vector
// and a D x D factor each) and the KLs: closed-form between Gaussians, kl_draws Monte Carlo
// draws against a multi-component Gaussian ED, N² kernel evaluations per KDE pair. The sampler
// dominates; benchmarks/bench_diagnoser.py measures a step. Buffers are owned and sized in the
// constructor; the sampler's draw matrices and the fitted models' small matrices are what a step
// allocates. Not const and not thread-safe: one Diagnoser per thread.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <random>
#include <vector>

#include "cffdi/counterfactual.h"
#include "cffdi/density.h"
#include "cffdi/ekf.h"
#include "cffdi/faults.h"
#include "cffdi/fdi.h"
#include "cffdi/geometry.h"
#include "cffdi/information.h"

namespace cffdi {

// The noise of the paper's six tests r1..r6 that the counterfactual model leaves out, one
// standard deviation each, as `cffdi calibrate` measures it on fault-free flights of the
// geometric mode (scenarios/fault_free.toml, seeds 0-19: the root mean square of the
// observations' misfit beyond the δ0 draws' own spread): 0, 0, 7.5e-5, 1.7e-4, 6.1e-3 and
// 2.1e-3. Floored at 1e-3, so that a density stays proper where the draws and the observation
// agree exactly (r2 = 0 without stuck pixels; r1 to within a feature or two). The image mode has
// its own (scenarios/*_image.toml).
inline Eigen::VectorXd default_test_noise() {
  return (Eigen::VectorXd(6) << 0.001, 0.001, 0.001, 0.001, 0.006, 0.002).finished();
}

struct DiagnoserConfig {
  // Likelihood-ratio threshold: a fault is declared when the likelihood ratio of δ_j over δ0
  // exceeds tau, accumulated over the frames since its likeliest onset (`cumulative`) or of one
  // frame, max_j p(r' | δ_j) / p(r' | δ_0) > tau, as in the paper.
  // 1e5 (11.5 nats), not the 100 of one "decisive" step: a flight tests about a hundred steps,
  // and a healthy frame that loses a few more features than usual (a blur or occlusion dip that
  // the fit to 30 draws under-weights) scored up to 6 nats in fault-free flights, while every
  // fault case scored more than 15 nats within 0.4 s of its onset (PF on the calibration
  // flights: fault-free on the default, contact-binary and pitted bodies, seeds 0-29 / 0-19, and
  // the default body's severe and mild cases, seeds 0-29; docs/counterfactual.md).
  double tau = 1e5;
  // PassiveFdiConfig::cumulative (fdi.h): Page's CUSUM on each log ratio. On the calibration
  // flights above a healthy flight's cumulative ratio never exceeded its largest single step,
  // while a fault that favours its hypothesis by a few nats a frame (Case 3 at severity 0.8 on
  // Itokawa, 2 to 6 nats) passed 1e5 within a few frames instead of never.
  bool cumulative = true;
  // Smallest hypothesis weight, so a belief can recover (M · weight_floor < 1). The floor caps
  // what the weights remember at log(1 / weight_floor) nats against a hypothesis; with the
  // measured test noise one frame's evidence is tens of nats, so 1e-6 (13.8 nats) let one
  // ambiguous frame undo seconds of consistent evidence, while 1e-12 (27.6 nats) still gives
  // way within a frame or two to a hypothesis that explains the frames better. Chosen on the
  // default body's severe and mild cases, seeds 0-29 (docs/counterfactual.md).
  double weight_floor = 1e-12;
  // ε, the weight of the uniform outlier component of every density.
  double outlier_weight = 1e-9;
  // eps_r, one per test (the registry's size).
  Eigen::VectorXd test_noise = default_test_noise();
  DensityModel density = DensityModel::Gaussian;
  // Monte Carlo draws of a KL without a closed form.
  int kl_draws = 200;
  // Whether the EKF's verdict on the frame's pose weighs as evidence.
  bool weigh_update_status = true;
  // Whether the feature-count test is weighed by the draws' counts with their blur losses left
  // random (see "the count" above; the Gaussian density only, and only with a registry that
  // holds the feature-count test); false scores it by the Student t like every other test.
  bool count_likelihood = true;
  // Whether each fault hypothesis learns its fault's severity from the frames since its likeliest
  // onset (see "the severity" above); false: every step's draws take the prior's.
  bool severity_posterior = true;
  // The admissible torques U of the ED (K x 3, body frame, N m); empty: the applied torque.
  Eigen::Matrix<double, Eigen::Dynamic, 3> admissible_torques;

  // Throws InvalidArgument naming the field that is out of range: tau not finite or <= 1,
  // weight_floor or outlier_weight outside (0, 1), test_noise empty or not finite and > 0, an
  // unknown density, kl_draws < 1, a torque that is not finite.
  void validate() const;
};

// What one FDI step concluded.
struct DiagnosisStep {
  bool declared = false;  // a fault is declared (latched)
  int isolated = 0;       // 0: none; else the index j in 1..M of the isolated hypothesis
  Eigen::VectorXd weights;          // w_1..w_M after this step's update
  Eigen::VectorXd log_likelihoods;  // ℓ_0..ℓ_M as weighed (verdict and outliers included)
  double max_log_likelihood_ratio = 0.0;  // max_j ℓ_j - ℓ_0
  double ei = 0.0;                        // EI_w of the applied torque
  Eigen::VectorXd fault_ei;  // EI(u | δ_j) of the applied torque, j = 1..M (before weighting)
};

// The EI of one control, scored without updating the weights.
struct ControlScore {
  Eigen::VectorXd fault_ei;  // EI(u | δ_j), j = 1..M
  double ei = 0.0;           // EI_w = Σ_j w_j EI(u | δ_j) with the weights it was scored with
};

class Diagnoser {
 public:
  // `hypotheses` are δ_0..δ_M: FaultKind::None first, then at least one fault, no duplicates.
  // Throws InvalidArgument for such a list, an invalid config, a test_noise whose size is not
  // the sampler's number of tests, M · weight_floor >= 1, or a Kde density with fewer than 2
  // draws per hypothesis.
  Diagnoser(CounterfactualSampler sampler, std::vector<FaultKind> hypotheses,
            const DiagnoserConfig& config = {});

  // One FDI step: the belief at k-1 (estimate and covariance over the tangent space), the torque
  // applied since, the observed tests r' at k (the registry's size, finite), the sun direction,
  // the caller's generator, the pipeline's history up to k-1 (counterfactual.h), and its EKF's
  // verdict on the pose at k (nullopt leaves it out of the evidence). The sampler's checks
  // apply to the belief, torque, sun and history.
  DiagnosisStep step(const State& belief, const Eigen::Matrix<double, 12, 12>& covariance,
                     const Eigen::Vector3d& torque, const Eigen::VectorXd& observed,
                     const Eigen::Vector3d& sun, std::mt19937_64& rng,
                     const PipelineHistory& history = {},
                     std::optional<UpdateStatus> observed_update = std::nullopt);

  // EI(u | δ_j) and EI_w of holding `torque` over the frame from the belief (x̂, P), against the
  // ED of that belief as step() fits it, without touching the weights or the detection.
  // `weights` (M values, >= 0, summing to 1) replace the current weights passive().weights() in
  // EI_w. Draws, in order: sample_all, then the KL draws, as the step's; the ED's candidates
  // draw from copies of `rng` taken before sample_all. Throws InvalidArgument for bad weights;
  // the sampler's checks apply to the belief, torque, sun and history.
  ControlScore score_control(const State& belief, const Eigen::Matrix<double, 12, 12>& covariance,
                             const Eigen::Vector3d& torque, const Eigen::Vector3d& sun,
                             std::mt19937_64& rng, const PipelineHistory& history = {},
                             const std::optional<Eigen::VectorXd>& weights = std::nullopt);

  // Uniform weights, nothing declared, every fault's severity from the prior (a new episode).
  void reset() {
    passive_.reset();
    for (auto& p : posterior_) p.resize(0);
  }

  const DiagnoserConfig& config() const { return config_; }
  const std::vector<FaultKind>& hypotheses() const { return hypotheses_; }
  int fault_count() const { return static_cast<int>(hypotheses_.size()) - 1; }
  // Its last_update_statuses are the last sampler call's: the last candidate's when there are
  // admissible torques.
  const CounterfactualSampler& sampler() const { return sampler_; }
  const PassiveFdi& passive() const { return passive_; }
  // Each hypothesis' posterior over its fault's severity, as masses of N equal bins of the
  // severity prior, which the next step's draws take their severities from; empty: the prior
  // (always for δ0). See "the severity" above.
  const std::vector<Eigen::VectorXd>& severity_posterior() const { return posterior_; }
  // The last fitted ED (by a step or score_control), in units of eps_r; empty before.
  const EffectDistribution& effect_distribution() const { return ed_; }

 private:
  // sample_all at (belief, torque) into samples_, in units of eps_r, and the Gaussian fits.
  void sample_hypotheses(const State& belief, const Eigen::Matrix<double, 12, 12>& covariance,
                         const Eigen::Vector3d& torque, const Eigen::Vector3d& sun,
                         std::mt19937_64& rng, const PipelineHistory& history);
  // ℓ_j of the observation (in units of eps_r) and the verdict, when weighed, under samples_.
  void weigh(const Eigen::VectorXd& observed, std::optional<int> verdict);
  // Where a test's value (in units of eps_r) lies in [0, 1 / eps_r]: at an end or inside.
  enum class End { Lower, Inside, Upper };
  End end_of(double scaled, Eigen::Index test) const;
  // log p(point) under the density model fitted to `draws` (both in units of eps_r).
  double density_log_likelihood(const Eigen::MatrixXd& draws, const Eigen::VectorXd& point) const;
  // log p of the observed tests `tests` (in units of eps_r) under hypothesis j's draws `rows`:
  // the density model's, with the feature count by the count likelihood when it applies.
  double tests_log_likelihood(std::size_t j, const Eigen::MatrixXd& draws,
                              const std::vector<Eigen::Index>& rows,
                              const std::vector<Eigen::Index>& tests,
                              const Eigen::VectorXd& observed);
  // log p(r1) of "the count" above, the observation and the draws in units of eps_r.
  double count_log_likelihood(std::size_t j, const Eigen::MatrixXd& draws,
                              const std::vector<Eigen::Index>& rows, double observed);
  // The frame's outcome: where each test lies, the tests inside, and the verdict when weighed.
  struct Outcome {
    std::vector<End> seen;
    std::vector<Eigen::Index> inside;
    std::optional<int> verdict;
  };
  // ℓ_j of the observation under `draws` of hypothesis j (samples_ or their shift by one
  // coincidence): its outcome by its count, then the tests inside. `fitted` holds the Gaussian
  // fits of samples_, or is null for other draws.
  double outcome_log_likelihood(std::size_t j, const Eigen::MatrixXd& draws,
                                const std::vector<GaussianModel>* fitted,
                                const Eigen::VectorXd& observed, const Outcome& outcome);
  // The ED of eq. (ED) at the belief into ed_: δ_0 of samples_ without admissible torques, else
  // the δ_0 draws at each admissible torque, each from a copy of `common` (so every torque sees
  // the belief draws of samples_, and no caller's generator advances).
  void fit_effect_distribution(const State& belief,
                               const Eigen::Matrix<double, 12, 12>& covariance,
                               const Eigen::Vector3d& sun, const std::mt19937_64& common,
                               const PipelineHistory& history);
  // Each draw's weight under hypothesis j at the observation (see "the severity") into
  // draw_weights_[j], from the outcome's rows same_rows_ (none shares it when empty).
  void weigh_draws(std::size_t j, const Eigen::VectorXd& observed, const Outcome& outcome);
  // The feature count s1 of a feature-count test's value in units of eps_r (count_test_ >= 0).
  double feature_count(double scaled) const;
  // Each row's Gaussian kernel of `tests` at the observation, its variance h² σ²_t + 1 over the
  // rows (Scott's h), relative to the largest.
  Eigen::ArrayXd kernel_weights(const Eigen::MatrixXd& draws, const std::vector<Eigen::Index>& rows,
                                const std::vector<Eigen::Index>& tests,
                                const Eigen::VectorXd& observed) const;
  // After the step's detection: each fault's severity posterior updated by its draws' weights, or
  // returned to the prior (see "the severity").
  void learn_severities(const Eigen::VectorXd& step_ratios);
  // The draws' severities of the next sampler call, from each fault's posterior (none: the
  // prior), into severities_.
  void draw_severities(std::mt19937_64& rng);
  // EI(u | δ_j) of samples_ against ed_.
  Eigen::VectorXd fault_information(std::mt19937_64& rng);
  void scale(Eigen::MatrixXd& samples) const;

  CounterfactualSampler sampler_;
  std::vector<FaultKind> hypotheses_;
  DiagnoserConfig config_;
  PassiveFdi passive_;
  double log_inlier_ = 0.0;   // log(1 - ε)
  double log_outlier_ = 0.0;  // log ε + Σ log eps_r
  InformationConfig kde_config_;

  // Reused buffers.
  Eigen::ArrayXd inverse_noise_;
  HypothesisSamples samples_;                 // in units of eps_r
  std::vector<GaussianModel> models_;         // Gaussian
  std::vector<Eigen::MatrixXd> candidates_;   // δ_0 draws per admissible torque
  std::vector<GaussianModel> candidate_models_;
  EffectDistribution ed_;
  Eigen::VectorXd log_likelihoods_;
  // The feature-count test's index in the registry (-1: not weighed by its count) and c1.
  Eigen::Index count_test_ = -1;
  double count_scale_ = 1.0;
  std::vector<double> loss_pmf_;  // a draw's Poisson-binomial number of blur losses
  // The count likelihood's draws: values of r1 (units of eps_r) and their masses, and each
  // draw's mean.
  std::vector<double> count_values_, count_masses_, count_means_;
  // The stationary-pixels test's index (-1: its coincidences are not weighed) and c2, and a
  // hypothesis' draws with one coincidence more.
  Eigen::Index stationary_test_ = -1;
  double stationary_scale_ = 1.0;
  Eigen::MatrixXd shifted_;
  std::vector<Eigen::Index> same_rows_, all_rows_, all_tests_;
  // The registry's feature-count test (-1: none) and the tests that are 0 by definition when it
  // counts no feature (sharpness, optical flow).
  Eigen::Index features_test_ = -1;
  std::vector<Eigen::Index> per_feature_tests_;
  // The severity posterior: per hypothesis its bin masses (empty: the prior), the severities its
  // draws take at the next sampler call, those its draws took at the last step, and those draws'
  // weights at the observation.
  std::vector<Eigen::VectorXd> posterior_, severities_, drawn_severities_, draw_weights_;
};

}  // namespace cffdi
