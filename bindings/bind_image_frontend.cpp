#include <cstring>
#include <random>
#include <sstream>
#include <string>

#include "arguments.h"
#include "cffdi/faults.h"
#include "cffdi/image_frontend.h"

namespace py = pybind11;
using cffdi::bindings::ImageArray;
using cffdi::bindings::image_arg;
using cffdi::FaultScenario;
using cffdi::ImageDetectionConfig;
using cffdi::ImageNoiseConfig;
using cffdi::InvalidArgument;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::shape_string;

namespace {

std::string detection_repr(const ImageDetectionConfig& c) {
  std::ostringstream s;
  s << "ImageDetectionConfig(max_features=" << c.max_features
    << ", quality_level=" << c.quality_level << ", min_distance_px=" << c.min_distance_px
    << ", block_size=" << c.block_size << ", subpixel=" << (c.subpixel ? "True" : "False") << ")";
  return s.str();
}

}  // namespace

void bind_image_frontend(py::module_& m) {
  const ImageDetectionConfig detection_defaults;
  py::class_<ImageDetectionConfig>(m, "ImageDetectionConfig",
                                   "Settings of the Shi-Tomasi corner detector of image mode.")
      .def(py::init([](int max_features, double quality_level, double min_distance_px,
                       int block_size, bool subpixel) {
             ImageDetectionConfig c;
             c.max_features = max_features;
             c.quality_level = quality_level;
             c.min_distance_px = min_distance_px;
             c.block_size = block_size;
             c.subpixel = subpixel;
             return c;
           }),
           py::kw_only(), py::arg("max_features") = detection_defaults.max_features,
           py::arg("quality_level") = detection_defaults.quality_level,
           py::arg("min_distance_px") = detection_defaults.min_distance_px,
           py::arg("block_size") = detection_defaults.block_size,
           py::arg("subpixel") = detection_defaults.subpixel,
           R"doc(Parameters (keyword only; checked by detect_corners)
----------
max_features : int
    Most corners returned, the strongest first (> 0).
quality_level : float
    Corners weaker than this fraction of the strongest one are dropped, in (0, 1].
min_distance_px : float
    Smallest distance between two corners, pixels (> 0).
block_size : int
    Side of the window of the structure tensor, pixels (> 0).
subpixel : bool
    Refine the corners with Förstner's operator (the better of a corner and a round-blob
    fit; cv::cornerSubPix, a corner fit only, misplaces the landmarks' round marks).
)doc")
      .def_readwrite("max_features", &ImageDetectionConfig::max_features,
                     "Most corners returned.")
      .def_readwrite("quality_level", &ImageDetectionConfig::quality_level,
                     "Relative corner strength threshold, (0, 1].")
      .def_readwrite("min_distance_px", &ImageDetectionConfig::min_distance_px,
                     "Smallest distance between corners, pixels.")
      .def_readwrite("block_size", &ImageDetectionConfig::block_size,
                     "Structure-tensor window side, pixels.")
      .def_readwrite("subpixel", &ImageDetectionConfig::subpixel,
                     "Subpixel refinement (Förstner's operator) on/off.")
      .def("__repr__", &detection_repr)
      .def(py::pickle(
          [](const ImageDetectionConfig& c) {
            return py::make_tuple(c.max_features, c.quality_level, c.min_distance_px,
                                  c.block_size, c.subpixel);
          },
          [](const py::tuple& t) {
            ImageDetectionConfig c;
            c.max_features = t[0].cast<int>();
            c.quality_level = t[1].cast<double>();
            c.min_distance_px = t[2].cast<double>();
            c.block_size = t[3].cast<int>();
            c.subpixel = t[4].cast<bool>();
            return c;
          }));

  py::class_<ImageNoiseConfig>(m, "ImageNoiseConfig", "The image sensor's noise.")
      .def(py::init([](double read_noise_dn) {
             ImageNoiseConfig n;
             n.read_noise_dn = read_noise_dn;
             return n;
           }),
           py::kw_only(), py::arg("read_noise_dn") = ImageNoiseConfig().read_noise_dn,
           R"doc(Parameters (keyword only; checked by apply_image_effects)
----------
read_noise_dn : float
    Standard deviation of the Gaussian read noise, grey levels (>= 0; 0 adds none).
)doc")
      .def_readwrite("read_noise_dn", &ImageNoiseConfig::read_noise_dn,
                     "Read-noise standard deviation, grey levels.")
      .def("__repr__",
           [](const ImageNoiseConfig& n) {
             std::ostringstream s;
             s << "ImageNoiseConfig(read_noise_dn=" << n.read_noise_dn << ")";
             return s.str();
           })
      .def(py::pickle([](const ImageNoiseConfig& n) { return py::make_tuple(n.read_noise_dn); },
                      [](const py::tuple& t) {
                        ImageNoiseConfig n;
                        n.read_noise_dn = t[0].cast<double>();
                        return n;
                      }));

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

  m.def(
      "apply_image_effects",
      [](const ArrayLike& image, const FaultScenario& fault, const ImageNoiseConfig& noise,
         std::mt19937_64& rng) {
        const ImageArray img = image_arg(image, "image");
        const int height = static_cast<int>(img.shape(0));
        const int width = static_cast<int>(img.shape(1));
        ImageArray out({img.shape(0), img.shape(1)});
        std::memcpy(out.mutable_data(), img.data(), static_cast<std::size_t>(img.size()));
        {
          py::gil_scoped_release release;
          cffdi::apply_image_effects(out.mutable_data(), height, width, fault, noise, rng);
        }
        return out;
      },
      py::arg("image"), py::arg("fault"), py::arg("noise"), py::arg("rng"),
      R"doc(The sensor's noise and the fault's image-domain effects, on a copy of the image.

In this order: read noise N(0, read_noise_dn^2) on every pixel (rounded, clipped to 0..255);
for visually_deprived, brightness below window.low * 255 becomes 0 and above
window.high * 255 becomes 255; for sensor_damage, the lens disc takes one uniform random grey
level in [0, 191] (its scene is lost), Poisson(spurious_rate) saturated 3 x 3 speckles at
uniform random places inside it, and saturated 3 x 3 blocks at fault.stuck_pixels (the same
every call, so the detector finds them at the same place every frame).

Parameters
----------
image : (H, W) ndarray of uint8
    Not modified.
fault : FaultScenario
noise : ImageNoiseConfig
rng : Rng
    Advanced by the draws (none when read_noise_dn = 0 and there is no lens disc).

Returns
-------
(H, W) ndarray of uint8
    A new image.
)doc");
}
