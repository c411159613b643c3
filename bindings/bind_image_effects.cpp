// The image sensor's noise and the faults' effects on the image (image_effects.h).
#include <cstring>
#include <random>
#include <sstream>

#include "arguments.h"
#include "cffdi/image_effects.h"

namespace py = pybind11;
using cffdi::FaultScenario;
using cffdi::ImageNoiseConfig;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::ImageArray;
using cffdi::bindings::checked_field;
using cffdi::bindings::checked_pickle;
using cffdi::bindings::image_arg;
using cffdi::bindings::validated;

void bind_image_effects(py::module_& m) {
  py::class_<ImageNoiseConfig> noise(m, "ImageNoiseConfig", "The image sensor's noise.");
  noise
      .def(py::init([](double read_noise_dn) { return validated(ImageNoiseConfig{read_noise_dn}); }),
           py::kw_only(), py::arg("read_noise_dn") = ImageNoiseConfig().read_noise_dn,
           R"doc(Parameters (keyword only)
----------
read_noise_dn : float
    Standard deviation of the Gaussian read noise, grey levels (>= 0; 0 adds none).
)doc")
      .def("validate", &ImageNoiseConfig::validate, "Raise CffdiError for a bad read noise.")
      .def("__repr__",
           [](const ImageNoiseConfig& n) {
             std::ostringstream s;
             s << "ImageNoiseConfig(read_noise_dn=" << n.read_noise_dn << ")";
             return s.str();
           })
      .def(checked_pickle("ImageNoiseConfig", &ImageNoiseConfig::read_noise_dn));
  checked_field(noise, "read_noise_dn", &ImageNoiseConfig::read_noise_dn,
                "Read-noise standard deviation, grey levels.");
  m.def(
      "apply_image_effects",
      [](const ArrayLike& image, const FaultScenario& fault, const ImageNoiseConfig& noise,
         std::mt19937_64& rng) {
        const ImageArray img = image_arg(image, "image");
        const int height = static_cast<int>(img.shape(0));
        const int width = static_cast<int>(img.shape(1));
        ImageArray out({img.shape(0), img.shape(1)});
        std::memcpy(out.mutable_data(), img.data(), static_cast<std::size_t>(img.size()));
        const cffdi::bindings::BusyGuard busy_rng(&rng, "Rng");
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
