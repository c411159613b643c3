#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <random>
#include <string>
#include <vector>

#include "arguments.h"
#include "cffdi/density.h"

namespace py = pybind11;
using cffdi::bindings::checked_enum;
using cffdi::BandwidthRule;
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
using cffdi::bindings::dynamic_vector_arg;
using cffdi::bindings::finite_arg;
using cffdi::bindings::float_array;

namespace {

// An (N, D) array of draws, D any extent.
Eigen::MatrixXd samples_arg(const py::handle& obj, const std::string& name) {
  const auto a = float_array(obj, name.c_str(), {-1, -1});
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  return Eigen::Map<const RowMajor>(a.data(), a.shape(0), a.shape(1));
}

// A list of (N_k, D) arrays, named name[k] in errors.
std::vector<Eigen::MatrixXd> sample_list_arg(const py::handle& obj, const char* name) {
  if (!py::isinstance<py::sequence>(obj) || py::isinstance<py::str>(obj)) {
    throw InvalidArgument(std::string("argument '") + name +
                          "': expected a sequence of (N, D) arrays");
  }
  const auto seq = py::reinterpret_borrow<py::sequence>(obj);
  std::vector<Eigen::MatrixXd> out;
  out.reserve(seq.size());
  for (std::size_t k = 0; k < seq.size(); ++k) {
    out.push_back(samples_arg(seq[k], std::string(name) + "[" + std::to_string(k) + "]"));
  }
  return out;
}

// Points (M, D) give an (M,) array, one point (D,) gives a float.
template <typename Model>
py::object log_density_of(const Model& model, const ArrayLike& points) {
  const py::array a = py::array::ensure(points);
  if (a && a.ndim() == 1) {
    const Eigen::VectorXd x = dynamic_vector_arg(points, "points");
    double value = 0.0;
    {
      py::gil_scoped_release release;
      value = model.log_density(x);
    }
    return py::float_(value);
  }
  const Eigen::MatrixXd p = samples_arg(points, "points");
  Eigen::VectorXd values;
  {
    py::gil_scoped_release release;
    values = model.log_density(p);
  }
  return py::cast(values);
}

constexpr const char* kLogDensityDoc = R"doc(Natural log of the density.

Parameters
----------
points : (M, D) or (D,) array_like

Returns
-------
(M,) ndarray, or a float for one point of shape (D,).
)doc";

}  // namespace

void bind_density(py::module_& m) {
  m.attr("DEFAULT_REGULARIZATION") = cffdi::kDefaultRegularization;

  checked_enum(py::enum_<BandwidthRule>(m, "BandwidthRule", "Rule of thumb for a KDE's bandwidth factor.")
      .value("Scott", BandwidthRule::Scott, "n^(-1/(d+4)), scipy's default.")
      .value("Silverman", BandwidthRule::Silverman, "(n (d+2) / 4)^(-1/(d+4))."));

  checked_enum(py::enum_<DensityModel>(m, "DensityModel", "Density model of r under each hypothesis.")
      .value("Gaussian", DensityModel::Gaussian, "One Gaussian per hypothesis (closed-form KLs).")
      .value("Kde", DensityModel::Kde, "A Gaussian KDE per hypothesis (plug-in KLs)."));

  py::class_<GaussianModel>(m, "GaussianModel",
                            "A multivariate normal density N(mean, covariance) of r.")
      .def(py::init([](const ArrayLike& mean, const ArrayLike& covariance) {
             const Eigen::VectorXd mu = dynamic_vector_arg(mean, "mean");
             const auto c = float_array(covariance, "covariance", {mu.size(), mu.size()});
             using RowMajor =
                 Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
             return cffdi::make_gaussian(mu, Eigen::Map<const RowMajor>(c.data(), mu.size(),
                                                                         mu.size()));
           }),
           py::arg("mean"), py::arg("covariance"), R"doc(Parameters
----------
mean : (D,) array_like
covariance : (D, D) array_like
    Symmetric positive definite.
)doc")
      .def_readonly("mean", &GaussianModel::mean, "Mean (D,).")
      .def_readonly("covariance", &GaussianModel::covariance, "Covariance (D, D).")
      .def_readonly("log_normalizer", &GaussianModel::log_normalizer,
                    "-0.5 (D log 2 pi + log det covariance).")
      .def_property_readonly("dimension", &GaussianModel::dimension, "D, the number of tests.")
      .def("log_density", &log_density_of<GaussianModel>, py::arg("points"), kLogDensityDoc)
      .def(
          "sample",
          [](const GaussianModel& g, int count, std::mt19937_64& rng) {
            Eigen::MatrixXd out;
            {
              py::gil_scoped_release release;
              out = g.sample(count, rng);
            }
            return out;
          },
          py::arg("count"), py::arg("rng"), R"doc(Draws from the density.

Parameters
----------
count : int
rng : Rng

Returns
-------
(count, D) ndarray
)doc")
      .def(cffdi::bindings::checked_state_pickle(
          "GaussianModel", 2,
          [](const GaussianModel& g) { return py::make_tuple(g.mean, g.covariance); },
          [](const py::tuple& t) {
            return cffdi::make_gaussian(t[0].cast<Eigen::VectorXd>(),
                                        t[1].cast<Eigen::MatrixXd>());
          }));

  m.def(
      "fit_gaussian",
      [](const ArrayLike& samples, double regularization) {
        const Eigen::MatrixXd s = samples_arg(samples, "samples");
        finite_arg(regularization, "regularization");
        py::gil_scoped_release release;
        return cffdi::fit_gaussian(s, regularization);
      },
      py::arg("samples"), py::arg("regularization") = cffdi::kDefaultRegularization,
      R"doc(Gaussian fit: the sample mean and the ddof = 1 covariance + regularization * I.

Parameters
----------
samples : (N, D) array_like
    N >= 2 draws of r.
regularization : float
    Added to the covariance's diagonal, so that a test constant over every draw still gives a
    proper density.

Returns
-------
GaussianModel

Raises
------
CffdiError
    Fewer than 2 draws, NaN, or a covariance singular to machine precision.
)doc");

  m.def("scott_factor", &cffdi::scott_factor, py::arg("count"), py::arg("dimension"),
        "Scott's bandwidth factor n^(-1/(d+4)).");
  m.def("silverman_factor", &cffdi::silverman_factor, py::arg("count"), py::arg("dimension"),
        "Silverman's bandwidth factor (n (d+2) / 4)^(-1/(d+4)).");

  py::class_<KernelDensity>(m, "KernelDensity", R"doc(A Gaussian kernel density estimate of r.

(1/N) sum_i N(r; r_i, h^2 Sigma), Sigma the data covariance (ddof = 1) + regularization * I:
scipy.stats.gaussian_kde when regularization = 0. Built by fit_kde.
)doc")
      .def_readonly("samples", &KernelDensity::samples, "The draws (N, D).")
      .def_readonly("bandwidth_factor", &KernelDensity::bandwidth_factor, "The factor h.")
      .def_readonly("data_covariance", &KernelDensity::data_covariance,
                    "Data covariance (D, D), ddof = 1, regularised.")
      .def_readonly("covariance", &KernelDensity::covariance, "Kernel covariance h^2 Sigma.")
      .def_property_readonly("dimension", &KernelDensity::dimension, "D.")
      .def_property_readonly("count", &KernelDensity::count, "N.")
      .def("log_density", &log_density_of<KernelDensity>, py::arg("points"), kLogDensityDoc)
      .def(
          "log_density_leave_one_out",
          [](const KernelDensity& k) {
            Eigen::VectorXd out;
            {
              py::gil_scoped_release release;
              out = k.log_density_leave_one_out();
            }
            return out;
          },
          R"doc(Log density at every sample without its own kernel, (N,).)doc");

  m.def(
      "fit_kde",
      [](const ArrayLike& samples, BandwidthRule rule, double regularization) {
        const Eigen::MatrixXd s = samples_arg(samples, "samples");
        finite_arg(regularization, "regularization");
        py::gil_scoped_release release;
        return cffdi::fit_kde(s, rule, regularization);
      },
      py::arg("samples"), py::arg_v("bandwidth", BandwidthRule::Scott, "BandwidthRule.Scott"),
      py::arg("regularization") = cffdi::kDefaultRegularization,
      R"doc(Gaussian KDE with a rule-of-thumb bandwidth factor, or a given factor (overload).

Parameters
----------
samples : (N, D) array_like
    N >= 2 draws of r.
bandwidth : BandwidthRule or float
    Scott (default), Silverman, or the factor h > 0 itself (e.g. from
    cffdi.density.select_bandwidth_factor).
regularization : float
    Added to the data covariance's diagonal before scaling by h^2.

Returns
-------
KernelDensity
)doc");
  m.def(
      "fit_kde",
      [](const ArrayLike& samples, double factor, double regularization) {
        const Eigen::MatrixXd s = samples_arg(samples, "samples");
        finite_arg(factor, "bandwidth");
        finite_arg(regularization, "regularization");
        py::gil_scoped_release release;
        return cffdi::fit_kde(s, factor, regularization);
      },
      py::arg("samples"), py::arg("bandwidth"),
      py::arg("regularization") = cffdi::kDefaultRegularization,
      "Gaussian KDE with the bandwidth factor h = bandwidth.");

  py::class_<GaussianMixture>(m, "GaussianMixture",
                              "sum_k w_k N(r; mu_k, Sigma_k), e.g. the ED of Remark 1.")
      .def(py::init([](const ArrayLike& weights, std::vector<GaussianModel> components) {
             return cffdi::make_mixture(dynamic_vector_arg(weights, "weights"),
                                        std::move(components));
           }),
           py::arg("weights"), py::arg("components"), R"doc(Parameters
----------
weights : (K,) array_like
    >= 0, summing to 1 within 1e-9.
components : list of GaussianModel
    K components of one dimension.
)doc")
      .def_readonly("weights", &GaussianMixture::weights, "Weights (K,).")
      .def_readonly("components", &GaussianMixture::components, "The K GaussianModels.")
      .def_property_readonly("dimension", &GaussianMixture::dimension, "D.")
      .def("log_density", &log_density_of<GaussianMixture>, py::arg("points"), kLogDensityDoc)
      .def(
          "sample",
          [](const GaussianMixture& g, int count, std::mt19937_64& rng) {
            Eigen::MatrixXd out;
            {
              py::gil_scoped_release release;
              out = g.sample(count, rng);
            }
            return out;
          },
          py::arg("count"), py::arg("rng"), "Draws (count, D) from the mixture.");

  m.def("mixture_of", &cffdi::mixture_of, py::arg("components"),
        "The equal-weight mixture of the components (the paper's Remark 1).");

  m.def("kl_gaussian", &cffdi::kl_gaussian, py::arg("p"), py::arg("q"),
        "KL(p || q) of two Gaussians in closed form, nats.");
  m.def(
      "kl_estimate",
      [](const ArrayLike& log_p, const ArrayLike& log_q) {
        return cffdi::kl_estimate(dynamic_vector_arg(log_p, "log_p", false),
                                  dynamic_vector_arg(log_q, "log_q", false));
      },
      py::arg("log_p"), py::arg("log_q"), R"doc(Plug-in KL estimate mean(log_p - log_q).

Parameters
----------
log_p, log_q : (N,) array_like
    log p and log q at N draws of p (log_q may be -inf: the estimate is then inf).

Returns
-------
float
)doc");

  const char* kl_mc_doc = R"doc(KL(p || q) by Monte Carlo over `draws` draws of p, nats.

Parameters
----------
p : GaussianModel or GaussianMixture
q : GaussianMixture or KernelDensity
draws : int
rng : Rng
)doc";
  m.def(
      "kl",
      [](const GaussianModel& p, const GaussianMixture& q, int draws, std::mt19937_64& rng) {
        return cffdi::kl(p, q, draws, rng);
      },
      py::arg("p"), py::arg("q"), py::arg("draws"), py::arg("rng"),
      py::call_guard<py::gil_scoped_release>(), kl_mc_doc);
  m.def(
      "kl",
      [](const GaussianModel& p, const KernelDensity& q, int draws, std::mt19937_64& rng) {
        return cffdi::kl(p, q, draws, rng);
      },
      py::arg("p"), py::arg("q"), py::arg("draws"), py::arg("rng"),
      py::call_guard<py::gil_scoped_release>(), kl_mc_doc);
  m.def(
      "kl",
      [](const GaussianMixture& p, const GaussianMixture& q, int draws, std::mt19937_64& rng) {
        return cffdi::kl(p, q, draws, rng);
      },
      py::arg("p"), py::arg("q"), py::arg("draws"), py::arg("rng"),
      py::call_guard<py::gil_scoped_release>(), kl_mc_doc);
  const char* kl_kde_doc =
      "KL(p || q) of a KDE p over its own samples, log p leave-one-out (no draws), nats.";
  m.def(
      "kl", [](const KernelDensity& p, const KernelDensity& q) { return cffdi::kl(p, q); },
      py::arg("p"), py::arg("q"), py::call_guard<py::gil_scoped_release>(), kl_kde_doc);
  m.def(
      "kl", [](const KernelDensity& p, const GaussianModel& q) { return cffdi::kl(p, q); },
      py::arg("p"), py::arg("q"), py::call_guard<py::gil_scoped_release>(), kl_kde_doc);
  m.def(
      "kl", [](const KernelDensity& p, const GaussianMixture& q) { return cffdi::kl(p, q); },
      py::arg("p"), py::arg("q"), py::call_guard<py::gil_scoped_release>(), kl_kde_doc);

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
