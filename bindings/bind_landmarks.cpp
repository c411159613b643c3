// The landmark map, the detection model's parameters and the detections (landmarks.h).
#include <sstream>
#include <string>

#include "arguments.h"
#include "cffdi/landmarks.h"

namespace py = pybind11;
using cffdi::Detections;
using cffdi::GeometricDetectionConfig;
using cffdi::LandmarkMap;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::checked_field;
using cffdi::bindings::checked_pickle;
using cffdi::bindings::checked_state_pickle;
using cffdi::bindings::dynamic_vector_arg;
using cffdi::bindings::index_array;
using cffdi::bindings::landmark_ids_arg;
using cffdi::bindings::rows_arg;
using cffdi::bindings::validated;

void bind_landmarks(py::module_& m) {
  py::class_<LandmarkMap>(m, "LandmarkMap", R"doc(The known keypoints M: surface points, outward normals, albedo.

All in the asteroid frame. Normals must be unit vectors (within 1e-6; they are stored exactly
unit) and albedo must lie in (0, 1].
)doc")
      .def(py::init([](const ArrayLike& points, const ArrayLike& normals, const ArrayLike& albedo) {
             return LandmarkMap(rows_arg<3>(points, "points"), rows_arg<3>(normals, "normals"),
                                dynamic_vector_arg(albedo, "albedo"));
           }),
           py::arg("points"), py::arg("normals"), py::arg("albedo"),
           R"doc(Parameters
----------
points : (N, 3) array_like
    Landmark positions, asteroid frame, m.
normals : (N, 3) array_like
    Outward unit normals.
albedo : (N,) array_like
    Albedo of each landmark's mark, in (0, 1].
)doc")
      .def_property_readonly(
          "points", [](const LandmarkMap& map) { return Eigen::Matrix<double, Eigen::Dynamic, 3>(map.points); },
          "Positions (N, 3), asteroid frame, m (a copy).")
      .def_property_readonly(
          "normals", [](const LandmarkMap& map) { return Eigen::Matrix<double, Eigen::Dynamic, 3>(map.normals); },
          "Unit outward normals (N, 3) (a copy).")
      .def_property_readonly(
          "albedo", [](const LandmarkMap& map) { return Eigen::VectorXd(map.albedo); },
          "Albedo (N,) (a copy).")
      .def_property_readonly("size", &LandmarkMap::size, "Number of landmarks N.")
      .def("__len__", &LandmarkMap::size)
      .def("__repr__",
           [](const LandmarkMap& map) { return "LandmarkMap(" + std::to_string(map.size()) + " landmarks)"; })
      .def(checked_state_pickle(
          "LandmarkMap", 3,
          [](const LandmarkMap& map) {
            return py::make_tuple(Eigen::Matrix<double, Eigen::Dynamic, 3>(map.points),
                                  Eigen::Matrix<double, Eigen::Dynamic, 3>(map.normals),
                                  Eigen::VectorXd(map.albedo));
          },
          [](const py::tuple& t) {
            return LandmarkMap(rows_arg<3>(t[0], "points"), rows_arg<3>(t[1], "normals"),
                               dynamic_vector_arg(t[2], "albedo"));
          }));

  py::class_<GeometricDetectionConfig> geometric(m, "GeometricDetectionConfig",
                                       "Parameters of the geometric detection model (landmarks.h).");
  geometric
      .def(py::init([](double noise, double angle, double gain, double blur, double clipped) {
             return validated(GeometricDetectionConfig{noise, angle, gain, blur, clipped});
           }),
           py::arg("pixel_noise_px") = GeometricDetectionConfig{}.pixel_noise_px,
           py::arg("max_view_angle_rad") = GeometricDetectionConfig{}.max_view_angle_rad,
           py::arg("gain") = GeometricDetectionConfig{}.gain,
           py::arg("blur_scale_px") = GeometricDetectionConfig{}.blur_scale_px,
           py::arg("clipped_noise_px") = GeometricDetectionConfig{}.clipped_noise_px,
           R"doc(Parameters
----------
pixel_noise_px : float
    Standard deviation of a detected pixel per axis (>= 0).
max_view_angle_rad : float
    Largest angle between a landmark's normal and the line of sight, in (0, pi].
gain : float
    The renderer's gain, for the brightness b = gain albedo max(0, n . s) / 255 (> 0).
blur_scale_px : float
    δ1: a feature is lost with probability 1 - exp(-streak / blur_scale_px) (> 0).
clipped_noise_px : float
    Per-axis localisation noise added at a window of detectable brightness that clips
    everything: the noise is pixel_noise_px + clipped_noise_px (1 - (high - low)) (>= 0;
    0 for the geometric truth).
)doc")
      .def("validate", &GeometricDetectionConfig::validate,
           "Raise CffdiError naming the field that is out of range.")
      .def("localisation_noise_px", &GeometricDetectionConfig::localisation_noise_px,
           py::arg("window_low"), py::arg("window_high"),
           "The per-axis localisation noise, px, of a detection through the brightness window "
           "[window_low, window_high].");
  checked_field(geometric, "pixel_noise_px", &GeometricDetectionConfig::pixel_noise_px,
                "Pixel noise standard deviation per axis, px.");
  checked_field(geometric, "max_view_angle_rad", &GeometricDetectionConfig::max_view_angle_rad,
                "Largest angle off the normal at which a landmark is seen, rad.");
  checked_field(geometric, "gain", &GeometricDetectionConfig::gain,
                "Renderer gain used for the brightness.");
  checked_field(geometric, "blur_scale_px", &GeometricDetectionConfig::blur_scale_px,
                "δ1 blur scale, px.");
  checked_field(geometric, "clipped_noise_px", &GeometricDetectionConfig::clipped_noise_px,
                "Localisation noise added at a fully clipping brightness window, px.");
  geometric
      .def("__repr__",
           [](const GeometricDetectionConfig& c) {
             std::ostringstream s;
             s << "GeometricDetectionConfig(pixel_noise_px=" << c.pixel_noise_px
               << ", max_view_angle_rad=" << c.max_view_angle_rad << ", gain=" << c.gain
               << ", blur_scale_px=" << c.blur_scale_px
               << ", clipped_noise_px=" << c.clipped_noise_px << ")";
             return s.str();
           })
      .def(checked_pickle("GeometricDetectionConfig", &GeometricDetectionConfig::pixel_noise_px,
                          &GeometricDetectionConfig::max_view_angle_rad,
                          &GeometricDetectionConfig::gain, &GeometricDetectionConfig::blur_scale_px,
                          &GeometricDetectionConfig::clipped_noise_px));

  py::class_<Detections>(m, "Detections", "The detected features of one frame.")
      .def(py::init([](const ArrayLike& pixels, const ArrayLike& truth) {
             return validated(
                 Detections{rows_arg<2>(pixels, "pixels"), landmark_ids_arg(truth, "truth_landmark")});
           }),
           py::arg("pixels"), py::arg("truth_landmark"),
           R"doc(Parameters
----------
pixels : (N, 2) array_like
    Detected pixels (u, v).
truth_landmark : (N,) array_like of int
    The true landmark of each detection, -1 for spurious and stuck ones.
)doc")
      .def_property_readonly(
          "pixels", [](const Detections& d) { return Eigen::Matrix<double, Eigen::Dynamic, 2>(d.pixels); },
          "Detected pixels (N, 2) as (u, v).")
      .def_property_readonly(
          "truth_landmark", [](const Detections& d) { return index_array(d.truth_landmark); },
          "Truth only, for diagnostics: the landmark of each detection, -1 when it has none.")
      .def("__len__", [](const Detections& d) { return d.pixels.rows(); })
      .def("__repr__",
           [](const Detections& d) { return "Detections(" + std::to_string(d.pixels.rows()) + ")"; })
      .def(checked_state_pickle(
          "Detections", 2,
          [](const Detections& d) {
            return py::make_tuple(Eigen::Matrix<double, Eigen::Dynamic, 2>(d.pixels),
                                  index_array(d.truth_landmark));
          },
          [](const py::tuple& t) {
            return validated(
                Detections{rows_arg<2>(t[0], "pixels"), landmark_ids_arg(t[1], "truth_landmark")});
          }));
}
