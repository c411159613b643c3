// The image sensor's simulated noise and the faults of faults.h applied to the rendered image
// itself, before the corner detector (corners.h) sees it; the motion blur of δ1 is made by the
// renderer, which averages sub-frame renders over the exposure.
//
// Sensor noise: each pixel gets N(0, read_noise_dn^2) before quantisation, so that corners of a
// static scene jitter between frames as they would on a real detector.
// δ3: brightness outside [low, high] (the scenario's window, in pixel value / 255) is clipped
// to black below and to white above, after the read noise, which leaves the region flat.
// δ2 (applied last, over everything): the lens disc takes one uniform random grey level in
// [0, 191] per frame, so the scene inside is lost; Poisson(spurious_rate) saturated 3 x 3
// speckles appear at uniform random places inside it each frame, and the stuck pixels are
// saturated 3 x 3 blocks at fixed places, which the detector finds at the same subpixel
// position every frame. (Independent random values per pixel, tried first, make the detector
// fire all over the disc, about one corner per 40 px^2 instead of λ <= 25 a frame, and hide
// the stuck blocks, which then move by 1-3 px between frames.)
#pragma once

#include <cstdint>
#include <random>

#include "cffdi/faults.h"

namespace cffdi {

struct ImageNoiseConfig {
  double read_noise_dn = 2.0;

  // Throws InvalidArgument for a negative or non-finite read noise.
  void validate() const;
};

// Applies sensor noise and the fault's image-domain effects in place.
void apply_image_effects(std::uint8_t* image, int height, int width, const FaultScenario& fault,
                         const ImageNoiseConfig& noise, std::mt19937_64& rng);

}  // namespace cffdi
