#include "arguments.h"

#include <array>
#include <cmath>
#include <limits>
#include <mutex>
#include <sstream>
#include <unordered_set>
#include <utility>

namespace cffdi::bindings {

std::string shape_string(const py::array& array) {
  std::ostringstream s;
  s << "(";
  for (py::ssize_t i = 0; i < array.ndim(); ++i) {
    s << array.shape(i) << (array.ndim() == 1 || i + 1 < array.ndim() ? "," : "");
    if (i + 1 < array.ndim()) s << " ";
  }
  s << ")";
  return s.str();
}

namespace {

std::string expected_string(std::initializer_list<py::ssize_t> shape) {
  std::ostringstream s;
  s << "(";
  std::size_t i = 0;
  for (const auto extent : shape) {
    if (extent < 0) {
      s << (i == 0 ? "N" : "M");
    } else {
      s << extent;
    }
    s << (shape.size() == 1 || i + 1 < shape.size() ? "," : "");
    if (i + 1 < shape.size()) s << " ";
    ++i;
  }
  s << ")";
  return s.str();
}

}  // namespace

py::array_t<double, py::array::c_style> float_array(const py::handle& obj, const char* name,
                                                    std::initializer_list<py::ssize_t> shape,
                                                    bool finite) {
  if (obj.is_none()) {
    throw InvalidArgument(std::string("argument '") + name + "': expected an array of shape " +
                          expected_string(shape) + ", got None");
  }
  const py::array raw = py::array::ensure(obj);
  if (!raw) {
    throw InvalidArgument(std::string("argument '") + name +
                          "': expected a numeric array, got " +
                          std::string(py::str(py::type::of(obj).attr("__name__"))));
  }
  const char kind = raw.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw InvalidArgument(std::string("argument '") + name +
                          "': expected a real numeric dtype (float or integer), got " +
                          std::string(py::str(raw.dtype())));
  }
  bool shape_ok = raw.ndim() == static_cast<py::ssize_t>(shape.size());
  if (shape_ok) {
    py::ssize_t i = 0;
    for (const auto extent : shape) {
      if (extent >= 0 && raw.shape(i) != extent) shape_ok = false;
      ++i;
    }
  }
  if (!shape_ok) {
    throw InvalidArgument(std::string("argument '") + name + "': expected shape " +
                          expected_string(shape) + ", got " + shape_string(raw));
  }
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(raw);
  if (finite) {
    const double* data = a.data();
    for (py::ssize_t i = 0; i < a.size(); ++i) {
      if (!std::isfinite(data[i])) {
        throw InvalidArgument(std::string("argument '") + name +
                              "': contains NaN or infinity");
      }
    }
  }
  return a;
}

Eigen::MatrixXd samples_arg(const py::handle& obj, const std::string& name) {
  const auto a = float_array(obj, name.c_str(), {-1, -1});
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  return Eigen::Map<const RowMajor>(a.data(), a.shape(0), a.shape(1));
}

std::vector<Eigen::MatrixXd> sample_list_arg(const py::handle& obj, const char* name) {
  if (!py::isinstance<py::sequence>(obj) || py::isinstance<py::str>(obj)) {
    throw InvalidArgument(std::string("argument '") + name +
                          "': expected a sequence of (N, D) arrays");
  }
  const auto seq = py::reinterpret_borrow<py::sequence>(obj);
  std::vector<Eigen::MatrixXd> out;
  out.reserve(seq.size());
  for (std::size_t k = 0; k < seq.size(); ++k) {
    out.push_back(samples_arg(seq[k], std::string(name) + "[" + std::to_string(k) + "]"));
  }
  return out;
}

double finite_arg(double value, const char* name) {
  if (!std::isfinite(value)) {
    throw InvalidArgument(std::string("argument '") + name + "': must be finite, got " +
                          std::to_string(value));
  }
  return value;
}

double positive_arg(double value, const char* name) {
  finite_arg(value, name);
  if (value <= 0.0) {
    throw InvalidArgument(std::string("argument '") + name + "': must be > 0, got " +
                          std::to_string(value));
  }
  return value;
}

double non_negative_arg(double value, const char* name) {
  finite_arg(value, name);
  if (value < 0.0) {
    throw InvalidArgument(std::string("argument '") + name + "': must be >= 0, got " +
                          std::to_string(value));
  }
  return value;
}

double severity_arg(double value) {
  finite_arg(value, "severity");
  if (value < 0.0 || value > 1.0) {
    throw InvalidArgument("argument 'severity': must lie in [0, 1], got " +
                          std::to_string(value));
  }
  return value;
}

ImageArray image_arg(const py::handle& obj, const char* name) {
  const std::string prefix = std::string("argument '") + name + "': ";
  if (obj.is_none()) throw InvalidArgument(prefix + "expected a (H, W) uint8 array, got None");
  const py::array raw = py::array::ensure(obj);
  if (!raw) {
    throw InvalidArgument(prefix + "expected a (H, W) uint8 array, got " +
                          std::string(py::str(py::type::of(obj).attr("__name__"))));
  }
  if (!raw.dtype().is(py::dtype::of<std::uint8_t>())) {
    throw InvalidArgument(prefix + "expected dtype uint8, got " + std::string(py::str(raw.dtype())));
  }
  if (raw.ndim() != 2) {
    throw InvalidArgument(prefix + "expected a 2-D (H, W) grey image, got shape " +
                          shape_string(raw));
  }
  if (raw.shape(0) == 0 || raw.shape(1) == 0) {
    throw InvalidArgument(prefix + "expected a non-empty image, got shape " + shape_string(raw));
  }
  return ImageArray::ensure(raw);
}

Eigen::Matrix<int, Eigen::Dynamic, 3> index_triples_arg(const py::handle& obj, const char* name) {
  const std::string prefix = std::string("argument '") + name + "': ";
  if (obj.is_none()) throw InvalidArgument(prefix + "expected an (N, 3) integer array, got None");
  const py::array raw = py::array::ensure(obj);
  if (!raw) {
    throw InvalidArgument(prefix + "expected an (N, 3) integer array, got " +
                          std::string(py::str(py::type::of(obj).attr("__name__"))));
  }
  const char kind = raw.dtype().kind();
  if (kind != 'i' && kind != 'u') {
    throw InvalidArgument(prefix + "expected an integer dtype, got " +
                          std::string(py::str(raw.dtype())));
  }
  if (raw.ndim() != 2 || raw.shape(1) != 3) {
    throw InvalidArgument(prefix + "expected shape (N, 3), got " + shape_string(raw));
  }
  const auto a = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(raw);
  Eigen::Matrix<int, Eigen::Dynamic, 3> out(a.shape(0), 3);
  const std::int64_t* data = a.data();
  for (py::ssize_t i = 0; i < a.size(); ++i) {
    if (data[i] < std::numeric_limits<int>::min() || data[i] > std::numeric_limits<int>::max()) {
      throw InvalidArgument(prefix + "index " + std::to_string(data[i]) + " does not fit an int");
    }
    out(i / 3, i % 3) = static_cast<int>(data[i]);
  }
  return out;
}

std::vector<int> landmark_ids_arg(const py::handle& obj, const char* name) {
  const py::array raw = py::array::ensure(obj);
  const bool integer = raw && (raw.dtype().kind() == 'i' || raw.dtype().kind() == 'u');
  if (!raw || raw.ndim() != 1 || (!integer && raw.size() > 0)) {
    throw InvalidArgument(std::string("argument '") + name + "': expected a 1-D integer array");
  }
  const auto a = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(raw);
  std::vector<int> out(static_cast<std::size_t>(a.shape(0)));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    const std::int64_t id = a.data()[i];
    if (id < -1 || id > std::numeric_limits<int>::max()) {
      throw InvalidArgument(std::string("argument '") + name +
                            "': ids must be >= -1 (-1: no landmark), got " + std::to_string(id));
    }
    out[static_cast<std::size_t>(i)] = static_cast<int>(id);
  }
  return out;
}

py::array_t<std::int64_t> index_array(const std::vector<int>& v) {
  py::array_t<std::int64_t> out(static_cast<py::ssize_t>(v.size()));
  auto o = out.mutable_unchecked<1>();
  for (std::size_t i = 0; i < v.size(); ++i) o(static_cast<py::ssize_t>(i)) = v[i];
  return out;
}

std::vector<FaultKind> fault_kinds_arg(const py::handle& obj, const char* name) {
  if (!py::isinstance<py::sequence>(obj) || py::isinstance<py::str>(obj)) {
    throw InvalidArgument(std::string("argument '") + name + "': expected a sequence of FaultKind");
  }
  std::vector<FaultKind> out;
  const auto seq = py::reinterpret_borrow<py::sequence>(obj);
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const py::object item = seq[i];
    if (!py::isinstance<FaultKind>(item)) {
      throw InvalidArgument(std::string("argument '") + name + "': item " + std::to_string(i) +
                            " is not a FaultKind");
    }
    out.push_back(item.cast<FaultKind>());
  }
  if (out.empty()) throw InvalidArgument(std::string("argument '") + name + "': must not be empty");
  return out;
}

namespace {

std::mutex& busy_mutex() {
  static std::mutex mutex;
  return mutex;
}

std::unordered_set<const void*>& busy_objects() {
  static std::unordered_set<const void*> objects;
  return objects;
}

}  // namespace

BusyGuard::BusyGuard(const void* object, const char* type_name) : object_(object) {
  const std::lock_guard<std::mutex> lock(busy_mutex());
  if (!busy_objects().insert(object).second) {
    throw InvalidArgument(std::string(type_name) +
                          " is in use by another thread; use one per thread");
  }
}

BusyGuard::~BusyGuard() {
  const std::lock_guard<std::mutex> lock(busy_mutex());
  busy_objects().erase(object_);
}

namespace {

// pybind11 calls type_info::operator_new only to allocate the value of an instance that has none,
// which is an instance made by __new__ whose __init__ never ran: the one place to refuse it.
// The hook takes only a size, so each class gets its own instantiation, which knows its name.
constexpr std::size_t kMaxClasses = 128;

std::array<std::string, kMaxClasses>& class_names() {
  static std::array<std::string, kMaxClasses> names;
  return names;
}

template <std::size_t I>
void* refuse_uninitialised(std::size_t) {
  throw py::type_error(class_names()[I] +
                       " is not initialised: it was made with __new__ and its __init__ never "
                       "ran; create it by calling " + class_names()[I] + "(...)");
}

template <std::size_t... I>
constexpr std::array<void* (*)(std::size_t), sizeof...(I)> refusers(std::index_sequence<I...>) {
  return {{&refuse_uninitialised<I>...}};
}

}  // namespace

void refuse_uninitialised_instances(py::module_& m) {
  static constexpr auto table = refusers(std::make_index_sequence<kMaxClasses>{});
  std::size_t next = 0;
  for (const auto& item : py::dict(m.attr("__dict__"))) {
    if (!PyType_Check(item.second.ptr())) continue;
    auto* info = py::detail::get_type_info(reinterpret_cast<PyTypeObject*>(item.second.ptr()));
    if (info == nullptr) continue;
    if (next == kMaxClasses) py::pybind11_fail("refuse_uninitialised_instances: raise kMaxClasses");
    class_names()[next] = py::str(item.second.attr("__name__"));
    info->operator_new = table[next++];
  }
}

PipelineHistory history_arg(int consecutive_rejections, double clutter_density_per_px2,
                            int frames_since_correction, const py::object& error_covariance) {
  PipelineHistory history{consecutive_rejections, clutter_density_per_px2,
                          frames_since_correction, std::nullopt};
  if (!error_covariance.is_none()) {
    history.error_covariance = matrix_arg<12, 12>(error_covariance, "error_covariance");
  }
  return history;
}

}  // namespace cffdi::bindings
