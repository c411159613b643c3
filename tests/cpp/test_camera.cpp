#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cffdi/camera.h"
#include "cffdi/error.h"

namespace cffdi {
namespace {

TEST(Camera, FromFovPutsTheImageEdgeAtHalfTheFieldOfView) {
  const auto cam = PinholeCamera::from_fov(512, 384, 30.0 * M_PI / 180.0, 0.01);
  EXPECT_DOUBLE_EQ(cam.cx(), 255.5);
  EXPECT_DOUBLE_EQ(cam.cy(), 191.5);
  // A point 15 degrees right of the axis lands on the outer edge of the last column.
  const Eigen::Vector3d p(std::tan(15.0 * M_PI / 180.0), 0.0, 1.0);
  EXPECT_NEAR(cam.project(p).x(), 511.5, 1e-9);
  EXPECT_FALSE(cam.in_fov(p * 1.0001 + Eigen::Vector3d(1e-6, 0, 0)));
  EXPECT_TRUE(cam.in_fov(Eigen::Vector3d(0.0, 0.0, 5.0)));
  EXPECT_FALSE(cam.in_fov(Eigen::Vector3d(0.0, 0.0, -5.0)));
}

TEST(Camera, RayIsTheInverseOfProjection) {
  const PinholeCamera cam(800.0, 810.0, 320.3, 240.7, 640, 480, 0.02);
  const Eigen::Vector2d px(100.25, 399.5);
  const Eigen::Vector3d r = cam.ray(px);
  EXPECT_NEAR(r.norm(), 1.0, 1e-15);
  EXPECT_LT((cam.project(7.0 * r) - px).norm(), 1e-9);
}

TEST(Camera, JacobianMatchesCentralDifferences) {
  const PinholeCamera cam(800.0, 810.0, 320.0, 240.0, 640, 480, 0.02);
  const Eigen::Vector3d p(1.3, -0.4, 9.0);
  const Eigen::Matrix<double, 2, 3> j = cam.projection_jacobian(p);
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d dp = Eigen::Vector3d::Zero();
    dp[k] = h;
    const Eigen::Vector2d numeric = (cam.project(p + dp) - cam.project(p - dp)) / (2 * h);
    EXPECT_LT((numeric - j.col(k)).norm(), 1e-6);
  }
  // The paper's H_blur with f t_exp / z^2 [z 0 -x; 0 z -y] when fx = fy = f.
  const PinholeCamera square(800.0, 800.0, 320.0, 240.0, 640, 480, 0.02);
  Eigen::Matrix<double, 2, 3> paper;
  paper << p.z(), 0, -p.x(), 0, p.z(), -p.y();
  paper *= 800.0 * 0.02 / (p.z() * p.z());
  EXPECT_LT((square.blur_matrix(p) - paper).norm(), 1e-12);
  // The streak is |H_blur v| for any camera, square pixels or not.
  for (const Eigen::Vector3d& v : {Eigen::Vector3d(0.3, -0.2, 0.1), Eigen::Vector3d(-2.0, 0.5, 7.0)}) {
    EXPECT_NEAR(cam.blur_streak(p, v), (cam.blur_matrix(p) * v).norm(),
                1e-12 * (cam.blur_matrix(p) * v).norm());
  }
}

TEST(Camera, CameraFrameUsesTheDcm) {
  // Camera at +z looking down -z: its optical axis is -z_A, so R(q) maps +z_C to -z_A.
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d::UnitX();
  r.col(1) = -Eigen::Vector3d::UnitY();
  r.col(2) = -Eigen::Vector3d::UnitZ();
  const Quaternion q = rotation_to_quat(r);
  Eigen::Matrix<double, Eigen::Dynamic, 3> pts(2, 3);
  pts << 0, 0, 0, 10, 0, 0;
  const auto pc = PinholeCamera::to_camera_frame(pts, Eigen::Vector3d(0, 0, 1000), q);
  EXPECT_TRUE(pc.row(0).isApprox(Eigen::RowVector3d(0, 0, 1000)));
  EXPECT_TRUE(pc.row(1).isApprox(Eigen::RowVector3d(10, 0, 1000)));
  const PinholeCamera cam(1000.0, 1000.0, 256.0, 256.0, 512, 512, 0.01);
  const auto px = cam.project_points(pc);
  EXPECT_NEAR(px(1, 0), 266.0, 1e-9);
  Eigen::Matrix<double, Eigen::Dynamic, 3> behind(1, 3);
  behind << 0, 0, -1;
  EXPECT_TRUE(std::isnan(cam.project_points(behind)(0, 0)));
}

TEST(Camera, RejectsBadIntrinsics) {
  EXPECT_THROW(PinholeCamera(0.0, 1.0, 0, 0, 10, 10, 0.01), InvalidArgument);
  EXPECT_THROW(PinholeCamera(1.0, 1.0, 0, 0, 0, 10, 0.01), InvalidArgument);
  EXPECT_THROW(PinholeCamera(1.0, 1.0, 0, 0, 10, 10, -1.0), InvalidArgument);
  EXPECT_THROW(PinholeCamera::from_fov(10, 10, M_PI, 0.01), InvalidArgument);
}

}  // namespace
}  // namespace cffdi
