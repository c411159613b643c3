#include "cffdi/geometry.h"

#include <cmath>

#include "cffdi/error.h"

namespace cffdi {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return s;
}

Quaternion quat_identity() { return Quaternion(1.0, 0.0, 0.0, 0.0); }

Quaternion quat_multiply(const Quaternion& a, const Quaternion& b) {
  const double aw = a[0];
  const double bw = b[0];
  const Eigen::Vector3d av = a.tail<3>();
  const Eigen::Vector3d bv = b.tail<3>();
  Quaternion out;
  out[0] = aw * bw - av.dot(bv);
  out.tail<3>() = aw * bv + bw * av + av.cross(bv);
  return out;
}

Quaternion quat_conjugate(const Quaternion& q) { return Quaternion(q[0], -q[1], -q[2], -q[3]); }

Quaternion quat_normalize(const Quaternion& q) {
  const double n = q.norm();
  CFFDI_CHECK(std::isfinite(n) && n > 1e-12, "quaternion has zero or non-finite norm");
  return q / n;
}

Eigen::Vector3d quat_rotate(const Quaternion& q, const Eigen::Vector3d& v) {
  return quat_to_rotation(q) * v;
}

Eigen::Matrix3d quat_to_rotation(const Quaternion& q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  Eigen::Matrix3d r;
  r << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),  //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return r;
}

Eigen::Matrix3d quat_to_dcm(const Quaternion& q) { return quat_to_rotation(q).transpose(); }

Quaternion rotation_to_quat(const Eigen::Matrix3d& rotation) {
  const double det = rotation.determinant();
  const double orthogonality = (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).norm();
  CFFDI_CHECK(std::abs(det - 1.0) < 1e-6 && orthogonality < 1e-6,
              "rotation must be orthonormal with determinant +1 (det " << det << ", |R^T R - I| "
                                                                       << orthogonality << ")");
  const Eigen::Quaterniond e(rotation);
  Quaternion q(e.w(), e.x(), e.y(), e.z());
  if (q[0] < 0.0) q = -q;
  return q.normalized();
}

Quaternion quat_exp(const Eigen::Vector3d& rotation_vector) {
  const double angle = rotation_vector.norm();
  Quaternion q;
  if (angle < 1e-8) {
    // Second-order Taylor terms keep the result smooth through zero.
    q[0] = 1.0 - angle * angle / 8.0;
    q.tail<3>() = 0.5 * rotation_vector * (1.0 - angle * angle / 24.0);
    return q.normalized();
  }
  q[0] = std::cos(0.5 * angle);
  q.tail<3>() = std::sin(0.5 * angle) / angle * rotation_vector;
  return q;
}

Eigen::Vector3d quat_log(const Quaternion& q_in) {
  Quaternion q = quat_normalize(q_in);
  if (q[0] < 0.0) q = -q;  // the shorter of the two equivalent rotations
  const Eigen::Vector3d v = q.tail<3>();
  const double vn = v.norm();
  if (vn < 1e-12) return 2.0 * v / q[0];
  return 2.0 * std::atan2(vn, q[0]) / vn * v;
}

double quat_angle_between(const Quaternion& a, const Quaternion& b) {
  return quat_log(quat_multiply(quat_conjugate(a), b)).norm();
}

StateTangent state_difference(const State& x_a, const State& x_b) {
  StateTangent d;
  d.segment<3>(kTangentPosition) = x_a.segment<3>(kPosition) - x_b.segment<3>(kPosition);
  d.segment<3>(kTangentVelocity) = x_a.segment<3>(kVelocity) - x_b.segment<3>(kVelocity);
  d.segment<3>(kTangentAttitude) = quat_log(
      quat_multiply(quat_conjugate(x_b.segment<4>(kAttitude)), x_a.segment<4>(kAttitude)));
  d.segment<3>(kTangentRate) = x_a.segment<3>(kRate) - x_b.segment<3>(kRate);
  return d;
}

State state_plus(const State& x, const StateTangent& dx) {
  State out;
  out.segment<3>(kPosition) = x.segment<3>(kPosition) + dx.segment<3>(kTangentPosition);
  out.segment<3>(kVelocity) = x.segment<3>(kVelocity) + dx.segment<3>(kTangentVelocity);
  out.segment<4>(kAttitude) = quat_normalize(
      quat_multiply(x.segment<4>(kAttitude), quat_exp(dx.segment<3>(kTangentAttitude))));
  out.segment<3>(kRate) = x.segment<3>(kRate) + dx.segment<3>(kTangentRate);
  return out;
}

State make_state(const Eigen::Vector3d& position, const Eigen::Vector3d& velocity,
                 const Quaternion& attitude, const Eigen::Vector3d& rate) {
  State x;
  x << position, velocity, quat_normalize(attitude), rate;
  return x;
}

}  // namespace cffdi
