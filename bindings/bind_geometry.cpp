#include "arguments.h"
#include "cffdi/geometry.h"

namespace py = pybind11;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::vector_arg;
using cffdi::bindings::matrix_arg;

void bind_geometry(py::module_& m) {
  m.attr("STATE_SIZE") = 13;
  m.attr("TANGENT_SIZE") = 12;

  m.def(
      "skew", [](const ArrayLike& v) { return cffdi::skew(vector_arg<3>(v, "v")); }, py::arg("v"),
      R"doc(Skew-symmetric matrix of a 3-vector.

Parameters
----------
v : (3,) array_like

Returns
-------
(3, 3) ndarray S with S @ a == np.cross(v, a).
)doc");
  m.def("quat_identity", &cffdi::quat_identity,
        "The identity quaternion [1, 0, 0, 0] (scalar first, Hamilton).");
  m.def(
      "quat_multiply",
      [](const ArrayLike& a, const ArrayLike& b) {
        return cffdi::quat_multiply(vector_arg<4>(a, "a"), vector_arg<4>(b, "b"));
      },
      py::arg("a"), py::arg("b"),
      R"doc(Hamilton product a ⊗ b of quaternions [w, x, y, z].

Parameters
----------
a, b : (4,) array_like

Returns
-------
(4,) ndarray
)doc");
  m.def(
      "quat_conjugate", [](const ArrayLike& q) { return cffdi::quat_conjugate(vector_arg<4>(q, "q")); },
      py::arg("q"), "Conjugate [w, -x, -y, -z]; the inverse of a unit quaternion.");
  m.def(
      "quat_normalize", [](const ArrayLike& q) { return cffdi::quat_normalize(vector_arg<4>(q, "q")); },
      py::arg("q"), "q / |q|; raises CffdiError for a zero quaternion.");
  m.def(
      "quat_rotate",
      [](const ArrayLike& q, const ArrayLike& v) {
        return cffdi::quat_rotate(vector_arg<4>(q, "q"), vector_arg<3>(v, "v"));
      },
      py::arg("q"), py::arg("v"), "R(q) @ v: a body-frame vector expressed in the asteroid frame.");
  m.def(
      "quat_to_rotation",
      [](const ArrayLike& q) { return cffdi::quat_to_rotation(vector_arg<4>(q, "q")); },
      py::arg("q"),
      R"doc(Rotation matrix R(q), body frame to asteroid frame.

Parameters
----------
q : (4,) array_like
    Unit quaternion [w, x, y, z].

Returns
-------
(3, 3) ndarray
)doc");
  m.def(
      "quat_to_dcm", [](const ArrayLike& q) { return cffdi::quat_to_dcm(vector_arg<4>(q, "q")); },
      py::arg("q"), "The paper's direction cosine matrix T(q) = R(q)^T, asteroid frame to body frame.");
  m.def(
      "rotation_to_quat",
      [](const ArrayLike& r) { return cffdi::rotation_to_quat(matrix_arg<3, 3>(r, "rotation")); },
      py::arg("rotation"),
      R"doc(Unit quaternion (w >= 0) of an orthonormal rotation matrix.

Parameters
----------
rotation : (3, 3) array_like
    Proper rotation; raises CffdiError if it is not orthonormal with determinant +1.

Returns
-------
(4,) ndarray
)doc");
  m.def(
      "quat_exp",
      [](const ArrayLike& v) { return cffdi::quat_exp(vector_arg<3>(v, "rotation_vector")); },
      py::arg("rotation_vector"), "Exponential map: rotation vector (axis * angle) to unit quaternion.");
  m.def(
      "quat_log", [](const ArrayLike& q) { return cffdi::quat_log(vector_arg<4>(q, "q")); },
      py::arg("q"), "Logarithm map: unit quaternion to rotation vector with angle in [0, pi].");
  m.def(
      "quat_angle_between",
      [](const ArrayLike& a, const ArrayLike& b) {
        return cffdi::quat_angle_between(vector_arg<4>(a, "a"), vector_arg<4>(b, "b"));
      },
      py::arg("a"), py::arg("b"), "Angle (rad, in [0, pi]) of the rotation between two attitudes.");
  m.def(
      "state_difference",
      [](const ArrayLike& a, const ArrayLike& b) {
        return cffdi::state_difference(vector_arg<13>(a, "x_a"), vector_arg<13>(b, "x_b"));
      },
      py::arg("x_a"), py::arg("x_b"),
      R"doc(The paper's state difference x_a ⊖ x_b.

Parameters
----------
x_a, x_b : (13,) array_like
    States [p, v, q, omega].

Returns
-------
(12,) ndarray
    [dp, dv, dtheta, domega]; dtheta = log(q_b^* ⊗ q_a) in the body frame of x_b.
)doc");
  m.def(
      "state_plus",
      [](const ArrayLike& x, const ArrayLike& dx) {
        return cffdi::state_plus(vector_arg<13>(x, "x"), vector_arg<12>(dx, "dx"));
      },
      py::arg("x"), py::arg("dx"),
      R"doc(x ⊕ dx, the inverse of state_difference: state_plus(b, state_difference(a, b)) == a.

Parameters
----------
x : (13,) array_like
dx : (12,) array_like

Returns
-------
(13,) ndarray
)doc");
  m.def(
      "make_state",
      [](const ArrayLike& p, const ArrayLike& v, const ArrayLike& q, const ArrayLike& w) {
        return cffdi::make_state(vector_arg<3>(p, "position"), vector_arg<3>(v, "velocity"),
                                 vector_arg<4>(q, "attitude"), vector_arg<3>(w, "rate"));
      },
      py::arg("position"), py::arg("velocity"), py::arg("attitude"), py::arg("rate"),
      R"doc(Assemble a state [p, v, q, omega]; the quaternion is normalised.

Returns
-------
(13,) ndarray
)doc");
}
