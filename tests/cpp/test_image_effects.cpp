#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "cffdi/corners.h"
#include "cffdi/error.h"
#include "cffdi/faults.h"
#include "cffdi/image_effects.h"
#include "support.h"

// What the effects do to the image is checked partly through the corner detector, which is what
// the pipeline sees of them.
namespace cffdi {
namespace {

using testing::Corners;
using testing::Image;
using testing::detect;
using testing::dot_centres;
using testing::dots_image;
using testing::kSize;
using testing::nearest;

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

TEST(ImageEffects, ReadNoiseHasTheConfiguredDeviation) {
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

TEST(ImageEffects, ReadNoiseIsClippedAtTheRails) {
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

TEST(ImageEffects, LensDiscLosesTheSceneAndStuckBlocksStay) {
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

TEST(ImageEffects, LensDiscAddsPoissonSpeckles) {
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

TEST(ImageEffects, StuckBlocksAreDetectedAtTheSamePlaceEveryFrame) {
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

TEST(ImageEffects, SensorDamageWithoutARegionOnlySaturatesStuckPixels) {
  FaultScenario fault = sensor_damage();
  fault.lens_radius_px = 0.0;
  std::mt19937_64 rng(10);
  Image image(kSize * kSize, 100);
  apply_image_effects(image.data(), kSize, kSize, fault, no_noise(), rng);
  int white = 0;
  for (const auto p : image) white += p == 255;
  EXPECT_EQ(white, 9 * fault.stuck_pixels.rows());
}

TEST(ImageEffects, HugeAndOffImageLensesAreClipped) {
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

TEST(ImageEffects, VisuallyDeprivedClipsOutsideTheWindow) {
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

TEST(ImageEffects, VisuallyDeprivedRemovesTheTextureOutsideTheWindow) {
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

TEST(ImageEffects, SameSeedSameImageOtherSeedOtherImage) {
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

TEST(ImageEffects, ZeroNoiseAndNoFaultLeaveTheImageAlone) {
  const Image base = dots_image(dot_centres());
  Image image = base;
  std::mt19937_64 rng(7);
  const std::mt19937_64 before = rng;
  apply_image_effects(image.data(), kSize, kSize, FaultScenario(), no_noise(), rng);
  EXPECT_EQ(image, base);
  EXPECT_EQ(rng, before);  // nothing drawn
}

TEST(ImageEffects, RejectsBadArgumentsWithoutTouchingTheImage) {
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
