// Reliability tests, their registry, and tests written in Python (a trampoline class).
#include <pybind11/stl.h>
#include <pybind11/typing.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "arguments.h"
#include "cffdi/detection.h"
#include "cffdi/reliability.h"

namespace py = pybind11;
using cffdi::bindings::index_array;
using cffdi::FrameRecord;
using cffdi::InvalidArgument;
using cffdi::LandmarkMap;
using cffdi::PinholeCamera;
using cffdi::ReliabilityConfig;
using cffdi::ReliabilityRegistry;
using cffdi::ReliabilityTest;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::dynamic_vector_arg;
using cffdi::bindings::checked_field;
using cffdi::bindings::checked_pickle;
using cffdi::bindings::checked_state_pickle;
using cffdi::bindings::finite_arg;
using cffdi::bindings::validated;
using cffdi::bindings::rows_arg;
using cffdi::bindings::vector_arg;
using Window = std::vector<const FrameRecord*>;

namespace {

// A window argument, converted (and checked) by window_arg; the type exists for the stubs.
class FrameSequence : public py::object {
 public:
  PYBIND11_OBJECT_DEFAULT(FrameSequence, py::object, cffdi::bindings::accepts_any_object)
};

}  // namespace

namespace pybind11::detail {
template <>
struct handle_type_name<FrameSequence> {
  static constexpr auto name = const_name("collections.abc.Sequence[FrameRecord]");
};
}  // namespace pybind11::detail

namespace {

// The context a Python test sees: `map` and `camera` attributes. Made from Python, it holds the
// caller's objects. Made by the trampoline, it points at C++ objects that live only for the
// call, so each attribute is copied into a Python object on first access and the pointers are
// cleared when statistic() returns: a test that keeps the context keeps valid copies (or gets a
// clear error), never a dangling reference.
struct PythonContext {
  const LandmarkMap* map = nullptr;
  const PinholeCamera* camera = nullptr;
  py::object map_object;
  py::object camera_object;

  cffdi::ReliabilityContext resolve() const {
    cffdi::ReliabilityContext c;
    c.map = map != nullptr ? map : (map_object ? &map_object.cast<const LandmarkMap&>() : nullptr);
    c.camera = camera != nullptr
                   ? camera
                   : (camera_object ? &camera_object.cast<const PinholeCamera&>() : nullptr);
    if (c.map == nullptr || c.camera == nullptr) {
      throw InvalidArgument(
          "argument 'context': this ReliabilityContext was lent to statistic() and is no longer "
          "valid");
    }
    return c;
  }
};

template <class T>
py::object context_attribute(const T* pointer, py::object& cache, const char* name) {
  if (!cache) {
    if (pointer == nullptr) {
      throw InvalidArgument(std::string("ReliabilityContext.") + name +
                            ": the context was lent to statistic() and is no longer valid");
    }
    cache = py::cast(*pointer, py::return_value_policy::copy);
  }
  return cache;
}

// A window given from Python: the FrameRecords stay owned by the sequence, alive for the call.
Window window_arg(const py::handle& obj) {
  if (!py::isinstance<py::sequence>(obj) || py::isinstance<py::str>(obj)) {
    throw InvalidArgument("argument 'window': expected a sequence of FrameRecord, got " +
                          std::string(py::str(py::type::of(obj).attr("__name__"))));
  }
  const auto seq = py::reinterpret_borrow<py::sequence>(obj);
  Window out;
  out.reserve(seq.size());
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const py::object item = seq[i];
    if (!py::isinstance<FrameRecord>(item)) {
      throw InvalidArgument("argument 'window': item " + std::to_string(i) + " is a " +
                            std::string(py::str(py::type::of(item).attr("__name__"))) +
                            ", expected FrameRecord");
    }
    out.push_back(&item.cast<const FrameRecord&>());
  }
  return out;
}

class PyReliabilityTest : public ReliabilityTest, public py::trampoline_self_life_support {
 public:
  // The GIL is taken explicitly: C++ (a pipeline, a sampler) may call with it released.
  std::string name() const override {
    py::gil_scoped_acquire gil;
    const py::function f = py::get_override(static_cast<const ReliabilityTest*>(this), "name");
    if (!f) throw cffdi::Error("a ReliabilityTest written in Python must define name()");
    const py::object result = f();
    if (!py::isinstance<py::str>(result)) {
      throw cffdi::Error("ReliabilityTest.name() must return a str");
    }
    return result.cast<std::string>();
  }

  bool higher_is_healthy() const override {
    py::gil_scoped_acquire gil;
    const py::function f =
        py::get_override(static_cast<const ReliabilityTest*>(this), "higher_is_healthy");
    if (!f) return ReliabilityTest::higher_is_healthy();
    return f().cast<bool>();
  }

  double statistic(const Window& window, const cffdi::ReliabilityContext& context) const override {
    py::gil_scoped_acquire gil;
    const py::function f =
        py::get_override(static_cast<const ReliabilityTest*>(this), "statistic");
    if (!f) {
      throw cffdi::Error("a ReliabilityTest written in Python must define statistic(window, context)");
    }
    py::list frames;
    for (const FrameRecord* frame : window) {
      frames.append(py::cast(*frame, py::return_value_policy::copy));
    }
    py::object lent = py::cast(PythonContext{context.map, context.camera, {}, {}});
    PythonContext& lent_context = lent.cast<PythonContext&>();
    struct Revoke {
      PythonContext& c;
      ~Revoke() {
        c.map = nullptr;
        c.camera = nullptr;
      }
    } revoke{lent_context};
    const py::object result = f(frames, lent);
    try {
      return result.cast<double>();
    } catch (const py::cast_error&) {
      throw cffdi::Error("ReliabilityTest.statistic() must return a float, got " +
                         std::string(py::str(py::type::of(result).attr("__name__"))));
    }
  }
};

// Landmark ids; None gives -1 for each of `rows` detections.
std::vector<int> landmark_ids_arg(const py::handle& obj, std::size_t rows) {
  if (obj.is_none()) return std::vector<int>(rows, -1);
  return cffdi::bindings::landmark_ids_arg(obj, "landmarks");
}

FrameRecord make_record(double time_s, const ArrayLike& estimate, const ArrayLike& pixels,
                        const ArrayLike& landmarks,
                        const py::typing::Optional<cffdi::PoseStatus>& pose_status) {
  FrameRecord f;
  f.time_s = time_s;
  if (!estimate.is_none()) f.estimate = vector_arg<13>(estimate, "estimate");
  if (!pixels.is_none()) f.pixels = rows_arg<2>(pixels, "pixels");
  f.landmarks = landmark_ids_arg(landmarks, static_cast<std::size_t>(f.pixels.rows()));
  if (!pose_status.is_none()) {
    if (!py::isinstance<cffdi::PoseStatus>(pose_status)) {
      throw InvalidArgument("argument 'pose_status': expected a PoseStatus or None");
    }
    f.pose_status = pose_status.cast<cffdi::PoseStatus>();
  }
  return validated(f);
}

cffdi::State estimate_arg(const py::handle& obj) { return vector_arg<13>(obj, "estimate"); }

Eigen::Matrix<double, Eigen::Dynamic, 2> pixels_arg(const py::handle& obj) {
  return rows_arg<2>(obj, "pixels");
}

Eigen::Matrix<double, 6, 1> scales_arg(const py::handle& obj) { return vector_arg<6>(obj, "scales"); }

Eigen::Vector4d interframe_weights_arg(const py::handle& obj) {
  return vector_arg<4>(obj, "interframe_weights");
}

// Pixels of landmarks `ids` at state x: the frame the geometric model would record.
Eigen::Matrix<double, Eigen::Dynamic, 2> project_ids(const LandmarkMap& map,
                                                     const PinholeCamera& camera,
                                                     const cffdi::State& x,
                                                     const std::vector<int>& ids) {
  const Eigen::Matrix3d dcm = cffdi::quat_to_dcm(cffdi::quat_normalize(x.segment<4>(cffdi::kAttitude)));
  Eigen::Matrix<double, Eigen::Dynamic, 2> px(static_cast<Eigen::Index>(ids.size()), 2);
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const Eigen::Vector3d p =
        dcm * (map.points.row(ids[k]).transpose() - x.segment<3>(cffdi::kPosition));
    px.row(static_cast<Eigen::Index>(k)) = camera.project(p).transpose();
  }
  return px;
}

}  // namespace

void bind_reliability(py::module_& m) {
  py::class_<FrameRecord> record(m, "FrameRecord", "What the reliability tests read of one frame.");
  record
      .def(py::init(&make_record), py::arg("time_s") = 0.0, py::arg("estimate") = py::none(),
           py::arg("pixels") = py::none(), py::arg("landmarks") = py::none(),
           py::arg("pose_status") = py::none(),
           R"doc(Parameters
----------
time_s : float
estimate : (13,) array_like, optional
    The perception's state estimate x̂ (zeros when not given).
pixels : (N, 2) array_like, optional
    Every detection of the frame, (u, v).
landmarks : (N,) array_like of int, optional
    Per detection the associated landmark index, or -1 (all -1 when not given).
pose_status : PoseStatus, optional
    Status of the frame's PnP (PoseStatus.ok when not given).
)doc")
      .def("validate", &FrameRecord::validate, "Raise CffdiError naming the field that is out of range.");
  checked_field(record, "time_s", &FrameRecord::time_s, "Time, s.");
  checked_field(record, "estimate", &FrameRecord::estimate, estimate_arg,
                "State estimate (13,) (a copy: assign to change it).");
  checked_field(record, "pixels", &FrameRecord::pixels, pixels_arg,
                "Detections (N, 2) (a copy); the same N as `landmarks`.");
  record.def_property(
      "landmarks", [](const FrameRecord& f) { return index_array(f.landmarks); },
      cffdi::bindings::validated_setter(&FrameRecord::landmarks,
                                        [](const py::handle& ids) { return landmark_ids_arg(ids, 0); }),
      "Per detection: landmark index or -1, int64 (N,) (a copy).");
  checked_field(record, "pose_status", &FrameRecord::pose_status, "PoseStatus of the frame's PnP.");
  record
      .def("__repr__",
           [](const FrameRecord& f) {
             std::ostringstream s;
             s << "FrameRecord(time_s=" << f.time_s << ", detections=" << f.pixels.rows() << ")";
             return s.str();
           })
      .def(checked_state_pickle(
          "FrameRecord", 5,
          [](const FrameRecord& f) {
            return py::make_tuple(f.time_s, cffdi::State(f.estimate),
                                  Eigen::Matrix<double, Eigen::Dynamic, 2>(f.pixels),
                                  index_array(f.landmarks), static_cast<int>(f.pose_status));
          },
          [](const py::tuple& t) {
            FrameRecord f;
            f.time_s = t[0].cast<double>();
            f.estimate = estimate_arg(t[1]);
            f.pixels = pixels_arg(t[2]);
            f.landmarks = landmark_ids_arg(t[3], 0);
            f.pose_status = static_cast<cffdi::PoseStatus>(t[4].cast<int>());
            return validated(f);
          }));

  py::class_<ReliabilityConfig> reliability(m, "ReliabilityConfig", "Scales and tolerance of the paper's six tests.");
  reliability
      .def(py::init([](const ArrayLike& scales, double tolerance, const ArrayLike& weights) {
             return validated(ReliabilityConfig{scales_arg(scales), tolerance,
                                                interframe_weights_arg(weights)});
           }),
           py::arg_v("scales", ReliabilityConfig{}.scales, "[15.0, 5.0, 20.0, 1.0, 2.0, 0.02]"),
           py::arg("stationary_tolerance_px") = ReliabilityConfig{}.stationary_tolerance_px,
           py::arg_v("interframe_weights", ReliabilityConfig{}.interframe_weights,
                     "[0.01, 1.0, 1.0, 0.1]"),
           R"doc(Parameters
----------
scales : (6,) array_like
    c1..c6 of the normalisation r1 = 1 - tanh(s1 / c1), rj = tanh(sj / cj); all > 0.
stationary_tolerance_px : float
    s2 counts detections within this distance of one in the previous frame (>= 0).
interframe_weights : (4,) array_like
    Weights of s6 for the tangent blocks [dp, dv, dtheta, domega] (see reliability.h).
)doc")
      .def("validate", &ReliabilityConfig::validate,
           "Raise CffdiError naming the field that is out of range.")
      .def(checked_pickle("ReliabilityConfig", &ReliabilityConfig::scales,
                          &ReliabilityConfig::stationary_tolerance_px,
                          &ReliabilityConfig::interframe_weights));
  checked_field(reliability, "scales", &ReliabilityConfig::scales, scales_arg,
                "c1..c6 (6,) (a copy: assign to change it).");
  checked_field(reliability, "stationary_tolerance_px", &ReliabilityConfig::stationary_tolerance_px,
                "Tolerance of s2, px.");
  checked_field(reliability, "interframe_weights", &ReliabilityConfig::interframe_weights,
                interframe_weights_arg, "Weights (4,) of s6's tangent blocks [dp, dv, dtheta, domega].");

  py::class_<PythonContext>(m, "ReliabilityContext", R"doc(What a reliability test may read besides the window.

Attributes `map` (LandmarkMap) and `camera` (PinholeCamera). The context a registry lends to a
test written in Python is valid during statistic() only (attributes read then stay valid).
)doc")
      .def(py::init([](const LandmarkMap& map, const PinholeCamera& camera) {
             // The caller's own Python objects (pybind11 finds them by address), kept alive.
             PythonContext c;
             c.map_object = py::cast(&map, py::return_value_policy::reference);
             c.camera_object = py::cast(&camera, py::return_value_policy::reference);
             return c;
           }),
           py::arg("map"), py::arg("camera"), "A context over a map and a camera.")
      .def_property_readonly(
          "map", [](PythonContext& c) { return context_attribute(c.map, c.map_object, "map"); },
          "The LandmarkMap.")
      .def_property_readonly(
          "camera",
          [](PythonContext& c) { return context_attribute(c.camera, c.camera_object, "camera"); },
          "The PinholeCamera.");

  py::classh<ReliabilityTest, PyReliabilityTest>(m, "ReliabilityTest", R"doc(A reliability test s_j over a window of frames.

Subclass it in Python to add a test to a ReliabilityRegistry next to the C++ ones: call
super().__init__(), define name() -> str and statistic(window, context) -> float (window: a list
of FrameRecord, oldest first; context: a ReliabilityContext with `map` and `camera`), and
optionally higher_is_healthy() -> bool (default False: the test rises under a fault).
)doc")
      .def(py::init<>(), "For subclasses written in Python.")
      .def("name", &ReliabilityTest::name, "The test's name, unique within a registry.")
      .def("higher_is_healthy", &ReliabilityTest::higher_is_healthy,
           "True when high values are healthy: normalised 1 - tanh(s / c) instead of tanh(s / c).")
      .def(
          "statistic",
          [](const ReliabilityTest& t, const FrameSequence& window, const PythonContext& context) {
            const Window w = window_arg(window);
            return t.statistic(w, context.resolve());
          },
          py::arg("window"), py::arg("context"),
          R"doc(The raw statistic s_j of a window.

Parameters
----------
window : list of FrameRecord
    Oldest first.
context : ReliabilityContext

Returns
-------
float
)doc")
      .def("__repr__", [](const ReliabilityTest& t) { return "<ReliabilityTest " + t.name() + ">"; });

  m.def("make_feature_count_test", &cffdi::make_feature_count_test,
        "s1 = |Q_k|, the number of landmarks associated at the last frame (higher is healthy).");
  m.def(
      "make_stationary_pixels_test",
      [](double tolerance_px) {
        return cffdi::make_stationary_pixels_test(finite_arg(tolerance_px, "tolerance_px"));
      },
      py::arg("tolerance_px"),
      "s2: detections of the last frame within tolerance_px of a detection of the frame before.");
  m.def("make_ego_motion_test", &cffdi::make_ego_motion_test,
        "s3 = |v̂_k| + sqrt(2) H |ω̂_k|, H the image height in pixels.");
  m.def("make_sharpness_test", &cffdi::make_sharpness_test,
        "s4: the mean blur streak |H_blur v_app| (pixels) over the landmarks of the last frame.");
  m.def("make_optical_flow_test", &cffdi::make_optical_flow_test,
        "s5: the summed image displacement of the landmarks seen in both frames, over s1.");
  m.def(
      "make_interframe_test",
      [](const ArrayLike& weights) {
        return cffdi::make_interframe_test(vector_arg<4>(weights, "block_weights"));
      },
      py::arg_v("block_weights", Eigen::Vector4d(Eigen::Vector4d::Ones()), "[1.0, 1.0, 1.0, 1.0]"),
      "s6 = |W (x̂_k ⊖ x̂_{k-1})|, W weighing the tangent blocks [dp, dv, dtheta, domega].");

  py::class_<ReliabilityRegistry>(m, "ReliabilityRegistry", R"doc(The reliability tests of the FDI, over a window of W frames.

Tests written in C++ and in Python (subclasses of ReliabilityTest) sit side by side; each has a
scale c_j for its normalisation to [0, 1], where every r_j rises under a fault.
)doc")
      .def(py::init<int>(), py::arg("window") = 2,
           "An empty registry over windows of `window` frames (>= 1).")
      .def_static("paper", &ReliabilityRegistry::paper,
                  py::arg_v("config", ReliabilityConfig{}, "ReliabilityConfig()"),
                  "The paper's s1..s6 (names feature_count, stationary_pixels, ego_motion, "
                  "sharpness, optical_flow, interframe), W = 2.")
      .def("add", &ReliabilityRegistry::add, py::arg("test"), py::arg("scale"),
           R"doc(Append a test.

Parameters
----------
test : ReliabilityTest
    Kept alive by the registry (a Python subclass too).
scale : float
    Its normalisation scale c (> 0).

Raises CffdiError for None, a non-positive scale or a name already registered.
)doc")
      .def_property_readonly("window", &ReliabilityRegistry::window, "Frames per window W.")
      .def_property_readonly("size", &ReliabilityRegistry::size, "Number of tests D.")
      .def_property_readonly("names", &ReliabilityRegistry::names, "Test names, in order.")
      .def_property_readonly(
          "scales", [](const ReliabilityRegistry& r) { return Eigen::VectorXd(r.scales()); },
          "Normalisation scales (D,).")
      .def("__len__", &ReliabilityRegistry::size)
      .def(
          "statistics",
          [](const ReliabilityRegistry& r, const FrameSequence& window, const LandmarkMap& map,
             const PinholeCamera& camera) {
            const Window w = window_arg(window);
            return r.statistics(w, {&map, &camera});
          },
          py::arg("window"), py::arg("map"), py::arg("camera"),
          R"doc(Raw statistics s (D,) of a window.

Parameters
----------
window : list of FrameRecord
    Exactly `window` frames, oldest first.
map : LandmarkMap
camera : PinholeCamera

Returns
-------
(D,) ndarray
)doc")
      .def(
          "normalise",
          [](const ReliabilityRegistry& r, const ArrayLike& s) {
            return r.normalise(dynamic_vector_arg(s, "statistics", false));
          },
          py::arg("statistics"),
          "r (D,) from s (D,): 1 - tanh(s / c) for the healthy-high tests, tanh(s / c) for the others.")
      .def(
          "evaluate",
          [](const ReliabilityRegistry& r, const FrameSequence& window, const LandmarkMap& map,
             const PinholeCamera& camera) {
            const Window w = window_arg(window);
            return r.evaluate(w, {&map, &camera});
          },
          py::arg("window"), py::arg("map"), py::arg("camera"),
          "The normalised tests r (D,) of a window: normalise(statistics(window, map, camera)).")
      .def("__repr__", [](const ReliabilityRegistry& r) {
        std::ostringstream s;
        s << "ReliabilityRegistry(window=" << r.window() << ", tests=[";
        const auto names = r.names();
        for (std::size_t i = 0; i < names.size(); ++i) s << (i ? ", " : "") << names[i];
        s << "])";
        return s.str();
      });

  m.def(
      "_benchmark_reliability",
      [](const LandmarkMap& map, const PinholeCamera& camera, const ArrayLike& x_previous,
         const ArrayLike& x, const ArrayLike& sun, const cffdi::GeometricDetectionConfig& config,
         const ReliabilityRegistry& registry, int repeats) {
        const cffdi::State x0 = vector_arg<13>(x_previous, "x_previous");
        const cffdi::State x1 = vector_arg<13>(x, "x");
        const Eigen::Vector3d s = vector_arg<3>(sun, "sun_direction");
        if (repeats < 1) throw InvalidArgument("argument 'repeats': must be >= 1");
        const cffdi::FaultScenario healthy;
        const cffdi::ReliabilityContext context{&map, &camera};
        using Clock = std::chrono::steady_clock;
        double detect_s = 0.0, records_s = 0.0, evaluate_s = 0.0;
        Eigen::VectorXd r;
        std::size_t detected = 0;
        {
          // Released so that a Python test in the registry exercises the trampoline's GIL.
          py::gil_scoped_release release;
          for (int i = 0; i < repeats; ++i) {
            const auto t0 = Clock::now();
            const std::vector<int> ids = cffdi::detectable_landmarks(map, camera, x1, s, config, healthy);
            const auto t1 = Clock::now();
            FrameRecord before, now;
            before.time_s = 0.0;
            before.estimate = x0;
            before.pixels = project_ids(map, camera, x0, ids);
            before.landmarks = ids;
            now.time_s = 0.1;
            now.estimate = x1;
            now.pixels = project_ids(map, camera, x1, ids);
            now.landmarks = ids;
            const auto t2 = Clock::now();
            r = registry.evaluate({&before, &now}, context);
            const auto t3 = Clock::now();
            detect_s += std::chrono::duration<double>(t1 - t0).count();
            records_s += std::chrono::duration<double>(t2 - t1).count();
            evaluate_s += std::chrono::duration<double>(t3 - t2).count();
            detected = ids.size();
          }
        }
        py::dict out;
        out["detectable_us"] = 1e6 * detect_s / repeats;
        out["records_us"] = 1e6 * records_s / repeats;
        out["evaluate_us"] = 1e6 * evaluate_s / repeats;
        out["total_us"] = 1e6 * (detect_s + records_s + evaluate_s) / repeats;
        out["detected"] = detected;
        out["reliability"] = r;
        return out;
      },
      py::arg("map"), py::arg("camera"), py::arg("x_previous"), py::arg("x"),
      py::arg("sun_direction"), py::arg("config"), py::arg("registry"), py::arg("repeats"),
      R"doc(Benchmark helper (benchmarks/bench_reliability.py), not API.

Repeats, in C++ with the GIL released: detectable_landmarks at x (healthy), two FrameRecords
(estimates x_previous and x, the detected landmarks projected at each) and registry.evaluate.

Returns
-------
dict
    Mean microseconds per repeat of each part ('detectable_us', 'records_us', 'evaluate_us',
    'total_us'), the number detected and the last reliability vector.
)doc");
}
