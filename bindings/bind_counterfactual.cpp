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
using cffdi::bindings::non_negative_arg;
using cffdi::bindings::positive_arg;
using cffdi::bindings::severity_arg;
using cffdi::CounterfactualConfig;
using cffdi::CounterfactualSampler;
using cffdi::FaultKind;
using cffdi::InvalidArgument;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::finite_arg;
using cffdi::bindings::matrix_arg;
using cffdi::bindings::vector_arg;

namespace {

int positive_int_arg(int value, const char* name) {
  if (value < 1) {
    throw InvalidArgument(std::string("argument '") + name + "': must be >= 1, got " +
                          std::to_string(value));
  }
  return value;
}

std::vector<FaultKind> hypotheses_arg(const py::handle& obj) {
  if (!py::isinstance<py::sequence>(obj) || py::isinstance<py::str>(obj)) {
    throw InvalidArgument("argument 'hypotheses': expected a sequence of FaultKind");
  }
  std::vector<FaultKind> out;
  const auto seq = py::reinterpret_borrow<py::sequence>(obj);
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const py::object item = seq[i];
    if (!py::isinstance<FaultKind>(item)) {
      throw InvalidArgument("argument 'hypotheses': item " + std::to_string(i) +
                            " is not a FaultKind");
    }
    out.push_back(item.cast<FaultKind>());
  }
  if (out.empty()) throw InvalidArgument("argument 'hypotheses': must not be empty");
  return out;
}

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
  m.attr("GATE_REJECTION_PROBABILITY") = cffdi::kGateRejectionProbability;
  py::class_<CounterfactualConfig>(m, "CounterfactualConfig",
                                   "Draws, frame timing and fault severity of the counterfactual sampler.")
      .def(py::init([](int samples, int steps_per_frame, double dt, double severity) {
             CounterfactualConfig c;
             c.samples = positive_int_arg(samples, "samples");
             c.steps_per_frame = positive_int_arg(steps_per_frame, "steps_per_frame");
             c.dt = positive_arg(dt, "dt");
             c.severity = severity_arg(severity);
             return c;
           }),
           py::arg("samples") = CounterfactualConfig{}.samples,
           py::arg("steps_per_frame") = CounterfactualConfig{}.steps_per_frame,
           py::arg("dt") = CounterfactualConfig{}.dt,
           py::arg("severity") = CounterfactualConfig{}.severity,
           R"doc(Parameters
----------
samples : int
    Draws N per hypothesis (>= 1; the paper's 30).
steps_per_frame : int
    RK4 steps from frame k-1 to frame k (>= 1).
dt : float
    Seconds per step (> 0).
severity : float
    Severity of the hypothesised faults, in [0, 1] (MILD_SEVERITY mild, 1 severe).
)doc")
      .def_property(
          "samples", [](const CounterfactualConfig& c) { return c.samples; },
          [](CounterfactualConfig& c, int v) { c.samples = positive_int_arg(v, "samples"); },
          "Draws N per hypothesis.")
      .def_property(
          "steps_per_frame", [](const CounterfactualConfig& c) { return c.steps_per_frame; },
          [](CounterfactualConfig& c, int v) {
            c.steps_per_frame = positive_int_arg(v, "steps_per_frame");
          },
          "RK4 steps per frame.")
      .def_property(
          "dt", [](const CounterfactualConfig& c) { return c.dt; },
          [](CounterfactualConfig& c, double v) { c.dt = positive_arg(v, "dt"); },
          "Seconds per RK4 step.")
      .def_property(
          "severity", [](const CounterfactualConfig& c) { return c.severity; },
          [](CounterfactualConfig& c, double v) { c.severity = severity_arg(v); },
          "Severity of the hypothesised faults, in [0, 1].")
      .def("__repr__", [](const CounterfactualConfig& c) {
        std::ostringstream s;
        s << "CounterfactualConfig(samples=" << c.samples
          << ", steps_per_frame=" << c.steps_per_frame << ", dt=" << c.dt
          << ", severity=" << c.severity << ")";
        return s.str();
      });

  py::class_<CounterfactualSampler>(m, "CounterfactualSampler", R"doc(Samples p(r | do(u), do(delta_j)), the paper's eq. (intervention).

Abduction: the EKF belief N(x_hat, P) at frame k-1. Action: the torque u over the frame and
do(delta_j). Prediction: N draws of x_{k-1} from the belief, each with a fresh fault scenario
(sample_fault_scenario), propagated to x_k under u (under dynamic_scene the scene's spin is
added to the rate about +z_C and the disturbance holds it against the wheels), detected on the
geometric model, and scored by the registry's tests. With a MeshRayCaster the detections see
the mesh's occlusion and cast shadows, cast once per call at the belief's mean positions and
shared by every draw; without it, facing the camera implies visible. See counterfactual.h.

Landmarks that no draw can detect (facing away from every sampled position, or darker than the
healthy window) are set aside first, which changes no number; the registry's tests see this
candidate map in their context. The sampler reuses its buffers across calls: use one sampler
per thread.
)doc")
      .def(py::init([](cffdi::LandmarkMap map, const cffdi::PinholeCamera& camera,
                       const cffdi::Dynamics& dynamics,
                       const cffdi::GeometricDetectionConfig& detection,
                       cffdi::ReliabilityRegistry registry, const cffdi::IlluminationWindow& healthy,
                       const CounterfactualConfig& config,
                       std::shared_ptr<cffdi::MeshRayCaster> caster) {
             return std::make_unique<CounterfactualSampler>(std::move(map), camera, dynamics,
                                                            detection, std::move(registry),
                                                            healthy, config, std::move(caster));
           }),
           py::arg("map"), py::arg("camera"), py::arg("dynamics"), py::arg("detection"),
           py::arg("registry"), py::arg("healthy"),
           py::arg_v("config", CounterfactualConfig{}, "CounterfactualConfig()"),
           py::arg("caster") = py::none(),
           R"doc(Parameters
----------
map : LandmarkMap
camera : PinholeCamera
dynamics : Dynamics
detection : GeometricDetectionConfig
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
             const ArrayLike& torque, FaultKind kind, const ArrayLike& sun, std::mt19937_64& rng) {
            const BeliefArgs a = belief_args(x, covariance, torque, sun);
            py::gil_scoped_release release;
            return s.sample(a.x, a.covariance, a.torque, kind, a.sun, rng);
          },
          py::arg("x_prev_estimate"), py::arg("covariance"), py::arg("torque"), py::arg("kind"),
          py::arg("sun_direction"), py::arg("rng"),
          (std::string(R"doc(Draws of the normalised tests r under do(u), do(kind); releases the GIL.

Parameters
----------)doc") + kBeliefDoc + R"doc(
kind : FaultKind
    The hypothesis delta_j.
sun_direction : (3,) array_like
    Towards the sun, asteroid frame (any non-zero length).
rng : Rng
    Advanced by the draws.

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
             std::mt19937_64& rng) {
            const BeliefArgs a = belief_args(x, covariance, torque, sun);
            const std::vector<FaultKind> h = hypotheses_arg(hypotheses);
            py::gil_scoped_release release;
            return s.sample_all(a.x, a.covariance, a.torque, h, a.sun, rng);
          },
          py::arg("x_prev_estimate"), py::arg("covariance"), py::arg("torque"),
          py::arg("hypotheses"), py::arg("sun_direction"), py::arg("rng"),
          (std::string(R"doc(Draws under each hypothesis, with common belief draws; releases the GIL.

The N belief samples are drawn once and shared by every hypothesis, so the differences
between the hypotheses' distributions come from the faults alone.

Parameters
----------)doc") + kBeliefDoc + R"doc(
hypotheses : sequence of FaultKind
    Non-empty, in the order of the result.
sun_direction : (3,) array_like
rng : Rng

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
          << ", severity=" << s.config().severity
          << ", caster=" << (s.caster() ? "yes" : "no") << ")";
        return o.str();
      });
}
