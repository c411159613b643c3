#include "cffdi/camera.h"

#include <cmath>
#include <limits>

#include "cffdi/error.h"

namespace cffdi {

PinholeCamera::PinholeCamera(double fx, double fy, double cx, double cy, int width, int height,
                             double exposure_s)
    : fx_(fx), fy_(fy), cx_(cx), cy_(cy), width_(width), height_(height), exposure_s_(exposure_s) {
  CFFDI_CHECK(std::isfinite(fx) && fx > 0.0, "fx must be positive and finite, got " << fx);
  CFFDI_CHECK(std::isfinite(fy) && fy > 0.0, "fy must be positive and finite, got " << fy);
  CFFDI_CHECK(std::isfinite(cx) && std::isfinite(cy), "principal point must be finite");
  CFFDI_CHECK(width > 0 && height > 0 && width <= kMaxImageSide && height <= kMaxImageSide,
              "image size must lie in 1 x 1 .. " << kMaxImageSide << " x " << kMaxImageSide
                                                 << ", got " << width << " x " << height);
  CFFDI_CHECK(std::isfinite(exposure_s) && exposure_s > 0.0,
              "exposure_s must be positive and finite, got " << exposure_s);
}

PinholeCamera PinholeCamera::from_fov(int width, int height, double fov_x_rad, double exposure_s) {
  CFFDI_CHECK(std::isfinite(fov_x_rad) && fov_x_rad > 0.0 && fov_x_rad < M_PI,
              "fov_x_rad must lie in (0, pi), got " << fov_x_rad);
  CFFDI_CHECK(width > 0 && height > 0,
              "image size must be at least 1 x 1, got " << width << " x " << height);
  const double f = 0.5 * width / std::tan(0.5 * fov_x_rad);
  return PinholeCamera(f, f, 0.5 * (width - 1), 0.5 * (height - 1), width, height, exposure_s);
}

Eigen::Matrix3d PinholeCamera::intrinsic_matrix() const {
  Eigen::Matrix3d k;
  k << fx_, 0.0, cx_, 0.0, fy_, cy_, 0.0, 0.0, 1.0;
  return k;
}

Eigen::Vector3d PinholeCamera::ray(const Eigen::Vector2d& pixel) const {
  return Eigen::Vector3d((pixel.x() - cx_) / fx_, (pixel.y() - cy_) / fy_, 1.0).normalized();
}

bool PinholeCamera::in_fov(const Eigen::Vector3d& p) const {
  return p.z() > 0.0 && in_image(project(p));
}

Eigen::Matrix<double, Eigen::Dynamic, 3> PinholeCamera::to_camera_frame(
    const Eigen::Matrix<double, Eigen::Dynamic, 3>& points, const Eigen::Vector3d& position,
    const Quaternion& attitude) {
  // Row-wise T(q) (p - position) is (p - position)^T T(q)^T = (p - position)^T R(q).
  const Eigen::Matrix3d r = quat_to_rotation(quat_normalize(attitude));
  return (points.rowwise() - position.transpose()) * r;
}

Eigen::Matrix<double, Eigen::Dynamic, 2> PinholeCamera::project_points(
    const Eigen::Matrix<double, Eigen::Dynamic, 3>& points) const {
  Eigen::Matrix<double, Eigen::Dynamic, 2> pixels(points.rows(), 2);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d p = points.row(i).transpose();
    if (p.z() > 0.0) {
      pixels.row(i) = project(p).transpose();
    } else {
      pixels.row(i) << nan, nan;
    }
  }
  return pixels;
}

}  // namespace cffdi
