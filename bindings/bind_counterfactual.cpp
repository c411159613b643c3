// The counterfactual sampler of p(r | do(u), do(δ_j)) (counterfactual.h).
#include <pybind11/stl.h>

#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "arguments.h"
#include "cffdi/counterfactual.h"

namespace py = pybind11;
using cffdi::CounterfactualConfig;
using cffdi::CounterfactualSampler;
using cffdi::FaultKind;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::BusyGuard;
using cffdi::bindings::matrix_arg;
using cffdi::bindings::validated_setter;
using cffdi::bindings::vector_arg;

namespace {

// The arguments shared by sample and sample_all, converted with the GIL held.
struct BeliefArgs {
  cffdi::State x;
  Eigen::Matrix<double, 12, 12> covariance;
  Eigen::Vector3d torque;
  Eigen::Vector3d sun;
};

BeliefArgs belief_args(const ArrayLike& x, const ArrayLike& covariance, const ArrayLike& torque,
                       const ArrayLike& sun) {
  return {vector_arg<13>(x, "x_prev_estimate"), matrix_arg<12, 12>(covariance, "covariance"),
          vector_arg<3>(torque, "torque"), vector_arg<3>(sun, "sun_direction")};
}

constexpr const char* kBeliefDoc = R"doc(
x_prev_estimate : (13,) array_like
    The EKF's estimate at frame k-1, [p, v, q, omega] (the abduction's mean).
covariance : (12, 12) array_like
    Its covariance over the tangent space [dp, dv, dtheta, domega]; symmetric positive
    semi-definite (zeros give a point belief).
torque : (3,) array_like
    The control input u held over the frame, body frame, N m.)doc";

}  // namespace

void bind_counterfactual(py::module_& m) {
  m.attr("SPIN_LEARNED_PROBABILITY") = cffdi::kSpinLearnedProbability;
  m.attr("UNCORRECTED_DRAWS") = cffdi::kUncorrectedDraws;
  py::class_<CounterfactualConfig>(
      m, "CounterfactualConfig",
      "Draws, frame timing and the hypotheses' severity prior of the counterfactual sampler.")
      .def(py::init([](int samples, int steps_per_frame, double dt, double severity_low,
                       double severity_high) {
             CounterfactualConfig c;
             c.samples = samples;
             c.steps_per_frame = steps_per_frame;
             c.dt = dt;
             c.severity_low = severity_low;
             c.severity_high = severity_high;
             c.validate();
             return c;
           }),
           py::arg("samples") = CounterfactualConfig{}.samples,
           py::arg("steps_per_frame") = CounterfactualConfig{}.steps_per_frame,
           py::arg("dt") = CounterfactualConfig{}.dt,
           py::arg("severity_low") = CounterfactualConfig{}.severity_low,
           py::arg("severity_high") = CounterfactualConfig{}.severity_high,
           R"doc(Parameters
----------
samples : int
    Draws N per hypothesis (>= 1; the paper's 30).
steps_per_frame : int
    RK4 steps from frame k-1 to frame k (>= 1).
dt : float
    Seconds per step (> 0).
severity_low, severity_high : float
    The hypotheses' severity prior U(severity_low, severity_high), within [0, 1], not empty,
    severity_high > 0; by default from MILD_SEVERITY to 1. Equal ends fix the severity.
)doc")
      .def_property(
          "samples", [](const CounterfactualConfig& c) { return c.samples; },
          validated_setter(&CounterfactualConfig::samples), "Draws N per hypothesis.")
      .def_property(
          "steps_per_frame", [](const CounterfactualConfig& c) { return c.steps_per_frame; },
          validated_setter(&CounterfactualConfig::steps_per_frame), "RK4 steps per frame.")
      .def_property(
          "dt", [](const CounterfactualConfig& c) { return c.dt; },
          validated_setter(&CounterfactualConfig::dt), "Seconds per RK4 step.")
      .def_property(
          "severity_low", [](const CounterfactualConfig& c) { return c.severity_low; },
          validated_setter(&CounterfactualConfig::severity_low),
          "Lower end of the hypotheses' severity prior.")
      .def_property(
          "severity_high", [](const CounterfactualConfig& c) { return c.severity_high; },
          validated_setter(&CounterfactualConfig::severity_high),
          "Upper end of the hypotheses' severity prior.")
      .def("validate", &CounterfactualConfig::validate,
           "Raise CffdiError naming the field that is out of range.")
      .def(cffdi::bindings::checked_pickle(
          "CounterfactualConfig", &CounterfactualConfig::samples,
          &CounterfactualConfig::steps_per_frame, &CounterfactualConfig::dt,
          &CounterfactualConfig::severity_low, &CounterfactualConfig::severity_high))
      .def("__repr__", [](const CounterfactualConfig& c) {
        std::ostringstream s;
        s << "CounterfactualConfig(samples=" << c.samples
          << ", steps_per_frame=" << c.steps_per_frame << ", dt=" << c.dt
          << ", severity_low=" << c.severity_low << ", severity_high=" << c.severity_high << ")";
        return s.str();
      });

  py::class_<CounterfactualSampler>(m, "CounterfactualSampler", R"doc(Samples p(r | do(u), do(delta_j)), the paper's eq. (intervention).

Abduction: the EKF belief N(x_hat, P) at frame k-1. Action: the torque u over the frame and
do(delta_j). Prediction: N draws of the true x_{k-1} from the belief, each with a severity from
the prior and a fresh fault scenario (sample_fault_scenario), propagated to x_k under u (under
dynamic_scene the scene's spin is added to the rate about +z_C and the disturbance holds it
against the wheels), detected on the geometric model, and scored by the registry's tests on
the pipeline's estimates: x_hat at k-1, and at k the EKF's update of its prediction with the
pose PnP would measure from the draw's detections, through the filter's own gate. With a
MeshRayCaster the detections see the mesh's occlusion and cast shadows, cast once per call at the
belief's mean positions and shared by every draw; without it, facing the camera implies visible.
See counterfactual.h.

Landmarks that no draw can detect (facing away from every sampled position, or darker than the
healthy window) are set aside first, which changes no number; the registry's tests see this
candidate map in their context. The sampler reuses its buffers across calls: use one sampler
per thread (a call while another thread's call runs raises CffdiError).
)doc")
      .def(py::init([](cffdi::LandmarkMap map, const cffdi::PinholeCamera& camera,
                       const cffdi::Dynamics& dynamics, const cffdi::PipelineConfig& pipeline,
                       cffdi::ReliabilityRegistry registry, const cffdi::IlluminationWindow& healthy,
                       const CounterfactualConfig& config, const cffdi::MeshRayCaster* caster) {
             // Taken by pointer, not by its shared_ptr holder: pybind11 casts an instance made
             // by __new__ to a holder with a RuntimeError, but to a pointer through the
             // refusal of uninitialised instances (arguments.h). The holder is the instance's.
             std::shared_ptr<cffdi::MeshRayCaster> shared;
             if (caster != nullptr) {
               shared = py::cast(caster, py::return_value_policy::reference)
                            .cast<std::shared_ptr<cffdi::MeshRayCaster>>();
             }
             return std::make_unique<CounterfactualSampler>(std::move(map), camera, dynamics,
                                                            pipeline, std::move(registry),
                                                            healthy, config, std::move(shared));
           }),
           py::arg("map"), py::arg("camera"), py::arg("dynamics"), py::arg("pipeline"),
           py::arg("registry"), py::arg("healthy"),
           py::arg_v("config", CounterfactualConfig{}, "CounterfactualConfig()"),
           py::arg("caster") = py::none(),
           R"doc(Parameters
----------
map : LandmarkMap
camera : PinholeCamera
dynamics : Dynamics
pipeline : PipelineConfig
    The predicted pipeline's settings: detection, PnP, EKF and recovery.
registry : ReliabilityRegistry
    Its window must be 2 frames (copied: tests in Python stay shared).
healthy : IlluminationWindow
    The healthy camera's window, which visually_deprived narrows.
config : CounterfactualConfig
caster : MeshRayCaster, optional
    The shape model the detections see (shared, not copied); None for the fast approximation.
)doc")
      .def(
          "sample",
          [](CounterfactualSampler& s, const ArrayLike& x, const ArrayLike& covariance,
             const ArrayLike& torque, FaultKind kind, const ArrayLike& sun, std::mt19937_64& rng,
             int consecutive_rejections, double clutter_density_per_px2,
             int frames_since_correction, const py::object& error_covariance) {
            const BeliefArgs a = belief_args(x, covariance, torque, sun);
            const cffdi::PipelineHistory history = cffdi::bindings::history_arg(
                consecutive_rejections, clutter_density_per_px2, frames_since_correction,
                error_covariance);
            const BusyGuard busy(&s, "CounterfactualSampler");
            const BusyGuard busy_rng(&rng, "Rng");
            py::gil_scoped_release release;
            return s.sample(a.x, a.covariance, a.torque, kind, a.sun, rng, history);
          },
          py::arg("x_prev_estimate"), py::arg("covariance"), py::arg("torque"), py::arg("kind"),
          py::arg("sun_direction"), py::arg("rng"), py::arg("consecutive_rejections") = 0,
          py::arg("clutter_density_per_px2") = 0.0, py::arg("frames_since_correction") = 0,
          py::arg("error_covariance") = py::none(),
          (std::string(R"doc(Draws of the normalised tests r under do(u), do(kind); releases the GIL.

Parameters
----------)doc") + kBeliefDoc + R"doc(
kind : FaultKind
    The hypothesis delta_j.
sun_direction : (3,) array_like
    Towards the sun, asteroid frame (any non-zero length).
rng : Rng
    Advanced by the draws.
consecutive_rejections : int
    Poses the pipeline's EKF gate rejected in a row up to frame k-1
    (PerceptionPipeline.consecutive_rejections): a further rejection restarts the filter.
clutter_density_per_px2 : float
    Detections the association left unmatched at frame k-1, per square pixel
    (PerceptionPipeline.clutter_density_per_px2): the association clutter of the draws.
frames_since_correction : int
    Frames in a row up to frame k-1 at which no pose corrected the filter
    (PerceptionPipeline.frames_since_correction): how long the truth may have drifted from
    the estimate under a disturbance the filter does not model.
error_covariance : (12, 12) array_like, optional
    The covariance of the estimate's error at frame k-1 (PerceptionPipeline.error_covariance):
    where the draws put the truth about the estimate, while the filter's gains and gate keep
    `covariance` (they differ after a filter restart). None: `covariance` for both.

Returns
-------
(N, D) ndarray
    One row per draw, D = registry.size.
)doc")
              .c_str())
      .def(
          "sample_all",
          [](CounterfactualSampler& s, const ArrayLike& x, const ArrayLike& covariance,
             const ArrayLike& torque, const py::object& hypotheses, const ArrayLike& sun,
             std::mt19937_64& rng, int consecutive_rejections, double clutter_density_per_px2,
             int frames_since_correction, const py::object& error_covariance,
             const py::object& severities) {
            const BeliefArgs a = belief_args(x, covariance, torque, sun);
            const std::vector<FaultKind> h = cffdi::bindings::fault_kinds_arg(hypotheses, "hypotheses");
            const cffdi::PipelineHistory history = cffdi::bindings::history_arg(
                consecutive_rejections, clutter_density_per_px2, frames_since_correction,
                error_covariance);
            std::vector<Eigen::VectorXd> given;
            if (!severities.is_none()) {
              if (!py::isinstance<py::sequence>(severities) || py::isinstance<py::str>(severities)) {
                throw cffdi::InvalidArgument(
                    "argument 'severities': expected None or a sequence of (N,) arrays, one per "
                    "hypothesis");
              }
              for (const py::handle item : severities) {
                given.push_back(cffdi::bindings::dynamic_vector_arg(item, "severities"));
              }
            }
            const BusyGuard busy(&s, "CounterfactualSampler");
            const BusyGuard busy_rng(&rng, "Rng");
            py::gil_scoped_release release;
            return s.sample_all(a.x, a.covariance, a.torque, h, a.sun, rng, history, given);
          },
          py::arg("x_prev_estimate"), py::arg("covariance"), py::arg("torque"),
          py::arg("hypotheses"), py::arg("sun_direction"), py::arg("rng"),
          py::arg("consecutive_rejections") = 0, py::arg("clutter_density_per_px2") = 0.0,
          py::arg("frames_since_correction") = 0, py::arg("error_covariance") = py::none(),
          py::arg("severities") = py::none(),
          (std::string(R"doc(Draws under each hypothesis, with common belief draws; releases the GIL.

The N belief samples are drawn once and shared by every hypothesis, so the differences
between the hypotheses' distributions come from the faults alone.

Parameters
----------)doc") + kBeliefDoc + R"doc(
hypotheses : sequence of FaultKind
    Non-empty, in the order of the result.
sun_direction : (3,) array_like
rng : Rng
consecutive_rejections : int
clutter_density_per_px2 : float
frames_since_correction : int
error_covariance : (12, 12) array_like, optional
    As in sample.
severities : sequence of (N,) array_like, optional
    Per hypothesis, an empty array (the draws take their severities from the prior, stratified)
    or one severity in [0, 1] per draw, which the draws take instead (Diagnoser.severity_posterior);
    delta_0's must be empty.

Returns
-------
list of (N, D) ndarray
    One per hypothesis.
)doc")
              .c_str())
      // Copies: a reference would let Python change the sampler's config under its buffers.
      .def_property_readonly(
          "config", [](const CounterfactualSampler& s) { return s.config(); },
          "The CounterfactualConfig (a copy).")
      .def(
          "predict_belief",
          [](const CounterfactualSampler& s, const ArrayLike& x, const ArrayLike& covariance,
             const ArrayLike& torques) {
            const auto t = cffdi::bindings::rows_arg<3>(torques, "torques");
            std::vector<Eigen::Vector3d> sequence;
            for (Eigen::Index i = 0; i < t.rows(); ++i) sequence.emplace_back(t.row(i).transpose());
            const auto x0 = vector_arg<13>(x, "x_estimate");
            const auto p0 = matrix_arg<12, 12>(covariance, "covariance");
            const BusyGuard busy(&s, "CounterfactualSampler");
            py::gil_scoped_release release;
            return s.predict_belief(x0, p0, sequence);
          },
          py::arg("x_estimate"), py::arg("covariance"), py::arg("torques"),
          R"doc(The belief the EKF predicts after holding each torque for one frame in turn.

For predictions of a control sequence: sample_all at the returned belief under the sequence's
next torque predicts the frame after it.

Parameters
----------
x_estimate : (13,) array_like
covariance : (12, 12) array_like
torques : (K, 3) array_like
    One torque per frame, body frame, N m (K may be 0).

Returns
-------
tuple of (13,) ndarray and (12, 12) ndarray
    The predicted state and covariance.
)doc")
      .def_property_readonly(
          "last_update_statuses",
          cffdi::bindings::guarded(&CounterfactualSampler::last_update_statuses,
                                   "CounterfactualSampler"),
          R"doc(The EKF's verdict on each draw's pose at frame k in the last sample or sample_all call.

A list with one (N,) int array per hypothesis, values of UpdateStatus (accepted 0, rejected 1,
skipped 2): the back-end's own reliability signal, which the pipeline reports beside r
(FrameResult.update).
)doc")
      .def_property_readonly(
          "last_feature_counts",
          [](const CounterfactualSampler& s) {
            const cffdi::bindings::BusyGuard busy(&s, "CounterfactualSampler");
            py::list out;
            for (const auto& hypothesis : s.last_feature_counts()) {
              py::list draws;
              for (const auto& c : hypothesis) {
                draws.append(py::make_tuple(
                    c.lost, py::array_t<double>(static_cast<py::ssize_t>(c.loss_probability.size()),
                                                c.loss_probability.data())));
              }
              out.append(draws);
            }
            return out;
          },
          R"doc(Each draw's feature count at frame k with its blur losses left random, from the last sample or sample_all call.

A list with one list per hypothesis of one (lost, loss_probability) tuple per draw: the kept
landmarks that the association predicts and the draw's blur took (without a clutter match in
their place), and per such kept landmark its chance of being lost to the blur, a (K,) float
array. An empty array: the draw's count is its own (a wrong match, or no blur); else the count
is s1 + lost - L, L the Poisson-binomial number of losses (counterfactual.h).
)doc")
      .def_property_readonly(
          "last_severities",
          cffdi::bindings::guarded(&CounterfactualSampler::last_severities, "CounterfactualSampler"),
          "The severity each draw took, one (N,) array per hypothesis of the last sample or "
          "sample_all call (zeros under delta_0).")
      .def_property_readonly(
          "last_coincidence_chances",
          cffdi::bindings::guarded(&CounterfactualSampler::last_coincidence_chances,
                                   "CounterfactualSampler"),
          R"doc(Each draw's expected number of stationary coincidences at frame k beyond its own throw, from the last sample or sample_all call.

A list with one (N,) float array per hypothesis: over the landmarks detected in both frames,
the chance that the detector's pixel noise puts the frame-k detection within the
stationary-pixels test's tolerance of the frame k-1 one (counterfactual.h, "The stationary
detections"). Zeros without a stationary-pixels test, a zero tolerance or a noise-free
detector.
)doc")
      .def_property_readonly(
          "pipeline", [](const CounterfactualSampler& s) { return s.pipeline(); },
          "The PipelineConfig (a copy).")
      .def_property_readonly(
          "registry", [](const CounterfactualSampler& s) { return s.registry(); },
          "The ReliabilityRegistry (a copy sharing the tests).")
      .def_property_readonly(
          "healthy_window", [](const CounterfactualSampler& s) { return s.healthy_window(); },
          "The healthy IlluminationWindow (a copy).")
      .def_property_readonly(
          "caster",
          [](const CounterfactualSampler& s) {
            return std::const_pointer_cast<cffdi::MeshRayCaster>(s.caster());
          },
          "The MeshRayCaster the detections see, or None.")
      .def_property_readonly("frame_dt", &CounterfactualSampler::frame_dt,
                             "Seconds from frame k-1 to frame k (steps_per_frame * dt).")
      .def("__repr__", [](const CounterfactualSampler& s) {
        std::ostringstream o;
        o << "CounterfactualSampler(landmarks=" << s.map().size()
          << ", tests=" << s.registry().size() << ", samples=" << s.config().samples
          << ", severity=[" << s.config().severity_low << ", " << s.config().severity_high
          << "], caster=" << (s.caster() ? "yes" : "no") << ")";
        return o.str();
      });
}
