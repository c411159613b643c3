#include "cffdi/landmarks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "cffdi/error.h"

namespace cffdi {

LandmarkMap::LandmarkMap(Eigen::Matrix<double, Eigen::Dynamic, 3> points_in,
                         Eigen::Matrix<double, Eigen::Dynamic, 3> normals_in,
                         Eigen::VectorXd albedo_in)
    : points(std::move(points_in)), normals(std::move(normals_in)), albedo(std::move(albedo_in)) {
  CFFDI_CHECK(normals.rows() == points.rows() && albedo.size() == points.rows(),
              "landmark map: points, normals and albedo must have the same number of rows, got "
                  << points.rows() << ", " << normals.rows() << " and " << albedo.size());
  CFFDI_CHECK(points.allFinite(), "landmark map: points contain NaN or infinity");
  CFFDI_CHECK(normals.allFinite(), "landmark map: normals contain NaN or infinity");
  CFFDI_CHECK(albedo.allFinite(), "landmark map: albedo contains NaN or infinity");
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const double norm = normals.row(i).norm();
    CFFDI_CHECK(std::abs(norm - 1.0) <= 1e-6,
                "landmark map: normal " << i << " must be a unit vector (within 1e-6), its norm is "
                                        << norm);
    // Stored unit to round-off, so that the facing and brightness tests need no division. A
    // normal within a few ulp of unit is kept as it is: dividing it again would move it by an
    // ulp, and a map rebuilt from a map's arrays (its pickle) would not equal the map.
    if (std::abs(norm - 1.0) > 8.0 * std::numeric_limits<double>::epsilon()) normals.row(i) /= norm;
    CFFDI_CHECK(albedo[i] > 0.0 && albedo[i] <= 1.0,
                "landmark map: albedo " << i << " must lie in (0, 1], got " << albedo[i]);
  }
}

void GeometricDetectionConfig::validate() const {
  CFFDI_CHECK(std::isfinite(pixel_noise_px) && pixel_noise_px >= 0.0,
              "pixel_noise_px must be finite and >= 0, got " << pixel_noise_px);
  CFFDI_CHECK(std::isfinite(max_view_angle_rad) && max_view_angle_rad > 0.0 &&
                  max_view_angle_rad <= M_PI,
              "max_view_angle_rad must lie in (0, pi], got " << max_view_angle_rad);
  CFFDI_CHECK(std::isfinite(gain) && gain > 0.0, "gain must be positive and finite, got " << gain);
  CFFDI_CHECK(std::isfinite(blur_scale_px) && blur_scale_px > 0.0,
              "blur_scale_px must be positive and finite, got " << blur_scale_px);
  CFFDI_CHECK(std::isfinite(clipped_noise_px) && clipped_noise_px >= 0.0,
              "clipped_noise_px must be finite and >= 0, got " << clipped_noise_px);
}

double GeometricDetectionConfig::localisation_noise_px(double window_low,
                                                       double window_high) const {
  if (clipped_noise_px == 0.0) return pixel_noise_px;
  const double clipped = std::clamp(1.0 - (window_high - window_low), 0.0, 1.0);
  return pixel_noise_px + clipped_noise_px * clipped;
}

void check_landmark_ids(const std::vector<int>& ids, Eigen::Index rows, const char* name) {
  CFFDI_CHECK(ids.size() == static_cast<std::size_t>(rows),
              name << ": expected one id per pixel row (" << rows << "), got " << ids.size());
  for (const int id : ids) {
    CFFDI_CHECK(id >= -1, name << ": ids must be >= -1 (-1: no landmark), got " << id);
  }
}

void Detections::validate() const {
  CFFDI_CHECK(pixels.allFinite(), "pixels contain NaN or infinity");
  check_landmark_ids(truth_landmark, pixels.rows(), "truth_landmark");
}

}  // namespace cffdi
