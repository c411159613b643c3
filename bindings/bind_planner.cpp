// Active FDI: the MCTS-UCB planner of Algorithm 1 (planner.h).
#include <pybind11/stl.h>

#include <cstdint>
#include <optional>
#include <string>
#include <sstream>
#include <vector>

#include "arguments.h"
#include "cffdi/planner.h"

namespace py = pybind11;
using cffdi::Diagnoser;
using cffdi::InvalidArgument;
using cffdi::MctsPlanner;
using cffdi::NadirPointingController;
using cffdi::Plan;
using cffdi::PlanNode;
using cffdi::PlannerConfig;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::BusyGuard;
using cffdi::bindings::dynamic_vector_arg;
using cffdi::bindings::matrix_arg;
using cffdi::bindings::rows_arg;
using cffdi::bindings::validated_setter;
using cffdi::bindings::vector_arg;

namespace {

using Torques = Eigen::Matrix<double, Eigen::Dynamic, 3>;

Torques perturbations_arg(const py::handle& obj) { return rows_arg<3>(obj, "perturbations"); }

// pybind11 would refuse a negative or oversized int with a generic TypeError.
std::uint64_t seed_arg(const py::handle& obj) {
  if (!py::isinstance<py::int_>(obj) || py::isinstance<py::bool_>(obj)) {
    throw InvalidArgument("argument 'seed': expected an integer in [0, 2**64), got " +
                          std::string(py::repr(obj)));
  }
  const py::int_ seed = py::reinterpret_borrow<py::int_>(obj);
  if (seed < py::int_(0) || seed >= py::int_(1).attr("__lshift__")(64)) {
    throw InvalidArgument("argument 'seed': expected an integer in [0, 2**64), got " +
                          std::string(py::str(seed)));
  }
  return seed.cast<std::uint64_t>();
}

py::tuple config_state(const PlannerConfig& c) {
  return py::make_tuple(c.depth, c.simulations, c.time_budget_ms, c.exploration, c.discount,
                        c.widening, c.tracking_weight, c.tracking_tolerance, c.hold_frames,
                        c.perturbations, c.seed);
}

PlannerConfig config_from_state(const py::tuple& t) {
  PlannerConfig c;
  c.depth = t[0].cast<int>();
  c.simulations = t[1].cast<int>();
  c.time_budget_ms = t[2].cast<double>();
  c.exploration = t[3].cast<double>();
  c.discount = t[4].cast<double>();
  c.widening = t[5].cast<double>();
  c.tracking_weight = t[6].cast<double>();
  c.tracking_tolerance = t[7].cast<double>();
  c.hold_frames = t[8].cast<int>();
  c.perturbations = perturbations_arg(t[9]);
  c.seed = seed_arg(t[10]);
  c.validate();
  return c;
}

constexpr const char* kPlanDoc = R"doc(One plan at the EKF belief; releases the GIL.

Runs the MCTS with the reward EI_w - lambda P: the Diagnoser's score_control at each edge's
scored frame (the EI a step there would report, against that belief's ED), with the root's
weights at every depth (planner.h). Advances the plan counter of the common random numbers.

Parameters
----------
diagnoser : Diagnoser
    Scores the edges; its weights are the root's unless `weights` is given. Its ED is the last
    edge's afterwards.
x_estimate : (13,) array_like
    The EKF's estimate at the FDI step, [p, v, q, omega].
covariance : (12, 12) array_like
    Its covariance over the tangent space.
sun_direction : (3,) array_like
    Towards the sun, asteroid frame.
consecutive_rejections : int
    Poses the pipeline's EKF gate rejected in a row (kept through the tree).
clutter_density_per_px2 : float
    Detections the association left unmatched, per square pixel (kept through the tree).
weights : (M,) array_like, optional
    Weights of the faults (>= 0, summing to 1); None takes diagnoser.passive.weights.
frames_since_correction : int
    Frames in a row without a pose correcting the filter (kept through the tree).
error_covariance : (12, 12) array_like, optional
    The covariance of the estimate's error at the root (PerceptionPipeline.error_covariance);
    deeper nodes use their predicted covariance. None: `covariance`.

Returns
-------
Plan
    u* and the torque to apply, saturate(nominal torque + u*).
)doc";

}  // namespace

void bind_planner(py::module_& m) {
  m.def(
      "admissible_perturbations",
      [](const ArrayLike& max_torque_nm, int levels) {
        return cffdi::admissible_perturbations(vector_arg<3>(max_torque_nm, "max_torque_nm"),
                                               levels);
      },
      py::arg("max_torque_nm"), py::arg("levels") = 2,
      R"doc(The paper's admissible perturbations, (1 + 4 levels, 3), N m.

0, then +-(l / levels) a_x about x_C and +-(l / levels) a_z about z_C for l = levels..1, a the
wheels' limit; y stays zero, kept for pointing. levels = 2 gives {0, +-a, +-a/2} on x and z.

Parameters
----------
max_torque_nm : (3,) array_like
    The wheels' limit per axis (SpacecraftParams.max_torque_nm); x and z must be > 0.
levels : int
    Magnitudes per direction (>= 1).
)doc");

  const PlannerConfig defaults;
  py::class_<PlannerConfig>(m, "PlannerConfig", R"doc(Settings of the MCTS planner (planner.h).

Its defaults are the library's, chosen by benchmarks/bench_planner.py. Every setter and the
unpickling run validate(), so a refused value changes nothing.
)doc")
      .def(py::init([](int depth, int simulations, double time_budget_ms, double exploration,
                       double discount, double widening, double tracking_weight,
                       double tracking_tolerance, int hold_frames,
                       const py::object& perturbations, const py::object& seed) {
             PlannerConfig c;
             c.depth = depth;
             c.simulations = simulations;
             c.time_budget_ms = time_budget_ms;
             c.exploration = exploration;
             c.discount = discount;
             c.widening = widening;
             c.tracking_weight = tracking_weight;
             c.tracking_tolerance = tracking_tolerance;
             c.hold_frames = hold_frames;
             if (!perturbations.is_none()) c.perturbations = perturbations_arg(perturbations);
             c.seed = seed_arg(seed);
             c.validate();
             return c;
           }),
           py::kw_only(), py::arg("depth") = defaults.depth,
           py::arg("simulations") = defaults.simulations,
           py::arg("time_budget_ms") = defaults.time_budget_ms,
           py::arg("exploration") = defaults.exploration, py::arg("discount") = defaults.discount,
           py::arg("widening") = defaults.widening,
           py::arg("tracking_weight") = defaults.tracking_weight,
           py::arg("tracking_tolerance") = defaults.tracking_tolerance,
           py::arg("hold_frames") = defaults.hold_frames, py::arg("perturbations") = py::none(),
           py::arg("seed") = defaults.seed,
           R"doc(Parameters
----------
depth : int
    k, tree levels below the root (>= 1).
simulations : int
    Simulations per plan (>= 1); the node pool holds simulations + 1 nodes.
time_budget_ms : float
    Wall clock per plan (anytime, at least one simulation runs); 0: none.
exploration : float
    c of UCB (>= 0), on Q normalised to [0, 1] by the range seen in the search.
discount : float
    gamma, in (0, 1].
widening : float
    alpha of progressive widening, in (0, 1]: a node gets children while fewer than ceil(N^alpha).
tracking_weight : float
    lambda of the tracking penalty (>= 0), nats per unit of |x - x_d|.
tracking_tolerance : float
    epsilon of the tracking penalty (>= 0).
hold_frames : int
    Frames a tree edge holds its control (>= 1); the last one is scored.
perturbations : (K, 3) array_like, optional
    U, added to the nominal torque (body frame, N m), K >= 1; None keeps
    admissible_perturbations of the default wheels' limit.
seed : int
    Seed of the planner's generators, in [0, 2**64).
)doc")
      .def_property(
          "depth", [](const PlannerConfig& c) { return c.depth; },
          validated_setter(&PlannerConfig::depth), "k, tree levels below the root (>= 1).")
      .def_property(
          "simulations", [](const PlannerConfig& c) { return c.simulations; },
          validated_setter(&PlannerConfig::simulations), "Simulations per plan (>= 1).")
      .def_property(
          "time_budget_ms", [](const PlannerConfig& c) { return c.time_budget_ms; },
          validated_setter(&PlannerConfig::time_budget_ms), "Wall clock per plan, ms; 0: none.")
      .def_property(
          "exploration", [](const PlannerConfig& c) { return c.exploration; },
          validated_setter(&PlannerConfig::exploration), "c of UCB (>= 0).")
      .def_property(
          "discount", [](const PlannerConfig& c) { return c.discount; },
          validated_setter(&PlannerConfig::discount), "gamma, in (0, 1].")
      .def_property(
          "widening", [](const PlannerConfig& c) { return c.widening; },
          validated_setter(&PlannerConfig::widening), "alpha of progressive widening, in (0, 1].")
      .def_property(
          "tracking_weight", [](const PlannerConfig& c) { return c.tracking_weight; },
          validated_setter(&PlannerConfig::tracking_weight), "lambda of the penalty (>= 0).")
      .def_property(
          "tracking_tolerance", [](const PlannerConfig& c) { return c.tracking_tolerance; },
          validated_setter(&PlannerConfig::tracking_tolerance), "epsilon of the penalty (>= 0).")
      .def_property(
          "hold_frames", [](const PlannerConfig& c) { return c.hold_frames; },
          validated_setter(&PlannerConfig::hold_frames), "Frames an edge holds its control.")
      .def_property(
          "perturbations", [](const PlannerConfig& c) { return c.perturbations; },
          validated_setter(&PlannerConfig::perturbations, perturbations_arg),
          "U, (K, 3), N m, added to the nominal torque.")
      .def_property(
          "seed", [](const PlannerConfig& c) { return c.seed; },
          [](PlannerConfig& c, const py::object& seed) { c.seed = seed_arg(seed); },
          "Seed of the planner's generators, in [0, 2**64).")
      .def("validate", &PlannerConfig::validate,
           "Raise CffdiError naming the field that is out of range.")
      .def(cffdi::bindings::checked_state_pickle("PlannerConfig", 11, &config_state,
                                                 &config_from_state))
      .def("__repr__", [](const PlannerConfig& c) {
        std::ostringstream s;
        s << "PlannerConfig(depth=" << c.depth << ", simulations=" << c.simulations
          << ", time_budget_ms=" << c.time_budget_ms << ", exploration=" << c.exploration
          << ", discount=" << c.discount << ", widening=" << c.widening
          << ", tracking_weight=" << c.tracking_weight
          << ", tracking_tolerance=" << c.tracking_tolerance
          << ", hold_frames=" << c.hold_frames << ", perturbations=" << c.perturbations.rows()
          << ", seed=" << c.seed << ")";
        return s.str();
      });

  py::class_<PlanNode>(m, "PlanNode", "One node of the search tree (a copy), reached by its edge.")
      .def_readonly("parent", &PlanNode::parent, "Index of the parent node; -1 for the root.")
      .def_readonly("perturbation", &PlanNode::perturbation,
                    "The edge's row of the perturbations; -1 for the root.")
      .def_readonly("depth", &PlanNode::depth, "0 for the root.")
      .def_readonly("visits", &PlanNode::visits, "N(h, u), simulations through the edge.")
      .def_readonly("q", &PlanNode::q, "Q(h, u), the mean discounted return through the edge.")
      .def_readonly("reward", &PlanNode::reward, "EI_w - lambda P of the edge (cached).")
      .def_readonly("ei", &PlanNode::ei, "EI_w of the edge.")
      .def_readonly("penalty", &PlanNode::penalty, "P of the edge.")
      .def_readonly("rollout", &PlanNode::rollout,
                    "The rollout's discounted return from this node (cached).")
      .def_readonly("evaluated", &PlanNode::evaluated, "The edge's reward is computed.")
      .def_readonly("expanded", &PlanNode::expanded, "A simulation has reached the node.")
      .def_readonly("torque", &PlanNode::torque,
                    "The torque applied over the edge's scored frame, (3,), N m.")
      .def_readonly("estimate", &PlanNode::estimate, "The predicted estimate after the edge, (13,).")
      .def_readonly("covariance", &PlanNode::covariance, "Its covariance, (12, 12).")
      .def_readonly("children", &PlanNode::children,
                    "Indices of the child nodes, in the order they were added.")
      .def("__repr__", [](const PlanNode& n) {
        std::ostringstream o;
        o << "PlanNode(depth=" << n.depth << ", perturbation=" << n.perturbation
          << ", visits=" << n.visits << ", q=" << n.q << ", children=" << n.children.size()
          << ")";
        return o.str();
      });

  py::class_<Plan>(m, "Plan", "What one plan chose.")
      .def_readonly("best", &Plan::best, "Row of the perturbations of u* (the root's best Q).")
      .def_readonly("perturbation", &Plan::perturbation, "u*, (3,), N m.")
      .def_readonly("torque", &Plan::torque,
                    "saturate(nominal torque at the estimate + u*), (3,), N m: the torque to apply.")
      .def_readonly("value", &Plan::value, "Q of u*.")
      .def_readonly("simulations", &Plan::simulations, "Simulations run.")
      .def_readonly("nodes", &Plan::nodes, "Nodes in the tree, the root included.")
      .def_readonly("edges", &Plan::edges,
                    "Edges scored (reward calls): a rollout's edges count once, however many "
                    "prior-control children take them.")
      .def_readonly("elapsed_ms", &Plan::elapsed_ms, "Wall clock of the plan, ms.")
      .def_readonly("timed_out", &Plan::timed_out,
                    "The wall-clock budget ended the search before the simulations did.")
      .def("__repr__", [](const Plan& p) {
        std::ostringstream o;
        o << "Plan(best=" << p.best << ", value=" << p.value << ", simulations=" << p.simulations
          << ", nodes=" << p.nodes << ", edges=" << p.edges << ", elapsed_ms=" << p.elapsed_ms
          << ")";
        return o.str();
      });

  py::class_<MctsPlanner>(m, "MctsPlanner", R"doc(Active FDI (AF): MCTS-UCB over the admissible perturbations (planner.h).

Each tree edge holds a perturbation of the nominal controller for hold_frames frames of the
EKF's prediction; its reward is the Diagnoser's EI_w of the last frame minus lambda times the
tracking penalty. Deterministic from the seed and the plan counter. Not thread-safe: one
planner per thread (a call while another thread's plan runs raises CffdiError).
)doc")
      .def(py::init<const PlannerConfig&, const NadirPointingController&>(), py::arg("config"),
           py::arg("controller"),
           R"doc(Parameters
----------
config : PlannerConfig
controller : NadirPointingController
    The nominal controller: its torque is the prior control, its reference the tracking target.
)doc")
      .def(
          "plan",
          [](MctsPlanner& planner, Diagnoser& diagnoser, const ArrayLike& x,
             const ArrayLike& covariance, const ArrayLike& sun, int consecutive_rejections,
             double clutter_density_per_px2, const py::object& weights,
             int frames_since_correction, const py::object& error_covariance) {
            const cffdi::State estimate = vector_arg<13>(x, "x_estimate");
            const Eigen::Matrix<double, 12, 12> p = matrix_arg<12, 12>(covariance, "covariance");
            const Eigen::Vector3d s = vector_arg<3>(sun, "sun_direction");
            std::optional<Eigen::VectorXd> w;
            if (!weights.is_none()) w = dynamic_vector_arg(weights, "weights");
            const cffdi::PipelineHistory history = cffdi::bindings::history_arg(
                consecutive_rejections, clutter_density_per_px2, frames_since_correction,
                error_covariance);
            const BusyGuard busy(&planner, "MctsPlanner");
            const BusyGuard busy_diagnoser(&diagnoser, "Diagnoser");
            py::gil_scoped_release release;
            return planner.plan(diagnoser, estimate, p, s, history, w);
          },
          py::arg("diagnoser"), py::arg("x_estimate"), py::arg("covariance"),
          py::arg("sun_direction"), py::arg("consecutive_rejections") = 0,
          py::arg("clutter_density_per_px2") = 0.0, py::arg("weights") = py::none(),
          py::arg("frames_since_correction") = 0, py::arg("error_covariance") = py::none(),
          kPlanDoc)
      .def(
          "tree",
          [](const MctsPlanner& planner) {
            const BusyGuard busy(&planner, "MctsPlanner");
            std::vector<PlanNode> nodes;
            nodes.reserve(static_cast<std::size_t>(planner.node_count()));
            for (int i = 0; i < planner.node_count(); ++i) nodes.push_back(planner.node(i));
            return nodes;
          },
          "The last plan's tree as a list of PlanNode copies, the root first; empty before.")
      .def(
          "node",
          [](const MctsPlanner& planner, int index) {
            const BusyGuard busy(&planner, "MctsPlanner");
            return planner.node(index);
          },
          py::arg("index"), "A copy of node `index` of the last plan's tree (0: the root).")
      .def_property_readonly("node_count", &MctsPlanner::node_count,
                             "Nodes in the last plan's tree; 0 before the first plan.")
      .def_property_readonly("capacity", &MctsPlanner::capacity,
                             "Size of the node pool, simulations + 1.")
      .def_property_readonly("plans", &MctsPlanner::plans,
                             "Plans made since construction or reset().")
      .def_property_readonly(
          "config", [](const MctsPlanner& p) { return p.config(); }, "The PlannerConfig (a copy).")
      .def(
          "reset",
          [](MctsPlanner& planner) {
            const BusyGuard busy(&planner, "MctsPlanner");
            planner.reset();
          },
          "Sets the plan counter back to 0, so the next plans repeat those of a new planner.")
      .def("__repr__", [](const MctsPlanner& p) {
        std::ostringstream o;
        o << "MctsPlanner(depth=" << p.config().depth
          << ", simulations=" << p.config().simulations
          << ", hold_frames=" << p.config().hold_frames
          << ", perturbations=" << p.config().perturbations.rows() << ", plans=" << p.plans()
          << ")";
        return o.str();
      });
}
