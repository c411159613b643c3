#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "cffdi/corners.h"
#include "cffdi/error.h"
#include "support.h"

namespace cffdi {
namespace {

using testing::Corners;
using testing::Image;
using testing::detect;
using testing::dot_centres;
using testing::dots_image;
using testing::kSize;
using testing::nearest;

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

TEST(Corners, FindsDotCentresToATenthOfAPixel) {
  const auto centres = dot_centres();
  const Corners corners = detect(dots_image(centres), kSize, kSize);
  EXPECT_EQ(corners.rows(), static_cast<Eigen::Index>(centres.size()));
  for (const auto& c : centres) EXPECT_LT(nearest(corners, c), 0.2) << c.transpose();
}

TEST(Corners, SubpixelRefinementBeatsThePixelGrid) {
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

TEST(Corners, FindsCheckerboardCrossings) {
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

TEST(Corners, ConstantImagesHaveNoCorners) {
  for (const int value : {0, 128, 255}) {
    const Image image(kSize * kSize, static_cast<std::uint8_t>(value));
    EXPECT_EQ(detect(image, kSize, kSize).rows(), 0) << value;
  }
  const Image one_pixel(1, 7);
  EXPECT_EQ(detect(one_pixel, 1, 1).rows(), 0);
}

TEST(Corners, MaxFeaturesBoundsTheCount) {
  ImageDetectionConfig config;
  config.max_features = 7;
  EXPECT_EQ(detect(dots_image(dot_centres()), kSize, kSize, config).rows(), 7);
}

TEST(Corners, RejectsBadArguments) {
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

TEST(Corners, MinimumDistanceIsBoundedBeforeOpenCvSeesIt) {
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
}  // namespace cffdi
