#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "cffdi/error.h"
#include "cffdi/faults.h"
#include "cffdi/image_frontend.h"

namespace cffdi {
namespace {

using Image = std::vector<std::uint8_t>;
using Corners = Eigen::Matrix<double, Eigen::Dynamic, 2>;

constexpr int kSize = 160;

Corners detect(const Image& image, int height, int width,
               const ImageDetectionConfig& config = ImageDetectionConfig()) {
  return detect_corners(image.data(), height, width, config);
}

// Distance from `point` to the nearest corner (infinity if there is none).
double nearest(const Corners& corners, const Eigen::Vector2d& point) {
  double best = INFINITY;
  for (Eigen::Index i = 0; i < corners.rows(); ++i) {
    best = std::min(best, (corners.row(i).transpose() - point).norm());
  }
  return best;
}

// Dark Gaussian dots (sigma 1.5 px, `depth` DN deep on `ground`) at sub-pixel centres, sampled
// at the pixel centres: a blob like a landmark's pit, whose centre the refinement must recover.
Image dots_image(const std::vector<Eigen::Vector2d>& centres, double ground = 200.0,
                 double depth = 150.0) {
  Image image(kSize * kSize);
  for (int v = 0; v < kSize; ++v) {
    for (int u = 0; u < kSize; ++u) {
      double value = ground;
      for (const auto& c : centres) {
        const double r2 = (Eigen::Vector2d(u, v) - c).squaredNorm();
        value -= depth * std::exp(-r2 / (2.0 * 1.5 * 1.5));
      }
      image[v * kSize + u] = static_cast<std::uint8_t>(std::lround(value));
    }
  }
  return image;
}

std::vector<Eigen::Vector2d> dot_centres() {
  std::vector<Eigen::Vector2d> centres;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> frac(0.0, 1.0);
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      centres.emplace_back(20.0 + 30.0 * i + frac(rng), 20.0 + 30.0 * j + frac(rng));
    }
  }
  return centres;
}

// A checkerboard of 16 px squares whose crossings sit at (x0 + 16 i, y0 + 16 j), rendered
// with 16 x 16 supersampling so edges cross pixels with the right partial coverage.
Image checkerboard(double x0, double y0) {
  Image image(kSize * kSize);
  constexpr int kSub = 16;
  for (int v = 0; v < kSize; ++v) {
    for (int u = 0; u < kSize; ++u) {
      int white = 0;
      for (int a = 0; a < kSub; ++a) {
        for (int b = 0; b < kSub; ++b) {
          const double x = u - 0.5 + (a + 0.5) / kSub - x0;
          const double y = v - 0.5 + (b + 0.5) / kSub - y0;
          const long cell = static_cast<long>(std::floor(x / 16.0) + std::floor(y / 16.0));
          white += (cell % 2 == 0) ? 1 : 0;
        }
      }
      image[v * kSize + u] =
          static_cast<std::uint8_t>(std::lround(40.0 + 180.0 * white / (kSub * kSub)));
    }
  }
  return image;
}

TEST(ImageFrontendDetect, FindsDotCentresToATenthOfAPixel) {
  const auto centres = dot_centres();
  const Corners corners = detect(dots_image(centres), kSize, kSize);
  EXPECT_EQ(corners.rows(), static_cast<Eigen::Index>(centres.size()));
  for (const auto& c : centres) EXPECT_LT(nearest(corners, c), 0.2) << c.transpose();
}

TEST(ImageFrontendDetect, SubpixelRefinementBeatsThePixelGrid) {
  const auto centres = dot_centres();
  ImageDetectionConfig config;
  config.subpixel = false;
  const Corners coarse = detect(dots_image(centres), kSize, kSize, config);
  const Corners fine = detect(dots_image(centres), kSize, kSize);
  double coarse_sum = 0.0;
  double fine_sum = 0.0;
  for (const auto& c : centres) {
    coarse_sum += nearest(coarse, c);
    fine_sum += nearest(fine, c);
  }
  EXPECT_LT(fine_sum, 0.5 * coarse_sum);
}

TEST(ImageFrontendDetect, FindsCheckerboardCrossings) {
  const double x0 = 7.3;
  const double y0 = 12.6;
  const Corners corners = detect(checkerboard(x0, y0), kSize, kSize);
  int crossings = 0;
  for (int i = 1; i < 9; ++i) {
    for (int j = 1; j < 9; ++j) {
      const Eigen::Vector2d c(x0 + 16.0 * i, y0 + 16.0 * j);
      if (c.x() > kSize - 8 || c.y() > kSize - 8) continue;  // too near the border
      ++crossings;
      EXPECT_LT(nearest(corners, c), 0.2) << c.transpose();
    }
  }
  EXPECT_GT(crossings, 40);
}

TEST(ImageFrontendDetect, ConstantImagesHaveNoCorners) {
  for (const int value : {0, 128, 255}) {
    const Image image(kSize * kSize, static_cast<std::uint8_t>(value));
    EXPECT_EQ(detect(image, kSize, kSize).rows(), 0) << value;
  }
  const Image one_pixel(1, 7);
  EXPECT_EQ(detect(one_pixel, 1, 1).rows(), 0);
}

TEST(ImageFrontendDetect, MaxFeaturesBoundsTheCount) {
  ImageDetectionConfig config;
  config.max_features = 7;
  EXPECT_EQ(detect(dots_image(dot_centres()), kSize, kSize, config).rows(), 7);
}

TEST(ImageFrontendDetect, RejectsBadArguments) {
  const Image image(kSize * kSize, 100);
  const ImageDetectionConfig ok;
  EXPECT_THROW(detect_corners(nullptr, kSize, kSize, ok), InvalidArgument);
  EXPECT_THROW(detect_corners(image.data(), 0, kSize, ok), InvalidArgument);
  EXPECT_THROW(detect_corners(image.data(), kSize, -1, ok), InvalidArgument);
  auto bad = ok;
  bad.max_features = 0;
  EXPECT_THROW(detect(image, kSize, kSize, bad), InvalidArgument);
  bad = ok;
  bad.quality_level = 0.0;
  EXPECT_THROW(detect(image, kSize, kSize, bad), InvalidArgument);
  bad.quality_level = NAN;
  EXPECT_THROW(detect(image, kSize, kSize, bad), InvalidArgument);
  bad = ok;
  bad.min_distance_px = -1.0;
  EXPECT_THROW(detect(image, kSize, kSize, bad), InvalidArgument);
  bad = ok;
  bad.block_size = 0;
  EXPECT_THROW(detect(image, kSize, kSize, bad), InvalidArgument);
}

FaultScenario sensor_damage() {
  FaultScenario f;
  f.kind = FaultKind::SensorDamage;
  f.severity = 1.0;
  f.lens_centre_px = Eigen::Vector2d(70.3, 90.8);
  f.lens_radius_px = 40.0;
  f.spurious_rate = kSevereSpuriousRate;
  f.stuck_pixels.resize(4, 2);
  f.stuck_pixels << 60, 80, 75, 95, 90, 90, 55, 105;
  return f;
}

ImageNoiseConfig no_noise() {
  ImageNoiseConfig n;
  n.read_noise_dn = 0.0;
  return n;
}

TEST(ImageFrontendEffects, ReadNoiseHasTheConfiguredDeviation) {
  Image image(256 * 256, 128);
  std::mt19937_64 rng(1);
  ImageNoiseConfig noise;
  noise.read_noise_dn = 2.0;
  apply_image_effects(image.data(), 256, 256, FaultScenario(), noise, rng);
  double sum = 0.0;
  double sum2 = 0.0;
  for (const auto p : image) {
    sum += p - 128.0;
    sum2 += (p - 128.0) * (p - 128.0);
  }
  const double n = static_cast<double>(image.size());
  const double mean = sum / n;
  // Rounding adds a uniform error of variance 1/12.
  EXPECT_NEAR(mean, 0.0, 0.03);
  EXPECT_NEAR(std::sqrt(sum2 / n - mean * mean), std::sqrt(4.0 + 1.0 / 12.0), 0.03);
}

TEST(ImageFrontendEffects, ReadNoiseIsClippedAtTheRails) {
  Image image(64 * 64, 0);
  std::fill(image.begin() + 32 * 64, image.end(), 255);
  std::mt19937_64 rng(2);
  ImageNoiseConfig noise;
  noise.read_noise_dn = 20.0;
  apply_image_effects(image.data(), 64, 64, FaultScenario(), noise, rng);
  int low = 0;
  int high = 0;
  for (int i = 0; i < 32 * 64; ++i) low += image[i] == 0;
  for (int i = 32 * 64; i < 64 * 64; ++i) high += image[i] == 255;
  // Half of the noise is pushed past the rail and clipped onto it.
  EXPECT_NEAR(low / (32.0 * 64.0), 0.5, 0.05);
  EXPECT_NEAR(high / (32.0 * 64.0), 0.5, 0.05);
}

bool in_stuck_block(const FaultScenario& fault, int u, int v) {
  for (Eigen::Index i = 0; i < fault.stuck_pixels.rows(); ++i) {
    if (std::abs(u - fault.stuck_pixels(i, 0)) <= 1 && std::abs(v - fault.stuck_pixels(i, 1)) <= 1)
      return true;
  }
  return false;
}

TEST(ImageFrontendEffects, LensDiscLosesTheSceneAndStuckBlocksStay) {
  FaultScenario fault = sensor_damage();
  fault.spurious_rate = 0.0;
  std::mt19937_64 rng(3);
  std::vector<int> levels;
  for (int frame = 0; frame < 6; ++frame) {
    Image image = dots_image(dot_centres());
    const Image scene = image;
    apply_image_effects(image.data(), kSize, kSize, fault, no_noise(), rng);
    int level = -1;
    for (int v = 0; v < kSize; ++v) {
      for (int u = 0; u < kSize; ++u) {
        const std::size_t k = static_cast<std::size_t>(v) * kSize + u;
        if (in_stuck_block(fault, u, v)) {
          EXPECT_EQ(image[k], 255);
        } else if (fault.in_lens(Eigen::Vector2d(u, v))) {
          if (level < 0) level = image[k];
          EXPECT_EQ(image[k], level) << u << ", " << v;  // one flat grey level: no texture
        } else {
          EXPECT_EQ(image[k], scene[k]);
        }
      }
    }
    EXPECT_GE(level, 0);
    EXPECT_LE(level, 191);  // the saturated blocks keep a contrast of 64 or more
    levels.push_back(level);
  }
  std::sort(levels.begin(), levels.end());
  EXPECT_GE(std::unique(levels.begin(), levels.end()) - levels.begin(), 4);
}

TEST(ImageFrontendEffects, LensDiscAddsPoissonSpeckles) {
  FaultScenario fault = sensor_damage();
  fault.stuck_pixels.resize(0, 2);
  fault.spurious_rate = 10.0;
  std::mt19937_64 rng(9);
  constexpr int kFrames = 200;
  double saturated = 0.0;
  for (int frame = 0; frame < kFrames; ++frame) {
    Image image(kSize * kSize, 100);
    apply_image_effects(image.data(), kSize, kSize, fault, no_noise(), rng);
    for (int v = 0; v < kSize; ++v) {
      for (int u = 0; u < kSize; ++u) {
        const bool white = image[static_cast<std::size_t>(v) * kSize + u] == 255;
        // Speckles are centred inside the disc; their blocks reach one pixel beyond it.
        if (white) {
          EXPECT_LE((Eigen::Vector2d(u, v) - fault.lens_centre_px).norm(), 42.0);
        }
        saturated += white;
      }
    }
  }
  // Nine pixels a speckle; overlaps of two speckles (about 0.2 a frame) lose a little.
  EXPECT_NEAR(saturated / (9.0 * kFrames), fault.spurious_rate, 0.6);
}

TEST(ImageFrontendEffects, StuckBlocksAreDetectedAtTheSamePlaceEveryFrame) {
  FaultScenario fault = sensor_damage();
  fault.spurious_rate = 0.0;
  std::mt19937_64 rng(4);
  Corners previous;
  for (int frame = 0; frame < 4; ++frame) {
    Image image = dots_image(dot_centres());
    apply_image_effects(image.data(), kSize, kSize, fault, ImageNoiseConfig(), rng);
    const Corners corners = detect(image, kSize, kSize);
    for (Eigen::Index i = 0; i < fault.stuck_pixels.rows(); ++i) {
      const Eigen::Vector2d stuck = fault.stuck_pixels.row(i).transpose();
      EXPECT_LT(nearest(corners, stuck), 0.05) << "frame " << frame << ", stuck pixel " << i;
      // The reliability test s2 asks for 0.05 px between frames; the flat disc gives 0.
      if (frame > 0) {
        Eigen::Index j = 0;
        (corners.rowwise() - stuck.transpose()).rowwise().squaredNorm().minCoeff(&j);
        EXPECT_LT(nearest(previous, corners.row(j).transpose()), 1e-6);
      }
    }
    previous = corners;
  }
}

TEST(ImageFrontendEffects, SensorDamageWithoutARegionOnlySaturatesStuckPixels) {
  FaultScenario fault = sensor_damage();
  fault.lens_radius_px = 0.0;
  std::mt19937_64 rng(10);
  Image image(kSize * kSize, 100);
  apply_image_effects(image.data(), kSize, kSize, fault, no_noise(), rng);
  int white = 0;
  for (const auto p : image) white += p == 255;
  EXPECT_EQ(white, 9 * fault.stuck_pixels.rows());
}

TEST(ImageFrontendEffects, HugeAndOffImageLensesAreClipped) {
  FaultScenario fault = sensor_damage();
  fault.lens_radius_px = 1e12;  // covers the whole image
  fault.stuck_pixels.resize(2, 2);
  fault.stuck_pixels << -1e300, 5.0, 1e12, 7.0;  // nowhere on the image
  std::mt19937_64 rng(12);
  Image image = dots_image(dot_centres());
  apply_image_effects(image.data(), kSize, kSize, fault, no_noise(), rng);
  // One flat level everywhere but for the speckles.
  int flat = 0;
  for (const auto p : image) flat += p == image[0] || p == 255;
  EXPECT_EQ(flat, kSize * kSize);
}

TEST(ImageFrontendEffects, VisuallyDeprivedClipsOutsideTheWindow) {
  Image image(256);
  for (int i = 0; i < 256; ++i) image[i] = static_cast<std::uint8_t>(i);
  FaultScenario fault;
  fault.kind = FaultKind::VisuallyDeprived;
  fault.severity = 1.0;
  fault.window.low = 0.3;   // 76.5
  fault.window.high = 0.7;  // 178.5
  std::mt19937_64 rng(5);
  Image clipped = image;
  apply_image_effects(clipped.data(), 16, 16, fault, no_noise(), rng);
  for (int i = 0; i < 256; ++i) {
    const int expected = i < 77 ? 0 : (i > 178 ? 255 : i);
    EXPECT_EQ(clipped[i], expected) << i;
  }
  // The same window on a healthy scenario does nothing: only δ3 narrows it.
  fault.kind = FaultKind::None;
  Image healthy = image;
  apply_image_effects(healthy.data(), 16, 16, fault, no_noise(), rng);
  EXPECT_EQ(healthy, image);
}

TEST(ImageFrontendEffects, VisuallyDeprivedRemovesTheTextureOutsideTheWindow) {
  FaultScenario fault;
  fault.kind = FaultKind::VisuallyDeprived;
  fault.window.low = 0.2;    // 51 DN
  fault.window.high = 0.75;  // 191 DN
  std::mt19937_64 rng(6);
  const auto centres = dot_centres();
  // Bright ground with shallow dots (207..232 DN) and dark ground (10..35 DN): both outside
  // the window by more than four noise deviations, so the clipped images are flat.
  for (const double ground : {232.0, 35.0}) {
    const Image image = dots_image(centres, ground, 25.0);
    EXPECT_GE(detect(image, kSize, kSize).rows(), static_cast<Eigen::Index>(centres.size()));
    Image clipped = image;
    apply_image_effects(clipped.data(), kSize, kSize, fault, ImageNoiseConfig(), rng);
    EXPECT_EQ(detect(clipped, kSize, kSize).rows(), 0) << ground;
  }
}

TEST(ImageFrontendEffects, SameSeedSameImageOtherSeedOtherImage) {
  const FaultScenario fault = sensor_damage();
  const Image base = dots_image(dot_centres());
  auto run = [&](std::uint64_t seed) {
    Image image = base;
    std::mt19937_64 rng(seed);
    apply_image_effects(image.data(), kSize, kSize, fault, ImageNoiseConfig(), rng);
    return image;
  };
  EXPECT_EQ(run(11), run(11));
  EXPECT_NE(run(11), run(12));
}

TEST(ImageFrontendEffects, ZeroNoiseAndNoFaultLeaveTheImageAlone) {
  const Image base = dots_image(dot_centres());
  Image image = base;
  std::mt19937_64 rng(7);
  const std::mt19937_64 before = rng;
  apply_image_effects(image.data(), kSize, kSize, FaultScenario(), no_noise(), rng);
  EXPECT_EQ(image, base);
  EXPECT_EQ(rng, before);  // nothing drawn
}

TEST(ImageFrontendEffects, RejectsBadArgumentsWithoutTouchingTheImage) {
  const Image base(kSize * kSize, 100);
  std::mt19937_64 rng(8);
  Image image = base;
  EXPECT_THROW(apply_image_effects(nullptr, kSize, kSize, FaultScenario(), no_noise(), rng),
               InvalidArgument);
  EXPECT_THROW(apply_image_effects(image.data(), 0, kSize, FaultScenario(), no_noise(), rng),
               InvalidArgument);
  ImageNoiseConfig negative;
  negative.read_noise_dn = -1.0;
  EXPECT_THROW(apply_image_effects(image.data(), kSize, kSize, FaultScenario(), negative, rng),
               InvalidArgument);
  FaultScenario fault = sensor_damage();
  fault.stuck_pixels(2, 1) = NAN;
  EXPECT_THROW(apply_image_effects(image.data(), kSize, kSize, fault, ImageNoiseConfig(), rng),
               InvalidArgument);
  fault = sensor_damage();
  fault.lens_radius_px = -3.0;
  EXPECT_THROW(apply_image_effects(image.data(), kSize, kSize, fault, ImageNoiseConfig(), rng),
               InvalidArgument);
  EXPECT_EQ(image, base);
}

}  // namespace
}  // namespace cffdi

namespace {

TEST(ImageFrontendValidate, MinimumDistanceIsBoundedBeforeOpenCvSeesIt) {
  std::vector<std::uint8_t> image(64 * 64);
  std::mt19937_64 rng(0);
  for (auto& p : image) p = static_cast<std::uint8_t>(rng() % 256);
  cffdi::ImageDetectionConfig config;
  config.min_distance_px = cffdi::kMaxCornerDistancePx;
  EXPECT_GT(cffdi::detect_corners(image.data(), 64, 64, config).rows(), 0);
  config.min_distance_px = 2.5e9;  // overflowed OpenCV's int grid and crashed
  EXPECT_THROW(cffdi::detect_corners(image.data(), 64, 64, config), cffdi::InvalidArgument);
  config = {};
  config.block_size = cffdi::kMaxBlockSize + 1;
  EXPECT_THROW(config.validate(), cffdi::InvalidArgument);
}

}  // namespace
