// The information metrics (information.h).
#include <pybind11/stl.h>

#include <random>
#include <string>
#include <vector>

#include "arguments.h"
#include "cffdi/information.h"

namespace py = pybind11;
using cffdi::DensityModel;
using cffdi::EffectDistribution;
using cffdi::GaussianMixture;
using cffdi::GaussianModel;
using cffdi::HypothesisSamples;
using cffdi::InformationConfig;
using cffdi::InformationMetrics;
using cffdi::InvalidArgument;
using cffdi::KernelDensity;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::checked_enum;
using cffdi::bindings::dynamic_vector_arg;
using cffdi::bindings::samples_arg;
using cffdi::bindings::sample_list_arg;

void bind_information(py::module_& m) {
  checked_enum(py::enum_<DensityModel>(m, "DensityModel", "Density model of r under each hypothesis.")
      .value("Gaussian", DensityModel::Gaussian, "One Gaussian per hypothesis (closed-form KLs).")
      .value("Kde", DensityModel::Kde, "A Gaussian KDE per hypothesis (plug-in KLs)."));


  py::class_<InformationConfig> information(m, "InformationConfig", "How the information metrics are estimated.");
  information
      .def(py::init([](DensityModel model, int kl_draws, double regularization) {
             return cffdi::bindings::validated(InformationConfig{model, kl_draws, regularization});
           }),
           py::arg_v("model", DensityModel::Gaussian, "DensityModel.Gaussian"), py::arg("kl_draws") = 200,
           py::arg("regularization") = cffdi::kDefaultRegularization, R"doc(Parameters
----------
model : DensityModel
    Density of r under each hypothesis (and of the ED).
kl_draws : int
    Monte Carlo draws of each KL without a closed form.
regularization : float
    Added to every fitted covariance's diagonal.
)doc")
      .def("validate", &InformationConfig::validate,
           "Raise CffdiError naming the field that is out of range.")
      .def(cffdi::bindings::checked_pickle("InformationConfig", &InformationConfig::model,
                                           &InformationConfig::kl_draws,
                                           &InformationConfig::regularization));
  using cffdi::bindings::checked_field;
  checked_field(information, "model", &InformationConfig::model, "DensityModel.");
  checked_field(information, "kl_draws", &InformationConfig::kl_draws, "Monte Carlo draws per KL.");
  checked_field(information, "regularization", &InformationConfig::regularization,
                "Covariance regularisation.");

  py::class_<InformationMetrics>(m, "InformationMetrics",
                                 "D_detect, D_isolate and EI per fault i = 1..M (index i - 1).")
      .def_readonly("detect", &InformationMetrics::detect, "D_detect^i = KL(p_i || ED), (M,).")
      .def_readonly("isolate", &InformationMetrics::isolate,
                    "D_isolate^i = sum_{j != i, j >= 1} KL(p_i || p_j), (M,).")
      .def_readonly("ei", &InformationMetrics::ei, "EI(u | delta_i) = detect + isolate, (M,).");

  py::class_<EffectDistribution>(m, "EffectDistribution",
                                 "The fault-free baseline ED(r) over the admissible controls.")
      .def_readonly("model", &EffectDistribution::model, "DensityModel.")
      .def_readonly("mixture", &EffectDistribution::mixture, "The mixture (model Gaussian).")
      .def_readonly("kde", &EffectDistribution::kde, "The KDE (model Kde).")
      .def_property_readonly("dimension", &EffectDistribution::dimension, "D.")
      .def(
          "log_density",
          [](const EffectDistribution& ed, const ArrayLike& points) {
            const Eigen::MatrixXd p = samples_arg(points, "points");
            py::gil_scoped_release release;
            return ed.log_density(p);
          },
          py::arg("points"), "Log ED at points (M, D), (M,).");

  m.def(
      "effect_distribution",
      [](const py::object& healthy, const InformationConfig& config) {
        const auto sets = sample_list_arg(healthy, "healthy_per_control");
        py::gil_scoped_release release;
        return cffdi::effect_distribution(sets, config);
      },
      py::arg("healthy_per_control"), py::arg_v("config", InformationConfig(), "InformationConfig()"),
      R"doc(The ED (eq. ED): a Gaussian mixture (Remark 1) or a KDE of the pooled draws.

Parameters
----------
healthy_per_control : list of (N_k, D) array_like
    Draws of r under delta_0 at each admissible control.
config : InformationConfig

Returns
-------
EffectDistribution
)doc");
  m.def("ed_mixture", &cffdi::ed_mixture, py::arg("healthy_per_control"),
        "The ED as the equal-weight mixture of the fault-free Gaussians per control.");
  m.def("detectability", &cffdi::detectability, py::arg("p_i"), py::arg("ed"),
        py::arg("draws"), py::arg("rng"), py::call_guard<py::gil_scoped_release>(),
        R"doc(D_detect = KL(p_i || ED) (eq. detect); exact when the ED has one component.

Parameters
----------
p_i : GaussianModel
ed : GaussianMixture
draws : int
rng : Rng
)doc");
  m.def("isolability", &cffdi::isolability, py::arg("i"), py::arg("models"),
        R"doc(D_isolate^i = sum_{j = 1..M, j != i} KL(p_i || p_j) (eq. isolate).

Parameters
----------
i : int
    Fault index in 1..M.
models : list of GaussianModel
    models[0] = delta_0, models[1..M] the faults.
)doc");

  m.def(
      "information_metrics",
      [](const std::vector<GaussianModel>& models, const GaussianMixture& ed, int kl_draws,
         std::mt19937_64& rng) { return cffdi::information_metrics(models, ed, kl_draws, rng); },
      py::arg("models"), py::arg("ed"), py::arg("kl_draws"), py::arg("rng"),
      py::call_guard<py::gil_scoped_release>(),
      R"doc(D_detect, D_isolate and EI from fitted Gaussians (models[0] = delta_0).

Parameters
----------
models : list of GaussianModel
ed : GaussianMixture
kl_draws : int
rng : Rng

Returns
-------
InformationMetrics
)doc");
  m.def(
      "information_metrics",
      [](const py::object& hypotheses, const EffectDistribution* ed,
         const InformationConfig& config, std::mt19937_64& rng) {
        HypothesisSamples h{sample_list_arg(hypotheses, "hypotheses")};
        py::gil_scoped_release release;
        return ed == nullptr ? cffdi::information_metrics(h, config, rng)
                             : cffdi::information_metrics(h, *ed, config, rng);
      },
      py::arg("hypotheses"), py::arg("ed").none(true), py::arg("config"), py::arg("rng"),
      R"doc(D_detect, D_isolate and EI (eqs. detect, isolate, EI) from draws of r at one control.

Parameters
----------
hypotheses : list of (N_j, D) array_like
    Index 0 delta_0, 1..M the faults.
ed : EffectDistribution or None
    None: the ED is the fault-free density at this control alone.
config : InformationConfig
rng : Rng

Returns
-------
InformationMetrics
)doc");
  m.def(
      "effective_information",
      [](const py::object& hypotheses, const EffectDistribution& ed,
         const InformationConfig& config, std::mt19937_64& rng) {
        HypothesisSamples h{sample_list_arg(hypotheses, "hypotheses")};
        py::gil_scoped_release release;
        return cffdi::effective_information(h, ed, config, rng);
      },
      py::arg("hypotheses"), py::arg("ed"), py::arg("config"), py::arg("rng"),
      R"doc(EI(u | delta_i) for i = 1..M, (M,); see information_metrics.)doc");
  m.def(
      "weighted_ei",
      [](const ArrayLike& ei, const ArrayLike& weights) {
        return cffdi::weighted_ei(dynamic_vector_arg(ei, "ei"),
                                  dynamic_vector_arg(weights, "weights"));
      },
      py::arg("ei"), py::arg("weights"), R"doc(EI_w = sum_i w_i EI_i (eq. EI_weighted).

Parameters
----------
ei : (M,) array_like
weights : (M,) array_like
    >= 0, summing to 1 within 1e-9.
)doc");
}
