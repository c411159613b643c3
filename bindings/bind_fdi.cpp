// Passive FDI (likelihood ratio + Bayes weights) and the threshold baseline FB (fdi.h).
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "arguments.h"
#include "cffdi/fdi.h"

namespace py = pybind11;
using cffdi::InvalidArgument;
using cffdi::PassiveFdi;
using cffdi::PassiveFdiConfig;
using cffdi::PassiveFdiResult;
using cffdi::ThresholdBaselineConfig;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::dynamic_vector_arg;
using cffdi::bindings::checked_field;
using cffdi::bindings::checked_pickle;
using cffdi::bindings::validated;
using cffdi::bindings::validated_setter;

namespace {

// tau and weight_floor are stored as logs; a value outside (0, inf) has none.
double log_arg(double value, const char* name) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw InvalidArgument(std::string("argument '") + name + "': must be positive and finite, got " +
                          std::to_string(value));
  }
  return std::log(value);
}

// Log-likelihoods may be -inf but never NaN or +inf; the C++ check says which entry, the
// message here names the argument.
Eigen::VectorXd log_likelihoods_arg(const ArrayLike& obj) {
  const Eigen::VectorXd l = dynamic_vector_arg(obj, "log_likelihoods", false);
  for (Eigen::Index j = 0; j < l.size(); ++j) {
    if (std::isnan(l[j]) || l[j] == std::numeric_limits<double>::infinity()) {
      throw InvalidArgument("argument 'log_likelihoods': entry " + std::to_string(j) +
                            " must be a number < +inf (-inf is allowed), got " +
                            std::to_string(l[j]));
    }
  }
  return l;
}

}  // namespace

void bind_fdi(py::module_& m) {
  py::class_<PassiveFdiConfig> passive(m, "PassiveFdiConfig", "Threshold, weight floor and latching of the passive FDI.");
  passive
      .def(py::init([](double tau, double weight_floor, int clear_after, bool cumulative) {
             return validated(PassiveFdiConfig{log_arg(tau, "tau"),
                                               log_arg(weight_floor, "weight_floor"), clear_after,
                                               cumulative});
           }),
           py::arg("tau") = 100.0, py::arg("weight_floor") = 1e-6, py::arg("clear_after") = 0,
           py::arg("cumulative") = PassiveFdiConfig{}.cumulative,
           R"doc(Parameters
----------
tau : float
    Likelihood-ratio threshold (> 0): a fault is declared when max_j S_j > log tau.
weight_floor : float
    Lowest weight, in (0, 1); M * weight_floor < 1 is checked by PassiveFdi.
clear_after : int
    Consecutive steps below tau that clear a declared fault; 0 latches the declaration.
cumulative : bool
    S_j is Page's CUSUM max(0, S_j + log(p_j / p_0)) over the steps (True), or this step's
    log(p_j / p_0) alone, the paper's test (False).
)doc")
      .def_property(
          "tau", [](const PassiveFdiConfig& c) { return std::exp(c.log_tau); },
          [](PassiveFdiConfig& c, double tau) {
            validated_setter(&PassiveFdiConfig::log_tau)(c, log_arg(tau, "tau"));
          },
          "The threshold tau (> 0).")
      .def("validate", &PassiveFdiConfig::validate,
           "Raise CffdiError naming the field that is out of range.")
      .def(checked_pickle("PassiveFdiConfig", &PassiveFdiConfig::log_tau,
                          &PassiveFdiConfig::log_weight_floor, &PassiveFdiConfig::clear_after,
                          &PassiveFdiConfig::cumulative));
  checked_field(passive, "log_tau", &PassiveFdiConfig::log_tau, "log tau (finite).");
  checked_field(passive, "log_weight_floor", &PassiveFdiConfig::log_weight_floor,
                "log of the lowest weight (< 0).");
  checked_field(passive, "clear_after", &PassiveFdiConfig::clear_after,
                "Steps below tau that clear a declaration (0: latch).");
  checked_field(passive, "cumulative", &PassiveFdiConfig::cumulative,
                "The test on Page's CUSUM of each log ratio (True) or on one step's (False).");
  passive
      .def("__repr__", [](const PassiveFdiConfig& c) {
        std::ostringstream s;
        s << "PassiveFdiConfig(tau=" << std::exp(c.log_tau)
          << ", weight_floor=" << std::exp(c.log_weight_floor)
          << ", clear_after=" << c.clear_after
          << ", cumulative=" << (c.cumulative ? "True" : "False") << ")";
        return s.str();
      });

  py::class_<PassiveFdiResult>(m, "PassiveFdiResult", "What one passive FDI step decided.")
      .def_readonly("detected", &PassiveFdiResult::detected,
                    "This step's test: detection_statistic > log tau.")
      .def_readonly("detection_statistic", &PassiveFdiResult::detection_statistic,
                    "max_j S_j (cumulative) or this step's max_j log(p_j / p_0).")
      .def_readonly("declared", &PassiveFdiResult::declared,
                    "A fault is declared (latched unless clear_after > 0).")
      .def_readonly("best", &PassiveFdiResult::best, "j* = argmax_j p_j / p_0, in 1..M.")
      .def_readonly("max_log_likelihood_ratio", &PassiveFdiResult::max_log_likelihood_ratio,
                    "max_j log(p_j / p_0).")
      .def_readonly("log_likelihood_ratios", &PassiveFdiResult::log_likelihood_ratios,
                    "log(p_j / p_0) for j = 1..M, shape (M,).")
      .def_readonly("weights", &PassiveFdiResult::weights,
                    "Weights w_1..w_M after the update, shape (M,), summing to 1.")
      .def_readonly("isolated", &PassiveFdiResult::isolated,
                    "argmax_j w_j (1..M) once a fault is declared, else 0 (healthy).")
      .def("__repr__", [](const PassiveFdiResult& r) {
        std::ostringstream s;
        s << "PassiveFdiResult(detected=" << (r.detected ? "True" : "False")
          << ", declared=" << (r.declared ? "True" : "False") << ", best=" << r.best
          << ", isolated=" << r.isolated << ")";
        return s.str();
      });

  py::class_<PassiveFdi>(m, "PassiveFdi", R"doc(Passive FDI: likelihood-ratio detection and Bayes weights (fdi.h).

Weights over the faults delta_1..delta_M live in log space, update at every step by the
paper's eq. (weight), and are floored so that a belief can recover. A fault is declared when
max_j p(r' | delta_j) / p(r' | delta_0) exceeds tau; the isolated fault is then argmax_j w_j.
)doc")
      .def(py::init([](int fault_count, const PassiveFdiConfig& config) {
             if (fault_count < 1) {
               throw InvalidArgument("argument 'fault_count': must be >= 1, got " +
                                     std::to_string(fault_count));
             }
             return PassiveFdi(fault_count, config);
           }),
           py::arg("fault_count") = 3, py::arg_v("config", PassiveFdiConfig{}, "PassiveFdiConfig()"),
           R"doc(Parameters
----------
fault_count : int
    M, the number of fault hypotheses (>= 1).
config : PassiveFdiConfig
)doc")
      .def(
          "step",
          [](PassiveFdi& f, const ArrayLike& log_likelihoods) {
            return f.step(log_likelihoods_arg(log_likelihoods));
          },
          py::arg("log_likelihoods"),
          R"doc(One FDI step.

Parameters
----------
log_likelihoods : (M + 1,) array_like
    log p(r' | do(u), do(delta_j)) for j = 0 (healthy), 1..M; -inf is allowed.

Returns
-------
PassiveFdiResult
)doc")
      .def("reset", &PassiveFdi::reset,
           "Back to uniform weights, the cumulative sums at 0, nothing declared.")
      .def("reset_weights", &PassiveFdi::reset_weights,
           "Back to uniform weights alone; the cumulative sums and the declaration stay.")
      .def(
          "set_weights",
          [](PassiveFdi& f, const ArrayLike& w) { f.set_weights(dynamic_vector_arg(w, "weights")); },
          py::arg("weights"), "Replace the weights (M,), each > 0 (normalised and floored).")
      .def_property_readonly("fault_count", &PassiveFdi::fault_count, "M.")
      .def_property_readonly(
          "config", [](const PassiveFdi& f) { return f.config(); }, "The PassiveFdiConfig (a copy).")
      .def_property_readonly(
          "weights", [](const PassiveFdi& f) { return f.weights(); }, "w_1..w_M, shape (M,).")
      .def_property_readonly(
          "log_weights", [](const PassiveFdi& f) { return Eigen::VectorXd(f.log_weights()); },
          "log w_1..log w_M, shape (M,).")
      .def_property_readonly(
          "cumulative_log_likelihood_ratios",
          [](const PassiveFdi& f) { return Eigen::VectorXd(f.cumulative_log_likelihood_ratios()); },
          "S_1..S_M after the last step, shape (M,) (zeros when not cumulative).")
      .def_property_readonly("declared", &PassiveFdi::declared, "A fault is declared.")
      .def_property_readonly("steps", &PassiveFdi::steps, "Steps taken since the last reset.")
      .def_property_readonly("most_likely", &PassiveFdi::most_likely,
                             "argmax_j w_j in 1..M, declared or not.");

  py::class_<ThresholdBaselineConfig>(m, "ThresholdBaselineConfig",
                                      "Thresholds of the baseline FB (the paper's 0.3, 0.5, 0.02).")
      .def(py::init([](double r6, double r2, double r1) {
             return validated(ThresholdBaselineConfig{r6, r2, r1});
           }),
           py::arg("r6") = 0.3, py::arg("r2") = 0.5, py::arg("r1") = 0.02,
           R"doc(Parameters
----------
r6, r2, r1 : float
    dynamic_scene above r6, else sensor_damage above r2, else visually_deprived above r1.
)doc")
      .def_readonly("r6", &ThresholdBaselineConfig::r6, "dynamic_scene threshold on r6.")
      .def_readonly("r2", &ThresholdBaselineConfig::r2, "sensor_damage threshold on r2.")
      .def_readonly("r1", &ThresholdBaselineConfig::r1, "visually_deprived threshold on r1.")
      .def(checked_pickle("ThresholdBaselineConfig", &ThresholdBaselineConfig::r6,
                          &ThresholdBaselineConfig::r2, &ThresholdBaselineConfig::r1));

  m.def(
      "threshold_baseline",
      [](const ArrayLike& r, const ThresholdBaselineConfig& config) {
        return cffdi::threshold_baseline(dynamic_vector_arg(r, "r"), config);
      },
      py::arg("r"), py::arg_v("config", ThresholdBaselineConfig{}, "ThresholdBaselineConfig()"),
      R"doc(The paper's threshold baseline FB.

dynamic_scene if r6 > 0.3; else sensor_damage if r2 > 0.5; else visually_deprived if r1 > 0.02;
else none.

Parameters
----------
r : (6,) array_like
    The normalised tests r1..r6.
config : ThresholdBaselineConfig

Returns
-------
FaultKind
)doc");
}
