#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <set>
#include <tuple>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include "cffdi/ekf.h"
#include "cffdi/error.h"
#include "cffdi/planner.h"
#include "support.h"

namespace {

using cffdi::CounterfactualConfig;
using cffdi::CounterfactualSampler;
using cffdi::Diagnoser;
using cffdi::DiagnoserConfig;
using cffdi::EdgeQuery;
using cffdi::FaultKind;
using cffdi::InvalidArgument;
using cffdi::MctsPlanner;
using cffdi::Plan;
using cffdi::PlanNode;
using cffdi::PlannerConfig;
using cffdi::State;
using Covariance = Eigen::Matrix<double, 12, 12>;

constexpr double kRadius = 250.0;
constexpr double kGm = 8.7;

Covariance belief_covariance() {
  Eigen::Matrix<double, 12, 1> sigma;
  sigma << Eigen::Vector3d::Constant(0.3), Eigen::Vector3d::Constant(0.003),
      Eigen::Vector3d::Constant(1e-3), Eigen::Vector3d::Constant(1e-4);
  return sigma.array().square().matrix().asDiagonal();
}

class PlannerTests : public ::testing::Test {
 protected:
  PlannerConfig config(int depth, int simulations) const {
    PlannerConfig c;
    c.depth = depth;
    c.simulations = simulations;
    c.hold_frames = 1;
    c.tracking_weight = 0.0;
    return c;
  }

  // A belief that stays where it is: the bandit's arms are the only thing that matters.
  static std::pair<State, Covariance> stay(const State& x, const Covariance& p,
                                           const Eigen::Vector3d&) {
    return {x, p};
  }

  // Arm j pays mean[j] plus noise of the depth's generator (the common random numbers make it
  // the same for every arm at one depth).
  cffdi::EdgeReward bandit(const Eigen::VectorXd& mean, double noise = 0.0) const {
    return [mean, noise](const EdgeQuery& q) {
      std::normal_distribution<double> n(0.0, 1.0);
      const double base = q.perturbation < 0 ? 0.0 : mean[q.perturbation];
      return base + noise * n(q.rng);
    };
  }

  Plan plan(MctsPlanner& planner, const cffdi::EdgeReward& reward) const {
    return planner.plan(x, covariance, &PlannerTests::stay, reward);
  }

  cffdi::Dynamics dynamics = cffdi::testing::small_body_dynamics(kGm);
  cffdi::NadirPointingController controller{dynamics, cffdi::AttitudeGains{}};
  State x = cffdi::testing::nadir_state_on_x(1000.0, kGm);
  Covariance covariance = belief_covariance();
};

TEST(PlannerConfigTests, DefaultsAreValidAndBadFieldsAreNamed) {
  const PlannerConfig defaults;
  EXPECT_NO_THROW(defaults.validate());
  EXPECT_EQ(defaults.perturbations.rows(), 9);
  const auto expect_named = [](const PlannerConfig& c, const char* field) {
    try {
      c.validate();
      ADD_FAILURE() << field << " was accepted";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  PlannerConfig c;
  c.depth = 0;
  expect_named(c, "depth");
  c = {};
  c.simulations = 0;
  expect_named(c, "simulations");
  c = {};
  c.time_budget_ms = -1.0;
  expect_named(c, "time_budget_ms");
  c = {};
  c.exploration = -0.1;
  expect_named(c, "exploration");
  c = {};
  c.discount = 0.0;
  expect_named(c, "discount");
  c = {};
  c.discount = 1.5;
  expect_named(c, "discount");
  c = {};
  c.widening = 0.0;
  expect_named(c, "widening");
  c = {};
  c.widening = 1.01;
  expect_named(c, "widening");
  c = {};
  c.tracking_weight = -1.0;
  expect_named(c, "tracking_weight");
  c = {};
  c.tracking_tolerance = std::nan("");
  expect_named(c, "tracking_tolerance");
  c = {};
  c.hold_frames = 0;
  expect_named(c, "hold_frames");
  c = {};
  c.perturbations.resize(0, 3);
  expect_named(c, "perturbations");
  c = {};
  c.perturbations(2, 1) = INFINITY;
  expect_named(c, "perturbations[2]");
}

TEST(PlannerConfigTests, ThePapersPerturbationsLieOnXAndZWithinTheWheels) {
  const Eigen::Vector3d limit(0.01, 0.02, 0.004);
  const auto u = cffdi::admissible_perturbations(limit, 2);
  ASSERT_EQ(u.rows(), 9);
  EXPECT_TRUE(u.row(0).isZero());
  EXPECT_TRUE(u.col(1).isZero());
  for (Eigen::Index k = 1; k < u.rows(); ++k) {
    EXPECT_EQ((u.row(k).array() != 0.0).count(), 1) << k;
    EXPECT_LE(std::abs(u(k, 0)), 0.01);
    EXPECT_LE(std::abs(u(k, 2)), 0.004);
  }
  EXPECT_DOUBLE_EQ(u.col(0).maxCoeff(), 0.01);
  EXPECT_DOUBLE_EQ(u.col(0).minCoeff(), -0.01);
  EXPECT_DOUBLE_EQ(u.col(2).maxCoeff(), 0.004);
  EXPECT_EQ((u.col(0).array() == 0.005).count(), 1);
  EXPECT_EQ(cffdi::admissible_perturbations(limit, 1).rows(), 5);
  EXPECT_THROW(cffdi::admissible_perturbations(limit, 0), InvalidArgument);
  EXPECT_THROW(cffdi::admissible_perturbations(Eigen::Vector3d(0.0, 1.0, 1.0)), InvalidArgument);
}

TEST_F(PlannerTests, ABadConfigIsRefusedByTheConstructor) {
  PlannerConfig c;
  c.simulations = 0;
  EXPECT_THROW(MctsPlanner(c, controller), InvalidArgument);
}

TEST_F(PlannerTests, FindsTheBestArmOfAKnownBandit) {
  Eigen::VectorXd mean(9);
  mean << 1.0, 0.5, 2.0, 0.2, 3.0, 0.1, 1.5, 0.3, 0.7;
  MctsPlanner planner(config(1, 200), controller);
  const Plan p = plan(planner, bandit(mean, 0.5));
  EXPECT_EQ(p.best, 4);
  PlannerConfig slow = config(1, 200);
  slow.widening = 0.5;  // ceil(200^0.5) = 15: every arm is tried
  MctsPlanner widening(slow, controller);
  EXPECT_EQ(plan(widening, bandit(mean, 0.5)).best, 4);
  EXPECT_EQ(widening.node(0).children.size(), 9u);
  EXPECT_TRUE(p.perturbation.isApprox(planner.config().perturbations.row(4).transpose()));
  // Deeper: the same arm at every level is the best sequence.
  MctsPlanner deep(config(3, 400), controller);
  EXPECT_EQ(plan(deep, bandit(mean, 0.5)).best, 4);
}

TEST_F(PlannerTests, AControlThatPaysLaterIsFoundThroughTheTree) {
  // The belief remembers how far the torque last held was from the nominal one (in a variance,
  // which the controller does not read); a perturbation pays nothing now but makes the next
  // level pay 10, the null perturbation pays 1 at once.
  PlannerConfig c = config(2, 300);
  c.widening = 1.0;
  MctsPlanner planner(c, controller);
  const auto remember = [this](const State& s, const Covariance& p, const Eigen::Vector3d& u) {
    Covariance next = p;
    next(0, 0) = (u - controller.torque(s)).norm();
    return std::make_pair(s, next);
  };
  const auto reward = [](const EdgeQuery& q) {
    if (q.depth == 0) return q.perturbation == 0 ? 1.0 : 0.0;
    return q.covariance(0, 0) > 1e-4 ? 10.0 : 0.0;
  };
  const Plan p = planner.plan(x, covariance, remember, reward);
  EXPECT_NE(p.best, 0);  // 0 + 10 beats 1 + 0
  EXPECT_NEAR(p.value, 10.0, 1e-9);
}

TEST_F(PlannerTests, ProgressiveWideningCountsAndVisitsAddUp) {
  for (const double alpha : {0.3, 0.5, 0.8, 1.0}) {
    PlannerConfig c = config(3, 150);
    c.widening = alpha;
    MctsPlanner planner(c, controller);
    Eigen::VectorXd mean = Eigen::VectorXd::LinSpaced(9, 0.0, 1.0);
    const Plan p = plan(planner, bandit(mean, 1.0));
    ASSERT_EQ(p.simulations, 150);
    ASSERT_EQ(p.nodes, planner.node_count());
    ASSERT_LE(planner.node_count(), planner.capacity());
    const int arms = 9;
    for (int i = 0; i < planner.node_count(); ++i) {
      const PlanNode& n = planner.node(i);
      int sum = 0;
      std::vector<int> seen;
      for (int ch : n.children) {
        const PlanNode& child = planner.node(ch);
        EXPECT_EQ(child.parent, i);
        EXPECT_EQ(child.depth, n.depth + 1);
        sum += child.visits;
        seen.push_back(child.perturbation);
      }
      std::sort(seen.begin(), seen.end());
      EXPECT_EQ(std::adjacent_find(seen.begin(), seen.end()), seen.end())
          << "a perturbation was drawn twice at node " << i;
      if (i == 0) {
        EXPECT_EQ(n.visits, 150);
        EXPECT_EQ(sum, n.visits);
      } else if (n.depth < c.depth) {
        EXPECT_EQ(sum, n.visits - 1) << "node " << i;  // the expanding visit did not descend
      } else {
        EXPECT_TRUE(n.children.empty());
      }
      // Widening: after D descents, min(|U|, ceil(D^α)) children.
      const int descents = i == 0 ? n.visits : n.visits - 1;
      int expected = 0;
      if (n.depth < c.depth && descents > 0) {
        expected = std::min(arms, static_cast<int>(std::ceil(std::pow(descents, alpha) - 1e-9)));
      }
      EXPECT_EQ(static_cast<int>(n.children.size()), expected)
          << "node " << i << " visits " << n.visits << " alpha " << alpha;
    }
  }
}

TEST_F(PlannerTests, TheSameSeedGivesTheSameTree) {
  const Eigen::VectorXd mean = Eigen::VectorXd::LinSpaced(9, 0.0, 2.0);
  const auto run = [&](std::uint64_t seed, int plans) {
    PlannerConfig c = config(3, 80);
    c.seed = seed;
    MctsPlanner planner(c, controller);
    for (int i = 0; i < plans; ++i) plan(planner, bandit(mean, 1.0));
    std::vector<std::tuple<int, int, int, double>> tree;
    for (int i = 0; i < planner.node_count(); ++i) {
      const PlanNode& n = planner.node(i);
      tree.emplace_back(n.parent, n.perturbation, n.visits, n.q);
    }
    return tree;
  };
  EXPECT_EQ(run(3, 1), run(3, 1));
  EXPECT_EQ(run(3, 2), run(3, 2));
  EXPECT_NE(run(3, 1), run(4, 1));
  EXPECT_NE(run(3, 1), run(3, 2));  // the plan counter moves the draws
}

TEST_F(PlannerTests, SiblingsShareTheirDrawsAndEveryEdgeIsScoredOnce) {
  // A belief that keeps the path's torques: every edge of the tree has its own belief, so an
  // edge scored twice shows as a repeated query. A rollout's edges are those of the
  // prior-control children below its node, which must take them instead of scoring them again.
  const auto walk = [](const State& x, const Covariance& p, const Eigen::Vector3d& u) {
    State y = x;
    y.segment<3>(cffdi::kPosition) += 1e3 * u;
    return std::make_pair(y, p);
  };
  int calls = 0;
  std::set<std::tuple<int, int, std::vector<double>>> scored;
  std::vector<std::uint64_t> first_draw(4, 0);
  const auto reward = [&](const EdgeQuery& q) {
    ++calls;
    const std::vector<double> belief(q.estimate.data(), q.estimate.data() + q.estimate.size());
    EXPECT_TRUE(scored.emplace(q.depth, q.perturbation, belief).second)
        << "edge at depth " << q.depth << ", row " << q.perturbation << " scored again";
    const std::uint64_t draw = q.rng();
    if (first_draw[static_cast<std::size_t>(q.depth)] == 0) {
      first_draw[static_cast<std::size_t>(q.depth)] = draw;
    }
    EXPECT_EQ(draw, first_draw[static_cast<std::size_t>(q.depth)]) << "depth " << q.depth;
    return static_cast<double>(q.perturbation) + q.estimate.head<3>().sum() * 1e-3;
  };
  MctsPlanner planner(config(3, 120), controller);
  const Plan p = planner.plan(x, covariance, walk, reward);
  int evaluated = 0, rollout_edges = 0, prior_children = 0;
  for (int i = 1; i < planner.node_count(); ++i) {
    const PlanNode& n = planner.node(i);
    evaluated += n.evaluated ? 1 : 0;
    if (n.expanded) rollout_edges += 3 - n.depth;
    if (n.evaluated && n.perturbation == 0 && n.parent != 0) ++prior_children;
  }
  EXPECT_GT(prior_children, 0);
  EXPECT_LE(calls, evaluated + rollout_edges - prior_children);
  EXPECT_EQ(p.edges, calls);
  EXPECT_EQ(p.simulations, 120);
}

TEST_F(PlannerTests, TheBudgetsAreRespected) {
  const Eigen::VectorXd mean = Eigen::VectorXd::LinSpaced(9, 0.0, 1.0);
  MctsPlanner planner(config(2, 37), controller);
  const Plan p = plan(planner, bandit(mean));
  EXPECT_EQ(p.simulations, 37);
  EXPECT_FALSE(p.timed_out);
  EXPECT_EQ(planner.node(0).visits, 37);
  EXPECT_EQ(planner.capacity(), 38);

  PlannerConfig c = config(2, 100000);
  c.time_budget_ms = 20.0;
  MctsPlanner timed(c, controller);
  const auto slow = [](const EdgeQuery& q) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    return static_cast<double>(q.perturbation);
  };
  const Plan t = plan(timed, slow);
  EXPECT_TRUE(t.timed_out);
  EXPECT_GE(t.simulations, 1);
  EXPECT_LT(t.simulations, 100000);
  // One simulation costs at most depth + 1 rewards of 1 ms beyond the budget.
  EXPECT_LT(t.elapsed_ms, 20.0 + 3 * 1.0 + 15.0);
}

TEST_F(PlannerTests, TheAppliedTorqueIsTheSaturatedNominalPlusThePerturbation) {
  const Eigen::VectorXd mean = (Eigen::VectorXd(9) << 0, 0, 0, 0, 0, 0, 0, 5, 0).finished();
  PlannerConfig c = config(1, 60);
  c.widening = 1.0;  // every arm is tried
  MctsPlanner planner(c, controller);
  const Plan p = plan(planner, bandit(mean));
  ASSERT_EQ(p.best, 7);
  const Eigen::Vector3d expected =
      dynamics.saturate(controller.torque(x) + planner.config().perturbations.row(7).transpose());
  EXPECT_TRUE(p.torque.isApprox(expected, 1e-12));
}

TEST_F(PlannerTests, TheTrackingPenaltyWeighsTheDeviationBeyondTheTolerance) {
  // A real belief prediction: a held perturbation turns the camera away from the reference.
  const auto predict = [this](const State& s, const Covariance& p, const Eigen::Vector3d& u) {
    cffdi::Ekf filter(dynamics, cffdi::EkfConfig{});
    filter.initialize(s, p);
    for (int i = 0; i < 5; ++i) filter.predict(u, 0.02);
    return std::make_pair(filter.state(), filter.covariance());
  };
  PlannerConfig c = config(1, 30);
  c.hold_frames = 5;
  c.tracking_weight = 100.0;
  c.tracking_tolerance = 0.0;
  MctsPlanner planner(c, controller);
  const Plan p = planner.plan(x, covariance, predict, [](const EdgeQuery&) { return 0.0; });
  for (int ch : planner.node(0).children) {
    const PlanNode& n = planner.node(ch);
    const double deviation = cffdi::state_difference(n.estimate, controller.reference(n.estimate)).norm();
    EXPECT_NEAR(n.penalty, deviation, 1e-12);
    EXPECT_NEAR(n.reward, -100.0 * deviation, 1e-9);
  }
  // With nothing to learn, the control that stays on the reference wins.
  EXPECT_EQ(p.best, 0);
}

TEST_F(PlannerTests, AFailingRewardLeavesThePlannerUsable) {
  MctsPlanner planner(config(2, 20), controller);
  int calls = 0;
  const auto failing = [&calls](const EdgeQuery&) -> double {
    if (++calls == 3) throw cffdi::Error("the model failed");
    return 1.0;
  };
  EXPECT_THROW(plan(planner, failing), cffdi::Error);
  EXPECT_EQ(planner.plans(), 1u);
  const Plan p = plan(planner, [](const EdgeQuery& q) { return q.perturbation == 2 ? 1.0 : 0.0; });
  EXPECT_EQ(p.best, 2);
  EXPECT_EQ(planner.plans(), 2u);
}

TEST_F(PlannerTests, RefusesANonFiniteBelief) {
  MctsPlanner planner(config(1, 5), controller);
  State bad = x;
  bad[0] = NAN;
  const auto reward = [](const EdgeQuery&) { return 0.0; };
  EXPECT_THROW(planner.plan(bad, covariance, &PlannerTests::stay, reward), InvalidArgument);
  EXPECT_THROW(planner.node(0), InvalidArgument);  // no tree yet
}

// The production reward: the Diagnoser's EI on a small body.
class DiagnoserPlannerTests : public PlannerTests {
 protected:
  Diagnoser diagnoser(const DiagnoserConfig& config = {}) const {
    CounterfactualConfig cc;
    cc.samples = 12;
    cc.severity_low = 1.0;
    CounterfactualSampler sampler(map, camera, dynamics, cffdi::PipelineConfig{},
                                  cffdi::ReliabilityRegistry::paper(),
                                  cffdi::IlluminationWindow{}, cc);
    return Diagnoser(std::move(sampler),
                     {FaultKind::None, FaultKind::DynamicScene, FaultKind::SensorDamage,
                      FaultKind::VisuallyDeprived},
                     config);
  }

  cffdi::LandmarkMap map = cffdi::testing::fibonacci_sphere_map(400, kRadius);
  cffdi::PinholeCamera camera =
      cffdi::PinholeCamera::from_fov(512, 512, 30.0 * M_PI / 180.0, 0.04);
  Eigen::Vector3d sun = dynamics.environment().sun_direction;
};

TEST_F(DiagnoserPlannerTests, ScoreControlIsTheStepsEi) {
  DiagnoserConfig dc;
  dc.admissible_torques = cffdi::admissible_perturbations(Eigen::Vector3d::Constant(0.01), 1);
  Diagnoser d = diagnoser(dc);
  const Eigen::Vector3d u(0.0, 0.0, 0.01);
  // A healthy observation: the model's own mean under δ0 at this belief and torque.
  std::mt19937_64 world(6);
  CounterfactualSampler healthy = d.sampler();
  const Eigen::VectorXd observed =
      healthy.sample(x, covariance, u, FaultKind::None, sun, world).colwise().mean();
  std::mt19937_64 rng(5);
  std::mt19937_64 copy = rng;
  const cffdi::DiagnosisStep s = d.step(x, covariance, u, observed, sun, rng);
  // Scoring the same draws gives the step's EI: per fault, and weighted with the step's
  // posterior weights (the step weighs its EI after its update).
  const cffdi::ControlScore score = d.score_control(x, covariance, u, sun, copy, {}, s.weights);
  ASSERT_EQ(score.fault_ei.size(), 3);
  for (Eigen::Index j = 0; j < 3; ++j) EXPECT_EQ(score.fault_ei[j], s.fault_ei[j]) << j;
  EXPECT_EQ(score.ei, s.ei);
  // Without weights: the current ones, uniform again since nothing is declared.
  ASSERT_FALSE(s.declared);
  std::mt19937_64 uniform(5);
  EXPECT_NEAR(d.score_control(x, covariance, u, sun, uniform).ei, s.fault_ei.mean(),
              1e-9 * s.fault_ei.mean());
  const Eigen::VectorXd w = (Eigen::VectorXd(3) << 1.0, 0.0, 0.0).finished();
  std::mt19937_64 again(5);
  EXPECT_NEAR(d.score_control(x, covariance, u, sun, again, {}, w).ei, s.fault_ei[0],
              1e-9 * s.fault_ei[0]);
  EXPECT_THROW(d.score_control(x, covariance, u, sun, again, {}, Eigen::VectorXd::Ones(2)),
               InvalidArgument);
}

TEST_F(DiagnoserPlannerTests, ScoringFitsTheEffectDistributionOfTheScoredBelief) {
  // A score is the EI a step at that belief and torque reports, whatever was fitted before it:
  // an ED fitted at another belief (a step elsewhere) must not leak into it.
  const Eigen::Vector3d u(0.01, 0.0, 0.0);
  State elsewhere = x;
  elsewhere.segment<3>(cffdi::kRate) += Eigen::Vector3d(0.0, 0.0, 0.05);
  for (const int levels : {0, 1}) {
    DiagnoserConfig dc;
    if (levels > 0) {
      dc.admissible_torques =
          cffdi::admissible_perturbations(dynamics.spacecraft().max_torque_nm, levels);
    }
    Diagnoser stepped = diagnoser(dc);
    std::mt19937_64 world(6);
    CounterfactualSampler healthy = stepped.sampler();
    const Eigen::VectorXd observed =
        healthy.sample(x, covariance, u, FaultKind::None, sun, world).colwise().mean();
    std::mt19937_64 rng(5);
    const cffdi::DiagnosisStep s = stepped.step(x, covariance, u, observed, sun, rng);
    ASSERT_FALSE(s.declared);

    Diagnoser fresh = diagnoser(dc);
    std::mt19937_64 same(5);
    const cffdi::ControlScore first = fresh.score_control(x, covariance, u, sun, same);
    std::mt19937_64 other(9);
    fresh.step(elsewhere, covariance, Eigen::Vector3d(0.0, 0.0, -0.01), observed, sun, other);
    std::mt19937_64 again(5);
    const cffdi::ControlScore after = fresh.score_control(x, covariance, u, sun, again);
    for (Eigen::Index j = 0; j < 3; ++j) {
      EXPECT_EQ(first.fault_ei[j], s.fault_ei[j]) << levels << " " << j;
      EXPECT_EQ(after.fault_ei[j], s.fault_ei[j]) << levels << " " << j;
    }
    EXPECT_EQ(fresh.effect_distribution().mixture.components.size(),
              levels > 0 ? 5u : 1u);
  }
}

TEST_F(DiagnoserPlannerTests, PlansWithTheDiagnosersEiDeterministically) {
  Diagnoser d = diagnoser();
  PlannerConfig c;
  c.depth = 2;
  c.simulations = 12;
  c.hold_frames = 2;
  c.seed = 9;
  MctsPlanner a(c, controller);
  MctsPlanner b(c, controller);
  const Plan pa = a.plan(d, x, covariance, sun);
  const Plan pb = b.plan(d, x, covariance, sun);
  EXPECT_EQ(pa.best, pb.best);
  EXPECT_EQ(pa.value, pb.value);
  ASSERT_EQ(a.node_count(), b.node_count());
  for (int i = 0; i < a.node_count(); ++i) {
    EXPECT_EQ(a.node(i).ei, b.node(i).ei) << i;
    EXPECT_EQ(a.node(i).visits, b.node(i).visits) << i;
  }
  EXPECT_GE(pa.best, 0);
  EXPECT_TRUE(std::isfinite(pa.value));
  for (int ch : a.node(0).children) EXPECT_GT(a.node(ch).ei, 0.0);
  // Weights of the wrong size are refused before the search.
  EXPECT_THROW(a.plan(d, x, covariance, sun, {}, Eigen::VectorXd::Ones(2) / 2.0),
               InvalidArgument);
}

}  // namespace
