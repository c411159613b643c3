#include <pybind11/stl.h>

#include "arguments.h"
#include "cffdi/control.h"
#include "cffdi/dynamics.h"

namespace py = pybind11;
using cffdi::bindings::ArrayLike;
using cffdi::AttitudeGains;
using cffdi::Dynamics;
using cffdi::Environment;
using cffdi::NadirPointingController;
using cffdi::SpacecraftParams;
using cffdi::bindings::checked_pickle;
using cffdi::bindings::finite_arg;
using cffdi::bindings::validated;
using cffdi::bindings::matrix_arg;
using cffdi::bindings::rows_arg;
using cffdi::bindings::vector_arg;

namespace {

// Principal moments (3,) or a full inertia matrix (3, 3).
Eigen::Matrix3d inertia_arg(const ArrayLike& obj) {
  const py::array a = py::array::ensure(obj);
  if (a && a.ndim() == 1) {
    return vector_arg<3>(obj, "inertia_kg_m2").asDiagonal();
  }
  return matrix_arg<3, 3>(obj, "inertia_kg_m2");
}

}  // namespace

void bind_dynamics(py::module_& m) {
  py::class_<SpacecraftParams>(m, "SpacecraftParams", "Mass properties, wheels and SRP of the spacecraft.")
      .def(py::init([](double mass, const ArrayLike& inertia, const ArrayLike& torque,
                       double area, double reflectivity) {
             SpacecraftParams p;
             p.mass_kg = mass;
             p.inertia_kg_m2 = inertia_arg(inertia);
             p.max_torque_nm = vector_arg<3>(torque, "max_torque_nm");
             p.srp_area_m2 = area;
             p.srp_reflectivity = reflectivity;
             return validated(p);
           }),
           py::arg("mass_kg") = 20.0,
           py::arg_v("inertia_kg_m2", Eigen::Vector3d(0.40, 0.50, 0.30), "[0.4, 0.5, 0.3]"),
           py::arg_v("max_torque_nm", Eigen::Vector3d(Eigen::Vector3d::Constant(0.01)), "[0.01, 0.01, 0.01]"), py::arg("srp_area_m2") = 0.3,
           py::arg("srp_reflectivity") = 1.3,
           R"doc(Parameters
----------
mass_kg : float
inertia_kg_m2 : (3,) or (3, 3) array_like
    Principal moments (body axes) or the full inertia matrix.
max_torque_nm : (3,) array_like
    Reaction-wheel torque limit per body axis.
srp_area_m2 : float
    Area facing the sun for solar radiation pressure.
srp_reflectivity : float
    C_r in [0, 2].
)doc")
      .def_readonly("mass_kg", &SpacecraftParams::mass_kg, "Mass, kg.")
      .def_readonly("inertia_kg_m2", &SpacecraftParams::inertia_kg_m2, "Inertia matrix (3, 3), kg m^2.")
      .def_readonly("max_torque_nm", &SpacecraftParams::max_torque_nm, "Wheel torque limits (3,), N m.")
      .def_readonly("srp_area_m2", &SpacecraftParams::srp_area_m2, "SRP area, m^2.")
      .def_readonly("srp_reflectivity", &SpacecraftParams::srp_reflectivity, "SRP coefficient C_r.")
      .def("validate", &SpacecraftParams::validate,
           "Raise CffdiError naming the field that is out of range.")
      .def(checked_pickle("SpacecraftParams", &SpacecraftParams::mass_kg,
                          &SpacecraftParams::inertia_kg_m2, &SpacecraftParams::max_torque_nm,
                          &SpacecraftParams::srp_area_m2, &SpacecraftParams::srp_reflectivity));

  py::class_<Environment>(m, "Environment", "The asteroid's gravity and the sun.")
      .def(py::init([](double gm, const ArrayLike& sun, double distance, bool srp) {
             Environment e;
             e.gm_m3_s2 = gm;
             e.sun_direction = vector_arg<3>(sun, "sun_direction");
             e.solar_distance_au = distance;
             e.solar_radiation_pressure = srp;
             return validated(e);
           }),
           py::arg("gm_m3_s2"), py::arg_v("sun_direction", Eigen::Vector3d(Eigen::Vector3d::UnitX()), "[1.0, 0.0, 0.0]"),
           py::arg("solar_distance_au") = 1.0, py::arg("solar_radiation_pressure") = true,
           R"doc(Parameters
----------
gm_m3_s2 : float
    Gravitational parameter G M of the asteroid (point mass).
sun_direction : (3,) array_like
    Towards the sun, in the asteroid frame (normalised).
solar_distance_au : float
    Heliocentric distance, scales the solar pressure as 1/d^2.
solar_radiation_pressure : bool
    Whether to apply SRP.
)doc")
      .def_readonly("gm_m3_s2", &Environment::gm_m3_s2, "G M, m^3 s^-2.")
      .def_readonly("sun_direction", &Environment::sun_direction, "Unit vector to the sun, asteroid frame.")
      .def_readonly("solar_distance_au", &Environment::solar_distance_au, "Distance to the sun, au.")
      .def_readonly("solar_radiation_pressure", &Environment::solar_radiation_pressure,
                    "Whether SRP is applied.")
      .def("validate", &Environment::validate,
           "Raise CffdiError naming the field that is out of range.")
      .def(checked_pickle("Environment", &Environment::gm_m3_s2, &Environment::sun_direction,
                          &Environment::solar_distance_au, &Environment::solar_radiation_pressure));

  py::class_<Dynamics>(m, "Dynamics", R"doc(Truth dynamics x = [p, v, q, omega] relative to the asteroid.

Point-mass gravity and optional solar radiation pressure in translation; rigid-body attitude
dynamics with quaternion kinematics; fixed-step RK4 with the (saturated) torque held constant.
)doc")
      .def(py::init<const SpacecraftParams&, const Environment&>(), py::arg("spacecraft"),
           py::arg("environment"))
      .def_property_readonly("spacecraft", &Dynamics::spacecraft, "The SpacecraftParams.")
      .def_property_readonly("environment", &Dynamics::environment, "The Environment.")
      .def(
          "derivative",
          [](const Dynamics& d, const ArrayLike& x, const ArrayLike& u) {
            return d.derivative(vector_arg<13>(x, "x"), vector_arg<3>(u, "torque"));
          },
          py::arg("x"), py::arg("torque"), "Continuous-time dx/dt (13,), torque unsaturated.")
      .def(
          "saturate",
          [](const Dynamics& d, const ArrayLike& u) { return d.saturate(vector_arg<3>(u, "torque")); },
          py::arg("torque"), "Torque clipped to the wheel limits, direction kept.")
      .def(
          "step",
          [](const Dynamics& d, const ArrayLike& x, const ArrayLike& u, double dt,
             const ArrayLike& noise, const ArrayLike& disturbance) {
            const auto xs = vector_arg<13>(x, "x");
            const auto us = vector_arg<3>(u, "torque");
            finite_arg(dt, "dt");
            if (disturbance.is_none()) {
              if (noise.is_none()) return d.step(xs, us, dt);
              return d.step(xs, us, dt, vector_arg<12>(noise, "process_noise"));
            }
            const cffdi::StateTangent w = noise.is_none() ? cffdi::StateTangent::Zero()
                                                          : vector_arg<12>(noise, "process_noise");
            return d.step(xs, us, dt, w, vector_arg<3>(disturbance, "disturbance"));
          },
          py::arg("x"), py::arg("torque"), py::arg("dt"), py::arg("process_noise") = py::none(),
          py::arg("disturbance") = py::none(),
          R"doc(One RK4 step.

Parameters
----------
x : (13,) array_like
torque : (3,) array_like
    Commanded body torque, N m; saturated by the wheels before use.
dt : float
    Step, s.
process_noise : (12,) array_like, optional
    Tangent-space noise w applied after the step: x' = step ⊕ w.
disturbance : (3,) array_like, optional
    External body torque, N m, added after the wheels' saturation.

Returns
-------
(13,) ndarray
)doc")
      .def(
          "drift",
          [](const Dynamics& d, const ArrayLike& x, double dt) {
            return d.drift(vector_arg<13>(x, "x"), finite_arg(dt, "dt"));
          },
          py::arg("x"), py::arg("dt"), "f(x) of x(t+1) = f(x) + g(x) u + w: the step with u = 0.")
      .def(
          "input_matrix",
          [](const Dynamics& d, const ArrayLike& x, double dt) {
            return d.input_matrix(vector_arg<13>(x, "x"), finite_arg(dt, "dt"));
          },
          py::arg("x"), py::arg("dt"), "g(x) (13, 3): the step's exact derivative in u at u = 0.")
      .def(
          "jacobians",
          [](const Dynamics& d, const ArrayLike& x, const ArrayLike& u, double dt) {
            const auto j = d.jacobians(vector_arg<13>(x, "x"), vector_arg<3>(u, "torque"),
                                       finite_arg(dt, "dt"));
            return py::make_tuple(j.state, j.input);
          },
          py::arg("x"), py::arg("torque"), py::arg("dt"),
          "Exact Jacobians (F (13, 13), G (13, 3)) of one step at (x, torque), by autodiff.")
      .def(
          "propagate",
          [](const Dynamics& d, const ArrayLike& x0, const ArrayLike& torques, double dt) {
            const auto xs = vector_arg<13>(x0, "x0");
            const auto us = rows_arg<3>(torques, "torques");
            finite_arg(dt, "dt");
            py::gil_scoped_release release;
            return d.propagate(xs, us, dt);
          },
          py::arg("x0"), py::arg("torques"), py::arg("dt"),
          R"doc(Trajectory under a torque sequence, one RK4 step each (releases the GIL).

Parameters
----------
x0 : (13,) array_like
torques : (N, 3) array_like
dt : float

Returns
-------
(N + 1, 13) ndarray
    Row 0 is x0.
)doc")
      .def(
          "rotational_energy",
          [](const Dynamics& d, const ArrayLike& x) { return d.rotational_energy(vector_arg<13>(x, "x")); },
          py::arg("x"), "1/2 omega^T J omega, J.")
      .def(
          "angular_momentum",
          [](const Dynamics& d, const ArrayLike& x) { return d.angular_momentum(vector_arg<13>(x, "x")); },
          py::arg("x"), "R(q) J omega (3,), asteroid frame, N m s.")
      .def(
          "orbital_energy",
          [](const Dynamics& d, const ArrayLike& x) { return d.orbital_energy(vector_arg<13>(x, "x")); },
          py::arg("x"), "Specific orbital energy v^2/2 - GM/|p|, J/kg.")
      .def("solar_radiation_acceleration", &Dynamics::solar_radiation_acceleration,
           "a_srp (3,), asteroid frame, m s^-2.")
      .def(cffdi::bindings::checked_state_pickle(
          "Dynamics", 2,
          [](const Dynamics& d) { return py::make_tuple(d.spacecraft(), d.environment()); },
          [](const py::tuple& t) {
            return Dynamics(t[0].cast<SpacecraftParams>(), t[1].cast<Environment>());
          }));

  py::class_<AttitudeGains>(m, "AttitudeGains", "Gains of the nadir-pointing controller.")
      .def(py::init([](double wn, double zeta) {
             return validated(AttitudeGains{wn, zeta});
           }),
           py::arg("natural_frequency_rad_s") = 0.8, py::arg("damping_ratio") = 0.9,
           "k_p = wn^2 and k_d = 2 zeta wn of the PD law.")
      .def_readonly("natural_frequency_rad_s", &AttitudeGains::natural_frequency_rad_s, "wn, rad/s.")
      .def_readonly("damping_ratio", &AttitudeGains::damping_ratio, "zeta.")
      .def(checked_pickle("AttitudeGains", &AttitudeGains::natural_frequency_rad_s,
                          &AttitudeGains::damping_ratio));

  py::class_<NadirPointingController>(m, "NadirPointingController",
                                      R"doc(Quaternion-feedback controller keeping the camera on the asteroid's centre.

The desired frame D has z along -p, y against the orbit normal p x v; the law is
u = J (-k_p e - k_d (omega - omega_d)) + omega x J omega, saturated by the wheels.
)doc")
      .def(py::init<const Dynamics&, const AttitudeGains&>(), py::arg("dynamics"),
           py::arg_v("gains", AttitudeGains{}, "AttitudeGains()"))
      .def_property_readonly("gains", &NadirPointingController::gains, "The AttitudeGains.")
      .def(
          "desired_attitude",
          [](const NadirPointingController& c, const ArrayLike& p, const ArrayLike& v) {
            return c.desired_attitude(vector_arg<3>(p, "position"), vector_arg<3>(v, "velocity"));
          },
          py::arg("position"), py::arg("velocity"), "Quaternion (4,) of the nadir-pointing frame D.")
      .def(
          "desired_rate",
          [](const NadirPointingController& c, const ArrayLike& p, const ArrayLike& v) {
            return c.desired_rate(vector_arg<3>(p, "position"), vector_arg<3>(v, "velocity"));
          },
          py::arg("position"), py::arg("velocity"), "Angular rate (3,) of D, expressed in D, rad/s.")
      .def(
          "torque",
          [](const NadirPointingController& c, const ArrayLike& x) {
            return c.torque(vector_arg<13>(x, "x"));
          },
          py::arg("x"), "Commanded body torque (3,), saturated, N m.")
      .def(
          "reference",
          [](const NadirPointingController& c, const ArrayLike& x) {
            return c.reference(vector_arg<13>(x, "x"));
          },
          py::arg("x"), "Reference state (13,): x's p and v, attitude D, rate omega_d.")
      .def_static(
          "pointing_error",
          [](const ArrayLike& x) { return NadirPointingController::pointing_error(vector_arg<13>(x, "x")); },
          py::arg("x"), "Angle (rad) between the optical axis and the direction to the centre.");
}
