// The simulated geometric detection Q(x, e) (detection.h).
#include <pybind11/typing.h>

#include <string>

#include "arguments.h"
#include "cffdi/detection.h"

namespace py = pybind11;
using cffdi::FaultScenario;
using cffdi::GeometricDetectionConfig;
using cffdi::InvalidArgument;
using cffdi::LandmarkMap;
using cffdi::MeshVisibility;
using cffdi::PinholeCamera;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::index_array;
using cffdi::bindings::vector_arg;

namespace {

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

void bind_detection(py::module_& m) {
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
}
