#include "cffdi/planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "cffdi/error.h"

namespace cffdi {

namespace {

using Covariance = Eigen::Matrix<double, 12, 12>;

// splitmix64's finaliser: decorrelates seeds that differ in a few low bits (plan counters,
// depths), which std::mt19937_64 seeded directly would not.
std::uint64_t mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t plan, std::uint64_t stream) {
  return mix(mix(mix(seed) ^ plan) ^ stream);
}

// Streams of one plan: the depths' rewards 0..k-1, and the widening order.
constexpr std::uint64_t kWideningStream = 0xffffffffULL;

// min(|U|, ceil(n^α)), with a margin so that n^α of a perfect power (4^0.5) is not rounded up
// by the last bit of pow.
int widening_limit(int descents, double alpha, int arms) {
  const double allowed = std::ceil(std::pow(static_cast<double>(descents), alpha) - 1e-9);
  return std::min(arms, static_cast<int>(allowed));
}

PlannerConfig validated(const PlannerConfig& config) {
  config.validate();
  return config;
}

void check_belief(const State& estimate, const Covariance& covariance) {
  CFFDI_CHECK(estimate.allFinite(), "estimate: contains NaN or infinity");
  CFFDI_CHECK(covariance.allFinite(), "covariance: contains NaN or infinity");
}

}  // namespace

Eigen::Matrix<double, Eigen::Dynamic, 3> admissible_perturbations(
    const Eigen::Vector3d& max_torque_nm, int levels) {
  CFFDI_CHECK(levels >= 1, "levels must be >= 1, got " << levels);
  for (int axis : {0, 2}) {
    CFFDI_CHECK(std::isfinite(max_torque_nm[axis]) && max_torque_nm[axis] > 0.0,
                "max_torque_nm[" << axis << "] must be finite and > 0, got "
                                 << max_torque_nm[axis]);
  }
  Eigen::Matrix<double, Eigen::Dynamic, 3> u =
      Eigen::Matrix<double, Eigen::Dynamic, 3>::Zero(1 + 4 * levels, 3);
  int row = 1;
  for (int axis : {0, 2}) {
    for (int l = levels; l >= 1; --l) {
      const double a = max_torque_nm[axis] * static_cast<double>(l) / levels;
      u(row++, axis) = a;
      u(row++, axis) = -a;
    }
  }
  return u;
}

void PlannerConfig::validate() const {
  CFFDI_CHECK(depth >= 1, "depth must be >= 1, got " << depth);
  CFFDI_CHECK(simulations >= 1, "simulations must be >= 1, got " << simulations);
  CFFDI_CHECK(std::isfinite(time_budget_ms) && time_budget_ms >= 0.0,
              "time_budget_ms must be finite and >= 0 (0: none), got " << time_budget_ms);
  CFFDI_CHECK(std::isfinite(exploration) && exploration >= 0.0,
              "exploration must be finite and >= 0, got " << exploration);
  CFFDI_CHECK(std::isfinite(discount) && discount > 0.0 && discount <= 1.0,
              "discount must lie in (0, 1], got " << discount);
  CFFDI_CHECK(std::isfinite(widening) && widening > 0.0 && widening <= 1.0,
              "widening must lie in (0, 1], got " << widening);
  CFFDI_CHECK(std::isfinite(tracking_weight) && tracking_weight >= 0.0,
              "tracking_weight must be finite and >= 0, got " << tracking_weight);
  CFFDI_CHECK(std::isfinite(tracking_tolerance) && tracking_tolerance >= 0.0,
              "tracking_tolerance must be finite and >= 0, got " << tracking_tolerance);
  CFFDI_CHECK(hold_frames >= 1, "hold_frames must be >= 1, got " << hold_frames);
  CFFDI_CHECK(perturbations.rows() >= 1,
              "perturbations must hold at least one admissible torque, got none");
  for (Eigen::Index k = 0; k < perturbations.rows(); ++k) {
    CFFDI_CHECK(perturbations.row(k).allFinite(), "perturbations[" << k << "] must be finite");
  }
}

MctsPlanner::MctsPlanner(const PlannerConfig& config, const NadirPointingController& controller)
    : config_(validated(config)), controller_(controller) {
  const auto arms = static_cast<std::size_t>(config_.perturbations.rows());
  const auto capacity = static_cast<std::size_t>(config_.simulations) + 1;
  nodes_.resize(capacity);
  for (auto& n : nodes_) n.children.reserve(arms);
  order_.resize(capacity * arms);
  prior_edges_.resize(capacity);
  for (auto& edges : prior_edges_) edges.reserve(static_cast<std::size_t>(config_.depth));
  for (Eigen::Index k = 0; k < config_.perturbations.rows(); ++k) {
    if ((config_.perturbations.row(k).array() == 0.0).all()) {
      prior_row_ = static_cast<int>(k);
      break;
    }
  }
}

const PlanNode& MctsPlanner::node(int index) const {
  CFFDI_CHECK(index >= 0 && index < node_count_,
              "node: index " << index << " outside the tree of " << node_count_ << " nodes");
  return nodes_[static_cast<std::size_t>(index)];
}

std::mt19937_64 MctsPlanner::depth_generator(int depth) const {
  return std::mt19937_64(
      stream_seed(config_.seed, plans_, static_cast<std::uint64_t>(depth)));
}

Eigen::Vector3d MctsPlanner::applied_torque(const State& estimate, int row) const {
  Eigen::Vector3d u = controller_.torque(estimate);
  if (row >= 0) u += config_.perturbations.row(row).transpose();
  return controller_.dynamics().saturate(u);
}

MctsPlanner::EdgeOutcome MctsPlanner::evaluate_edge(const State& estimate,
                                                    const Covariance& covariance, int row,
                                                    int depth) {
  State x = estimate;
  Covariance p = covariance;
  for (int f = 1; f < config_.hold_frames; ++f) {
    std::tie(x, p) = (*predict_)(x, p, applied_torque(x, row));
  }
  EdgeOutcome e;
  e.torque = applied_torque(x, row);
  std::mt19937_64 rng = depth_generator(depth);
  e.ei = (*reward_)(EdgeQuery{x, p, e.torque, row, depth, rng});
  ++edges_;
  std::tie(e.next, e.next_covariance) = (*predict_)(x, p, e.torque);
  const double deviation = state_difference(e.next, controller_.reference(e.next)).norm();
  e.penalty = std::max(0.0, deviation - config_.tracking_tolerance);
  e.reward = e.ei - config_.tracking_weight * e.penalty;
  return e;
}

void MctsPlanner::set_edge(PlanNode& child, const EdgeOutcome& e) {
  child.reward = e.reward;
  child.ei = e.ei;
  child.penalty = e.penalty;
  child.torque = e.torque;
  child.estimate = e.next;
  child.covariance = e.next_covariance;
  child.evaluated = true;
}

double MctsPlanner::rollout(int index) {
  const PlanNode& h = nodes_[static_cast<std::size_t>(index)];
  std::vector<EdgeOutcome>& edges = prior_edges_[static_cast<std::size_t>(index)];
  for (int d = h.depth + static_cast<int>(edges.size()); d < config_.depth; ++d) {
    const State& x = edges.empty() ? h.estimate : edges.back().next;
    const Covariance& p = edges.empty() ? h.covariance : edges.back().next_covariance;
    edges.push_back(evaluate_edge(x, p, prior_row_, d));
  }
  double total = 0.0;
  double scale = 1.0;
  for (const EdgeOutcome& e : edges) {
    total += scale * e.reward;
    scale *= config_.discount;
  }
  return total;
}

int MctsPlanner::add_child(int parent) {
  PlanNode& h = nodes_[static_cast<std::size_t>(parent)];
  const auto arms = static_cast<std::size_t>(config_.perturbations.rows());
  const int index = node_count_++;
  PlanNode& c = nodes_[static_cast<std::size_t>(index)];
  c.parent = parent;
  c.perturbation = order_[static_cast<std::size_t>(parent) * arms + h.children.size()];
  c.depth = h.depth + 1;
  c.visits = 0;
  c.q = c.reward = c.ei = c.penalty = c.rollout = 0.0;
  c.evaluated = c.expanded = false;
  c.children.clear();
  prior_edges_[static_cast<std::size_t>(index)].clear();
  // This node's own order of U, drawn now so that the tree does not depend on when it widens.
  int* order = order_.data() + static_cast<std::size_t>(index) * arms;
  std::iota(order, order + arms, 0);
  std::shuffle(order, order + arms, widening_rng_);
  h.children.push_back(index);
  return index;
}

int MctsPlanner::select(int node) const {
  const PlanNode& h = nodes_[static_cast<std::size_t>(node)];
  int descents = 0;
  for (int c : h.children) {
    const int n = nodes_[static_cast<std::size_t>(c)].visits;
    if (n == 0) return c;
    descents += n;
  }
  const double log_n = std::log(static_cast<double>(descents));
  const double range = q_max_ - q_min_;
  int best = -1;
  double best_score = -std::numeric_limits<double>::infinity();
  for (int c : h.children) {
    const PlanNode& child = nodes_[static_cast<std::size_t>(c)];
    const double q = range > 0.0 ? (child.q - q_min_) / range : 0.0;
    const double score =
        q + config_.exploration * std::sqrt(log_n / static_cast<double>(child.visits));
    if (score > best_score) {
      best_score = score;
      best = c;
    }
  }
  return best;
}

double MctsPlanner::simulate(int index) {
  if (nodes_[static_cast<std::size_t>(index)].depth == config_.depth) return 0.0;
  {
    PlanNode& h = nodes_[static_cast<std::size_t>(index)];
    if (!h.expanded) {
      h.expanded = true;
      h.rollout = rollout(index);
      return h.rollout;
    }
    // N(h) of the widening counts the descents from h, this one included: the root's visits
    // count the simulations before this one, another node's include the one that expanded it,
    // which did not descend.
    const int descents = index == 0 ? h.visits + 1 : h.visits;
    const int arms = static_cast<int>(config_.perturbations.rows());
    if (static_cast<int>(h.children.size()) < widening_limit(descents, config_.widening, arms) &&
        node_count_ < capacity()) {
      add_child(index);
    }
  }
  const int c = select(index);
  PlanNode& child = nodes_[static_cast<std::size_t>(c)];
  if (!child.evaluated) {
    const PlanNode& h = nodes_[static_cast<std::size_t>(index)];
    const std::vector<EdgeOutcome>& known = prior_edges_[static_cast<std::size_t>(index)];
    if (child.perturbation == prior_row_ && !known.empty()) {
      set_edge(child, known.front());
      prior_edges_[static_cast<std::size_t>(c)].assign(known.begin() + 1, known.end());
    } else {
      set_edge(child, evaluate_edge(h.estimate, h.covariance, child.perturbation, h.depth));
    }
  }
  const double ret = child.reward + config_.discount * simulate(c);
  child.visits += 1;
  child.q += (ret - child.q) / static_cast<double>(child.visits);
  q_min_ = std::min(q_min_, child.q);
  q_max_ = std::max(q_max_, child.q);
  return ret;
}

Plan MctsPlanner::plan(const State& estimate, const Covariance& covariance,
                       const BeliefPrediction& predict, const EdgeReward& reward) {
  check_belief(estimate, covariance);
  CFFDI_CHECK(static_cast<bool>(predict), "predict: no belief prediction given");
  CFFDI_CHECK(static_cast<bool>(reward), "reward: no reward given");
  const auto start = std::chrono::steady_clock::now();
  predict_ = &predict;
  reward_ = &reward;
  widening_rng_.seed(stream_seed(config_.seed, plans_, kWideningStream));

  const auto arms = static_cast<std::size_t>(config_.perturbations.rows());
  node_count_ = 1;
  edges_ = 0;
  PlanNode& root = nodes_.front();
  root.parent = root.perturbation = -1;
  root.depth = 0;
  root.visits = 0;
  root.q = root.reward = root.ei = root.penalty = root.rollout = 0.0;
  root.evaluated = root.expanded = true;
  root.torque = applied_torque(estimate, -1);
  root.estimate = estimate;
  root.covariance = covariance;
  root.children.clear();
  prior_edges_.front().clear();
  std::iota(order_.begin(), order_.begin() + static_cast<std::ptrdiff_t>(arms), 0);
  std::shuffle(order_.begin(), order_.begin() + static_cast<std::ptrdiff_t>(arms), widening_rng_);
  q_min_ = std::numeric_limits<double>::infinity();
  q_max_ = -std::numeric_limits<double>::infinity();

  Plan out;
  const double budget = config_.time_budget_ms;
  const auto elapsed_ms = [&start] {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
        .count();
  };
  try {
    while (out.simulations < config_.simulations) {
      if (out.simulations > 0 && budget > 0.0 && elapsed_ms() >= budget) {
        out.timed_out = true;
        break;
      }
      simulate(0);
      nodes_.front().visits += 1;
      ++out.simulations;
    }
  } catch (...) {
    predict_ = nullptr;
    reward_ = nullptr;
    ++plans_;
    throw;
  }
  predict_ = nullptr;
  reward_ = nullptr;

  double best_q = -std::numeric_limits<double>::infinity();
  for (int c : nodes_.front().children) {
    const PlanNode& child = nodes_[static_cast<std::size_t>(c)];
    if (child.visits > 0 && child.q > best_q) {
      best_q = child.q;
      out.best = child.perturbation;
    }
  }
  out.value = best_q;
  out.perturbation = config_.perturbations.row(out.best).transpose();
  out.torque = applied_torque(estimate, out.best);
  out.nodes = node_count_;
  out.edges = edges_;
  ++plans_;
  out.elapsed_ms = elapsed_ms();
  return out;
}

Plan MctsPlanner::plan(Diagnoser& diagnoser, const State& estimate, const Covariance& covariance,
                       const Eigen::Vector3d& sun, const PipelineHistory& history,
                       const std::optional<Eigen::VectorXd>& weights) {
  check_belief(estimate, covariance);
  const Eigen::VectorXd w = weights.has_value() ? *weights : diagnoser.passive().weights();
  CFFDI_CHECK(w.size() == diagnoser.fault_count(),
              "weights: expected " << diagnoser.fault_count() << " values (one per fault), got "
                                   << w.size());
  CFFDI_CHECK(w.allFinite() && (w.array() >= 0.0).all() && std::abs(w.sum() - 1.0) <= 1e-9,
              "weights: must be finite, >= 0 and sum to 1");

  const CounterfactualSampler& sampler = diagnoser.sampler();
  const BeliefPrediction predict = [&sampler](const State& x, const Covariance& p,
                                              const Eigen::Vector3d& u) {
    return sampler.predict_belief(x, p, {u});
  };
  // Beyond the first frame the belief is the filter's prediction, with only its own covariance
  // propagated: the estimate's error covariance of k-1 holds at the root alone.
  PipelineHistory ahead = history;
  ahead.error_covariance.reset();
  const EdgeReward reward = [&diagnoser, &sun, &history, &ahead, &w](const EdgeQuery& q) {
    const PipelineHistory& known = q.depth == 0 ? history : ahead;
    return diagnoser.score_control(q.estimate, q.covariance, q.torque, sun, q.rng, known, w).ei;
  };
  return plan(estimate, covariance, predict, reward);
}

}  // namespace cffdi
