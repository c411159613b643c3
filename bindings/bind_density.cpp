// The density models of r and the KL divergences between them (density.h).
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <random>
#include <string>
#include <vector>

#include "arguments.h"
#include "cffdi/density.h"

namespace py = pybind11;
using cffdi::BandwidthRule;
using cffdi::GaussianMixture;
using cffdi::GaussianModel;
using cffdi::InvalidArgument;
using cffdi::KernelDensity;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::checked_enum;
using cffdi::bindings::dynamic_vector_arg;
using cffdi::bindings::finite_arg;
using cffdi::bindings::samples_arg;
using cffdi::bindings::sample_list_arg;

namespace {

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
}
