#include <pybind11/stl.h>

#include <memory>
#include <utility>

#include "arguments.h"
#include "cffdi/pipeline.h"

namespace py = pybind11;
using cffdi::FrameResult;
using cffdi::PerceptionPipeline;
using cffdi::PipelineConfig;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::BusyGuard;
using cffdi::bindings::checked_pickle;
using cffdi::bindings::checked_state_pickle;
using cffdi::bindings::guarded;
using cffdi::bindings::validated;
using cffdi::bindings::finite_arg;
using cffdi::bindings::matrix_arg;
using cffdi::bindings::rows_arg;
using cffdi::bindings::vector_arg;

namespace {

// Python's PipelineConfig has one view angle, the detection config's (see bind_association.cpp):
// the association predicts the landmarks the detection model can see.
PipelineConfig pipeline_config(const cffdi::GeometricDetectionConfig& detection,
                               cffdi::AssociationConfig association, const cffdi::PnpConfig& pnp,
                               const cffdi::EkfConfig& ekf, const cffdi::ImageDetectionConfig& image,
                               const cffdi::RecoveryConfig& recovery) {
  association.max_view_angle_rad = detection.max_view_angle_rad;
  return validated(PipelineConfig{detection, association, pnp, ekf, image, recovery});
}

}  // namespace

void bind_pipeline(py::module_& m) {
  static constexpr const char* kName = "PerceptionPipeline";
  // The least share of its associations that an Ok pose's inliers must be (pipeline.h).
  m.attr("MIN_INLIER_FRACTION") = cffdi::kMinInlierFraction;
  py::class_<cffdi::RecoveryConfig>(m, "RecoveryConfig",
                                    "How the pipeline recovers when the motion outruns the EKF.")
      .def(py::init([](double gate_px, int max_rejections, double reset_rate_sigma) {
             return validated(cffdi::RecoveryConfig{gate_px, max_rejections, reset_rate_sigma});
           }),
           py::arg("gate_px") = 30.0, py::arg("max_rejections") = 2,
           py::arg("reset_rate_sigma") = 0.3,
           R"doc(Parameters
----------
gate_px : float
    Association gate of the second attempt when PnP fails on the normal gate.
max_rejections : int
    Consecutive good poses rejected by the EKF's gate before the filter restarts at the pose.
reset_rate_sigma : float
    Standard deviation (rad/s) of the body rate after a restart.
)doc")
      .def_readonly("gate_px", &cffdi::RecoveryConfig::gate_px, "Recovery association gate, px.")
      .def_readonly("max_rejections", &cffdi::RecoveryConfig::max_rejections,
                    "Rejections before a restart.")
      .def_readonly("reset_rate_sigma", &cffdi::RecoveryConfig::reset_rate_sigma,
                    "Rate uncertainty after a restart, rad/s.")
      .def(checked_pickle("RecoveryConfig", &cffdi::RecoveryConfig::gate_px,
                          &cffdi::RecoveryConfig::max_rejections,
                          &cffdi::RecoveryConfig::reset_rate_sigma));

  py::class_<PipelineConfig>(m, "PipelineConfig", "Settings of every stage of the perception pipeline.")
      .def(py::init([](const cffdi::GeometricDetectionConfig& detection,
                       const cffdi::AssociationConfig& association, const cffdi::PnpConfig& pnp,
                       const cffdi::EkfConfig& ekf, const cffdi::ImageDetectionConfig& image,
                       const cffdi::RecoveryConfig& recovery) {
             return pipeline_config(detection, association, pnp, ekf, image, recovery);
           }),
           py::arg_v("detection", cffdi::GeometricDetectionConfig{}, "GeometricDetectionConfig()"),
           py::arg_v("association", cffdi::AssociationConfig{}, "AssociationConfig()"),
           py::arg_v("pnp", cffdi::PnpConfig{}, "PnpConfig()"),
           py::arg_v("ekf", cffdi::EkfConfig{}, "EkfConfig()"),
           py::arg_v("image", cffdi::ImageDetectionConfig{}, "ImageDetectionConfig()"),
           py::arg_v("recovery", cffdi::RecoveryConfig{}, "RecoveryConfig()"),
           "Each stage's config; the detection config's view angle and gain also shape the association.")
      .def_readonly("detection", &PipelineConfig::detection, "GeometricDetectionConfig.")
      .def_readonly("association", &PipelineConfig::association, "AssociationConfig.")
      .def_readonly("pnp", &PipelineConfig::pnp, "PnpConfig.")
      .def_readonly("ekf", &PipelineConfig::ekf, "EkfConfig.")
      .def_readonly("image", &PipelineConfig::image, "ImageDetectionConfig.")
      .def_readonly("recovery", &PipelineConfig::recovery, "RecoveryConfig.")
      .def("validate", &PipelineConfig::validate, "Raise CffdiError naming the stage's bad field.")
      .def(checked_state_pickle(
          "PipelineConfig", 6,
          [](const PipelineConfig& c) {
            return py::make_tuple(c.detection, c.association, c.pnp, c.ekf, c.image, c.recovery);
          },
          [](const py::tuple& t) {
            return pipeline_config(t[0].cast<cffdi::GeometricDetectionConfig>(),
                                   t[1].cast<cffdi::AssociationConfig>(),
                                   t[2].cast<cffdi::PnpConfig>(), t[3].cast<cffdi::EkfConfig>(),
                                   t[4].cast<cffdi::ImageDetectionConfig>(),
                                   t[5].cast<cffdi::RecoveryConfig>());
          }));

  py::class_<FrameResult>(m, "FrameResult", "What the pipeline made of one frame.")
      .def_readonly("time_s", &FrameResult::time_s, "Time of the frame, s.")
      .def_readonly("detections", &FrameResult::detections, "Number of detections.")
      .def_readonly("associated", &FrameResult::associated, "Detections matched to a landmark.")
      .def_readonly("pose", &FrameResult::pose, "The PnP PoseEstimate.")
      .def_readonly("update", &FrameResult::update, "UpdateStatus of the EKF's pose update.")
      .def_readonly("prior", &FrameResult::prior, "EKF prediction for this frame (13,).")
      .def_readonly("estimate", &FrameResult::estimate, "EKF state after the update (13,).")
      .def_readonly("covariance", &FrameResult::covariance, "EKF error-state covariance (12, 12).")
      .def_readonly("error_covariance", &FrameResult::error_covariance,
                    "Covariance (12, 12) of the estimate's actual error (Ekf.error_covariance).")
      .def_readonly("landmarks", &FrameResult::landmarks,
                    "Per detection: the associated landmark index or -1.")
      .def_readonly("recovery_gate", &FrameResult::recovery_gate,
                    "Whether the association needed the recovery gate.")
      .def_readonly("filter_reset", &FrameResult::filter_reset,
                    "Whether the EKF restarted at this frame's pose.")
      .def_readonly("statistics", &FrameResult::statistics,
                    "Raw reliability statistics s (empty until the window is full).")
      .def_readonly("reliability", &FrameResult::reliability,
                    "Normalised reliability tests r (empty until the window is full).");

  py::class_<PerceptionPipeline>(m, "PerceptionPipeline", R"doc(The perception pipeline of one camera frame.

Detections -> association through the EKF's predicted pose -> PnP RANSAC + Ceres refinement
-> EKF update -> reliability tests over the last W frames. Call predict() between frames with
the commanded torques, then process() (detected pixels) or process_image() (an 8-bit image).
)doc")
      .def(py::init([](cffdi::LandmarkMap map, const cffdi::PinholeCamera& camera,
                       const cffdi::Dynamics& dynamics, const PipelineConfig& config,
                       cffdi::ReliabilityRegistry registry) {
             // The config's detection view angle may have been set in place since it was built.
             PipelineConfig routed = config;
             routed.association.max_view_angle_rad = config.detection.max_view_angle_rad;
             return std::make_unique<PerceptionPipeline>(std::move(map), camera, dynamics, routed,
                                                         std::move(registry));
           }),
           py::arg("map"), py::arg("camera"), py::arg("dynamics"), py::arg("config"),
           py::arg("registry"))
      .def(
          "initialize",
          [](PerceptionPipeline& p, const ArrayLike& x0, const ArrayLike& p0) {
            const BusyGuard busy(&p, kName);
            p.initialize(vector_arg<13>(x0, "x0"), matrix_arg<12, 12>(p0, "p0"));
          },
          py::arg("x0"), py::arg("p0"),
          "Start the EKF at x0 (13,) with error covariance p0 (12, 12); empties the window.")
      .def(
          "predict",
          [](PerceptionPipeline& p, const ArrayLike& torque, double dt) {
            const BusyGuard busy(&p, kName);
            p.predict(vector_arg<3>(torque, "torque"), finite_arg(dt, "dt"));
          },
          py::arg("torque"), py::arg("dt"), "Propagate the EKF over dt (s) under the commanded torque (3,).")
      .def(
          "process",
          [](PerceptionPipeline& p, const ArrayLike& pixels, double time_s) {
            const auto px = rows_arg<2>(pixels, "pixels");
            const BusyGuard busy(&p, kName);
            py::gil_scoped_release release;
            return p.process(px, time_s);
          },
          py::arg("pixels"), py::arg("time_s"),
          R"doc(Run one frame on detected pixels.

Parameters
----------
pixels : (N, 2) array_like
    Detections (u, v).
time_s : float

Returns
-------
FrameResult
)doc")
      .def(
          "process_image",
          [](PerceptionPipeline& p, const ArrayLike& image, double time_s) {
            const cffdi::bindings::ImageArray c = cffdi::bindings::image_arg(image, "image");
            const int h = static_cast<int>(c.shape(0));
            const int w = static_cast<int>(c.shape(1));
            const BusyGuard busy(&p, kName);
            py::gil_scoped_release release;
            return p.process_image(c.data(), h, w, time_s);
          },
          py::arg("image"), py::arg("time_s"),
          "Detect corners on a (H, W) uint8 image, then run the frame; returns a FrameResult.")
      // Readers of state that process() writes with the GIL released take the guard too.
      .def_property_readonly("estimate", guarded(&PerceptionPipeline::estimate, kName),
                             "EKF state (13,).")
      .def_property_readonly("consecutive_rejections",
                             guarded(&PerceptionPipeline::consecutive_rejections, kName),
                             "Poses the EKF's gate rejected in a row up to the last frame.")
      .def_property_readonly(
          "clutter_density_per_px2",
          [](const PerceptionPipeline& p) {
            const BusyGuard busy(&p, kName);
            return p.history().clutter_density_per_px2;
          },
          "The last frame's detections that the association left unmatched, per square pixel "
          "(the counterfactual model's association clutter).")
      .def_property_readonly(
          "frames_since_correction", guarded(&PerceptionPipeline::frames_since_correction, kName),
          "Frames in a row up to the last one at which no pose corrected the EKF (no accepted "
          "update, no restart); 0 when the last frame's did.")
      .def_property_readonly("covariance", guarded(&PerceptionPipeline::covariance, kName),
                             "EKF covariance (12, 12).")
      .def_property_readonly(
          "error_covariance", guarded(&PerceptionPipeline::error_covariance, kName),
          "Covariance (12, 12) of the estimate's actual error: the EKF covariance without the "
          "restarts' reset rate sigma (Ekf.error_covariance).")
      .def_property_readonly("registry", &PerceptionPipeline::registry, "The ReliabilityRegistry.")
      .def_property_readonly("camera", &PerceptionPipeline::camera, "The PinholeCamera.");
}
