#include "cffdi/image_effects.h"

#include <algorithm>
#include <cmath>

#include "cffdi/error.h"

namespace cffdi {

namespace {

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
void ImageNoiseConfig::validate() const {
  CFFDI_CHECK(std::isfinite(read_noise_dn) && read_noise_dn >= 0.0,
              "read_noise_dn must be finite and >= 0, got " << read_noise_dn);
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
