#include "cffdi/corners.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <vector>

#include "cffdi/error.h"

namespace cffdi {

namespace {

// Förstner's point refinement. A feature's position q is the least-squares intersection of
// lines through the window's pixels p: for a corner, the lines along the edges (the gradient g
// is orthogonal to p - q); for a round blob such as a landmark's pit, the lines along the
// gradients (g parallel to p - q, i.e. its normal g_perp orthogonal). Both models are fitted,
// and the one with the smaller residual, relative to the window's gradient energy, wins.
// cv::cornerSubPix fits only the corner model, which on a pit walks off by about 2 px
// (benchmarks/bench_detectors.py and the dots test show it).
constexpr int kRefineHalfWindow = 3;        // 7 x 7: the pit and the ring around it at 1 km
constexpr double kRefineWeightSigma = 2.0;  // px: Gaussian weights favour the centre pixels
constexpr int kRefinePasses = 2;            // a second pass re-centres on the first estimate
// A model whose normal matrix has a smaller eigenvalue ratio than this (an edge, or flat
// ground) does not locate a point.
constexpr double kMinConditioning = 1e-3;

struct PointFit {
  Eigen::Vector2d offset = Eigen::Vector2d::Zero();
  double residual = INFINITY;
};

PointFit solve_lines(const Eigen::Matrix2d& a, const Eigen::Vector2d& b, double c) {
  PointFit fit;
  const double trace = a.trace();
  const double det = a.determinant();
  // det / trace^2 is about the eigenvalue ratio when one eigenvalue dominates.
  if (!(trace > 0.0) || det <= kMinConditioning * trace * trace) return fit;
  fit.offset = a.inverse() * b;
  fit.residual = std::max(0.0, c - b.dot(fit.offset)) / trace;
  return fit;
}

// The refined position of the feature detected at `pixel`, or nothing when neither model locates
// a point there (an edge, such as the body's limb against the sky, or a window off the image):
// the detector's integer pixel would come back unchanged frame after frame and read as a stuck
// pixel, so such a feature is dropped rather than reported unrefined.
std::optional<cv::Point2f> refine_point(const cv::Mat& image, cv::Point2f pixel) {
  constexpr int r = kRefineHalfWindow;
  Eigen::Vector2d estimate(pixel.x, pixel.y);
  bool located = false;
  for (int pass = 0; pass < kRefinePasses; ++pass) {
    const int u0 = static_cast<int>(std::lround(estimate.x()));
    const int v0 = static_cast<int>(std::lround(estimate.y()));
    // Central differences need one more pixel around the window.
    if (u0 - r - 1 < 0 || v0 - r - 1 < 0 || u0 + r + 1 >= image.cols ||
        v0 + r + 1 >= image.rows) {
      break;
    }
    Eigen::Matrix2d a_corner = Eigen::Matrix2d::Zero();
    Eigen::Matrix2d a_blob = Eigen::Matrix2d::Zero();
    Eigen::Vector2d b_corner = Eigen::Vector2d::Zero();
    Eigen::Vector2d b_blob = Eigen::Vector2d::Zero();
    double c_corner = 0.0;
    double c_blob = 0.0;
    for (int dv = -r; dv <= r; ++dv) {
      const std::uint8_t* row = image.ptr<std::uint8_t>(v0 + dv);
      const std::uint8_t* up = image.ptr<std::uint8_t>(v0 + dv - 1);
      const std::uint8_t* down = image.ptr<std::uint8_t>(v0 + dv + 1);
      for (int du = -r; du <= r; ++du) {
        const int u = u0 + du;
        const double w =
            std::exp(-(du * du + dv * dv) / (2.0 * kRefineWeightSigma * kRefineWeightSigma));
        const Eigen::Vector2d g(0.5 * (row[u + 1] - row[u - 1]), 0.5 * (down[u] - up[u]));
        const Eigen::Vector2d n(-g.y(), g.x());
        // Offsets relative to the window centre keep the normal equations well scaled.
        const Eigen::Vector2d p(du, dv);
        const Eigen::Matrix2d gg = w * g * g.transpose();
        const Eigen::Matrix2d nn = w * n * n.transpose();
        a_corner += gg;
        a_blob += nn;
        b_corner += gg * p;
        b_blob += nn * p;
        c_corner += w * g.dot(p) * g.dot(p);
        c_blob += w * n.dot(p) * n.dot(p);
      }
    }
    const PointFit corner = solve_lines(a_corner, b_corner, c_corner);
    const PointFit blob = solve_lines(a_blob, b_blob, c_blob);
    const PointFit& best = corner.residual <= blob.residual ? corner : blob;
    if (!std::isfinite(best.residual) || best.offset.cwiseAbs().maxCoeff() > r) break;
    estimate = Eigen::Vector2d(u0, v0) + best.offset;
    located = true;
    if (best.offset.cwiseAbs().maxCoeff() <= 0.5) break;  // the window was centred already
  }
  if (!located) return std::nullopt;
  return cv::Point2f(static_cast<float>(estimate.x()), static_cast<float>(estimate.y()));
}
void check_image(const std::uint8_t* image, int height, int width) {
  CFFDI_CHECK(image != nullptr, "image must not be null");
  CFFDI_CHECK(height > 0 && width > 0,
              "image height and width must be positive, got " << height << " x " << width);
}
}  // namespace

void ImageDetectionConfig::validate() const {
  CFFDI_CHECK(max_features > 0, "max_features must be positive, got " << max_features);
  CFFDI_CHECK(std::isfinite(quality_level) && quality_level > 0.0 && quality_level <= 1.0,
              "quality_level must lie in (0, 1], got " << quality_level);
  CFFDI_CHECK(std::isfinite(min_distance_px) && min_distance_px > 0.0 &&
                  min_distance_px <= kMaxCornerDistancePx,
              "min_distance_px must lie in (0, " << kMaxCornerDistancePx << "], got "
                                                 << min_distance_px);
  CFFDI_CHECK(block_size > 0 && block_size <= kMaxBlockSize,
              "block_size must lie in [1, " << kMaxBlockSize << "], got " << block_size);
}
Eigen::Matrix<double, Eigen::Dynamic, 2> detect_corners(const std::uint8_t* image, int height,
                                                        int width,
                                                        const ImageDetectionConfig& config) {
  check_image(image, height, width);
  config.validate();

  Eigen::Matrix<double, Eigen::Dynamic, 2> out(0, 2);
  // OpenCV only reads the buffer; the const_cast is what cv::Mat's wrapping constructor needs.
  const cv::Mat mat(height, width, CV_8UC1, const_cast<std::uint8_t*>(image));
  double lo = 0.0;
  double hi = 0.0;
  cv::minMaxLoc(mat, &lo, &hi);
  // A constant image has no structure; the eigenvalue threshold (quality times the largest,
  // here zero) would otherwise let rounding residue through.
  if (lo == hi) return out;

  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(mat, corners, config.max_features, config.quality_level,
                          config.min_distance_px, cv::noArray(), config.block_size);
  if (corners.empty()) return out;
  if (config.subpixel) {
    std::size_t kept = 0;
    for (const cv::Point2f& p : corners) {
      if (const auto refined = refine_point(mat, p)) corners[kept++] = *refined;
    }
    corners.resize(kept);
    if (corners.empty()) return out;
  }
  out.resize(static_cast<Eigen::Index>(corners.size()), 2);
  for (std::size_t i = 0; i < corners.size(); ++i) {
    out(static_cast<Eigen::Index>(i), 0) = corners[i].x;
    out(static_cast<Eigen::Index>(i), 1) = corners[i].y;
  }
  return out;
}
}  // namespace cffdi
