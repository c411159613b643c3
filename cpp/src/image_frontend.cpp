#include "cffdi/image_frontend.h"

#include <algorithm>
#include <optional>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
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

// Half-size of a stuck or spurious block: 3 x 3 pixels, the smallest blob the detector fires on.
constexpr int kStuckHalfSize = 1;
// Brightest grey level of the broken lens region: the saturated blocks on it keep a contrast
// of at least 64 levels, well above the detector's quality threshold.
constexpr int kLensMaxLevel = 191;

void check_image(const std::uint8_t* image, int height, int width) {
  CFFDI_CHECK(image != nullptr, "image must not be null");
  CFFDI_CHECK(height > 0 && width > 0,
              "image height and width must be positive, got " << height << " x " << width);
}

std::uint8_t to_pixel(double value) {
  return static_cast<std::uint8_t>(std::clamp(std::nearbyint(value), 0.0, 255.0));
}

void add_read_noise(std::uint8_t* image, std::size_t size, double sigma, std::mt19937_64& rng) {
  std::normal_distribution<double> noise(0.0, sigma);
  for (std::size_t i = 0; i < size; ++i) image[i] = to_pixel(image[i] + noise(rng));
}

// δ3 acts on the measured brightness, after the read noise, so a clipped region is exactly
// flat and holds no corner, as the geometric model's illumination selection assumes.
void clip_to_window(std::uint8_t* image, std::size_t size, const IlluminationWindow& window) {
  const double low = window.low * 255.0;
  const double high = window.high * 255.0;
  for (std::size_t i = 0; i < size; ++i) {
    if (image[i] < low) {
      image[i] = 0;
    } else if (image[i] > high) {
      image[i] = 255;
    }
  }
}

// Saturates the 3 x 3 block around the pixel nearest `centre` (clipped to the image).
void saturate_block(std::uint8_t* image, int height, int width, const Eigen::Vector2d& centre) {
  // Off the image the block has nothing to saturate (and lround could overflow).
  if (!(centre.x() > -2.0 && centre.x() < width + 1.0 && centre.y() > -2.0 &&
        centre.y() < height + 1.0)) {
    return;
  }
  const long cu = std::lround(centre.x());
  const long cv = std::lround(centre.y());
  for (long row = cv - kStuckHalfSize; row <= cv + kStuckHalfSize; ++row) {
    if (row < 0 || row >= height) continue;
    for (long col = cu - kStuckHalfSize; col <= cu + kStuckHalfSize; ++col) {
      if (col < 0 || col >= width) continue;
      image[static_cast<std::size_t>(row) * width + col] = 255;
    }
  }
}

// The broken lens region of δ2, made to give the detector what faults.h says δ2 does: the
// scene inside is lost, Poisson(λ) spurious features appear at uniform random places inside,
// and the stuck pixels are found at exactly the same place every frame. The disc takes one
// uniform random grey level per frame (so its texture is gone) and each spurious feature is a
// saturated 3 x 3 speckle on it. Independent random values per pixel were tried first: the
// detector then fires all over the disc (about one corner per 40 px^2, hundreds per frame
// instead of λ <= 25) and the stuck blocks, lost in that noise, move by 1-3 px between frames,
// so the stationary-pixel test s2 would never see them.
void damage_lens(std::uint8_t* image, int height, int width, const FaultScenario& fault,
                 std::mt19937_64& rng) {
  const Eigen::Vector2d& c = fault.lens_centre_px;
  const double r = fault.lens_radius_px;
  if (r > 0.0) {
    const auto level = static_cast<std::uint8_t>(
        std::uniform_int_distribution<int>(0, kLensMaxLevel)(rng));
    // Clamped as doubles: a disc far larger than the image must not overflow the cast.
    auto bound = [](double value, int size) {
      return static_cast<int>(std::clamp(value, 0.0, static_cast<double>(size - 1)));
    };
    const int row0 = bound(std::floor(c.y() - r), height);
    const int row1 = bound(std::ceil(c.y() + r), height);
    const int col0 = bound(std::floor(c.x() - r), width);
    const int col1 = bound(std::ceil(c.x() + r), width);
    for (int v = row0; v <= row1; ++v) {
      for (int u = col0; u <= col1; ++u) {
        if (fault.in_lens(Eigen::Vector2d(u, v))) {
          image[static_cast<std::size_t>(v) * width + u] = level;
        }
      }
    }
    if (fault.spurious_rate > 0.0) {
      const int count = std::poisson_distribution<int>(fault.spurious_rate)(rng);
      std::uniform_real_distribution<double> unit(0.0, 1.0);
      for (int i = 0; i < count; ++i) {
        // Uniform in area, hence the square root of the radius fraction.
        const double rho = r * std::sqrt(unit(rng));
        const double phi = 2.0 * M_PI * unit(rng);
        saturate_block(image, height, width,
                       c + rho * Eigen::Vector2d(std::cos(phi), std::sin(phi)));
      }
    }
  }
  // The stuck pixels overwrite the region: they are the same every frame.
  for (Eigen::Index i = 0; i < fault.stuck_pixels.rows(); ++i) {
    saturate_block(image, height, width, fault.stuck_pixels.row(i).transpose());
  }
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

void ImageNoiseConfig::validate() const {
  CFFDI_CHECK(std::isfinite(read_noise_dn) && read_noise_dn >= 0.0,
              "read_noise_dn must be finite and >= 0, got " << read_noise_dn);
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

void apply_image_effects(std::uint8_t* image, int height, int width, const FaultScenario& fault,
                         const ImageNoiseConfig& noise, std::mt19937_64& rng) {
  check_image(image, height, width);
  noise.validate();
  fault.validate();
  const std::size_t size = static_cast<std::size_t>(height) * static_cast<std::size_t>(width);

  if (noise.read_noise_dn > 0.0) add_read_noise(image, size, noise.read_noise_dn, rng);
  if (fault.kind == FaultKind::VisuallyDeprived) clip_to_window(image, size, fault.window);
  if (fault.kind == FaultKind::SensorDamage) {
    damage_lens(image, height, width, fault, rng);
  }
}

}  // namespace cffdi
