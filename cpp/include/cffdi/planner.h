// Active fault detection and isolation (AF): the MCTS-UCB planner of the paper's Algorithm 1,
// which solves the causal bandit of eq. (ustar),
//   u* = argmax_{u in U} EI_w(u) - λ P(u),   P(u) = max(0, |x ⊖ x_d| - ε),
// over a horizon of k tree levels with progressive widening over the admissible set U.
//
// Controls. U is a set of perturbations of the nominal attitude controller (control.h), body
// frame = camera frame, N m: the torque applied over a frame at an estimate x̂ is
//   saturate(NadirPointingController::torque(x̂) + δu)            (Dynamics::saturate),
// so δu = 0 is the prior control the rollouts use (the paper's "rollouts based on prior control
// inputs"; a rollout's edges are those of U's zero row, or of no row when U has none) and the
// nominal pointing keeps acting under every perturbation. The paper perturbs
// the camera's x and z axes and keeps y for pointing: admissible_perturbations builds that set.
//
// One tree edge holds its perturbation for hold_frames frames: the belief (x̂, P) goes through
// hold_frames - 1 frames of the EKF's prediction (CounterfactualSampler::predict_belief, the
// nominal torque recomputed at each frame's predicted estimate) and the last frame is scored.
// One frame is too short for a control to tell: the largest wheel torque moves the rate by
// 2.5e-3 rad/s in a frame, and at a mild dynamic-scene state that changes EI_w by at most 0.3%,
// about its Monte Carlo noise, against up to 4.5% held five frames (PlannerConfig). The edge's
// child holds the belief after all hold_frames frames.
//
// Reward of an edge, R = EI_w(u') - λ P(u'):
//   EI_w    Diagnoser::score_control at the scored frame's belief and applied torque: the EI a
//           step there would report, against the ED of that belief (δ_0 at the applied torque,
//           or the mixture over the Diagnoser's admissible torques when it has some). One ED
//           fitted at the root would be no baseline a few frames ahead, where the control has
//           moved every hypothesis' draws from it (diagnoser.h);
//   weights the root's (the Diagnoser's current weights, or the caller's) at every depth: the
//           paper's w' inside the tree is not defined further, and a Bayes update needs an
//           observation the tree does not have;
//   P       on the predicted estimate x' after the edge, with x_d = reference(x') of the
//           nominal controller, the norm of cffdi.episode.tracking_error (attitude and rate).
// Common random numbers: the reward of any edge at depth d (the parent's depth, 0..k-1),
// in the tree or in a rollout, draws from a generator seeded from (seed, plan counter, d), so
// siblings differ by their control and not by their draws, and the planner's own randomness
// (the widening order) comes from another stream. A node's reward and its rollout's return are
// computed once and cached: a revisit costs nothing, a rollout's edges are the very edges of
// the prior-control children below its node (the same belief, torque and generator), which
// take them instead of scoring them again, and the search is deterministic from the seed and
// the plan counter.
//
// Search (Algorithm 1, with these choices):
//   visits   N of a node is N(parent, u) of its edge; the root's is the simulations run;
//   widening before each descent from a node, a new child is added while its children number
//            fewer than min(|U|, ceil(N^α)), N the descents from the node this one included,
//            drawn from U without replacement (a per-node random order); so after N descents
//            a node has min(|U|, ceil(N^α)) children;
//   selection argmax over children of Q̃ + c sqrt(ln n_h / N(h, u)), unvisited children first
//            (in the order they were added); Q̃ is Q normalised to [0, 1] by the smallest and
//            largest Q seen in this search, so that c does not depend on the scale of EI,
//            which varies by orders of magnitude between states and weights;
//   new node the first simulation that reaches a node below depth k returns the rollout's
//            discounted return from it, k - d edges of the prior control;
//   depth k  a node at depth k is a leaf: its edge's reward counts, nothing below it;
//   result   u* = the root child with the highest Q (ties: the first added).
// Budget: `simulations` (>= 1) always, and optionally a wall-clock budget after which no new
// simulation starts (at least one runs). The node pool holds simulations + 1 nodes, allocated
// in the constructor (a simulation adds at most one node: a new child is unvisited and so is
// selected at once); the tree allocates nothing during a plan, and what an edge allocates is
// the sampler's and the EI's (draw matrices, small fits).
//
// Cost. A new node at depth d costs its edge (hold_frames predictions, one score_control:
// sample_all over δ0..δM, and K further δ0 calls when the Diagnoser has K admissible torques)
// and, below depth k, its rollout's k - d edges; the prior-control child of a node costs
// nothing, nor does its rollout. benchmarks/bench_planner.py measures a plan.
// Not thread-safe: one planner (and one Diagnoser) per thread.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <random>
#include <utility>
#include <vector>

#include "cffdi/control.h"
#include "cffdi/diagnoser.h"
#include "cffdi/dynamics.h"
#include "cffdi/geometry.h"
#include "cffdi/pipeline.h"

namespace cffdi {

// The paper's admissible perturbations: 0, then ±(l / levels) a_x about x_C and ±(l / levels)
// a_z about z_C for l = levels..1, a the wheels' limit max_torque_nm, y zero (kept for
// pointing): 1 + 4 levels rows. levels = 2 gives {0, ±a/2, ±a} on x and on z. Throws
// InvalidArgument for levels < 1 or a limit that is not finite and > 0 on x and z.
Eigen::Matrix<double, Eigen::Dynamic, 3> admissible_perturbations(
    const Eigen::Vector3d& max_torque_nm, int levels = 2);

struct PlannerConfig {
  // The default budget is measured (benchmarks/bench_planner.py, one core, the mild
  // dynamic-scene case at 30 draws per hypothesis): an edge costs about 2.7 ms, almost all of
  // it score_control's sample_all over δ0..δ3 (2.3 ms; the four frames of the EKF's prediction
  // 0.4 ms). Within the 100 ms of an FDI step that is a few dozen edges at most: one level over
  // the nine perturbations (depth 1, 9 simulations, α = 1 scores each once: about 22 ms a
  // plan), not two (a second level costs an edge per node and one per rollout that no
  // prior-control child shares; depth 3 with 256 simulations scores about 205 edges, 0.5 s).
  // hold_frames 5: at that state, with δ1 and
  // δ3 equally weighted, a torque about x held five frames costs 3.5e3-4.1e3 of 9.6e3 nats
  // (paired standard errors 0.5e3-0.7e3), which the plan avoids; on the seeds 300-349 of the
  // six fault cases a hold of one frame did no better in any case (docs/active.md).
  int depth = 1;             // k, tree levels below the root
  int simulations = 9;       // simulations per plan (>= 1), and the node pool's size - 1
  double time_budget_ms = 0.0;  // wall clock per plan, anytime; 0: none
  double exploration = 0.7;  // c of UCB, on Q normalised to [0, 1]
  double discount = 1.0;     // γ in (0, 1]
  double widening = 1.0;     // α in (0, 1]: children < ceil(N^α)
  // λ (nats per unit of |x ⊖ x_d|, rad and rad/s) and ε of the tracking penalty. A held rate of
  // 0.05 rad/s past the tolerance costs λ 0.05 = 50 nats, against the thousands of nats a
  // revealing control adds in the dynamic-scene case: the penalty breaks ties between
  // controls that tell little, and does not veto one that tells much.
  double tracking_weight = 1e3;
  double tracking_tolerance = 0.02;
  int hold_frames = 5;  // frames a tree edge holds its control (>= 1)
  // U, K x 3 (body frame, N m), K >= 1.
  Eigen::Matrix<double, Eigen::Dynamic, 3> perturbations =
      admissible_perturbations(SpacecraftParams{}.max_torque_nm);
  std::uint64_t seed = 0;

  // Throws InvalidArgument naming the field that is out of range.
  void validate() const;
};

// One node of the search tree: the history h + [u], reached by the edge from its parent.
struct PlanNode {
  int parent = -1;        // index of the parent node; -1 for the root
  int perturbation = -1;  // the edge's row of U; -1 for the root
  int depth = 0;          // 0 for the root
  int visits = 0;         // N(h + [u]) = N(h, u)
  double q = 0.0;         // Q(h, u), the mean discounted return through the edge
  double reward = 0.0;    // R = EI_w - λ P of the edge (cached)
  double ei = 0.0;        // its EI_w
  double penalty = 0.0;   // its P
  double rollout = 0.0;   // the rollout's return from this node (cached), 0 at depth k
  bool evaluated = false;  // the edge's reward and belief are computed
  bool expanded = false;   // a simulation has reached the node (its rollout is done)
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();  // applied over the edge's scored frame
  State estimate = State::Zero();                   // the belief after the edge
  Eigen::Matrix<double, 12, 12> covariance = Eigen::Matrix<double, 12, 12>::Zero();
  std::vector<int> children;  // node indices, in the order they were added
};

struct Plan {
  int best = -1;  // row of U of u*, the root child with the highest Q
  Eigen::Vector3d perturbation = Eigen::Vector3d::Zero();  // U[best]
  // saturate(nominal torque at the root estimate + perturbation), to apply now.
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();
  double value = 0.0;  // Q of u*
  int simulations = 0;  // simulations run
  int nodes = 0;        // nodes in the tree, the root included
  int edges = 0;        // edges scored (reward calls): the search's cost
  double elapsed_ms = 0.0;
  bool timed_out = false;  // the wall-clock budget ended the search before `simulations`
};

// What a reward sees of one edge: the belief of its scored frame, the torque applied over it,
// which control it is and the generator of its depth.
struct EdgeQuery {
  const State& estimate;
  const Eigen::Matrix<double, 12, 12>& covariance;
  const Eigen::Vector3d& torque;
  int perturbation;  // row of U (a rollout's: U's zero row); -1: a rollout where U has none
  int depth;         // the parent's depth, 0..k-1
  std::mt19937_64& rng;
};

// EI_w of an edge (the planner subtracts λ P itself).
using EdgeReward = std::function<double(const EdgeQuery&)>;
// The belief one frame later under a torque held over it.
using BeliefPrediction = std::function<std::pair<State, Eigen::Matrix<double, 12, 12>>(
    const State&, const Eigen::Matrix<double, 12, 12>&, const Eigen::Vector3d&)>;

class MctsPlanner {
 public:
  // Throws InvalidArgument for an invalid config.
  MctsPlanner(const PlannerConfig& config, const NadirPointingController& controller);

  // One plan at the EKF belief (x̂, P) at the FDI step: searches with the Diagnoser's EI of
  // each edge's scored frame as the reward (see the header comment). `weights`
  // (M values) replace the Diagnoser's current weights. The history is the pipeline's at the
  // root and is kept through the tree. Advances the plan counter. Throws InvalidArgument for a
  // belief or covariance that is not finite and the Diagnoser's and sampler's errors.
  Plan plan(Diagnoser& diagnoser, const State& estimate,
            const Eigen::Matrix<double, 12, 12>& covariance, const Eigen::Vector3d& sun,
            const PipelineHistory& history = {},
            const std::optional<Eigen::VectorXd>& weights = std::nullopt);

  // The same search with a given reward and belief prediction (e.g. a known bandit in a test).
  Plan plan(const State& estimate, const Eigen::Matrix<double, 12, 12>& covariance,
            const BeliefPrediction& predict, const EdgeReward& reward);

  const PlannerConfig& config() const { return config_; }
  const NadirPointingController& controller() const { return controller_; }
  // The last plan's tree: node(0) is the root; node_count() == 0 before the first plan.
  int node_count() const { return node_count_; }
  const PlanNode& node(int index) const;
  int capacity() const { return static_cast<int>(nodes_.size()); }
  // Plans made since construction or reset(): the counter of the common random numbers.
  std::uint64_t plans() const { return plans_; }
  void reset() { plans_ = 0; }

 private:
  // What evaluate_edge gives for one edge.
  struct EdgeOutcome {
    double reward = 0.0, ei = 0.0, penalty = 0.0;
    Eigen::Vector3d torque = Eigen::Vector3d::Zero();
    State next = State::Zero();
    Eigen::Matrix<double, 12, 12> next_covariance = Eigen::Matrix<double, 12, 12>::Zero();
  };
  double simulate(int node);
  // The discounted return of the prior control from node `index` to depth k, scoring only the
  // edges its prior_edges_ lacks.
  double rollout(int index);
  // Holds perturbation `row` (-1: none) for hold_frames from the belief; the reward's inputs
  // and the belief after the edge.
  EdgeOutcome evaluate_edge(const State& estimate,
                            const Eigen::Matrix<double, 12, 12>& covariance, int row, int depth);
  // A child's edge from its outcome.
  static void set_edge(PlanNode& child, const EdgeOutcome& e);
  Eigen::Vector3d applied_torque(const State& estimate, int row) const;
  int add_child(int parent);
  int select(int node) const;
  std::mt19937_64 depth_generator(int depth) const;

  PlannerConfig config_;
  NadirPointingController controller_;
  std::vector<PlanNode> nodes_;  // the pool, capacity simulations + 1
  std::vector<int> order_;       // per node, the order in which U's rows become children
  // Per node, the prior control's edges from its belief, at depths depth..k-1, that a rollout
  // scored: the node's prior-control child is the first of them and that child's rollout the
  // rest, so neither is scored again. Reserved for k edges each in the constructor.
  std::vector<std::vector<EdgeOutcome>> prior_edges_;
  int prior_row_ = -1;  // the row of U that is exactly zero (the prior control); -1: none
  int node_count_ = 0;
  int edges_ = 0;  // edges the current plan has scored
  std::uint64_t plans_ = 0;
  double q_min_ = 0.0, q_max_ = 0.0;
  std::mt19937_64 widening_rng_;
  // The current plan's model, valid during a search.
  const BeliefPrediction* predict_ = nullptr;
  const EdgeReward* reward_ = nullptr;
};

}  // namespace cffdi
