// The geometric front-end: the landmark map, the detection model Q(x, e) and the association.
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include <pybind11/typing.h>

#include "arguments.h"
#include "cffdi/frontend.h"

namespace py = pybind11;
using cffdi::bindings::index_array;
using cffdi::bindings::checked_field;
using cffdi::bindings::checked_pickle;
using cffdi::bindings::checked_state_pickle;
using cffdi::bindings::validated;
using cffdi::AssociationConfig;
using cffdi::Detections;
using cffdi::FaultScenario;
using cffdi::GeometricDetectionConfig;
using cffdi::InvalidArgument;
using cffdi::LandmarkMap;
using cffdi::MeshVisibility;
using cffdi::PinholeCamera;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::dynamic_vector_arg;
using cffdi::bindings::landmark_ids_arg;
using cffdi::bindings::rows_arg;
using cffdi::bindings::vector_arg;

namespace {

// A 1-D boolean (or 0/1 integer) array as std::vector<bool>; None gives an empty vector.
std::vector<bool> bool_vector_arg(const py::handle& obj, const char* name) {
  if (obj.is_none()) return {};
  const py::array raw = py::array::ensure(obj);
  if (!raw) {
    throw InvalidArgument(std::string("argument '") + name + "': expected a boolean array, got " +
                          std::string(py::str(py::type::of(obj).attr("__name__"))));
  }
  const char kind = raw.dtype().kind();
  if (kind != 'b' && kind != 'i' && kind != 'u') {
    throw InvalidArgument(std::string("argument '") + name +
                          "': expected a boolean dtype, got " + std::string(py::str(raw.dtype())));
  }
  if (raw.ndim() != 1) {
    throw InvalidArgument(std::string("argument '") + name + "': expected shape (N,), got " +
                          cffdi::bindings::shape_string(raw));
  }
  const auto a = py::array_t<bool, py::array::c_style | py::array::forcecast>::ensure(raw);
  const bool* data = a.data();
  return std::vector<bool>(data, data + a.shape(0));
}

py::array_t<bool> bool_array(const std::vector<bool>& v) {
  py::array_t<bool> out(static_cast<py::ssize_t>(v.size()));
  auto o = out.mutable_unchecked<1>();
  for (std::size_t i = 0; i < v.size(); ++i) o(static_cast<py::ssize_t>(i)) = v[i];
  return out;
}

using OptionalVisibility = py::typing::Optional<MeshVisibility>;

MeshVisibility visibility_arg(const OptionalVisibility& obj) {
  if (obj.is_none()) return {};
  if (!py::isinstance<MeshVisibility>(obj)) {
    throw InvalidArgument("argument 'visibility': expected a MeshVisibility or None, got " +
                          std::string(py::str(py::type::of(obj).attr("__name__"))));
  }
  return obj.cast<MeshVisibility>();
}


}  // namespace

void bind_frontend(py::module_& m) {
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
                                       "Parameters of the geometric detection model (frontend.h).");
  geometric
      .def(py::init([](double noise, double angle, double gain, double blur) {
             return validated(GeometricDetectionConfig{noise, angle, gain, blur});
           }),
           py::arg("pixel_noise_px") = GeometricDetectionConfig{}.pixel_noise_px,
           py::arg("max_view_angle_rad") = GeometricDetectionConfig{}.max_view_angle_rad,
           py::arg("gain") = GeometricDetectionConfig{}.gain,
           py::arg("blur_scale_px") = GeometricDetectionConfig{}.blur_scale_px,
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
)doc")
      .def("validate", &GeometricDetectionConfig::validate,
           "Raise CffdiError naming the field that is out of range.");
  checked_field(geometric, "pixel_noise_px", &GeometricDetectionConfig::pixel_noise_px,
                "Pixel noise standard deviation per axis, px.");
  checked_field(geometric, "max_view_angle_rad", &GeometricDetectionConfig::max_view_angle_rad,
                "Largest angle off the normal at which a landmark is seen, rad.");
  checked_field(geometric, "gain", &GeometricDetectionConfig::gain,
                "Renderer gain used for the brightness.");
  checked_field(geometric, "blur_scale_px", &GeometricDetectionConfig::blur_scale_px,
                "δ1 blur scale, px.");
  geometric
      .def("__repr__",
           [](const GeometricDetectionConfig& c) {
             std::ostringstream s;
             s << "GeometricDetectionConfig(pixel_noise_px=" << c.pixel_noise_px
               << ", max_view_angle_rad=" << c.max_view_angle_rad << ", gain=" << c.gain
               << ", blur_scale_px=" << c.blur_scale_px << ")";
             return s.str();
           })
      .def(checked_pickle("GeometricDetectionConfig", &GeometricDetectionConfig::pixel_noise_px,
                          &GeometricDetectionConfig::max_view_angle_rad,
                          &GeometricDetectionConfig::gain, &GeometricDetectionConfig::blur_scale_px));

  py::class_<MeshVisibility>(m, "MeshVisibility", R"doc(The mesh's per-landmark answers (MeshRayCaster.landmark_visibility).

Empty arrays mean "use the fast approximation" (facing implies visible, no cast shadows).
)doc")
      .def(py::init([](const ArrayLike& occluded, const ArrayLike& shadowed) {
             MeshVisibility v;
             v.occluded = bool_vector_arg(occluded, "occluded");
             v.shadowed = bool_vector_arg(shadowed, "shadowed");
             return v;
           }),
           py::arg("occluded") = py::none(), py::arg("shadowed") = py::none(),
           R"doc(Parameters
----------
occluded : (N,) array_like of bool, optional
    Line of sight from the camera blocked, per landmark of the map.
shadowed : (N,) array_like of bool, optional
    In a cast shadow, per landmark.
)doc")
      .def_property_readonly(
          "occluded", [](const MeshVisibility& v) { return bool_array(v.occluded); },
          "Per landmark: line of sight blocked (empty: not given).")
      .def_property_readonly(
          "shadowed", [](const MeshVisibility& v) { return bool_array(v.shadowed); },
          "Per landmark: in a cast shadow (empty: not given).");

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

  py::class_<AssociationConfig> association(m, "AssociationConfig", "Parameters of the association.");
  association
      .def(py::init([](double gate) {
             return validated(AssociationConfig{gate});
           }),
           py::arg("gate_px") = AssociationConfig{}.gate_px,
           "gate_px : float -- detections further than this from every prediction stay unmatched (> 0).")
      .def("validate", &AssociationConfig::validate, "Raise CffdiError for a bad gate.");
  checked_field(association, "gate_px", &AssociationConfig::gate_px, "Association gate, px.");
  association
      .def("__repr__",
           [](const AssociationConfig& c) {
             std::ostringstream s;
             s << "AssociationConfig(gate_px=" << c.gate_px << ")";
             return s.str();
           })
      .def(checked_pickle("AssociationConfig", &AssociationConfig::gate_px));

  m.def(
      "detectable_landmarks",
      [](const LandmarkMap& map, const PinholeCamera& camera, const ArrayLike& x,
         const ArrayLike& sun, const GeometricDetectionConfig& config, const FaultScenario& fault,
         const OptionalVisibility& visibility) {
        return index_array(cffdi::detectable_landmarks(
            map, camera, vector_arg<13>(x, "x"), vector_arg<3>(sun, "sun_direction"), config,
            fault, visibility_arg(visibility)));
      },
      py::arg("map"), py::arg("camera"), py::arg("x"), py::arg("sun_direction"),
      py::arg_v("config", GeometricDetectionConfig{}, "GeometricDetectionConfig()"),
      py::arg_v("fault", FaultScenario{}, "FaultScenario()"),
      py::arg("visibility") = py::none(),
      R"doc(The landmarks of Q(x, e) before the random effects, in increasing order.

In the field of view, facing the camera, not occluded or shadowed (when `visibility` is given),
inside the fault's brightness window and, under δ2, outside the lens disc.

Parameters
----------
map : LandmarkMap
camera : PinholeCamera
x : (13,) array_like
    State [p, v, q, omega].
sun_direction : (3,) array_like
    Towards the sun, asteroid frame (normalised here).
config : GeometricDetectionConfig
fault : FaultScenario
visibility : MeshVisibility, optional
    The mesh's occlusion and shadows; None uses the fast approximation.

Returns
-------
(M,) ndarray of int64
    Landmark indices.
)doc");

  m.def(
      "detect_geometric",
      [](const LandmarkMap& map, const PinholeCamera& camera, const ArrayLike& x,
         const ArrayLike& sun, const GeometricDetectionConfig& config, const FaultScenario& fault,
         std::mt19937_64& rng, const OptionalVisibility& visibility) {
        return cffdi::detect_geometric(map, camera, vector_arg<13>(x, "x"),
                                       vector_arg<3>(sun, "sun_direction"), config, fault, rng,
                                       visibility_arg(visibility));
      },
      py::arg("map"), py::arg("camera"), py::arg("x"), py::arg("sun_direction"), py::arg("config"),
      py::arg("fault"), py::arg("rng"), py::arg("visibility") = py::none(),
      R"doc(The full geometric detection at the truth state x (the paper's eq. (detectfeature)).

The detectable landmarks, less those lost to motion blur under δ1, with N(0, pixel_noise_px^2)
pixel noise per axis; under δ2, plus Poisson(spurious_rate) spurious features uniform in the lens
disc and every stuck pixel (exact), all with truth id -1.

Parameters
----------
map : LandmarkMap
camera : PinholeCamera
x : (13,) array_like
sun_direction : (3,) array_like
config : GeometricDetectionConfig
fault : FaultScenario
rng : Rng
    Advanced by the draws.
visibility : MeshVisibility, optional

Returns
-------
Detections
)doc");

  m.def(
      "associate",
      [](const ArrayLike& pixels, const LandmarkMap& map, const PinholeCamera& camera,
         const ArrayLike& predicted, const GeometricDetectionConfig& detection,
         const AssociationConfig& config) {
        return index_array(cffdi::associate(rows_arg<2>(pixels, "pixels"), map, camera,
                                            vector_arg<13>(predicted, "predicted"), detection,
                                            config));
      },
      py::arg("pixels"), py::arg("map"), py::arg("camera"), py::arg("predicted"),
      py::arg_v("detection", GeometricDetectionConfig{}, "GeometricDetectionConfig()"),
      py::arg_v("config", AssociationConfig{}, "AssociationConfig()"),
      R"doc(Match detections to landmarks through the predicted state.

The landmarks in the field of view and facing the camera at `predicted` are projected;
detections and projections are paired when each is the other's nearest within the gate
(a sort-and-sweep along u, O((N + M) log(N + M))).

Parameters
----------
pixels : (N, 2) array_like
    Detections (u, v).
map : LandmarkMap
camera : PinholeCamera
predicted : (13,) array_like
    The predicted state (never the truth, in the pipeline).
detection : GeometricDetectionConfig
    Its max_view_angle_rad decides which landmarks face the camera.
config : AssociationConfig

Returns
-------
(N,) ndarray of int64
    Per detection the landmark index, or -1.
)doc");
}
