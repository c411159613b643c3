// The Python module cffdi._core. Each area binds itself in bind_<area>.cpp; this file owns the
// module and the translation of the library's exceptions into cffdi.CffdiError.
#include <pybind11/pybind11.h>

#include "arguments.h"
#include "cffdi/error.h"

namespace py = pybind11;

void bind_geometry(py::module_& m);
void bind_camera(py::module_& m);
void bind_dynamics(py::module_& m);
void bind_faults(py::module_& m);
void bind_frontend(py::module_& m);
void bind_raycast(py::module_& m);
void bind_backend(py::module_& m);
void bind_reliability(py::module_& m);
void bind_image_frontend(py::module_& m);
void bind_pipeline(py::module_& m);
void bind_density(py::module_& m);
void bind_counterfactual(py::module_& m);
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

  // Order matters where a binding refers to types bound before it.
  bind_geometry(m);
  bind_camera(m);
  bind_dynamics(m);
  bind_faults(m);
  bind_frontend(m);
  bind_raycast(m);
  bind_backend(m);
  bind_reliability(m);
  bind_image_frontend(m);
  bind_pipeline(m);
  bind_density(m);
  bind_counterfactual(m);
  bind_fdi(m);
  bind_diagnoser(m);
  bind_planner(m);

  cffdi::bindings::refuse_uninitialised_instances(m);
}
