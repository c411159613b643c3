// The pinhole camera: projection with its Jacobian, the field-of-view test, and the motion-blur
// matrix H_blur of the paper's sharpness test (its table of reliability tests, s4).
//
// Conventions: the camera frame is the body frame of geometry.h (+z optical axis, +x right,
// +y down). A point p_C = (x, y, z) with z > 0 projects to the pixel
//   u = fx x / z + cx,   v = fy y / z + cy,
// pixel centres sit at integer (u, v), so the image covers u in [-0.5, width - 0.5) and
// v in [-0.5, height - 0.5); pixel (row v, column u) is the ray through (u, v). No lens
// distortion: the renderer and OpenCV's PnP use exactly these intrinsics.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "cffdi/geometry.h"

namespace cffdi {

// Largest image side, pixels. Every image-mode frame renders, copies and scans width x height
// bytes several times; at 16384 px a side that is 268 MB a copy, beyond which a run stops being
// finite in practice. (The scenario layer allows up to 4096 px.)
inline constexpr int kMaxImageSide = 16384;

class PinholeCamera {
 public:
  // Throws InvalidArgument unless focal lengths and exposure are positive and finite and the
  // image is at least 1 x 1 and at most kMaxImageSide a side.
  PinholeCamera(double fx, double fy, double cx, double cy, int width, int height,
                double exposure_s);
  // Square pixels, principal point at the image centre, horizontal field of view fov_x_rad.
  static PinholeCamera from_fov(int width, int height, double fov_x_rad, double exposure_s);

  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  int width() const { return width_; }
  int height() const { return height_; }
  double exposure_s() const { return exposure_s_; }
  // The 3 x 3 intrinsic matrix K, as OpenCV expects it.
  Eigen::Matrix3d intrinsic_matrix() const;

  // The per-landmark kernels below are inline: the detection and the tests call them for
  // every landmark of every counterfactual draw.
  // Pixel of a camera-frame point; the caller checks z > 0 (see in_front).
  Eigen::Vector2d project(const Eigen::Vector3d& p_camera) const {
    return {fx_ * p_camera.x() / p_camera.z() + cx_, fy_ * p_camera.y() / p_camera.z() + cy_};
  }
  // d(u, v) / d(x, y, z) at a camera-frame point with z > 0.
  Eigen::Matrix<double, 2, 3> projection_jacobian(const Eigen::Vector3d& p_camera) const {
    const double iz = 1.0 / p_camera.z();
    Eigen::Matrix<double, 2, 3> j;
    j << fx_ * iz, 0.0, -fx_ * p_camera.x() * iz * iz, 0.0, fy_ * iz,
        -fy_ * p_camera.y() * iz * iz;
    return j;
  }
  // Unit direction, in the camera frame, of the ray through pixel (u, v).
  Eigen::Vector3d ray(const Eigen::Vector2d& pixel) const;
  // True when the pixel lies on the image (see the half-pixel border above).
  bool in_image(const Eigen::Vector2d& pixel) const {
    return pixel.x() >= -0.5 && pixel.x() < width_ - 0.5 && pixel.y() >= -0.5 &&
           pixel.y() < height_ - 0.5;
  }
  // True when the camera-frame point is in front of the camera and projects onto the image.
  bool in_fov(const Eigen::Vector3d& p_camera) const;

  // H_blur = t_exp * d(u, v)/d(x, y, z) = (t_exp / z^2) [fx z, 0, -fx x; 0, fy z, -fy y]:
  // multiplied by a point's camera-frame velocity it gives the blur streak in pixels
  // accumulated over one exposure (the paper writes it with fx = fy = f).
  Eigen::Matrix<double, 2, 3> blur_matrix(const Eigen::Vector3d& p_camera) const {
    return exposure_s_ * projection_jacobian(p_camera);
  }
  // |H_blur v|, the streak of a point moving at camera-frame velocity v, without forming H_blur:
  // the detection and the sharpness test evaluate it for every feature of every draw.
  double blur_streak(const Eigen::Vector3d& p_camera, const Eigen::Vector3d& v_camera) const {
    const double scale = exposure_s_ / (p_camera.z() * p_camera.z());
    const double du = fx_ * (p_camera.z() * v_camera.x() - p_camera.x() * v_camera.z());
    const double dv = fy_ * (p_camera.z() * v_camera.y() - p_camera.y() * v_camera.z());
    return scale * std::sqrt(du * du + dv * dv);
  }

  // Points given in the asteroid frame (N x 3) into the camera frame of a spacecraft at
  // `position` with attitude `attitude`: p_C = T(q) (p_A - position).
  static Eigen::Matrix<double, Eigen::Dynamic, 3> to_camera_frame(
      const Eigen::Matrix<double, Eigen::Dynamic, 3>& points_asteroid,
      const Eigen::Vector3d& position, const Quaternion& attitude);
  // Pixels of N camera-frame points; rows of points behind the camera (z <= 0) come out NaN.
  Eigen::Matrix<double, Eigen::Dynamic, 2> project_points(
      const Eigen::Matrix<double, Eigen::Dynamic, 3>& points_camera) const;

 private:
  double fx_, fy_, cx_, cy_;
  int width_, height_;
  double exposure_s_;
};

}  // namespace cffdi
