// The FDI step of passive fault detection and isolation (diagnoser.h).
#include <pybind11/stl.h>

#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "arguments.h"
#include "cffdi/diagnoser.h"

namespace py = pybind11;
using cffdi::ControlScore;
using cffdi::DensityModel;
using cffdi::Diagnoser;
using cffdi::DiagnoserConfig;
using cffdi::DiagnosisStep;
using cffdi::FaultKind;
using cffdi::InvalidArgument;
using cffdi::UpdateStatus;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::BusyGuard;
using cffdi::bindings::dynamic_vector_arg;
using cffdi::bindings::fault_kinds_arg;
using cffdi::bindings::guarded;
using cffdi::bindings::matrix_arg;
using cffdi::bindings::rows_arg;
using cffdi::bindings::validated_setter;
using cffdi::bindings::vector_arg;

namespace {

using Torques = Eigen::Matrix<double, Eigen::Dynamic, 3>;

Eigen::VectorXd test_noise_arg(const py::handle& obj) {
  return dynamic_vector_arg(obj, "test_noise");
}

Torques torques_arg(const py::handle& obj) { return rows_arg<3>(obj, "admissible_torques"); }

// None, an UpdateStatus or its integer value.
std::optional<UpdateStatus> update_status_arg(const py::handle& obj) {
  if (obj.is_none()) return std::nullopt;
  if (py::isinstance<UpdateStatus>(obj)) return obj.cast<UpdateStatus>();
  if (py::isinstance<py::int_>(obj) && !py::isinstance<py::bool_>(obj)) {
    const long v = obj.cast<long>();
    if (v >= 0 && v <= 2) return static_cast<UpdateStatus>(v);
  }
  throw InvalidArgument(
      "argument 'update_status': expected None, an UpdateStatus or 0, 1, 2, got " +
      std::string(py::repr(obj)));
}

py::tuple config_state(const DiagnoserConfig& c) {
  return py::make_tuple(c.tau, c.weight_floor, c.outlier_weight, c.test_noise, c.density,
                        c.kl_draws, c.weigh_update_status, c.admissible_torques, c.cumulative,
                        c.count_likelihood, c.severity_posterior);
}

DiagnoserConfig config_from_state(const py::tuple& t) {
  DiagnoserConfig c;
  c.tau = t[0].cast<double>();
  c.weight_floor = t[1].cast<double>();
  c.outlier_weight = t[2].cast<double>();
  c.test_noise = test_noise_arg(t[3]);
  c.density = t[4].cast<DensityModel>();
  c.kl_draws = t[5].cast<int>();
  c.weigh_update_status = t[6].cast<bool>();
  c.admissible_torques = torques_arg(t[7]);
  c.cumulative = t[8].cast<bool>();
  c.count_likelihood = t[9].cast<bool>();
  c.severity_posterior = t[10].cast<bool>();
  c.validate();
  return c;
}

constexpr const char* kStepDoc = R"doc(One FDI step; releases the GIL.

Samples every hypothesis at the belief, fits their densities in units of the tests' noise,
weighs the observed tests and the EKF's verdict, updates the passive FDI and measures the
weighted EI of the applied torque against this step's ED (diagnoser.h).

Parameters
----------
x_prev_estimate : (13,) array_like
    The EKF's estimate at frame k-1, [p, v, q, omega].
covariance : (12, 12) array_like
    Its covariance over the tangent space [dp, dv, dtheta, domega].
torque : (3,) array_like
    The torque applied over the frame, body frame, N m.
r : (D,) array_like
    The tests r' the pipeline observed at frame k (finite).
sun_direction : (3,) array_like
    Towards the sun, asteroid frame (any non-zero length).
rng : Rng
    Advanced by the hypotheses' draws and the KL draws.
consecutive_rejections : int
    Poses the pipeline's EKF gate rejected in a row up to frame k-1.
clutter_density_per_px2 : float
    Detections the association left unmatched at frame k-1, per square pixel.
update_status : UpdateStatus or int, optional
    The EKF's verdict on the pose at frame k; None leaves it out of the evidence.
frames_since_correction : int
    Frames in a row up to frame k-1 at which no pose corrected the filter
    (PerceptionPipeline.frames_since_correction).
error_covariance : (12, 12) array_like, optional
    The covariance of the estimate's error at frame k-1 (PerceptionPipeline.error_covariance):
    where the draws put the truth about the estimate, while the filter's gains and gate keep
    `covariance` (they differ after a filter restart). None: `covariance` for both.

Returns
-------
DiagnosisStep
)doc";

constexpr const char* kScoreDoc = R"doc(EI of one control without an FDI step; releases the GIL.

Samples every hypothesis at the belief under the torque and measures EI(u | delta_j) and EI_w
as a step there would: against the ED of that belief (delta_0 at the torque, or the mixture
over config.admissible_torques), with the current weights or the given ones. The weights and the
detection are left as they are (diagnoser.h).

Parameters
----------
x_estimate : (13,) array_like
    The belief's estimate at the frame before the scored one, [p, v, q, omega].
covariance : (12, 12) array_like
    Its covariance over the tangent space.
torque : (3,) array_like
    The torque held over the scored frame, body frame, N m.
sun_direction : (3,) array_like
    Towards the sun, asteroid frame.
rng : Rng
    Advanced by the hypotheses' draws and the KL draws; the ED's candidates draw from copies.
consecutive_rejections : int
    Poses the pipeline's EKF gate rejected in a row up to the belief's frame.
clutter_density_per_px2 : float
    Detections the association left unmatched, per square pixel.
weights : (M,) array_like, optional
    Weights of the faults (>= 0, summing to 1); None takes passive.weights.
frames_since_correction : int
    Frames in a row without a pose correcting the filter, up to the belief's frame.
error_covariance : (12, 12) array_like, optional
    The covariance of the estimate's error at the belief's frame; None: `covariance`.

Returns
-------
ControlScore
)doc";

}  // namespace

void bind_diagnoser(py::module_& m) {
  const DiagnoserConfig defaults;
  py::class_<DiagnoserConfig>(m, "DiagnoserConfig", R"doc(Settings of the FDI step (diagnoser.h).

Its defaults are the library's: the scenario layer reads them from here. Every setter and the
unpickling run validate(), so a refused value changes nothing.
)doc")
      .def(py::init([](double tau, double weight_floor, double outlier_weight,
                       const py::object& test_noise, DensityModel density, int kl_draws,
                       bool weigh_update_status, const py::object& admissible_torques,
                       bool cumulative, bool count_likelihood, bool severity_posterior) {
             DiagnoserConfig c;
             c.tau = tau;
             c.cumulative = cumulative;
             c.count_likelihood = count_likelihood;
             c.severity_posterior = severity_posterior;
             c.weight_floor = weight_floor;
             c.outlier_weight = outlier_weight;
             if (!test_noise.is_none()) c.test_noise = test_noise_arg(test_noise);
             c.density = density;
             c.kl_draws = kl_draws;
             c.weigh_update_status = weigh_update_status;
             if (!admissible_torques.is_none()) c.admissible_torques = torques_arg(admissible_torques);
             c.validate();
             return c;
           }),
           py::kw_only(), py::arg("tau") = defaults.tau,
           py::arg("weight_floor") = defaults.weight_floor,
           py::arg("outlier_weight") = defaults.outlier_weight,
           py::arg("test_noise") = py::none(),
           py::arg_v("density", defaults.density, "DensityModel.Gaussian"),
           py::arg("kl_draws") = defaults.kl_draws,
           py::arg("weigh_update_status") = defaults.weigh_update_status,
           py::arg("admissible_torques") = py::none(), py::arg("cumulative") = defaults.cumulative,
           py::arg("count_likelihood") = defaults.count_likelihood,
           py::arg("severity_posterior") = defaults.severity_posterior,
           R"doc(Parameters
----------
tau : float
    Likelihood-ratio threshold (> 1): a fault is declared when max_j p_j / p_0 > tau, p_j
    accumulated over the frames since the likeliest onset when `cumulative`.
weight_floor : float
    Smallest hypothesis weight, in (0, 1); M * weight_floor < 1 is checked by the Diagnoser.
outlier_weight : float
    Weight of the uniform outlier component of every density, in (0, 1).
test_noise : (D,) array_like, optional
    The tests' noise eps_r, each > 0; None keeps the measured noise of the paper's six tests.
density : DensityModel
    Diagonal Gaussians or kernel densities of r under each hypothesis.
kl_draws : int
    Monte Carlo draws of a KL without a closed form (>= 1).
weigh_update_status : bool
    Whether the EKF's verdict on the frame's pose weighs as evidence.
admissible_torques : (K, 3) array_like, optional
    The admissible torques of the ED (body frame, N m); None or K = 0: the applied torque.
cumulative : bool
    Page's CUSUM on each log likelihood ratio (True) or the paper's test of one step (False).
count_likelihood : bool
    Whether the feature-count test is weighed by the draws' counts with their blur losses left
    random (True; the Gaussian density only) or by its Student t like the other tests.
severity_posterior : bool
    Whether each fault hypothesis learns its fault's severity from the frames since its likeliest
    onset, its draws taking their severities from that posterior (True), or takes every step's
    severities from the prior.
)doc")
      .def_property(
          "tau", [](const DiagnoserConfig& c) { return c.tau; },
          validated_setter(&DiagnoserConfig::tau), "Likelihood-ratio threshold (> 1).")
      .def_property(
          "weight_floor", [](const DiagnoserConfig& c) { return c.weight_floor; },
          validated_setter(&DiagnoserConfig::weight_floor), "Smallest hypothesis weight.")
      .def_property(
          "outlier_weight", [](const DiagnoserConfig& c) { return c.outlier_weight; },
          validated_setter(&DiagnoserConfig::outlier_weight),
          "Weight of the uniform outlier component.")
      .def_property(
          "test_noise", [](const DiagnoserConfig& c) { return c.test_noise; },
          validated_setter(&DiagnoserConfig::test_noise, test_noise_arg),
          "The tests' noise eps_r, (D,).")
      .def_property(
          "density", [](const DiagnoserConfig& c) { return c.density; },
          validated_setter(&DiagnoserConfig::density), "The DensityModel of r.")
      .def_property(
          "kl_draws", [](const DiagnoserConfig& c) { return c.kl_draws; },
          validated_setter(&DiagnoserConfig::kl_draws), "Monte Carlo draws of a KL.")
      .def_property(
          "weigh_update_status", [](const DiagnoserConfig& c) { return c.weigh_update_status; },
          validated_setter(&DiagnoserConfig::weigh_update_status),
          "Whether the EKF's verdict weighs as evidence.")
      .def_property(
          "admissible_torques", [](const DiagnoserConfig& c) { return c.admissible_torques; },
          validated_setter(&DiagnoserConfig::admissible_torques, torques_arg),
          "The admissible torques of the ED, (K, 3), N m; K = 0: the applied torque.")
      .def_property(
          "cumulative", [](const DiagnoserConfig& c) { return c.cumulative; },
          validated_setter(&DiagnoserConfig::cumulative),
          "Page's CUSUM on each log likelihood ratio, or one step's test (False).")
      .def_property(
          "count_likelihood", [](const DiagnoserConfig& c) { return c.count_likelihood; },
          validated_setter(&DiagnoserConfig::count_likelihood),
          "Whether the feature count is weighed with the draws' blur losses left random.")
      .def_property(
          "severity_posterior", [](const DiagnoserConfig& c) { return c.severity_posterior; },
          validated_setter(&DiagnoserConfig::severity_posterior),
          "Whether the fault hypotheses learn their severity from the frames since their onset.")
      .def("validate", &DiagnoserConfig::validate,
           "Raise CffdiError naming the field that is out of range.")
      .def(cffdi::bindings::checked_state_pickle("DiagnoserConfig", 11, &config_state,
                                                 &config_from_state))
      .def("__repr__", [](const DiagnoserConfig& c) {
        std::ostringstream s;
        s << "DiagnoserConfig(tau=" << c.tau << ", weight_floor=" << c.weight_floor
          << ", outlier_weight=" << c.outlier_weight << ", tests=" << c.test_noise.size()
          << ", density=" << (c.density == DensityModel::Gaussian ? "Gaussian" : "Kde")
          << ", kl_draws=" << c.kl_draws
          << ", weigh_update_status=" << (c.weigh_update_status ? "True" : "False")
          << ", admissible_torques=" << c.admissible_torques.rows()
          << ", cumulative=" << (c.cumulative ? "True" : "False")
          << ", count_likelihood=" << (c.count_likelihood ? "True" : "False")
          << ", severity_posterior=" << (c.severity_posterior ? "True" : "False") << ")";
        return s.str();
      });

  py::class_<DiagnosisStep>(m, "DiagnosisStep", "What one FDI step concluded.")
      .def(py::init([](bool declared, int isolated, const py::object& weights,
                       const py::object& log_likelihoods, double max_log_likelihood_ratio,
                       double ei) {
             DiagnosisStep s;
             s.declared = declared;
             s.isolated = isolated;
             if (!weights.is_none()) s.weights = dynamic_vector_arg(weights, "weights");
             if (!log_likelihoods.is_none()) {
               s.log_likelihoods = dynamic_vector_arg(log_likelihoods, "log_likelihoods", false);
             }
             s.max_log_likelihood_ratio = max_log_likelihood_ratio;
             s.ei = ei;
             return s;
           }),
           py::kw_only(), py::arg("declared") = false, py::arg("isolated") = 0,
           py::arg("weights") = py::none(), py::arg("log_likelihoods") = py::none(),
           py::arg("max_log_likelihood_ratio") = 0.0, py::arg("ei") = 0.0,
           R"doc(A step's conclusion from given values (for methods other than the Diagnoser's).

Parameters
----------
declared : bool
isolated : int
    0 for none, else the index 1..M of the isolated hypothesis.
weights : (M,) array_like, optional
log_likelihoods : (M + 1,) array_like, optional
max_log_likelihood_ratio : float
ei : float
)doc")
      .def_readonly("declared", &DiagnosisStep::declared, "A fault is declared (latched).")
      .def_readonly("isolated", &DiagnosisStep::isolated,
                    "0: none; else the index 1..M of the isolated hypothesis.")
      .def_readonly("weights", &DiagnosisStep::weights, "w_1..w_M after the update, (M,).")
      .def_readonly("log_likelihoods", &DiagnosisStep::log_likelihoods,
                    "log p(r' | delta_j) for j = 0..M as weighed (the outcome with its verdict, "
                    "and the outliers), (M + 1,).")
      .def_readonly("max_log_likelihood_ratio", &DiagnosisStep::max_log_likelihood_ratio,
                    "max_j log(p_j / p_0).")
      .def_readonly("ei", &DiagnosisStep::ei, "EI_w of the applied torque.")
      .def_readonly("fault_ei", &DiagnosisStep::fault_ei,
                    "EI(u | delta_j) of the applied torque for j = 1..M, before weighting, (M,); "
                    "empty for a step built from given values.")
      .def("__repr__", [](const DiagnosisStep& s) {
        std::ostringstream o;
        o << "DiagnosisStep(declared=" << (s.declared ? "True" : "False")
          << ", isolated=" << s.isolated
          << ", max_log_likelihood_ratio=" << s.max_log_likelihood_ratio << ", ei=" << s.ei
          << ")";
        return o.str();
      });

  py::class_<ControlScore>(m, "ControlScore", "The EI of one control, scored without an FDI step.")
      .def_readonly("fault_ei", &ControlScore::fault_ei,
                    "EI(u | delta_j) for j = 1..M, (M,), nats.")
      .def_readonly("ei", &ControlScore::ei, "EI_w with the weights it was scored with, nats.")
      .def("__repr__", [](const ControlScore& s) {
        std::ostringstream o;
        o << "ControlScore(ei=" << s.ei << ", faults=" << s.fault_ei.size() << ")";
        return o.str();
      });

  py::class_<Diagnoser>(m, "Diagnoser", R"doc(Passive FDI (PF), one step per camera frame (diagnoser.h).

The counterfactual sampler predicts r under every hypothesis delta_0..delta_M from the EKF
belief and the applied torque; the frame's outcome (each test at 0, at 1 or inside [0, 1], and
the EKF's verdict), counted among the draws, and the densities fitted to the draws of that
outcome weigh the observed r' into likelihood ratios against delta_0 (detection) and Bayes
weights over the faults (isolation); the weighted EI of the applied torque is measured against
the effect distribution over the admissible torques. Not thread-safe: one Diagnoser per thread
(a call while another thread's step runs raises CffdiError).
)doc")
      .def(py::init([](const cffdi::CounterfactualSampler& sampler, const py::object& hypotheses,
                       const DiagnoserConfig& config) {
             const BusyGuard busy(&sampler, "CounterfactualSampler");
             return Diagnoser(sampler, fault_kinds_arg(hypotheses, "hypotheses"), config);
           }),
           py::arg("sampler"), py::arg("hypotheses"),
           py::arg_v("config", DiagnoserConfig{}, "DiagnoserConfig()"),
           R"doc(Parameters
----------
sampler : CounterfactualSampler
    Copied: the Diagnoser owns its sampler and its buffers.
hypotheses : sequence of FaultKind
    delta_0 (FaultKind.none) first, then at least one fault, no duplicates
    (cffdi.scm.fault_hypotheses gives the model's).
config : DiagnoserConfig
    Its test_noise needs one value per test of the sampler.
)doc")
      .def(
          "step",
          [](Diagnoser& d, const ArrayLike& x, const ArrayLike& covariance, const ArrayLike& torque,
             const ArrayLike& r, const ArrayLike& sun, std::mt19937_64& rng,
             int consecutive_rejections, double clutter_density_per_px2,
             const py::object& update_status, int frames_since_correction,
             const py::object& error_covariance) {
            const cffdi::State belief = vector_arg<13>(x, "x_prev_estimate");
            const Eigen::Matrix<double, 12, 12> p = matrix_arg<12, 12>(covariance, "covariance");
            const Eigen::Vector3d u = vector_arg<3>(torque, "torque");
            const Eigen::VectorXd observed = dynamic_vector_arg(r, "r");
            const Eigen::Vector3d s = vector_arg<3>(sun, "sun_direction");
            const std::optional<UpdateStatus> verdict = update_status_arg(update_status);
            const cffdi::PipelineHistory history = cffdi::bindings::history_arg(
                consecutive_rejections, clutter_density_per_px2, frames_since_correction,
                error_covariance);
            const BusyGuard busy(&d, "Diagnoser");
            const BusyGuard busy_rng(&rng, "Rng");
            py::gil_scoped_release release;
            return d.step(belief, p, u, observed, s, rng, history, verdict);
          },
          py::arg("x_prev_estimate"), py::arg("covariance"), py::arg("torque"), py::arg("r"),
          py::arg("sun_direction"), py::arg("rng"), py::arg("consecutive_rejections") = 0,
          py::arg("clutter_density_per_px2") = 0.0,
          py::arg("update_status") = py::none(), py::arg("frames_since_correction") = 0,
          py::arg("error_covariance") = py::none(), kStepDoc)
      .def(
          "score_control",
          [](Diagnoser& d, const ArrayLike& x, const ArrayLike& covariance, const ArrayLike& torque,
             const ArrayLike& sun, std::mt19937_64& rng, int consecutive_rejections,
             double clutter_density_per_px2, const py::object& weights,
             int frames_since_correction, const py::object& error_covariance) {
            const cffdi::State belief = vector_arg<13>(x, "x_estimate");
            const Eigen::Matrix<double, 12, 12> p = matrix_arg<12, 12>(covariance, "covariance");
            const Eigen::Vector3d u = vector_arg<3>(torque, "torque");
            const Eigen::Vector3d s = vector_arg<3>(sun, "sun_direction");
            std::optional<Eigen::VectorXd> w;
            if (!weights.is_none()) w = dynamic_vector_arg(weights, "weights");
            const cffdi::PipelineHistory history = cffdi::bindings::history_arg(
                consecutive_rejections, clutter_density_per_px2, frames_since_correction,
                error_covariance);
            const BusyGuard busy(&d, "Diagnoser");
            const BusyGuard busy_rng(&rng, "Rng");
            py::gil_scoped_release release;
            return d.score_control(belief, p, u, s, rng, history, w);
          },
          py::arg("x_estimate"), py::arg("covariance"), py::arg("torque"),
          py::arg("sun_direction"), py::arg("rng"), py::arg("consecutive_rejections") = 0,
          py::arg("clutter_density_per_px2") = 0.0, py::arg("weights") = py::none(),
          py::arg("frames_since_correction") = 0, py::arg("error_covariance") = py::none(),
          kScoreDoc)
      // Everything that step() writes with the GIL released is read or reset under the guard.
      .def("reset", guarded(&Diagnoser::reset, "Diagnoser"),
           "Uniform weights, nothing declared, every fault's severity from the prior (a new "
           "episode).")
      .def_property_readonly(
          "config", [](const Diagnoser& d) { return d.config(); }, "The DiagnoserConfig (a copy).")
      .def_property_readonly(
          "hypotheses", [](const Diagnoser& d) { return d.hypotheses(); },
          "delta_0..delta_M, a list of FaultKind.")
      .def_property_readonly("fault_count", &Diagnoser::fault_count, "M, the faults.")
      .def_property_readonly(
          "sampler", guarded(&Diagnoser::sampler, "Diagnoser"),
          "The CounterfactualSampler (a copy).")
      .def_property_readonly(
          "passive", guarded(&Diagnoser::passive, "Diagnoser"),
          "The PassiveFdi with its weights (a copy).")
      .def_property_readonly(
          "severity_posterior", guarded(&Diagnoser::severity_posterior, "Diagnoser"),
          R"doc(Each hypothesis' posterior over its fault's severity (a copy).

A list with one (N,) array per hypothesis: the masses of N equal bins of the severity prior
that the next step's draws take their severities from, learnt from the frames since the
likeliest onset (DiagnoserConfig.severity_posterior; diagnoser.h, "the severity"); an empty
array is the prior (always for delta_0).
)doc")
      .def_property_readonly(
          "effect_distribution", guarded(&Diagnoser::effect_distribution, "Diagnoser"),
          "The EffectDistribution of the last step or score_control, in units of test_noise (a copy).")
      .def("__repr__", [](const Diagnoser& d) {
        std::ostringstream o;
        o << "Diagnoser(hypotheses=" << d.hypotheses().size()
          << ", samples=" << d.sampler().config().samples
          << ", density=" << (d.config().density == DensityModel::Gaussian ? "Gaussian" : "Kde")
          << ", admissible_torques=" << d.config().admissible_torques.rows() << ")";
        return o.str();
      });
}
