// The EKF (ekf.h).
#include <pybind11/stl.h>

#include <sstream>
#include <string>

#include "arguments.h"
#include "cffdi/ekf.h"

namespace py = pybind11;
using cffdi::bindings::checked_enum;
using cffdi::bindings::checked_field;
using cffdi::bindings::checked_pickle;
using cffdi::bindings::checked_state_pickle;
using cffdi::bindings::positive_arg;
using cffdi::bindings::validated;
using cffdi::Ekf;
using cffdi::EkfConfig;
using cffdi::InvalidArgument;
using cffdi::PoseEstimate;
using cffdi::PoseStatus;
using cffdi::UpdateStatus;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::finite_arg;
using cffdi::bindings::matrix_arg;
using cffdi::bindings::rows_arg;
using cffdi::bindings::vector_arg;

namespace {

using Matrix12d = Eigen::Matrix<double, 12, 12>;

Eigen::Matrix<double, 12, 1> density_arg(const py::handle& obj) {
  return vector_arg<12>(obj, "process_noise_density");
}

}  // namespace

void bind_ekf(py::module_& m) {
  checked_enum(py::enum_<UpdateStatus>(m, "UpdateStatus", R"doc(Outcome of an EKF pose update.

accepted: fused; rejected: the innovation failed the chi-square gate (state unchanged);
skipped: the pose was not ok or carried no usable information (state unchanged).
)doc")
      .value("accepted", UpdateStatus::Accepted, "The pose was fused.")
      .value("rejected", UpdateStatus::Rejected, "The chi-square gate rejected the innovation.")
      .value("skipped", UpdateStatus::Skipped, "No usable pose; the state stays as predicted."));
  m.def("update_status_name", &cffdi::update_status_name, py::arg("status"),
        "The name of an UpdateStatus: 'accepted', 'rejected' or 'skipped'.");
  py::class_<EkfConfig> ekf(m, "EkfConfig", "Process noise and gate of the EKF.");
  ekf
      .def(py::init([](const ArrayLike& density, double gate) {
             EkfConfig c;
             if (!density.is_none()) c.process_noise_density = density_arg(density);
             c.gate_chi2 = gate;
             return validated(c);
           }),
           py::arg_v("process_noise_density", py::none(), "None"),
           py::arg("gate_chi2") = EkfConfig{}.gate_chi2,
           R"doc(Parameters
----------
process_noise_density : (12,) array_like, optional
    Per-second noise densities of the tangent blocks [p, v, theta, omega]: Q = diag(d^2) dt.
    None keeps the defaults (ekf.h: 1e-4 for p, 2e-4 for v and theta, 7e-5 for omega).
gate_chi2 : float
    Pose updates whose squared Mahalanobis innovation exceeds this are rejected (6 dof;
    22.46 is the 0.999 quantile).
)doc")
      .def("validate", &EkfConfig::validate, "Raise CffdiError naming the field that is out of range.");
  checked_field(ekf, "process_noise_density", &EkfConfig::process_noise_density, density_arg,
                "Noise densities (12,) of [p, v, theta, omega], per sqrt(s).");
  checked_field(ekf, "gate_chi2", &EkfConfig::gate_chi2, "Chi-square gate of the pose update (6 dof).");
  ekf
      .def("__repr__",
           [](const EkfConfig& c) {
             std::ostringstream s;
             s << "EkfConfig(process_noise_density=[";
             for (int i = 0; i < 12; ++i) s << (i ? ", " : "") << c.process_noise_density[i];
             s << "], gate_chi2=" << c.gate_chi2 << ")";
             return s.str();
           })
      .def(checked_pickle("EkfConfig", &EkfConfig::process_noise_density, &EkfConfig::gate_chi2));
  py::class_<cffdi::PoseCorrection>(m, "PoseCorrection",
                                    "The EKF's gate verdict and corrected state for one pose.")
      .def_readonly("status", &cffdi::PoseCorrection::status, "UpdateStatus of the pose.")
      .def_readonly("chi2", &cffdi::PoseCorrection::chi2,
                    "Squared Mahalanobis distance of the innovation (NaN when skipped).")
      .def_readonly("state", &cffdi::PoseCorrection::state,
                    "The corrected state (13,), the prior unless accepted.");

  m.def(
      "correct_with_pose",
      [](const ArrayLike& prior, const ArrayLike& covariance, const PoseEstimate& pose,
         double gate_chi2) {
        return cffdi::correct_with_pose(vector_arg<13>(prior, "prior"),
                                        matrix_arg<12, 12>(covariance, "covariance"), pose,
                                        positive_arg(gate_chi2, "gate_chi2"));
      },
      py::arg("prior"), py::arg("covariance"), py::arg("pose"), py::arg("gate_chi2"),
      R"doc(The EKF's pose update of a prior without its covariance: the test and correction of Ekf.update_pose.

Parameters
----------
prior : (13,) array_like
covariance : (12, 12) array_like
pose : PoseEstimate
gate_chi2 : float
    The chi-square gate (EkfConfig.gate_chi2).

Returns
-------
PoseCorrection
)doc");

  py::class_<Ekf>(m, "Ekf", R"doc(Extended Kalman filter on x = [p, v, q, omega] with a multiplicative attitude error.

The error state is [dp, dv, dtheta, domega] (12), q = q_hat (x) exp(dtheta). predict() runs
Dynamics.step with the commanded torque and propagates the covariance with the step's exact
tangent-space Jacobian; update_pose() fuses a PoseEstimate (Joseph form, chi-square gate).
)doc")
      .def(py::init<const cffdi::Dynamics&, const EkfConfig&>(), py::arg("dynamics"),
           py::arg_v("config", EkfConfig{}, "EkfConfig()"))
      .def(
          "initialize",
          [](Ekf& e, const ArrayLike& x, const ArrayLike& covariance,
             const py::object& error_covariance) {
            const auto p = matrix_arg<12, 12>(covariance, "covariance");
            if (error_covariance.is_none()) {
              e.initialize(vector_arg<13>(x, "x"), p);
            } else {
              e.initialize(vector_arg<13>(x, "x"), p,
                           matrix_arg<12, 12>(error_covariance, "error_covariance"));
            }
          },
          py::arg("x"), py::arg("covariance"), py::arg("error_covariance") = py::none(),
          R"doc(Start the filter.

Parameters
----------
x : (13,) array_like
    Initial state [p, v, q, omega]; q must be a unit quaternion.
covariance : (12, 12) array_like
    Symmetric positive definite error-state covariance.
error_covariance : (12, 12) array_like, optional
    The covariance of the estimate's actual error, where it differs from `covariance` (a
    restart that inflates the filter's on purpose); None: `covariance`. Symmetric positive
    definite.
)doc")
      .def(
          "predict",
          [](Ekf& e, const ArrayLike& torque, double dt) {
            e.predict(vector_arg<3>(torque, "torque"), finite_arg(dt, "dt"));
          },
          py::arg("torque"), py::arg("dt"),
          "Propagate over dt (s, > 0) under the commanded body torque (3,), N m (saturated).")
      .def("update_pose", &Ekf::update_pose, py::arg("pose"),
           R"doc(Fuse a pose measurement.

Parameters
----------
pose : PoseEstimate

Returns
-------
UpdateStatus
    skipped when the pose is not ok or unusable (non-finite, covariance not positive
    definite), rejected when the innovation fails the gate; the state is then unchanged.
)doc")
      .def_property_readonly(
          "state", [](const Ekf& e) { return cffdi::State(e.state()); }, "Estimated state (13,).")
      .def_property_readonly(
          "covariance", [](const Ekf& e) { return Matrix12d(e.covariance()); },
          "Error-state covariance (12, 12).")
      .def_property_readonly(
          "error_covariance", [](const Ekf& e) { return Matrix12d(e.error_covariance()); },
          "Covariance (12, 12) of the estimate's actual error: propagated and updated with the "
          "filter's own transitions and gains, from initialize's error_covariance.")
      .def_property_readonly("initialized", &Ekf::initialized, "Whether initialize() was called.")
      .def_property_readonly("last_innovation_chi2", &Ekf::last_innovation_chi2,
                             "Squared Mahalanobis distance of the last update's innovation; NaN "
                             "after a skipped update and before the first one.");
}
