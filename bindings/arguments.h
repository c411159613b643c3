// Conversion of Python arguments at the module boundary.
//
// Every bound function takes its array arguments as py::object and converts them here, so that
// a wrong shape, a non-real dtype or a NaN raises cffdi.CffdiError naming the argument and
// what was expected, instead of pybind11's generic "incompatible function arguments".
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "cffdi/error.h"
#include "cffdi/faults.h"
#include "cffdi/pipeline.h"

namespace cffdi::bindings {

namespace py = pybind11;

inline int accepts_any_object(PyObject*) { return 1; }

// A Python object that is converted (and checked) inside the bound function; it exists so that
// the signatures and the generated stubs say numpy.typing.ArrayLike instead of object.
class ArrayLike : public py::object {
 public:
  PYBIND11_OBJECT_DEFAULT(ArrayLike, py::object, accepts_any_object)
};

// A float64 C-contiguous copy of `obj` with the given shape; -1 in `shape` accepts any extent.
py::array_t<double, py::array::c_style> float_array(const py::handle& obj, const char* name,
                                                    std::initializer_list<py::ssize_t> shape,
                                                    bool finite = true);

std::string shape_string(const py::array& array);

template <int N>
Eigen::Matrix<double, N, 1> vector_arg(const py::handle& obj, const char* name,
                                       bool finite = true) {
  const auto a = float_array(obj, name, {N}, finite);
  return Eigen::Map<const Eigen::Matrix<double, N, 1>>(a.data());
}

inline Eigen::VectorXd dynamic_vector_arg(const py::handle& obj, const char* name,
                                          bool finite = true) {
  const auto a = float_array(obj, name, {-1}, finite);
  return Eigen::Map<const Eigen::VectorXd>(a.data(), a.shape(0));
}

template <int Rows, int Cols>
Eigen::Matrix<double, Rows, Cols> matrix_arg(const py::handle& obj, const char* name,
                                             bool finite = true) {
  const auto a = float_array(obj, name, {Rows, Cols}, finite);
  return Eigen::Map<const Eigen::Matrix<double, Rows, Cols, Eigen::RowMajor>>(a.data());
}

// An (N, Cols) array with any N, including zero.
template <int Cols>
Eigen::Matrix<double, Eigen::Dynamic, Cols> rows_arg(const py::handle& obj, const char* name,
                                                     bool finite = true) {
  const auto a = float_array(obj, name, {-1, Cols}, finite);
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Cols, Eigen::RowMajor>;
  return Eigen::Map<const RowMajor>(a.data(), a.shape(0), Cols);
}

// An (N, D) array of draws, D any extent.
Eigen::MatrixXd samples_arg(const py::handle& obj, const std::string& name);

// A list of (N_k, D) arrays, named name[k] in errors.
std::vector<Eigen::MatrixXd> sample_list_arg(const py::handle& obj, const char* name);

double finite_arg(double value, const char* name);

using ImageArray = py::array_t<std::uint8_t, py::array::c_style>;
// A (H, W) uint8 image, C-contiguous (copied only if it is not). Other dtypes are refused
// rather than cast: a float image in [0, 1] cast to uint8 would silently be all black.
ImageArray image_arg(const py::handle& obj, const char* name);

// An (N, 3) integer array of vertex indices, any N, e.g. a mesh's faces. Float arrays are
// refused rather than truncated; whether the indices fit the vertices is the library's check.
Eigen::Matrix<int, Eigen::Dynamic, 3> index_triples_arg(const py::handle& obj, const char* name);

// A 1-D array of landmark ids (>= -1; -1: none); an empty array of any dtype is accepted, as
// np.array([]) is float64. Whether they fit a map is the library's check.
std::vector<int> landmark_ids_arg(const py::handle& obj, const char* name);

// Landmark indices (-1: none) as a 1-D int64 array.
py::array_t<std::int64_t> index_array(const std::vector<int>& v);
// Finite and > 0.
double positive_arg(double value, const char* name);
// Finite and >= 0.
double non_negative_arg(double value, const char* name);
// A fault severity: finite, in [0, 1].
double severity_arg(double value);

// The setter of a config field that runs the struct's validate(): the field is set on a copy,
// which must validate before it replaces the object, so a refused value changes nothing.
template <class Config, class Value>
auto validated_setter(Value Config::*field) {
  return [field](Config& self, const Value& value) {
    Config copy = self;
    copy.*field = value;
    copy.validate();
    self = std::move(copy);
  };
}

// The same for a field that is converted from the Python object first (an array, whose
// conversion names the argument), e.g. validated_setter(&Config::noise, vector_converter("noise")).
template <class Config, class Value, class Convert>
auto validated_setter(Value Config::*field, Convert convert) {
  return [field, convert](Config& self, const ArrayLike& value) {
    Config copy = self;
    copy.*field = convert(value);
    copy.validate();
    self = std::move(copy);
  };
}

// A config's field as a property: the getter returns a copy, the setter is validated_setter.
// Every rule lives in the struct's validate(), so the property and the constructor agree.
template <class Class, class Config, class Value>
Class& checked_field(Class& cls, const char* name, Value Config::*field, const char* doc) {
  return cls.def_property(
      name, [field](const Config& c) { return c.*field; }, validated_setter(field), doc);
}

template <class Class, class Config, class Value, class Convert>
Class& checked_field(Class& cls, const char* name, Value Config::*field, Convert convert,
                     const char* doc) {
  return cls.def_property(
      name, [field](const Config& c) { return c.*field; }, validated_setter(field, convert), doc);
}

// A config built by `make` and checked by its validate() before Python sees it.
template <class Config>
Config validated(Config config) {
  config.validate();
  return config;
}

// Pickling by `get` (the object to a tuple) and `set` (a tuple of `size` entries back to the
// object, which checks the values): a state of another size, or an entry that does not cast to
// its field's type, is refused as a bad argument 'state' naming the type, not as pybind11's
// RuntimeError "Unable to cast".
template <class Get, class Set>
auto checked_state_pickle(const char* type_name, std::size_t size, Get get, Set set) {
  return py::pickle(std::move(get), [type_name, size, set](const py::tuple& t) {
    if (t.size() != size) {
      throw InvalidArgument(std::string("argument 'state': not a pickled ") + type_name);
    }
    try {
      return set(t);
    } catch (const py::cast_error&) {
      throw InvalidArgument(std::string("argument 'state': an entry of a pickled ") + type_name +
                            " has the wrong type");
    }
  });
}

// Pickling of a config as the tuple of its fields, in the given order; unpickling casts each
// entry back, then runs validate(), so a tampered state is refused like a bad argument.
template <class Config, class... Values>
auto checked_pickle(const char* type_name, Values Config::*... fields) {
  return checked_state_pickle(
      type_name, sizeof...(fields),
      [fields...](const Config& c) { return py::make_tuple(c.*fields...); },
      [fields...](const py::tuple& t) {
        Config c;
        std::size_t i = 0;
        ((c.*fields = t[i++].template cast<Values>()), ...);
        c.validate();
        return c;
      });
}

// Enum values from Python are checked against the members: pybind11 would accept FaultKind(99)
// (and unpickle it), which then reaches switch statements that have no such case.
template <class Enum>
void checked_enum(py::enum_<Enum>& e) {
  std::vector<long long> values;
  for (const auto& item : py::dict(e.attr("__members__"))) {
    values.push_back(py::int_(py::reinterpret_borrow<py::object>(item.second)).template cast<long long>());
  }
  const std::string name = py::str(e.attr("__name__"));
  auto check = [values, name](long long v) {
    if (std::find(values.begin(), values.end(), v) == values.end()) {
      throw InvalidArgument("argument 'value': " + std::to_string(v) + " is not a " + name);
    }
    return static_cast<Enum>(v);
  };
  e.def(py::init(check), py::arg("value"), py::prepend());
  e.def(
      "__setstate__",
      [check](py::detail::value_and_holder& v_h, long long state) {
        py::detail::initimpl::setstate<py::enum_<Enum>>(v_h, check(state),
                                                        Py_TYPE(v_h.inst) != v_h.type->type);
      },
      py::detail::is_new_style_constructor(), py::arg("state"), py::prepend());
}

// Refuses a second call on an object that is in a call already, from another thread: the
// sampler, the diagnoser and the pipeline reuse buffers, and their methods release the GIL, so
// two threads on one of them would free the same memory twice. Taken with the GIL held, before
// it is released, and dropped after it is taken back.
class BusyGuard {
 public:
  BusyGuard(const void* object, const char* type_name);
  ~BusyGuard();
  BusyGuard(const BusyGuard&) = delete;
  BusyGuard& operator=(const BusyGuard&) = delete;

 private:
  const void* object_;
};

// An accessor whose call takes the object's BusyGuard first; the result is a copy.
template <class Class, class Result>
auto guarded(Result (Class::*accessor)() const, const char* type_name) {
  return [accessor, type_name](const Class& self) {
    const BusyGuard busy(&self, type_name);
    return std::decay_t<Result>((self.*accessor)());
  };
}

template <class Class>
auto guarded(void (Class::*method)(), const char* type_name) {
  return [method, type_name](Class& self) {
    const BusyGuard busy(&self, type_name);
    (self.*method)();
  };
}

// Makes every class of the module refuse an instance that was made with Class.__new__ and never
// initialised: pybind11 would hand its methods unconstructed memory.
void refuse_uninitialised_instances(py::module_& m);

// A non-empty sequence of FaultKind (not a string).
std::vector<FaultKind> fault_kinds_arg(const py::handle& obj, const char* name);

// The pipeline's history from the bound methods' keyword arguments; `error_covariance` is None
// or a (12, 12) array.
PipelineHistory history_arg(int consecutive_rejections, double clutter_density_per_px2,
                            int frames_since_correction, const py::object& error_covariance);

}  // namespace cffdi::bindings

namespace pybind11::detail {
template <>
struct handle_type_name<cffdi::bindings::ArrayLike> {
  static constexpr auto name = const_name("numpy.typing.ArrayLike");
};
}  // namespace pybind11::detail
