// Faults, their randomised scenarios, and the random generator every draw goes through.
#include <cmath>
#include <random>
#include <sstream>

#include "arguments.h"
#include "cffdi/faults.h"

namespace py = pybind11;
using cffdi::bindings::severity_arg;
using cffdi::FaultKind;
using cffdi::FaultScenario;
using cffdi::IlluminationWindow;
using cffdi::InvalidArgument;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::rows_arg;
using cffdi::bindings::vector_arg;
using cffdi::bindings::matrix_arg;
using cffdi::bindings::checked_enum;
using cffdi::bindings::checked_field;
using cffdi::bindings::checked_pickle;
using cffdi::bindings::checked_state_pickle;
using cffdi::bindings::validated;

namespace {

std::uint64_t seed_arg(const py::int_& seed) {
  // pybind11 would turn a negative or oversized int into a generic TypeError; say what is wrong.
  if (seed < py::int_(0) || seed >= py::int_(1).attr("__lshift__")(64)) {
    throw InvalidArgument("argument 'seed': expected an integer in [0, 2**64), got " +
                          std::string(py::str(seed)));
  }
  return seed.cast<std::uint64_t>();
}

std::string rng_state(const std::mt19937_64& rng) {
  std::ostringstream s;
  s << rng;
  return s.str();
}

std::mt19937_64 rng_from_state(const std::string& state) {
  std::mt19937_64 rng;
  std::istringstream s(state);
  s >> rng;
  if (s.fail()) throw InvalidArgument("argument 'state': not a state of Rng (std::mt19937_64)");
  return rng;
}

Eigen::Matrix3d inertia_arg(const ArrayLike& obj) {
  const py::array a = py::array::ensure(obj);
  if (a && a.ndim() == 1) return vector_arg<3>(obj, "inertia").asDiagonal();
  return matrix_arg<3, 3>(obj, "inertia");
}

// Within 1e-6 of unit (validate()'s rule), stored exactly unit.
Eigen::Vector3d spin_axis_arg(const py::handle& obj) {
  const Eigen::Vector3d a = vector_arg<3>(obj, "spin_axis");
  return std::abs(a.norm() - 1.0) <= 1e-6 ? Eigen::Vector3d(a.normalized()) : a;
}

Eigen::Vector2d lens_centre_arg(const py::handle& obj) { return vector_arg<2>(obj, "lens_centre_px"); }

Eigen::Matrix<double, Eigen::Dynamic, 2> stuck_pixels_arg(const py::handle& obj) {
  return rows_arg<2>(obj, "stuck_pixels");
}

py::tuple scenario_state(const FaultScenario& f) {
  return py::make_tuple(static_cast<int>(f.kind), f.severity, f.spin_rate_rad_s,
                        Eigen::Vector2d(f.lens_centre_px), f.lens_radius_px, f.spurious_rate,
                        Eigen::Matrix<double, Eigen::Dynamic, 2>(f.stuck_pixels), f.window.low,
                        f.window.high, Eigen::Vector3d(f.spin_axis), f.stuck_jitter_px);
}

FaultScenario scenario_from_state(const py::tuple& t) {
  FaultScenario f;
  f.kind = static_cast<FaultKind>(t[0].cast<int>());
  f.severity = t[1].cast<double>();
  f.spin_rate_rad_s = t[2].cast<double>();
  f.lens_centre_px = lens_centre_arg(t[3]);
  f.lens_radius_px = t[4].cast<double>();
  f.spurious_rate = t[5].cast<double>();
  f.stuck_pixels = stuck_pixels_arg(t[6]);
  f.window.low = t[7].cast<double>();
  f.window.high = t[8].cast<double>();
  f.spin_axis = spin_axis_arg(t[9]);
  f.stuck_jitter_px = t[10].cast<double>();
  return validated(f);
}

}  // namespace

void bind_faults(py::module_& m) {
  m.attr("MILD_SEVERITY") = cffdi::kMildSeverity;
  m.attr("SEVERE_SPIN_RATE") = cffdi::kSevereSpinRate;
  m.attr("SLOWEST_SPIN_FRACTION") = cffdi::kSlowestSpinFraction;
  m.attr("SPIN_TIME_CONSTANT") = cffdi::kSpinTimeConstant;
  m.attr("SEVERE_SPURIOUS_RATE") = cffdi::kSevereSpuriousRate;
  m.attr("SEVERE_STUCK_COUNT") = cffdi::kSevereStuckCount;
  m.attr("MAX_SPURIOUS_RATE") = cffdi::kMaxSpuriousRate;
  m.attr("FAULT_KIND_COUNT") = cffdi::kFaultKindCount;

  py::class_<std::mt19937_64>(m, "Rng", R"doc(The seeded random generator that every draw of cffdi goes through.

A 64-bit Mersenne Twister (C++'s std::mt19937_64): the same seed gives the same numbers on every
platform, and the C++ functions that take an Rng advance this very generator, so a sequence of
calls is reproducible. It pickles (its full state), so a campaign can checkpoint and resume
mid-stream. Not thread-safe: give each thread its own.
)doc")
      .def(py::init([](const py::int_& seed) { return std::mt19937_64(seed_arg(seed)); }),
           py::arg("seed") = 0,
           R"doc(Parameters
----------
seed : int
    In [0, 2**64).
)doc")
      .def(
          "next_uint64", [](std::mt19937_64& r) { return static_cast<std::uint64_t>(r()); },
          "The next raw 64-bit output, an int in [0, 2**64).")
      .def(
          "uniform",
          [](std::mt19937_64& r) { return std::uniform_real_distribution<double>(0.0, 1.0)(r); },
          "A float uniform in [0, 1).")
      .def(
          "discard",
          [](std::mt19937_64& r, long long n) {
            // discard() is linear in n (5 ns an output measured on one core, so 2**32 took
            // 22 s) and C++ does not see Ctrl-C, so n is bounded to keep a call near a second.
            constexpr long long kMaxDiscard = 1LL << 28;
            if (n < 0 || n > kMaxDiscard) {
              throw InvalidArgument("argument 'n': must lie in [0, 2**28], got " +
                                    std::to_string(n));
            }
            r.discard(static_cast<unsigned long long>(n));
          },
          py::arg("n"), "Advance the generator by n raw outputs, 0 <= n <= 2**28 (linear in n).")
      .def(
          "copy", [](const std::mt19937_64& r) { return std::mt19937_64(r); },
          "An independent generator in the same state.")
      .def("__copy__", [](const std::mt19937_64& r) { return std::mt19937_64(r); })
      .def(
          "__deepcopy__", [](const std::mt19937_64& r, const py::dict&) { return std::mt19937_64(r); },
          py::arg("memo"))
      .def(
          "__eq__",
          [](const std::mt19937_64& a, const py::object& b) {
            return py::isinstance<std::mt19937_64>(b) && a == b.cast<const std::mt19937_64&>();
          },
          py::arg("other"), "True when both generators are in the same state.")
      .def(checked_state_pickle(
          "Rng", 1, [](const std::mt19937_64& r) { return py::make_tuple(rng_state(r)); },
          [](const py::tuple& t) { return rng_from_state(t[0].cast<std::string>()); }))
      .def("__repr__", [](const std::mt19937_64&) { return std::string("Rng(<mt19937_64 state>)"); });

  py::enum_<FaultKind> fault_kind(m, "FaultKind", R"doc(The fault hypotheses δ0..δ3 (faults.h).

Member names are the names of summary.json: none, dynamic_scene, sensor_damage,
visually_deprived (see fault_name and fault_from_name).
)doc");
  fault_kind.value("none", FaultKind::None, "δ0, the healthy pipeline.")
      .value("dynamic_scene", FaultKind::DynamicScene, "δ1: the scene spins about the optical axis.")
      .value("sensor_damage", FaultKind::SensorDamage, "δ2: a broken lens region, spurious and stuck pixels.")
      .value("visually_deprived", FaultKind::VisuallyDeprived,
             "δ3: the illumination window narrows.");
  checked_enum(fault_kind);

  m.def("fault_name", &cffdi::fault_name, py::arg("kind"),
        "The summary.json name of a FaultKind: 'none', 'dynamic_scene', 'sensor_damage' or "
        "'visually_deprived'.");
  m.def("fault_from_name", &cffdi::fault_from_name, py::arg("name"),
        "The FaultKind of a summary.json name; raises CffdiError for an unknown name.");

  py::class_<IlluminationWindow> window(m, "IlluminationWindow", R"doc(Window [low, high] of detectable brightness.

Brightness is normalised: b = gain * albedo * max(0, n . s) / 255, the renderer's pixel value
over 255. The healthy camera's window is [0.08, 0.97]; δ3 narrows it.
)doc");
  window
      .def(py::init([](double low, double high) { return validated(IlluminationWindow{low, high}); }),
           py::arg("low") = IlluminationWindow{}.low, py::arg("high") = IlluminationWindow{}.high,
           R"doc(Parameters
----------
low, high : float
    Bounds of the normalised brightness, low < high.
)doc");
  checked_field(window, "low", &IlluminationWindow::low,
                "Lower bound: darker landmarks are not detected (< high).");
  checked_field(window, "high", &IlluminationWindow::high,
                "Upper bound: brighter (saturated) landmarks are not detected (> low).");
  window.def("validate", &IlluminationWindow::validate,
             "Raise CffdiError unless low < high, both finite.")
      .def("__repr__",
           [](const IlluminationWindow& w) {
             std::ostringstream s;
             s << "IlluminationWindow(low=" << w.low << ", high=" << w.high << ")";
             return s.str();
           })
      .def(checked_pickle("IlluminationWindow", &IlluminationWindow::low, &IlluminationWindow::high));

  py::class_<FaultScenario> scenario(m, "FaultScenario", R"doc(One draw of a fault's random parameters (faults.h).

The default is the healthy scenario. Draw one with sample_fault_scenario; the attributes may
also be set by hand (each setter checks its value).
)doc");
  scenario
      .def(py::init([]() {
             FaultScenario f;
             f.stuck_pixels.resize(0, 2);
             return f;
           }),
           "The healthy scenario: kind none, severity 0, no lens region, the healthy window.")
      .def("validate", &FaultScenario::validate,
           "Raise CffdiError naming the field that is out of range.");
  checked_field(scenario, "kind", &FaultScenario::kind, "The FaultKind.");
  checked_field(scenario, "severity", &FaultScenario::severity,
                "Severity in [0, 1]: 0 no effect, MILD_SEVERITY mild, 1 severe.");
  checked_field(scenario, "spin_rate_rad_s", &FaultScenario::spin_rate_rad_s,
                "δ1: the spin rate about spin_axis that the disturbance drives the body to, rad/s "
                "(signed).");
  checked_field(scenario, "spin_axis", &FaultScenario::spin_axis, spin_axis_arg,
                "δ1: the unit spin axis, body (= camera) frame; +z_C, the optical axis, by default.");
  checked_field(scenario, "stuck_jitter_px", &FaultScenario::stuck_jitter_px,
                "δ2: per-frame N(0, jitter^2) offset of each stuck pixel's detection, px.");
  checked_field(scenario, "lens_centre_px", &FaultScenario::lens_centre_px, lens_centre_arg,
                "δ2: centre (u, v) of the broken lens disc, pixels, shape (2,).");
  checked_field(scenario, "lens_radius_px", &FaultScenario::lens_radius_px,
                "δ2: radius of the broken lens disc, pixels (0: no disc).");
  checked_field(scenario, "spurious_rate", &FaultScenario::spurious_rate,
                "δ2: mean number of spurious features per frame inside the disc (Poisson), at "
                "most MAX_SPURIOUS_RATE.");
  checked_field(scenario, "stuck_pixels", &FaultScenario::stuck_pixels, stuck_pixels_arg,
                "δ2: stuck pixels (N, 2) as (u, v), detected at exactly these places every frame.");
  checked_field(scenario, "window", &FaultScenario::window,
                "The IlluminationWindow in effect (δ3 narrows it; a copy: assign to change it).");
  scenario
      .def(
          "in_lens",
          [](const FaultScenario& f, const ArrayLike& pixel) -> py::object {
            const py::array a = py::array::ensure(pixel);
            if (a && a.ndim() == 2) {
              const auto px = rows_arg<2>(pixel, "pixel", false);
              py::array_t<bool> out(px.rows());
              auto o = out.mutable_unchecked<1>();
              for (Eigen::Index i = 0; i < px.rows(); ++i) o(i) = f.in_lens(px.row(i).transpose());
              return std::move(out);
            }
            return py::bool_(f.in_lens(vector_arg<2>(pixel, "pixel", false)));
          },
          py::arg("pixel"),
          R"doc(Whether pixels lie in the broken lens disc (closed; never for radius 0).

Parameters
----------
pixel : (2,) or (N, 2) array_like
    (u, v).

Returns
-------
bool or (N,) ndarray of bool
)doc")
      .def("__repr__",
           [](const FaultScenario& f) {
             std::ostringstream s;
             s << "FaultScenario(kind=" << cffdi::fault_name(f.kind) << ", severity=" << f.severity;
             if (f.kind == FaultKind::DynamicScene) s << ", spin_rate_rad_s=" << f.spin_rate_rad_s;
             if (f.kind == FaultKind::SensorDamage) {
               s << ", lens_centre_px=[" << f.lens_centre_px.x() << ", " << f.lens_centre_px.y()
                 << "], lens_radius_px=" << f.lens_radius_px << ", spurious_rate=" << f.spurious_rate
                 << ", stuck_pixels=" << f.stuck_pixels.rows();
             }
             s << ", window=[" << f.window.low << ", " << f.window.high << "])";
             return s.str();
           })
      .def(checked_state_pickle("FaultScenario", 11, &scenario_state, &scenario_from_state));

  py::enum_<cffdi::WindowShape> window_shape(
      m, "WindowShape", "How a variant of δ3 narrows the window of detectable brightness.");
  window_shape.value("both", cffdi::WindowShape::Both, "Both ends move in (the hypotheses' model).")
      .value("dark", cffdi::WindowShape::Dark, "Only the dark end rises: a dim scene.")
      .value("bright", cffdi::WindowShape::Bright, "Only the bright end falls: glare.");
  checked_enum(window_shape);

  py::class_<cffdi::FaultVariant> variant(m, "FaultVariant", R"doc(How the truth's fault generator differs from the hypotheses' (faults.h).

The default is no difference. The scenario's ``mismatch`` section sets it for the truth only.
)doc");
  variant
      .def(py::init([](double spin_axis_tilt_rad, double stuck_jitter_px, double stuck_cluster_px,
                       cffdi::WindowShape window_shape) {
             cffdi::FaultVariant v;
             v.spin_axis_tilt_rad = spin_axis_tilt_rad;
             v.stuck_jitter_px = stuck_jitter_px;
             v.stuck_cluster_px = stuck_cluster_px;
             v.window_shape = window_shape;
             v.validate();
             return v;
           }),
           py::arg("spin_axis_tilt_rad") = 0.0, py::arg("stuck_jitter_px") = 0.0,
           py::arg("stuck_cluster_px") = 0.0,
           py::arg_v("window_shape", cffdi::WindowShape::Both, "WindowShape.both"),
           R"doc(Parameters
----------
spin_axis_tilt_rad : float
    δ1: tilt of the spin axis from the optical axis, in [0, pi/2].
stuck_jitter_px : float
    δ2: per-frame jitter of the stuck pixels, >= 0.
stuck_cluster_px : float
    δ2: radius of the cluster the stuck pixels lie in, >= 0 (0: spread over the disc).
window_shape : WindowShape
    δ3: which ends of the brightness window move.
)doc")
;
  using cffdi::FaultVariant;
  checked_field(variant, "spin_axis_tilt_rad", &FaultVariant::spin_axis_tilt_rad,
                "δ1: tilt of the spin axis from the optical axis, rad.");
  checked_field(variant, "stuck_jitter_px", &FaultVariant::stuck_jitter_px,
                "δ2: per-frame jitter of the stuck pixels, px.");
  checked_field(variant, "stuck_cluster_px", &FaultVariant::stuck_cluster_px,
                "δ2: radius of the stuck pixels' cluster, px (0: spread).");
  checked_field(variant, "window_shape", &FaultVariant::window_shape,
                "δ3: which ends of the brightness window move.");
  variant
      .def("validate", &cffdi::FaultVariant::validate,
           "Raise CffdiError naming the field that is out of range.")
      .def("__repr__", [](const cffdi::FaultVariant& v) {
        std::ostringstream s;
        s << "FaultVariant(spin_axis_tilt_rad=" << v.spin_axis_tilt_rad
          << ", stuck_jitter_px=" << v.stuck_jitter_px
          << ", stuck_cluster_px=" << v.stuck_cluster_px
          << ", window_shape=" << static_cast<int>(v.window_shape) << ")";
        return s.str();
      })
      .def(checked_pickle("FaultVariant", &FaultVariant::spin_axis_tilt_rad,
                          &FaultVariant::stuck_jitter_px, &FaultVariant::stuck_cluster_px,
                          &FaultVariant::window_shape));

  m.def(
      "sample_fault_scenario",
      [](FaultKind kind, double severity, const cffdi::PinholeCamera& camera,
         const IlluminationWindow& healthy, std::mt19937_64& rng,
         const cffdi::FaultVariant& variant) {
        return cffdi::sample_fault_scenario(kind, severity_arg(severity), camera, healthy, rng,
                                            variant);
      },
      py::arg("kind"), py::arg("severity"), py::arg("camera"), py::arg("healthy"), py::arg("rng"),
      py::arg_v("variant", cffdi::FaultVariant{}, "FaultVariant()"),
      R"doc(One draw of a fault's randomised scenario (the distributions of faults.h).

Parameters
----------
kind : FaultKind
severity : float
    In [0, 1]; 0 gives a scenario without effect, FaultKind.none the healthy scenario.
camera : PinholeCamera
    Its image size bounds the lens disc of δ2.
healthy : IlluminationWindow
    The healthy window, which δ3 narrows.
rng : Rng
    Advanced by the draw.
variant : FaultVariant
    How the generator differs from the hypotheses' (the default: not at all).

Returns
-------
FaultScenario
)doc");

  m.def(
      "dynamic_scene_torque",
      [](const FaultScenario& fault, const ArrayLike& rate, const ArrayLike& wheel_torque,
         const ArrayLike& inertia) {
        return cffdi::dynamic_scene_torque(fault, vector_arg<3>(rate, "rate"),
                                           vector_arg<3>(wheel_torque, "wheel_torque"),
                                           inertia_arg(inertia));
      },
      py::arg("fault"), py::arg("rate"), py::arg("wheel_torque"), py::arg("inertia"),
      R"doc(The disturbance torque of δ1, body frame, N m.

tau = a (-(u . a) + J_aa (spin_rate - omega . a) / SPIN_TIME_CONSTANT) about the fault's unit
spin_axis a (J_aa = a^T J a; for a = +z_C, tau_z = -u_z + J_zz (spin_rate - omega_z) / tau_s),
and zero unless the fault is a dynamic scene of positive severity.

Parameters
----------
fault : FaultScenario
rate : (3,) array_like
    Body rate omega, rad/s.
wheel_torque : (3,) array_like
    The reaction wheels' torque u, N m.
inertia : (3,) or (3, 3) array_like
    Principal moments or the inertia matrix, kg m^2.

Returns
-------
(3,) ndarray
)doc");
}
