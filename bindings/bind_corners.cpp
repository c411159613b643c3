// The corner detector of the image mode (corners.h).
#include <sstream>
#include <string>

#include "arguments.h"
#include "cffdi/corners.h"

namespace py = pybind11;
using cffdi::ImageDetectionConfig;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::ImageArray;
using cffdi::bindings::checked_field;
using cffdi::bindings::checked_pickle;
using cffdi::bindings::image_arg;
using cffdi::bindings::validated;

namespace {

std::string detection_repr(const ImageDetectionConfig& c) {
  std::ostringstream s;
  s << "ImageDetectionConfig(max_features=" << c.max_features
    << ", quality_level=" << c.quality_level << ", min_distance_px=" << c.min_distance_px
    << ", block_size=" << c.block_size << ", subpixel=" << (c.subpixel ? "True" : "False") << ")";
  return s.str();
}

}  // namespace

void bind_corners(py::module_& m) {
  const ImageDetectionConfig detection_defaults;
  m.attr("MAX_CORNER_DISTANCE_PX") = cffdi::kMaxCornerDistancePx;
  m.attr("MAX_BLOCK_SIZE") = cffdi::kMaxBlockSize;
  py::class_<ImageDetectionConfig> detection(m, "ImageDetectionConfig",
                                   "Settings of the Shi-Tomasi corner detector of image mode.");
  detection
      .def(py::init([](int max_features, double quality_level, double min_distance_px,
                       int block_size, bool subpixel) {
             return validated(ImageDetectionConfig{max_features, quality_level, min_distance_px,
                                                   block_size, subpixel});
           }),
           py::kw_only(), py::arg("max_features") = detection_defaults.max_features,
           py::arg("quality_level") = detection_defaults.quality_level,
           py::arg("min_distance_px") = detection_defaults.min_distance_px,
           py::arg("block_size") = detection_defaults.block_size,
           py::arg("subpixel") = detection_defaults.subpixel,
           R"doc(Parameters (keyword only)
----------
max_features : int
    Most corners returned, the strongest first (> 0).
quality_level : float
    Corners weaker than this fraction of the strongest one are dropped, in (0, 1].
min_distance_px : float
    Smallest distance between two corners, pixels, in (0, MAX_CORNER_DISTANCE_PX].
block_size : int
    Side of the window of the structure tensor, pixels, in [1, MAX_BLOCK_SIZE].
subpixel : bool
    Refine the corners with Förstner's operator (the better of a corner and a round-blob
    fit; cv::cornerSubPix, a corner fit only, misplaces the landmarks' round marks).
)doc")
      .def("validate", &ImageDetectionConfig::validate,
           "Raise CffdiError naming the field that is out of range.")
      .def("__repr__", &detection_repr)
      .def(checked_pickle("ImageDetectionConfig", &ImageDetectionConfig::max_features,
                          &ImageDetectionConfig::quality_level,
                          &ImageDetectionConfig::min_distance_px, &ImageDetectionConfig::block_size,
                          &ImageDetectionConfig::subpixel));
  checked_field(detection, "max_features", &ImageDetectionConfig::max_features,
                "Most corners returned.");
  checked_field(detection, "quality_level", &ImageDetectionConfig::quality_level,
                "Relative corner strength threshold, (0, 1].");
  checked_field(detection, "min_distance_px", &ImageDetectionConfig::min_distance_px,
                "Smallest distance between corners, pixels.");
  checked_field(detection, "block_size", &ImageDetectionConfig::block_size,
                "Structure-tensor window side, pixels.");
  checked_field(detection, "subpixel", &ImageDetectionConfig::subpixel,
                "Subpixel refinement (Förstner's operator) on/off.");
  m.def(
      "detect_corners",
      [](const ArrayLike& image, const ImageDetectionConfig& config) {
        const ImageArray img = image_arg(image, "image");
        const int height = static_cast<int>(img.shape(0));
        const int width = static_cast<int>(img.shape(1));
        Eigen::Matrix<double, Eigen::Dynamic, 2> corners;
        {
          py::gil_scoped_release release;
          corners = cffdi::detect_corners(img.data(), height, width, config);
        }
        return corners;
      },
      py::arg("image"), py::arg_v("config", ImageDetectionConfig(), "ImageDetectionConfig()"),
      R"doc(Shi-Tomasi corners of a grey image, refined to subpixel accuracy.

Parameters
----------
image : (H, W) ndarray of uint8
    Row v, column u; copied only if not C-contiguous.
config : ImageDetectionConfig

Returns
-------
(N, 2) ndarray
    Corners (u, v) in pixels, pixel centres at integers; the strongest first. A constant
    image (all black, all white) gives N = 0.
)doc");
}
