#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <vector>

#include "cffdi/diagnoser.h"
#include "cffdi/error.h"
#include "support.h"

namespace {

using cffdi::CounterfactualConfig;
using cffdi::CounterfactualSampler;
using cffdi::DensityModel;
using cffdi::Diagnoser;
using cffdi::DiagnoserConfig;
using cffdi::DiagnosisStep;
using cffdi::FaultKind;
using cffdi::InvalidArgument;
using cffdi::State;
using cffdi::UpdateStatus;
using Covariance = Eigen::Matrix<double, 12, 12>;

constexpr double kRadius = 250.0;
constexpr double kGm = 8.7;  // a 250 m body of density 2000 kg/m^3

const std::vector<FaultKind> kAll = {FaultKind::None, FaultKind::DynamicScene,
                                     FaultKind::SensorDamage, FaultKind::VisuallyDeprived};

// A converged filter: decimetres, a milliradian, a tenth of a milliradian per second.
Covariance belief_covariance() {
  Eigen::Matrix<double, 12, 1> sigma;
  sigma << Eigen::Vector3d::Constant(0.3), Eigen::Vector3d::Constant(0.003),
      Eigen::Vector3d::Constant(1e-3), Eigen::Vector3d::Constant(1e-4);
  return sigma.array().square().matrix().asDiagonal();
}

// Per-test mean and var(ddof = 1) + 1, written apart from the Diagnoser's.
cffdi::GaussianModel reference_gaussian(const Eigen::MatrixXd& s) {
  const Eigen::VectorXd mean = s.colwise().mean().transpose();
  const Eigen::MatrixXd centred = s.rowwise() - mean.transpose();
  const Eigen::VectorXd var =
      centred.colwise().squaredNorm().transpose() / static_cast<double>(s.rows() - 1);
  return cffdi::make_gaussian(mean, (var.array() + 1.0).matrix().asDiagonal());
}

// The posterior predictive of per-test Gaussians with unknown mean and variance fitted to the
// draws s, with the unit noise: a product of Student t, N - 1 degrees of freedom, scale²
// (1 + 1/N) var + 1.
double reference_predictive(const Eigen::MatrixXd& s, const Eigen::VectorXd& x) {
  const double n = static_cast<double>(s.rows());
  const double nu = n - 1.0;
  const Eigen::VectorXd mean = s.colwise().mean().transpose();
  const Eigen::MatrixXd centred = s.rowwise() - mean.transpose();
  const Eigen::VectorXd var = centred.colwise().squaredNorm().transpose() / nu;
  double sum = 0.0;
  for (Eigen::Index d = 0; d < x.size(); ++d) {
    const double scale2 = (1.0 + 1.0 / n) * var[d] + 1.0;
    const double z2 = (x[d] - mean[d]) * (x[d] - mean[d]) / scale2;
    sum += std::lgamma((nu + 1.0) / 2.0) - std::lgamma(nu / 2.0) - 0.5 * std::log(nu * M_PI * scale2) -
           0.5 * (nu + 1.0) * std::log(1.0 + z2 / nu);
  }
  return sum;
}

class DiagnoserTests : public ::testing::Test {
 protected:
  // The severity prior [severity_low, 1]; severe only by default.
  CounterfactualSampler sampler(int samples = 30, double severity_low = 1.0) const {
    CounterfactualConfig config;
    config.samples = samples;
    config.severity_low = severity_low;
    return CounterfactualSampler(map, camera, dynamics, pipeline,
                                 cffdi::ReliabilityRegistry::paper(), cffdi::IlluminationWindow{},
                                 config);
  }

  // One draw of the tests and the EKF's verdict at the belief under `kind`, from the model.
  std::pair<Eigen::VectorXd, UpdateStatus> observe(FaultKind kind, std::mt19937_64& rng) const {
    CounterfactualSampler truth = sampler(1);
    const Eigen::MatrixXd r = truth.sample(x, covariance, torque, kind, sun, rng);
    return {r.row(0).transpose(),
            static_cast<UpdateStatus>(truth.last_update_statuses().front()[0])};
  }

  cffdi::LandmarkMap map = cffdi::testing::fibonacci_sphere_map(600, kRadius);
  cffdi::PipelineConfig pipeline;
  cffdi::PinholeCamera camera =
      cffdi::PinholeCamera::from_fov(512, 512, 30.0 * M_PI / 180.0, 0.04);
  cffdi::Dynamics dynamics = cffdi::testing::small_body_dynamics(kGm);
  Eigen::Vector3d sun = dynamics.environment().sun_direction;
  State x = cffdi::testing::nadir_state_on_x(1000.0, kGm);
  Covariance covariance = belief_covariance();
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();
};

TEST(DiagnoserConfigTests, DefaultsAreValidAndBadFieldsAreNamed) {
  const DiagnoserConfig defaults;
  EXPECT_NO_THROW(defaults.validate());
  EXPECT_EQ(defaults.test_noise.size(), 6);
  EXPECT_EQ(defaults.admissible_torques.rows(), 0);
  const auto expect_named = [](DiagnoserConfig c, const char* field) {
    try {
      c.validate();
      ADD_FAILURE() << field << " was accepted";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  DiagnoserConfig c;
  c.tau = 1.0;
  expect_named(c, "tau");
  c = {};
  c.tau = std::nan("");
  expect_named(c, "tau");
  c = {};
  c.weight_floor = 0.0;
  expect_named(c, "weight_floor");
  c = {};
  c.outlier_weight = 1.0;
  expect_named(c, "outlier_weight");
  c = {};
  c.test_noise.resize(0);
  expect_named(c, "test_noise");
  c = {};
  c.test_noise[3] = -0.1;
  expect_named(c, "test_noise[3]");
  c = {};
  c.density = static_cast<DensityModel>(5);
  expect_named(c, "density");
  c = {};
  c.kl_draws = 0;
  expect_named(c, "kl_draws");
  c = {};
  c.admissible_torques = Eigen::Matrix<double, 2, 3>::Zero();
  c.admissible_torques(1, 2) = INFINITY;
  expect_named(c, "admissible_torques[1]");
}

TEST_F(DiagnoserTests, RefusesBadHypothesisSetsAndConfigs) {
  using List = std::vector<FaultKind>;
  EXPECT_THROW(Diagnoser(sampler(), List{}), InvalidArgument);
  EXPECT_THROW(Diagnoser(sampler(), List{FaultKind::None}), InvalidArgument);
  EXPECT_THROW(Diagnoser(sampler(), List{FaultKind::SensorDamage, FaultKind::None}),
               InvalidArgument);
  EXPECT_THROW(Diagnoser(sampler(), List{FaultKind::None, FaultKind::SensorDamage,
                                         FaultKind::SensorDamage}),
               InvalidArgument);
  EXPECT_THROW(Diagnoser(sampler(), List{FaultKind::None, static_cast<FaultKind>(7)}),
               InvalidArgument);
  EXPECT_NO_THROW(Diagnoser(sampler(), List{FaultKind::None, FaultKind::VisuallyDeprived}));

  DiagnoserConfig c;
  c.test_noise = Eigen::VectorXd::Constant(5, 0.1);  // the registry has six tests
  EXPECT_THROW(Diagnoser(sampler(), kAll, c), InvalidArgument);
  c = {};
  c.weight_floor = 0.34;  // three faults: 3 * 0.34 >= 1
  EXPECT_THROW(Diagnoser(sampler(), kAll, c), InvalidArgument);
  EXPECT_NO_THROW(Diagnoser(sampler(), {FaultKind::None, FaultKind::SensorDamage}, c));
  c = {};
  c.density = DensityModel::Kde;
  EXPECT_THROW(Diagnoser(sampler(1), kAll, c), InvalidArgument);
  c.tau = 0.5;
  EXPECT_THROW(Diagnoser(sampler(), kAll, c), InvalidArgument);

  Diagnoser d(sampler(), kAll);
  std::mt19937_64 rng(1);
  EXPECT_THROW(d.step(x, covariance, torque, Eigen::VectorXd::Zero(5), sun, rng),
               InvalidArgument);
  Eigen::VectorXd r = Eigen::VectorXd::Zero(6);
  r[2] = std::nan("");
  EXPECT_THROW(d.step(x, covariance, torque, r, sun, rng), InvalidArgument);
  EXPECT_THROW(d.step(x, covariance, torque, Eigen::VectorXd::Zero(6), Eigen::Vector3d::Zero(),
                      rng),
               InvalidArgument);
}

TEST_F(DiagnoserTests, FaultFreeStepsDeclareNothing) {
  for (const DensityModel density : {DensityModel::Gaussian, DensityModel::Kde}) {
    DiagnoserConfig c;
    c.density = density;
    Diagnoser d(sampler(), kAll, c);
    std::mt19937_64 rng(3), world(4);
    for (int k = 0; k < 8; ++k) {
      const auto [r, verdict] = observe(FaultKind::None, world);
      const DiagnosisStep s = d.step(x, covariance, torque, r, sun, rng, {}, verdict);
      EXPECT_FALSE(s.declared) << "step " << k;
      EXPECT_EQ(s.isolated, 0);
      ASSERT_EQ(s.weights.size(), 3);
      ASSERT_EQ(s.log_likelihoods.size(), 4);
      EXPECT_NEAR(s.weights.sum(), 1.0, 1e-12);
      EXPECT_TRUE(std::isfinite(s.ei));
      EXPECT_GT(s.ei, 0.0);
      EXPECT_LT(s.max_log_likelihood_ratio, std::log(c.tau));
    }
    EXPECT_FALSE(d.passive().declared());
  }
}

TEST_F(DiagnoserTests, StrongSensorDamageIsDeclaredAndIsolated) {
  for (const DensityModel density : {DensityModel::Gaussian, DensityModel::Kde}) {
    DiagnoserConfig c;
    c.density = density;
    Diagnoser d(sampler(), kAll, c);
    std::mt19937_64 rng(5), world(6);
    DiagnosisStep s;
    for (int k = 0; k < 3; ++k) {
      const auto [r, verdict] = observe(FaultKind::SensorDamage, world);
      s = d.step(x, covariance, torque, r, sun, rng, {}, verdict);
      EXPECT_TRUE(s.declared) << "step " << k;
    }
    EXPECT_EQ(s.isolated, 2);  // hypotheses[2] = SensorDamage
    EXPECT_GT(s.weights[1], 0.99);
    EXPECT_GT(s.max_log_likelihood_ratio, std::log(c.tau));
    // The weights never reach zero (the floor), so the belief could still recover.
    EXPECT_GE(s.weights.minCoeff(), 0.9 * c.weight_floor);
  }
}

TEST_F(DiagnoserTests, TheSameSeedGivesTheSameSteps) {
  for (const DensityModel density : {DensityModel::Gaussian, DensityModel::Kde}) {
    DiagnoserConfig c;
    c.density = density;
    c.admissible_torques = Eigen::Matrix<double, 3, 3>::Identity() * 1e-3;
    Diagnoser a(sampler(), kAll, c), b(sampler(), kAll, c);
    std::mt19937_64 ra(9), rb(9), world(10);
    for (int k = 0; k < 3; ++k) {
      const auto [r, verdict] = observe(k == 0 ? FaultKind::None : FaultKind::VisuallyDeprived,
                                        world);
      const DiagnosisStep sa = a.step(x, covariance, torque, r, sun, ra, {}, verdict);
      const DiagnosisStep sb = b.step(x, covariance, torque, r, sun, rb, {}, verdict);
      EXPECT_EQ(sa.declared, sb.declared);
      EXPECT_EQ(sa.isolated, sb.isolated);
      EXPECT_EQ(sa.weights, sb.weights);
      EXPECT_EQ(sa.log_likelihoods, sb.log_likelihoods);
      EXPECT_EQ(sa.ei, sb.ei);
    }
    EXPECT_TRUE(ra == rb);
  }
}

// The frame's outcome under the draws r (in units of r): each test at 0, at 1 or inside, and
// the verdict, counted among the draws with Laplace's rule; then the predictive density of the
// tests inside, fitted to the draws of that outcome, or to all draws when only one shares it.
// When none does, the density of all tests and the verdict's own count, except that a frame
// without a feature (r1 = 1) leaves out the sharpness and optical flow (tests 4 and 5) at 0.
double reference_outcome_likelihood(const Eigen::MatrixXd& draws, const Eigen::VectorXi& verdicts,
                                    const Eigen::VectorXd& r, int verdict,
                                    const Eigen::ArrayXd& noise, int* shared) {
  const auto end = [](double value) { return value == 0.0 ? 0 : value == 1.0 ? 2 : 1; };
  std::vector<Eigen::Index> inside;
  for (Eigen::Index d = 0; d < r.size(); ++d) {
    if (end(r[d]) == 1) inside.push_back(d);
  }
  std::vector<Eigen::Index> same;
  for (Eigen::Index i = 0; i < draws.rows(); ++i) {
    bool match = verdicts[i] == verdict;
    for (Eigen::Index d = 0; d < r.size(); ++d) match = match && end(draws(i, d)) == end(r[d]);
    if (match) same.push_back(i);
  }
  const double n = static_cast<double>(same.size());
  *shared = static_cast<int>(same.size());
  if (same.empty()) {
    std::vector<Eigen::Index> scored;
    for (Eigen::Index d = 0; d < r.size(); ++d) {
      if (!(end(r[0]) == 2 && (d == 3 || d == 4) && end(r[d]) == 0)) scored.push_back(d);
    }
    const Eigen::MatrixXd scaled =
        draws(Eigen::all, scored).array().rowwise() / noise(scored).transpose();
    const double hits = static_cast<double>((verdicts.array() == verdict).count());
    return reference_predictive(scaled, Eigen::VectorXd(r(scored).array() / noise(scored))) +
           std::log((hits + 1.0) / (static_cast<double>(draws.rows()) + 3.0));
  }
  double l = std::log((n + 1.0) / (static_cast<double>(draws.rows()) + 2.0));
  if (inside.empty()) return l;
  const std::size_t rows = same.size() >= 2 ? same.size() : static_cast<std::size_t>(draws.rows());
  Eigen::MatrixXd fit(rows, inside.size());
  Eigen::VectorXd point(inside.size());
  for (std::size_t c = 0; c < inside.size(); ++c) {
    point[c] = r[inside[c]] / noise[inside[c]];
    for (std::size_t i = 0; i < rows; ++i) {
      const Eigen::Index row = same.size() >= 2 ? same[i] : static_cast<Eigen::Index>(i);
      fit(i, c) = draws(row, inside[c]) / noise[inside[c]];
    }
  }
  return l + reference_predictive(fit, point);
}

TEST_F(DiagnoserTests, LogLikelihoodsAreTheOutcomesCountTheDensityInsideAndTheOutlierMixture) {
  CounterfactualSampler reference = sampler();
  std::mt19937_64 world(22);
  const auto [damaged, verdict] = observe(FaultKind::SensorDamage, world);
  // A lost track: no feature associated (r1 = 1, r4 = r5 = 0), none stationary, no pose.
  Eigen::VectorXd lost(6);
  lost << 1.0, 0.0, 0.3, 0.0, 0.0, 0.2;
  // With the default outlier weight, and one small enough that no likelihood falls below it;
  // r1 by its Student t as every other test (its count likelihood: the test below, and
  // tests/python/test_diagnoser.py against the sampler's counts).
  DiagnoserConfig plain;
  plain.count_likelihood = false;
  DiagnoserConfig tiny = plain;
  tiny.outlier_weight = 1e-300;
  int shared = 0, unshared = 0, empty_unshared = 0;
  for (const auto& [r, v] : {std::pair{damaged, verdict}, std::pair{lost, UpdateStatus::Skipped}}) {
    for (const DiagnoserConfig& c : {plain, tiny}) {
      Diagnoser d(sampler(), kAll, c);
      std::mt19937_64 rng(21);
      std::mt19937_64 copy = rng;
      const DiagnosisStep s = d.step(x, covariance, torque, r, sun, rng, {}, v);
      const auto draws = reference.sample_all(x, covariance, torque, kAll, sun, copy);
      const Eigen::ArrayXd noise = c.test_noise.array();
      const double log_outlier = std::log(c.outlier_weight) + noise.log().sum();
      for (std::size_t j = 0; j < kAll.size(); ++j) {
        int same = 0;
        double l = reference_outcome_likelihood(
            draws[j], reference.last_update_statuses()[j], r, static_cast<int>(v), noise, &same);
        (same > 0 ? shared : unshared) += 1;
        if (same == 0 && r[0] == 1.0) ++empty_unshared;
        // And with one stationary coincidence more than each draw threw (r2 = tanh(s2 / 5)).
        const double chances = reference.last_coincidence_chances()[j].mean();
        ASSERT_GT(chances, 0.0);
        Eigen::MatrixXd shifted = draws[j];
        for (Eigen::Index i = 0; i < shifted.rows(); ++i) {
          if (shifted(i, 1) < 1.0) {
            shifted(i, 1) = std::tanh((std::round(5.0 * std::atanh(shifted(i, 1))) + 1.0) / 5.0);
          }
        }
        int ignored = 0;
        const double more = reference_outcome_likelihood(
            shifted, reference.last_update_statuses()[j], r, static_cast<int>(v), noise, &ignored);
        const double a = -chances + l;
        const double b = std::log(-std::expm1(-chances)) + more;
        l = std::max(a, b) + std::log1p(std::exp(-std::abs(a - b)));
        const double inlier = std::log(1.0 - c.outlier_weight) + l;
        const double expected = std::max(inlier, log_outlier) +
                                std::log1p(std::exp(-std::abs(inlier - log_outlier)));
        EXPECT_NEAR(s.log_likelihoods[static_cast<Eigen::Index>(j)], expected, 1e-9) << j;
      }
      EXPECT_TRUE(copy == rng);  // a one-component ED: the EI draws nothing
    }
  }
  EXPECT_GT(shared, 0);  // both ways of weighing are checked
  EXPECT_GT(unshared, 0);
  EXPECT_GT(empty_unshared, 0);  // and an empty frame that no draw shares
}

TEST_F(DiagnoserTests, TheEffectDistributionIsTheMixtureOverTheAdmissibleTorques) {
  Eigen::Matrix<double, 5, 3> torques;
  torques << 0, 0, 0, 2e-3, 0, 0, -2e-3, 0, 0, 0, 0, 2e-3, 0, 0, -2e-3;
  for (const DensityModel density : {DensityModel::Gaussian, DensityModel::Kde}) {
    DiagnoserConfig c;
    c.density = density;
    c.admissible_torques = torques;
    Diagnoser d(sampler(), kAll, c);
    CounterfactualSampler reference = sampler();
    std::mt19937_64 rng(31), world(32);
    const auto [r, verdict] = observe(FaultKind::None, world);
    const Eigen::Vector3d applied(1e-3, 0.0, -1e-3);
    const std::mt19937_64 common = rng;
    const DiagnosisStep s = d.step(x, covariance, applied, r, sun, rng, {}, verdict);

    const Eigen::ArrayXd noise = c.test_noise.array();
    std::vector<Eigen::MatrixXd> healthy;
    std::vector<cffdi::GaussianModel> components;
    for (Eigen::Index k = 0; k < torques.rows(); ++k) {
      std::mt19937_64 restart = common;
      const Eigen::MatrixXd draws = reference.sample(
          x, covariance, torques.row(k).transpose(), FaultKind::None, sun, restart);
      healthy.push_back(draws.array().rowwise() / noise.transpose());
      components.push_back(reference_gaussian(healthy.back()));
    }
    const cffdi::EffectDistribution& ed = d.effect_distribution();
    ASSERT_EQ(ed.model, density);
    if (density == DensityModel::Gaussian) {
      ASSERT_EQ(ed.mixture.components.size(), components.size());
      for (std::size_t k = 0; k < components.size(); ++k) {
        EXPECT_NEAR(ed.mixture.weights[static_cast<Eigen::Index>(k)], 0.2, 1e-15);
        EXPECT_LT((ed.mixture.components[k].mean - components[k].mean).norm(), 1e-12) << k;
        EXPECT_LT((ed.mixture.components[k].covariance - components[k].covariance).norm(), 1e-12);
      }
      // EI of the applied torque against that mixture, from the generator after sample_all.
      std::mt19937_64 after = common;
      const auto draws = reference.sample_all(x, covariance, applied, kAll, sun, after);
      std::vector<cffdi::GaussianModel> models;
      for (const auto& h : draws) {
        models.push_back(reference_gaussian(h.array().rowwise() / noise.transpose()));
      }
      const auto metrics =
          cffdi::information_metrics(models, cffdi::mixture_of(components), c.kl_draws, after);
      EXPECT_NEAR(s.ei, cffdi::weighted_ei(metrics.ei, s.weights), 1e-9 * std::abs(s.ei));
      EXPECT_TRUE(after == rng);
    } else {
      Eigen::MatrixXd pooled(30 * torques.rows(), 6);
      for (Eigen::Index k = 0; k < torques.rows(); ++k) {
        pooled.middleRows(30 * k, 30) = healthy[static_cast<std::size_t>(k)];
      }
      const double h = cffdi::scott_factor(static_cast<int>(pooled.rows()), 6);
      const cffdi::KernelDensity kde = cffdi::fit_kde(pooled, h, 1.0 / (h * h));
      EXPECT_LT((ed.kde.samples - kde.samples).norm(), 1e-12);
      EXPECT_LT((ed.kde.covariance - kde.covariance).norm(), 1e-12);
    }
  }
}

TEST_F(DiagnoserTests, OneAdmissibleTorqueAtTheAppliedOneIsTheHealthyHypothesis) {
  // Common random numbers: the candidate restarts from the generator sample_all started from,
  // so at the applied torque it draws exactly δ0's samples.
  DiagnoserConfig c;
  c.admissible_torques = torque.transpose();
  Diagnoser with(sampler(), kAll, c), without(sampler(), kAll);
  std::mt19937_64 r1(41), r2(41), world(42);
  const auto [r, verdict] = observe(FaultKind::None, world);
  const DiagnosisStep a = with.step(x, covariance, torque, r, sun, r1, {}, verdict);
  const DiagnosisStep b = without.step(x, covariance, torque, r, sun, r2, {}, verdict);
  const auto& ea = with.effect_distribution().mixture.components;
  const auto& eb = without.effect_distribution().mixture.components;
  ASSERT_EQ(ea.size(), 1u);
  ASSERT_EQ(eb.size(), 1u);
  EXPECT_EQ(ea[0].mean, eb[0].mean);
  EXPECT_EQ(ea[0].covariance, eb[0].covariance);
  EXPECT_EQ(a.ei, b.ei);
  EXPECT_EQ(a.log_likelihoods, b.log_likelihoods);
  EXPECT_TRUE(r1 == r2);
}

TEST_F(DiagnoserTests, TheVerdictWeighsOnlyWhenGivenAndWeighed) {
  DiagnoserConfig off;
  off.weigh_update_status = false;
  Diagnoser a(sampler(), kAll), b(sampler(), kAll, off), c(sampler(), kAll);
  std::mt19937_64 ra(51), rb(51), rc(51), world(52);
  const auto [r, verdict] = observe(FaultKind::None, world);
  const DiagnosisStep without = a.step(x, covariance, torque, r, sun, ra, {}, std::nullopt);
  const DiagnosisStep ignored = b.step(x, covariance, torque, r, sun, rb, {}, verdict);
  const DiagnosisStep weighed = c.step(x, covariance, torque, r, sun, rc, {}, verdict);
  EXPECT_EQ(without.log_likelihoods, ignored.log_likelihoods);
  EXPECT_NE(without.log_likelihoods, weighed.log_likelihoods);
}

}  // namespace

namespace {

// The truth's count at frame k from a point belief at x (no fault, no torque): the detections of
// x propagated over the frame, thrown `throws` times.
std::vector<double> truth_count_frequencies(const cffdi::LandmarkMap& map,
                                            const cffdi::PinholeCamera& camera,
                                            const cffdi::Dynamics& dynamics,
                                            const cffdi::PipelineConfig& pipeline,
                                            const Eigen::Vector3d& sun, State x, int throws) {
  const CounterfactualConfig frame;
  for (int s = 0; s < frame.steps_per_frame; ++s) {
    x = dynamics.step(x, Eigen::Vector3d::Zero(), frame.dt);
  }
  std::mt19937_64 rng(5);
  std::vector<double> frequency(static_cast<std::size_t>(map.size()) + 1, 0.0);
  for (int t = 0; t < throws; ++t) {
    const auto d = cffdi::detect_geometric(map, camera, x, sun, pipeline.detection, {}, rng);
    frequency[static_cast<std::size_t>(d.pixels.rows())] += 1.0 / throws;
  }
  return frequency;
}

}  // namespace

// A frame whose blur took a few more features than most: its likelihood under δ0 follows the
// chance of those losses, which the truth's own detections measure, where a density fitted to
// one throw of each draw's losses scores its tail by their sample spread.
TEST_F(DiagnoserTests, TheCoincidenceChancesAreTheDetectorsOwnFrequency) {
  // A tolerance of 0.02 px (t << σ = 0.2 px still) makes the coincidences frequent enough to
  // count: the draws' own throws of the detector's noise against the chances they report.
  cffdi::ReliabilityConfig tests;
  tests.stationary_tolerance_px = 0.02;
  CounterfactualConfig config;
  config.samples = 500;
  CounterfactualSampler model(map, camera, dynamics, pipeline,
                              cffdi::ReliabilityRegistry::paper(tests),
                              cffdi::IlluminationWindow{}, config);
  std::mt19937_64 rng(5);
  double thrown = 0.0, expected = 0.0;
  for (int call = 0; call < 8; ++call) {
    const Eigen::MatrixXd r =
        model.sample(x, Covariance::Zero(), torque, FaultKind::None, sun, rng);
    for (Eigen::Index i = 0; i < r.rows(); ++i) thrown += std::round(5.0 * std::atanh(r(i, 1)));
    expected += model.last_coincidence_chances().front().sum();
  }
  // About 0.2 a draw: 800 coincidences in 4,000 draws, a standard error of 3.5 %.
  ASSERT_GT(expected, 200.0);
  EXPECT_NEAR(thrown / expected, 1.0, 0.1) << thrown << " thrown, " << expected << " expected";
  // Without a tolerance there is no chance to report.
  tests.stationary_tolerance_px = 0.0;
  CounterfactualSampler exact(map, camera, dynamics, pipeline,
                              cffdi::ReliabilityRegistry::paper(tests),
                              cffdi::IlluminationWindow{}, config);
  exact.sample(x, Covariance::Zero(), torque, FaultKind::None, sun, rng);
  EXPECT_EQ(exact.last_coincidence_chances().front().maxCoeff(), 0.0);
}

TEST_F(DiagnoserTests, AHealthyFrameWithAChanceCoincidenceStaysWithTheHealthyHypothesis) {
  // One feature found within 0.001 px of its last place (s2 = 1) in a frame that is otherwise
  // the healthy model's: δ0 pays the chance of it (log λ_0) and no fault explains it better.
  std::mt19937_64 world(8);
  auto [r, verdict] = observe(FaultKind::None, world);
  ASSERT_EQ(r[1], 0.0);
  r[1] = std::tanh(1.0 / 5.0);
  Diagnoser d(sampler(), kAll, {});
  std::mt19937_64 rng(9);
  const DiagnosisStep s = d.step(x, covariance, torque, r, sun, rng, {}, verdict);
  const double chance = d.sampler().last_coincidence_chances().front().mean();
  EXPECT_GT(chance, 1e-5);
  EXPECT_LT(s.max_log_likelihood_ratio, 0.0) << s.log_likelihoods.transpose();
  EXPECT_FALSE(s.declared);
}

TEST_F(DiagnoserTests, AFaultsSeverityIsLearntFromTheFramesSinceItsOnset) {
  // The hypotheses' prior runs from mild to severe; the truth's window is severe, every frame.
  CounterfactualSampler truth = sampler(1);
  Diagnoser d(sampler(30, cffdi::kMildSeverity), kAll, {});
  std::mt19937_64 world(12), rng(13);
  const double width = (1.0 - cffdi::kMildSeverity) / 30.0;
  for (int k = 0; k < 8; ++k) {
    const Eigen::VectorXd r =
        truth.sample(x, covariance, torque, FaultKind::VisuallyDeprived, sun, world).row(0);
    const auto verdict = static_cast<UpdateStatus>(truth.last_update_statuses().front()[0]);
    d.step(x, covariance, torque, r, sun, rng, {}, verdict);
    const Eigen::VectorXd& sums = d.passive().cumulative_log_likelihood_ratios();
    for (int f = 0; f < 3; ++f) {
      // A posterior exactly while the evidence since the likeliest onset favours the fault.
      EXPECT_EQ(d.severity_posterior()[static_cast<std::size_t>(f + 1)].size() > 0, sums[f] > 0.0)
          << k << " " << f;
    }
  }
  EXPECT_EQ(d.severity_posterior()[0].size(), 0);
  const Eigen::VectorXd& mass = d.severity_posterior()[3];
  ASSERT_EQ(mass.size(), 30);
  EXPECT_NEAR(mass.sum(), 1.0, 1e-12);
  double mean = 0.0;
  for (int k = 0; k < 30; ++k) mean += mass[k] * (cffdi::kMildSeverity + (k + 0.5) * width);
  // The prior's mean is 0.675; eight severe frames move it most of the way to 1.
  EXPECT_GT(mean, 0.85) << mass.transpose();
  // The next step's draws take their severities from it.
  const Eigen::VectorXd r =
      truth.sample(x, covariance, torque, FaultKind::VisuallyDeprived, sun, world).row(0);
  d.step(x, covariance, torque, r, sun, rng, {}, std::nullopt);
  EXPECT_GT(d.sampler().last_severities()[3].mean(), 0.85);
  d.reset();
  for (const auto& p : d.severity_posterior()) EXPECT_EQ(p.size(), 0);
}

TEST_F(DiagnoserTests, AFrameNoDrawSharesStillTeachesTheSeverityByItsCount) {
  // A severe dynamic scene, whose spin blurs features away, observed with a verdict none of δ1's
  // draws gives: no draw shares the frame's outcome, and each draw weighs its own chance of the
  // observed count (and its kernel of the other tests inside). The severe draws lose features
  // as the truth does.
  CounterfactualSampler truth = sampler(1);
  Diagnoser d(sampler(30, cffdi::kMildSeverity), kAll, {});
  std::mt19937_64 world(31), rng(32);
  const Eigen::VectorXd r =
      truth.sample(x, covariance, torque, FaultKind::DynamicScene, sun, world).row(0);
  d.step(x, covariance, torque, r, sun, rng, {}, UpdateStatus::Skipped);
  const Eigen::VectorXi& verdicts = d.sampler().last_update_statuses()[1];
  ASSERT_TRUE((verdicts.array() != static_cast<int>(UpdateStatus::Skipped)).all());
  const Eigen::VectorXd& mass = d.severity_posterior()[1];
  ASSERT_EQ(mass.size(), 30);
  const double width = (1.0 - cffdi::kMildSeverity) / 30.0;
  double mean = 0.0;
  for (int k = 0; k < 30; ++k) mean += mass[k] * (cffdi::kMildSeverity + (k + 0.5) * width);
  // The prior's mean is 0.675, where a frame no draw shares used to leave it.
  EXPECT_GT(mean, 0.7) << mass.transpose();
}

TEST_F(DiagnoserTests, AFeatureCountIsWeighedByTheChanceOfItsBlurLosses) {
  // A sparser map, whose count r1 resolves (at 80 features tanh has saturated), and a body
  // rate whose 0.04 s streaks (about 0.04 px) take some 4 % of the features a frame.
  map = cffdi::testing::fibonacci_sphere_map(200, kRadius);
  State slewing = x;
  slewing[cffdi::kRate + 0] = 1e-3;
  const Covariance point = Covariance::Zero();
  const std::vector<double> p =
      truth_count_frequencies(map, camera, dynamics, pipeline, sun, slewing, 40000);
  const auto mode = static_cast<int>(std::max_element(p.begin(), p.end()) - p.begin());
  std::mt19937_64 world(3);
  CounterfactualSampler truth = sampler(1);
  Eigen::VectorXd r = truth.sample(slewing, point, torque, FaultKind::None, sun, world).row(0);
  const auto r1 = [](int n) { return 1.0 - std::tanh(n / 15.0); };
  const auto log_likelihood = [&](const DiagnoserConfig& c, int n) {
    Diagnoser d(sampler(), kAll, c);
    std::mt19937_64 rng(4);
    r[0] = r1(n);
    return d.step(slewing, point, torque, r, sun, rng).log_likelihoods[0];
  };
  DiagnoserConfig t_only;
  t_only.count_likelihood = false;
  for (const int lost : {2, 3}) {
    const int n = mode - lost;
    ASSERT_GT(p[static_cast<std::size_t>(n)], 2e-3) << n;  // measured to a few per cent
    const double expected = std::log(p[static_cast<std::size_t>(n)] / p[static_cast<std::size_t>(mode)]);
    const double got = log_likelihood({}, n) - log_likelihood({}, mode);
    const double smooth = log_likelihood(t_only, n) - log_likelihood(t_only, mode);
    EXPECT_NEAR(got, expected, 0.25) << lost;
    // The Student t of the draws alone: 4.9 and 9.9 nats against the truth's 1.8 and 3.3.
    EXPECT_LT(smooth, expected - 2.0) << lost;
  }
}
