// The Python module cffdi._core. Each area binds itself in bind_<area>.cpp; this file owns the
// module and the translation of the library's exceptions into cffdi.CffdiError.
#include <pybind11/pybind11.h>

#include "arguments.h"
#include "cffdi/error.h"

namespace py = pybind11;

void bind_geometry(py::module_& m);
void bind_camera(py::module_& m);
void bind_dynamics(py::module_& m);
void bind_landmarks(py::module_& m);
void bind_raycast(py::module_& m);
void bind_faults(py::module_& m);
void bind_image_effects(py::module_& m);
void bind_detection(py::module_& m);
void bind_corners(py::module_& m);
void bind_association(py::module_& m);
void bind_pnp(py::module_& m);
void bind_ekf(py::module_& m);
void bind_reliability(py::module_& m);
void bind_pipeline(py::module_& m);
void bind_counterfactual(py::module_& m);
void bind_density(py::module_& m);
void bind_information(py::module_& m);
void bind_fdi(py::module_& m);
void bind_diagnoser(py::module_& m);
void bind_planner(py::module_& m);

PYBIND11_MODULE(_core, m) {
  m.doc() = "cffdi's C++ core (see the cffdi package and the headers in cpp/include/cffdi).";

  // The exception class is defined in Python (cffdi.errors) so that pure-Python code raises the
  // same type; it is looked up once and kept for the life of the interpreter.
  PYBIND11_CONSTINIT static py::gil_safe_call_once_and_store<py::object> error_type;
  error_type.call_once_and_store_result(
      [] { return py::module_::import("cffdi.errors").attr("CffdiError"); });
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const cffdi::InvalidArgument& e) {
      PyErr_SetString(error_type.get_stored().ptr(), e.what());
    } catch (const cffdi::Error& e) {
      PyErr_SetString(error_type.get_stored().ptr(), e.what());
    }
  });

  // In the order data passes through the library (DESIGN.md), which also binds every type before
  // the signatures that name it: pybind11 writes a signature when it is defined.
  bind_geometry(m);
  bind_camera(m);
  bind_dynamics(m);
  bind_landmarks(m);
  bind_raycast(m);
  bind_faults(m);
  bind_image_effects(m);
  bind_detection(m);
  bind_corners(m);
  bind_association(m);
  bind_pnp(m);
  bind_ekf(m);
  bind_reliability(m);
  bind_pipeline(m);
  bind_counterfactual(m);
  bind_density(m);
  bind_information(m);
  bind_fdi(m);
  bind_diagnoser(m);
  bind_planner(m);

  cffdi::bindings::refuse_uninitialised_instances(m);
}
