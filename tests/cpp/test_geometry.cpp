#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cffdi/error.h"
#include "cffdi/geometry.h"

namespace cffdi {
namespace {

Quaternion random_quat(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return quat_normalize(Quaternion(n(rng), n(rng), n(rng), n(rng)));
}

State random_state(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d p(n(rng), n(rng), n(rng)), v(n(rng), n(rng), n(rng)), w(n(rng), n(rng), n(rng));
  return make_state(1000.0 * p, 0.1 * v, random_quat(rng), 0.05 * w);
}

TEST(Geometry, HamiltonProductOfBasisQuaternions) {
  const Quaternion i(0, 1, 0, 0), j(0, 0, 1, 0), k(0, 0, 0, 1);
  EXPECT_TRUE(quat_multiply(i, j).isApprox(k));         // i j = k
  EXPECT_TRUE(quat_multiply(j, i).isApprox(-k));        // j i = -k
  EXPECT_TRUE(quat_multiply(i, i).isApprox(Quaternion(-1, 0, 0, 0)));
}

TEST(Geometry, RotationAboutZBy90DegreesMapsXToY) {
  const Quaternion q = quat_exp(Eigen::Vector3d(0, 0, M_PI / 2));
  EXPECT_TRUE(quat_rotate(q, Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_TRUE(quat_to_dcm(q).isApprox(quat_to_rotation(q).transpose()));
}

TEST(Geometry, QuaternionIdentitiesOnRandomRotations) {
  std::mt19937_64 rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    const Quaternion a = random_quat(rng), b = random_quat(rng);
    // R(a ⊗ b) = R(a) R(b): composition order of the Hamilton convention.
    EXPECT_LT((quat_to_rotation(quat_multiply(a, b)) -
               quat_to_rotation(a) * quat_to_rotation(b)).norm(), 1e-12);
    // a ⊗ a^* = 1 and |a ⊗ b| = 1.
    EXPECT_LT((quat_multiply(a, quat_conjugate(a)) - quat_identity()).norm(), 1e-12);
    EXPECT_NEAR(quat_multiply(a, b).norm(), 1.0, 1e-12);
    // R is orthonormal, proper, and round-trips through rotation_to_quat up to sign.
    const Eigen::Matrix3d r = quat_to_rotation(a);
    EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
    const Quaternion back = rotation_to_quat(r);
    EXPECT_LT(std::min((back - a).norm(), (back + a).norm()), 1e-9);
    // exp(log(a)) = ±a.
    const Quaternion e = quat_exp(quat_log(a));
    EXPECT_LT(std::min((e - a).norm(), (e + a).norm()), 1e-12);
    EXPECT_LE(quat_log(a).norm(), M_PI + 1e-12);
  }
}

TEST(Geometry, LogExpNearZeroIsSmooth) {
  const Eigen::Vector3d tiny(1e-10, -2e-10, 3e-10);
  EXPECT_LT((quat_log(quat_exp(tiny)) - tiny).norm(), 1e-20);
  EXPECT_TRUE(quat_exp(Eigen::Vector3d::Zero()).isApprox(quat_identity()));
}

TEST(Geometry, SkewMatchesCrossProduct) {
  const Eigen::Vector3d a(0.3, -1.2, 2.0), b(-0.7, 0.4, 1.1);
  EXPECT_TRUE((skew(a) * b).isApprox(a.cross(b)));
}

TEST(Geometry, StateDifferenceRoundTrips) {
  std::mt19937_64 rng(2);
  for (int trial = 0; trial < 200; ++trial) {
    const State a = random_state(rng), b = random_state(rng);
    const State back = state_plus(b, state_difference(a, b));
    EXPECT_LT((back.head<6>() - a.head<6>()).norm(), 1e-9);
    EXPECT_LT(quat_angle_between(back.segment<4>(kAttitude), a.segment<4>(kAttitude)), 1e-9);
    EXPECT_LT((back.tail<3>() - a.tail<3>()).norm(), 1e-12);
    // x ⊖ x = 0 and (x ⊕ d) ⊖ x = d for |δθ| < pi.
    EXPECT_LT(state_difference(a, a).norm(), 1e-12);
    StateTangent d;
    std::normal_distribution<double> n(0.0, 0.5);
    for (int i = 0; i < 12; ++i) d[i] = n(rng);
    EXPECT_LT((state_difference(state_plus(a, d), a) - d).norm(), 1e-9);
  }
}

TEST(Geometry, StateDifferenceTakesTheShortRotation) {
  // q and -q are the same attitude: their difference is zero, not 2 pi.
  State a = make_state({1, 2, 3}, {0, 0, 0}, quat_exp(Eigen::Vector3d(0.3, 0.1, -0.2)), {0, 0, 0});
  State b = a;
  b.segment<4>(kAttitude) *= -1.0;
  EXPECT_LT(state_difference(a, b).norm(), 1e-12);
}

TEST(Geometry, BadInputThrowsInvalidArgument) {
  EXPECT_THROW(quat_normalize(Quaternion::Zero()), InvalidArgument);
  Eigen::Matrix3d not_rotation = Eigen::Matrix3d::Identity();
  not_rotation(0, 0) = -1.0;  // a reflection
  EXPECT_THROW(rotation_to_quat(not_rotation), InvalidArgument);
}

}  // namespace
}  // namespace cffdi
