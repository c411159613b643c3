// The association of detections with the map (association.h).
#include <sstream>

#include "arguments.h"
#include "cffdi/association.h"

namespace py = pybind11;
using cffdi::AssociationConfig;
using cffdi::GeometricDetectionConfig;
using cffdi::LandmarkMap;
using cffdi::PinholeCamera;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::checked_field;
using cffdi::bindings::checked_pickle;
using cffdi::bindings::index_array;
using cffdi::bindings::rows_arg;
using cffdi::bindings::validated;
using cffdi::bindings::vector_arg;

// Python's AssociationConfig has the gate only: the Python API takes the view angle from the
// detection config (associate's `detection`, PipelineConfig's `detection`), so one value decides
// both which landmarks are detected and which are predicted.
void bind_association(py::module_& m) {
  py::class_<AssociationConfig> association(m, "AssociationConfig", "Parameters of the association.");
  association
      .def(py::init([](double gate) {
             AssociationConfig c;
             c.gate_px = gate;
             return validated(c);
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
      "associate",
      [](const ArrayLike& pixels, const LandmarkMap& map, const PinholeCamera& camera,
         const ArrayLike& predicted, const GeometricDetectionConfig& detection,
         const AssociationConfig& config) {
        AssociationConfig with_angle = config;
        with_angle.max_view_angle_rad = detection.max_view_angle_rad;
        return index_array(cffdi::associate(rows_arg<2>(pixels, "pixels"), map, camera,
                                            vector_arg<13>(predicted, "predicted"), with_angle));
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
