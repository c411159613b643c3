// The flight corner detector of the image mode: OpenCV feature detection on the camera's 8-bit
// image, whose corners the pipeline associates with the map (association.h).
//
// Detector: Shi-Tomasi corners (cv::goodFeaturesToTrack), refined to subpixel accuracy by
// Förstner's operator, which fits both a corner model (edges through the point) and a round
// blob model (gradients through the point) to the 7 x 7 window and keeps the better fit. The
// landmark marks are blobs (a dark pit in a bright ring), on which cv::cornerSubPix, a corner
// model only, walks off by about 2 px. benchmarks/bench_detectors.py, 12 frames like the
// default scenario's (6 orbit phases x 2 attitudes, read noise 2 DN; 146 visible landmarks a
// frame, 45% of them lit), recall within 1.5 px of the visible / of the lit landmarks,
// spurious detections a frame, median localisation error, time a frame:
//   GFTT + Förstner (this)        0.32 / 0.71    328   0.20 px   2.8 ms
//   GFTT, no refinement           0.29 / 0.63    333   0.84 px   2.3 ms
//   GFTT + cv::cornerSubPix       0.14 / 0.30    355   0.96 px   2.2 ms
//   FAST t=10 + ORB descriptor    0.34 / 0.76   1015   0.45 px   1.8 ms
//   FAST t=20 + ORB descriptor    0.32 / 0.70    541   0.45 px   1.2 ms
//   ORB (FAST t=20)               0.26 / 0.57   1252   0.36 px   4.3 ms
// GFTT + Förstner comes within 0.05 of FAST t=10's recall with a third of its spurious
// detections and less than half its localisation error, and beats it with block 3 and a 3 px
// minimum distance (0.78 of the lit at 492 spurious); the misses are marks on dimly lit
// (n.s < 0.1) or grazing ground. FAST t=20 has FAST's error and 1.6x the spurious.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "cffdi/camera.h"

namespace cffdi {

// Upper bounds of ImageDetectionConfig. OpenCV rounds the minimum distance to an int cell size
// of its grid (min_distance_px >= 2^31 overflowed it and crashed); no two corners of an image
// the camera allows (kMaxImageSide) are further apart than its diagonal, so a larger distance
// means nothing more. The structure tensor's box filter costs block_size^2 per pixel.
inline constexpr double kMaxCornerDistancePx = 2.0 * kMaxImageSide;
inline constexpr int kMaxBlockSize = 63;

struct ImageDetectionConfig {
  int max_features = 1500;
  double quality_level = 0.01;
  double min_distance_px = 4.0;
  int block_size = 5;
  bool subpixel = true;

  // Throws InvalidArgument naming the field that is out of range: max_features > 0,
  // quality_level in (0, 1], min_distance_px in (0, kMaxCornerDistancePx], block_size in
  // [1, kMaxBlockSize].
  void validate() const;
};
// Detected corners (N x 2, (u, v)) of a grey 8-bit image given as a row-major buffer of
// height x width bytes. An all-black or all-white image gives no corners, never an error.
Eigen::Matrix<double, Eigen::Dynamic, 2> detect_corners(const std::uint8_t* image, int height,
                                                        int width,
                                                        const ImageDetectionConfig& config);

}  // namespace cffdi
