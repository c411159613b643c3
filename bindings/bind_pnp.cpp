// The pose from 2D-3D correspondences (pnp.h).
#include <pybind11/stl.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "arguments.h"
#include "cffdi/pnp.h"

namespace py = pybind11;
using cffdi::bindings::checked_enum;
using cffdi::bindings::checked_field;
using cffdi::bindings::checked_pickle;
using cffdi::bindings::checked_state_pickle;
using cffdi::bindings::positive_arg;
using cffdi::bindings::validated;
using cffdi::InvalidArgument;
using cffdi::PnpConfig;
using cffdi::PoseEstimate;
using cffdi::PoseStatus;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::finite_arg;
using cffdi::bindings::matrix_arg;
using cffdi::bindings::rows_arg;
using cffdi::bindings::vector_arg;

namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

std::vector<int> inliers_arg(const py::handle& obj) {
  std::vector<int> out;
  if (obj.is_none()) return out;
  const py::array raw = py::array::ensure(obj);
  if (!raw || raw.ndim() != 1 || (raw.size() > 0 && raw.dtype().kind() != 'i' &&
                                  raw.dtype().kind() != 'u')) {
    throw InvalidArgument("argument 'inliers': expected a 1-D sequence of integer indices");
  }
  const auto a = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(raw);
  out.reserve(static_cast<std::size_t>(a.size()));
  for (py::ssize_t i = 0; i < a.size(); ++i) {
    if (a.data()[i] < 0) throw InvalidArgument("argument 'inliers': indices must be >= 0");
    out.push_back(static_cast<int>(a.data()[i]));
  }
  return out;
}

Matrix6d covariance6_arg(const py::handle& obj) {
  Matrix6d c = matrix_arg<6, 6>(obj, "covariance");
  if ((c - c.transpose()).cwiseAbs().maxCoeff() > 1e-9 * std::max(1.0, c.cwiseAbs().maxCoeff())) {
    throw InvalidArgument("argument 'covariance': must be symmetric");
  }
  return c;
}

std::string pnp_repr(const PnpConfig& c) {
  std::ostringstream s;
  s << "PnpConfig(min_correspondences=" << c.min_correspondences
    << ", ransac_iterations=" << c.ransac_iterations
    << ", ransac_threshold_px=" << c.ransac_threshold_px
    << ", ransac_confidence=" << c.ransac_confidence << ", min_inliers=" << c.min_inliers
    << ", refine=" << (c.refine ? "True" : "False") << ", huber_scale_px=" << c.huber_scale_px
    << ", pixel_sigma_px=" << c.pixel_sigma_px << ")";
  return s.str();
}

}  // namespace

void bind_pnp(py::module_& m) {
  checked_enum(py::enum_<PoseStatus>(m, "PoseStatus", R"doc(Outcome of a pose estimate (pnp.h).

Member names are those of pose_status_name: ok, too_few_correspondences, ransac_failed,
refinement_failed, non_finite. Only ``ok`` carries a pose; the others are reliability signals.
)doc")
      .value("ok", PoseStatus::Ok, "A refined pose with its covariance.")
      .value("too_few_correspondences", PoseStatus::TooFewCorrespondences,
             "Fewer correspondences than PnpConfig.min_correspondences.")
      .value("ransac_failed", PoseStatus::RansacFailed,
             "No model explained PnpConfig.min_inliers correspondences.")
      .value("refinement_failed", PoseStatus::RefinementFailed,
             "The refinement did not converge, or the inliers leave the pose undetermined "
             "(collinear or coincident landmarks).")
      .value("non_finite", PoseStatus::NonFinite, "An input row or the result was NaN or infinite."));
  m.def("pose_status_name", &cffdi::pose_status_name, py::arg("status"),
        "The name of a PoseStatus: 'ok', 'too_few_correspondences', 'ransac_failed', "
        "'refinement_failed' or 'non_finite'.");

  m.attr("MAX_RANSAC_ITERATIONS") = cffdi::kMaxRansacIterations;
  const PnpConfig pnp_default{};
  py::class_<PnpConfig> pnp(m, "PnpConfig", "Settings of the PnP RANSAC and its Ceres refinement.");
  pnp
      .def(py::init([](int min_correspondences, int ransac_iterations, double ransac_threshold_px,
                       double ransac_confidence, int min_inliers, bool refine,
                       double huber_scale_px, double pixel_sigma_px) {
             return validated(PnpConfig{min_correspondences, ransac_iterations, ransac_threshold_px,
                                        ransac_confidence, min_inliers, refine, huber_scale_px,
                                        pixel_sigma_px});
           }),
           py::arg("min_correspondences") = pnp_default.min_correspondences,
           py::arg("ransac_iterations") = pnp_default.ransac_iterations,
           py::arg("ransac_threshold_px") = pnp_default.ransac_threshold_px,
           py::arg("ransac_confidence") = pnp_default.ransac_confidence,
           py::arg("min_inliers") = pnp_default.min_inliers,
           py::arg("refine") = pnp_default.refine,
           py::arg("huber_scale_px") = pnp_default.huber_scale_px,
           py::arg("pixel_sigma_px") = pnp_default.pixel_sigma_px,
           R"doc(Parameters
----------
min_correspondences : int
    Fewer correspondences give too_few_correspondences (>= 4).
ransac_iterations : int
    Most RANSAC samples drawn, in [1, MAX_RANSAC_ITERATIONS]; fewer when the confidence is reached.
ransac_threshold_px : float
    Reprojection error (pixels, Euclidean) below which a correspondence is an inlier.
ransac_confidence : float
    Probability in (0, 1) that RANSAC drew an outlier-free sample when it stops early.
min_inliers : int
    Fewer inliers give ransac_failed (>= 3).
refine : bool
    Refine the RANSAC pose over its inliers with Ceres (Huber loss).
huber_scale_px : float
    Scale of the refinement's Huber loss, pixels.
pixel_sigma_px : float
    Keypoint noise, pixels; scales the reported covariance.
)doc")
      .def("validate", &PnpConfig::validate, "Raise CffdiError naming the field that is out of range.")
      .def("__repr__", &pnp_repr)
      .def(checked_pickle("PnpConfig", &PnpConfig::min_correspondences, &PnpConfig::ransac_iterations,
                          &PnpConfig::ransac_threshold_px, &PnpConfig::ransac_confidence,
                          &PnpConfig::min_inliers, &PnpConfig::refine, &PnpConfig::huber_scale_px,
                          &PnpConfig::pixel_sigma_px));
  checked_field(pnp, "min_correspondences", &PnpConfig::min_correspondences,
                "Fewer correspondences give too_few_correspondences.");
  checked_field(pnp, "ransac_iterations", &PnpConfig::ransac_iterations, "Most RANSAC samples drawn.");
  checked_field(pnp, "ransac_threshold_px", &PnpConfig::ransac_threshold_px,
                "Inlier reprojection threshold, pixels.");
  checked_field(pnp, "ransac_confidence", &PnpConfig::ransac_confidence,
                "RANSAC's early-stopping confidence, in (0, 1).");
  checked_field(pnp, "min_inliers", &PnpConfig::min_inliers, "Fewer inliers give ransac_failed.");
  checked_field(pnp, "refine", &PnpConfig::refine, "Whether the Ceres refinement runs.");
  checked_field(pnp, "huber_scale_px", &PnpConfig::huber_scale_px,
                "Huber scale of the refinement, pixels.");
  checked_field(pnp, "pixel_sigma_px", &PnpConfig::pixel_sigma_px,
                "Keypoint noise that scales the covariance, pixels.");
  py::class_<PoseEstimate>(m, "PoseEstimate", R"doc(A camera pose from 2D-3D correspondences.

position: camera position in the asteroid frame (m); attitude: quaternion [w, x, y, z], camera
to asteroid; covariance (6, 6) of [dp (m), dtheta (rad, body frame, q = q_hat (x) exp(dtheta))];
inliers: indices into the correspondences; rms_reprojection_px over the inliers.
)doc")
      .def(py::init([](PoseStatus status, const ArrayLike& position, const ArrayLike& attitude,
                       const ArrayLike& covariance, const ArrayLike& inliers, double rms) {
             PoseEstimate e;
             e.status = status;
             e.position = vector_arg<3>(position, "position");
             e.attitude = vector_arg<4>(attitude, "attitude");
             const double qn = e.attitude.norm();
             if (!(qn > 0.5 && qn < 2.0)) {
               throw InvalidArgument("argument 'attitude': must be a (near) unit quaternion");
             }
             e.attitude /= qn;
             e.covariance = covariance6_arg(covariance);
             e.inliers = inliers_arg(inliers);
             e.rms_reprojection_px = finite_arg(rms, "rms_reprojection_px");
             return e;
           }),
           py::arg_v("status", PoseStatus::TooFewCorrespondences,
                     "PoseStatus.too_few_correspondences"),
           py::arg_v("position", Eigen::Vector3d(Eigen::Vector3d::Zero()), "[0.0, 0.0, 0.0]"),
           py::arg_v("attitude", Eigen::Vector4d(1.0, 0.0, 0.0, 0.0), "[1.0, 0.0, 0.0, 0.0]"),
           py::arg_v("covariance", PoseEstimate{}.covariance, "1e12 * numpy.eye(6)"),
           py::arg_v("inliers", py::none(), "None"), py::arg("rms_reprojection_px") = 0.0,
           R"doc(A pose measurement, e.g. to feed Ekf.update_pose from elsewhere.

The defaults are those of a failed estimate; a measurement passes status=PoseStatus.ok.

Parameters
----------
status : PoseStatus
position : (3,) array_like
attitude : (4,) array_like
    Quaternion [w, x, y, z], camera to asteroid; normalised.
covariance : (6, 6) array_like
    Symmetric covariance of [dp, dtheta].
inliers : sequence of int, optional
rms_reprojection_px : float
)doc")
      .def_readonly("status", &PoseEstimate::status, "PoseStatus.")
      .def_readonly("position", &PoseEstimate::position, "Camera position (3,) in the asteroid frame, m.")
      .def_readonly("attitude", &PoseEstimate::attitude,
                    "Quaternion (4,) [w, x, y, z], camera to asteroid.")
      .def_readonly("covariance", &PoseEstimate::covariance,
                    "Covariance (6, 6) of [dp, dtheta]; a large diagonal when not ok.")
      .def_readonly("inliers", &PoseEstimate::inliers, "Indices of the inlier correspondences.")
      .def_readonly("rms_reprojection_px", &PoseEstimate::rms_reprojection_px,
                    "RMS reprojection error over the inliers, pixels.")
      .def_property_readonly("ok", &PoseEstimate::ok, "True when status is PoseStatus.ok.")
      .def("__repr__",
           [](const PoseEstimate& e) {
             std::ostringstream s;
             s << "PoseEstimate(status=" << cffdi::pose_status_name(e.status) << ", position=["
               << e.position.x() << ", " << e.position.y() << ", " << e.position.z()
               << "], inliers=" << e.inliers.size() << ", rms_reprojection_px="
               << e.rms_reprojection_px << ")";
             return s.str();
           })
      .def(checked_state_pickle(
          "PoseEstimate", 6,
          [](const PoseEstimate& e) {
            return py::make_tuple(e.status, e.position, e.attitude, e.covariance, e.inliers,
                                  e.rms_reprojection_px);
          },
          [](const py::tuple& t) {
            PoseEstimate e;
            e.status = t[0].cast<PoseStatus>();
            e.position = t[1].cast<Eigen::Vector3d>();
            e.attitude = t[2].cast<Eigen::Vector4d>();
            e.covariance = t[3].cast<Matrix6d>();
            e.inliers = t[4].cast<std::vector<int>>();
            e.rms_reprojection_px = t[5].cast<double>();
            return e;
          }));

  m.def(
      "estimate_pose",
      [](const ArrayLike& points, const ArrayLike& pixels, const cffdi::PinholeCamera& camera,
         const PnpConfig& config, const ArrayLike& prior) {
        // NaN rows are camera data, not caller errors: they come back as PoseStatus.non_finite.
        const auto p3 = rows_arg<3>(points, "points", false);
        const auto p2 = rows_arg<2>(pixels, "pixels", false);
        if (p3.rows() != p2.rows()) {
          throw InvalidArgument("argument 'pixels': expected " + std::to_string(p3.rows()) +
                                " rows like 'points', got " + std::to_string(p2.rows()));
        }
        cffdi::State x;
        const bool has_prior = !prior.is_none();
        if (has_prior) x = vector_arg<13>(prior, "prior");
        py::gil_scoped_release release;
        return cffdi::estimate_pose(p3, p2, camera, config, has_prior ? &x : nullptr);
      },
      py::arg("points"), py::arg("pixels"), py::arg("camera"),
      py::arg_v("config", PnpConfig{}, "PnpConfig()"), py::arg_v("prior", py::none(), "None"),
      R"doc(Camera pose from 2D-3D correspondences: RANSAC (OpenCV), then Ceres with a Huber loss.

Releases the GIL.

Parameters
----------
points : (N, 3) array_like
    Landmark positions in the asteroid frame, m.
pixels : (N, 2) array_like
    Their detected pixels (u, v). Rows with NaN give PoseStatus.non_finite.
camera : PinholeCamera
config : PnpConfig
prior : (13,) array_like, optional
    A state (e.g. the EKF prediction) whose pose competes with RANSAC's model: it is used only
    when it explains strictly more correspondences.

Returns
-------
PoseEstimate
)doc");

  m.def(
      "estimate_pose_opencv_only",
      [](const ArrayLike& points, const ArrayLike& pixels, const cffdi::PinholeCamera& camera) {
        const auto p3 = rows_arg<3>(points, "points", false);
        const auto p2 = rows_arg<2>(pixels, "pixels", false);
        if (p3.rows() != p2.rows()) {
          throw InvalidArgument("argument 'pixels': expected " + std::to_string(p3.rows()) +
                                " rows like 'points', got " + std::to_string(p2.rows()));
        }
        py::gil_scoped_release release;
        return cffdi::estimate_pose_opencv_only(p3, p2, camera);
      },
      py::arg("points"), py::arg("pixels"), py::arg("camera"),
      R"doc(Camera pose from OpenCV's solvePnP (iterative, all points, no RANSAC, no refinement).

The peer of estimate_pose in the benchmarks; its covariance uses the residuals' own scale.
Releases the GIL.

Parameters
----------
points : (N, 3) array_like
pixels : (N, 2) array_like
camera : PinholeCamera

Returns
-------
PoseEstimate
)doc");

  m.def(
      "pose_information",
      [](const ArrayLike& camera_points, const ArrayLike& dcm, const cffdi::PinholeCamera& camera,
         double sigma_px) {
        const auto pc = rows_arg<3>(camera_points, "camera_points");
        return cffdi::pose_information(pc, matrix_arg<3, 3>(dcm, "dcm"), camera,
                                       positive_arg(sigma_px, "sigma_px"));
      },
      py::arg("camera_points"), py::arg("dcm"), py::arg("camera"), py::arg("sigma_px"),
      R"doc(Fisher information of a pose's [dp, dtheta] from landmarks seen at camera-frame points.

sum_i J_i^T J_i / sigma^2 with J_i = J_pi(p_C,i) [-T, [p_C,i]x]; estimate_pose's covariance is
its inverse at the refined pose (with the refinement's Huber weights).

Parameters
----------
camera_points : (N, 3) array_like
    The landmarks in the camera frame, m.
dcm : (3, 3) array_like
    T, the asteroid-to-camera rotation.
camera : PinholeCamera
sigma_px : float
    Pixel noise, > 0.

Returns
-------
(6, 6) ndarray
)doc");

  m.def(
      "pose_covariance",
      [](const ArrayLike& information, const ArrayLike& camera_points) -> py::object {
        Matrix6d covariance;
        const auto pc = rows_arg<3>(camera_points, "camera_points");
        if (!cffdi::pose_covariance(matrix_arg<6, 6>(information, "information"), pc, covariance)) {
          return py::none();
        }
        return py::cast(covariance);
      },
      py::arg("information"), py::arg("camera_points"),
      R"doc(The inverse of pose_information, or None when a direction of the pose is unobserved.

Parameters
----------
information : (6, 6) array_like
camera_points : (N, 3) array_like
    The points it came from (their mean depth scales the conditioning test).

Returns
-------
(6, 6) ndarray or None
)doc");
}
