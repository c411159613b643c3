// Rotations, frames and the state-difference operator.
//
// Conventions (written once here; every other header refers to them):
// - Frames. A: the asteroid frame, origin at the centre of mass, axes fixed to the body; the
//   asteroid's rotation is neglected over an episode (as in the paper), so A is treated as
//   inertial. B: the spacecraft body frame, which is also the camera frame C (the actuation
//   frame is aligned with the camera axes, as in the paper): +z optical axis, +x right, +y down.
// - Quaternions are Eigen::Vector4d q = [w, x, y, z]: scalar first, Hamilton product, unit
//   norm. The attitude quaternion maps body-frame vectors into the asteroid frame,
//   v_A = R(q) v_B. The paper's direction cosine matrix is T(q) = R(q)^T (asteroid to body).
// - Kinematics: dq/dt = 1/2 q ⊗ [0, ω], with ω the body rate expressed in B.
// - State x = [p, v, q, ω] (13 values): position and velocity of the spacecraft in A (m, m/s),
//   attitude quaternion, body rate (rad/s). Its tangent space has 12 values
//   [δp, δv, δθ, δω]; the attitude part is a rotation vector in the body frame.
// - The state difference of the paper, x_a ⊖ x_b, subtracts the Euclidean parts and takes the
//   quaternion log map of q_b^* ⊗ q_a for the attitude; state_plus is its inverse:
//   state_plus(x_b, x_a ⊖ x_b) = x_a.
// Units are SI, angles in radians.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace cffdi {

using Quaternion = Eigen::Vector4d;
using State = Eigen::Matrix<double, 13, 1>;
using StateTangent = Eigen::Matrix<double, 12, 1>;

// Offsets of the state blocks, so that code reads x.segment<3>(kVelocity) and not x.segment<3>(3).
inline constexpr int kPosition = 0;
inline constexpr int kVelocity = 3;
inline constexpr int kAttitude = 6;
inline constexpr int kRate = 10;
// Offsets of the tangent blocks.
inline constexpr int kTangentPosition = 0;
inline constexpr int kTangentVelocity = 3;
inline constexpr int kTangentAttitude = 6;
inline constexpr int kTangentRate = 9;

Eigen::Matrix3d skew(const Eigen::Vector3d& v);

Quaternion quat_identity();
Quaternion quat_multiply(const Quaternion& a, const Quaternion& b);
Quaternion quat_conjugate(const Quaternion& q);
// Throws InvalidArgument for a (near) zero quaternion.
Quaternion quat_normalize(const Quaternion& q);
// Rotates v by q: R(q) v.
Eigen::Vector3d quat_rotate(const Quaternion& q, const Eigen::Vector3d& v);
// R(q), body to asteroid.
Eigen::Matrix3d quat_to_rotation(const Quaternion& q);
// T(q) = R(q)^T, the paper's direction cosine matrix, asteroid to body.
Eigen::Matrix3d quat_to_dcm(const Quaternion& q);
// The unit quaternion with w >= 0 whose R(q) is the given rotation matrix.
Quaternion rotation_to_quat(const Eigen::Matrix3d& rotation);
// exp: rotation vector (axis times angle) to unit quaternion.
Quaternion quat_exp(const Eigen::Vector3d& rotation_vector);
// log: unit quaternion to the rotation vector of angle in [0, pi] (q and -q give the same).
Eigen::Vector3d quat_log(const Quaternion& q);
// Angle of the rotation between two attitudes, in [0, pi].
double quat_angle_between(const Quaternion& a, const Quaternion& b);

// x_a ⊖ x_b.
StateTangent state_difference(const State& x_a, const State& x_b);
// x ⊕ dx: Euclidean parts add, attitude q ⊗ exp(δθ).
State state_plus(const State& x, const StateTangent& dx);
// A state assembled from its parts; the quaternion is normalised.
State make_state(const Eigen::Vector3d& position, const Eigen::Vector3d& velocity,
                 const Quaternion& attitude, const Eigen::Vector3d& rate);

}  // namespace cffdi
