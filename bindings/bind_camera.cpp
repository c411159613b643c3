#include <sstream>

#include "arguments.h"
#include "cffdi/camera.h"

namespace py = pybind11;
using cffdi::bindings::ArrayLike;
using cffdi::PinholeCamera;
using cffdi::bindings::finite_arg;
using cffdi::bindings::rows_arg;
using cffdi::bindings::vector_arg;

void bind_camera(py::module_& m) {
  py::class_<PinholeCamera>(m, "PinholeCamera", R"doc(Pinhole camera without distortion.

Camera frame: +z optical axis, +x right, +y down (the body frame). A camera-frame point
(x, y, z) projects to u = fx x / z + cx, v = fy y / z + cy; pixel centres are at integer
(u, v), so pixel (row v, column u) is the ray through (u, v).
)doc")
      .def(py::init([](double fx, double fy, double cx, double cy, int width, int height,
                       double exposure_s) {
             return PinholeCamera(fx, fy, cx, cy, width, height, exposure_s);
           }),
           py::arg("fx"), py::arg("fy"), py::arg("cx"), py::arg("cy"), py::arg("width"),
           py::arg("height"), py::arg("exposure_s"),
           R"doc(Parameters
----------
fx, fy : float
    Focal lengths in pixels (> 0).
cx, cy : float
    Principal point in pixels.
width, height : int
    Image size in pixels.
exposure_s : float
    Exposure time in seconds (> 0), used by the blur matrix.
)doc")
      .def_static(
          "from_fov",
          [](int width, int height, double fov_x_rad, double exposure_s) {
            return PinholeCamera::from_fov(width, height, finite_arg(fov_x_rad, "fov_x_rad"),
                                           exposure_s);
          },
          py::arg("width"), py::arg("height"), py::arg("fov_x_rad"), py::arg("exposure_s"),
          "Square pixels, principal point at the image centre, horizontal field of view fov_x_rad.")
      .def_property_readonly("fx", &PinholeCamera::fx, "Focal length along u, pixels.")
      .def_property_readonly("fy", &PinholeCamera::fy, "Focal length along v, pixels.")
      .def_property_readonly("cx", &PinholeCamera::cx, "Principal point u, pixels.")
      .def_property_readonly("cy", &PinholeCamera::cy, "Principal point v, pixels.")
      .def_property_readonly("width", &PinholeCamera::width, "Image width, pixels.")
      .def_property_readonly("height", &PinholeCamera::height, "Image height, pixels.")
      .def_property_readonly("exposure_s", &PinholeCamera::exposure_s, "Exposure time, s.")
      .def("intrinsic_matrix", &PinholeCamera::intrinsic_matrix,
           "The 3 x 3 intrinsic matrix K, as OpenCV takes it.")
      .def(
          "project",
          [](const PinholeCamera& c, const ArrayLike& points) {
            return c.project_points(rows_arg<3>(points, "points_camera"));
          },
          py::arg("points_camera"),
          R"doc(Project camera-frame points to pixels.

Parameters
----------
points_camera : (N, 3) array_like

Returns
-------
(N, 2) ndarray
    Pixels (u, v); rows of points with z <= 0 are NaN.
)doc")
      .def(
          "projection_jacobian",
          [](const PinholeCamera& c, const ArrayLike& point) {
            const Eigen::Vector3d p = vector_arg<3>(point, "point_camera");
            if (p.z() <= 0.0) throw cffdi::InvalidArgument("argument 'point_camera': z must be > 0");
            return c.projection_jacobian(p);
          },
          py::arg("point_camera"), "d(u, v)/d(x, y, z), a (2, 3) ndarray, at a point with z > 0.")
      .def(
          "blur_matrix",
          [](const PinholeCamera& c, const ArrayLike& point) {
            const Eigen::Vector3d p = vector_arg<3>(point, "point_camera");
            if (p.z() <= 0.0) throw cffdi::InvalidArgument("argument 'point_camera': z must be > 0");
            return c.blur_matrix(p);
          },
          py::arg("point_camera"),
          "H_blur of the paper's sharpness test: exposure_s times the projection Jacobian, (2, 3).")
      .def(
          "rays",
          [](const PinholeCamera& c, const ArrayLike& pixels) {
            const auto px = rows_arg<2>(pixels, "pixels");
            Eigen::Matrix<double, Eigen::Dynamic, 3> out(px.rows(), 3);
            for (Eigen::Index i = 0; i < px.rows(); ++i) {
              out.row(i) = c.ray(px.row(i).transpose()).transpose();
            }
            return out;
          },
          py::arg("pixels"),
          "Unit camera-frame ray directions (N, 3) through pixels (N, 2) given as (u, v).")
      .def(
          "in_image",
          [](const PinholeCamera& c, const ArrayLike& pixels) {
            const auto px = rows_arg<2>(pixels, "pixels", false);
            Eigen::Array<bool, Eigen::Dynamic, 1> out(px.rows());
            for (Eigen::Index i = 0; i < px.rows(); ++i) out[i] = c.in_image(px.row(i).transpose());
            return out;
          },
          py::arg("pixels"), "Boolean (N,): pixel lies on the image (NaN pixels do not).")
      .def(
          "in_fov",
          [](const PinholeCamera& c, const ArrayLike& points) {
            const auto p = rows_arg<3>(points, "points_camera");
            Eigen::Array<bool, Eigen::Dynamic, 1> out(p.rows());
            for (Eigen::Index i = 0; i < p.rows(); ++i) out[i] = c.in_fov(p.row(i).transpose());
            return out;
          },
          py::arg("points_camera"),
          "Boolean (N,): camera-frame point is in front of the camera and projects onto the image.")
      .def_static(
          "to_camera_frame",
          [](const ArrayLike& points, const ArrayLike& position, const ArrayLike& attitude) {
            return PinholeCamera::to_camera_frame(rows_arg<3>(points, "points_asteroid"),
                                                  vector_arg<3>(position, "position"),
                                                  vector_arg<4>(attitude, "attitude"));
          },
          py::arg("points_asteroid"), py::arg("position"), py::arg("attitude"),
          R"doc(Asteroid-frame points into the camera frame: p_C = T(q) (p_A - position).

Parameters
----------
points_asteroid : (N, 3) array_like
position : (3,) array_like
    Spacecraft position in the asteroid frame.
attitude : (4,) array_like
    Quaternion [w, x, y, z] mapping camera-frame vectors into the asteroid frame.

Returns
-------
(N, 3) ndarray
)doc")
      .def("__repr__",
           [](const PinholeCamera& c) {
             std::ostringstream s;
             s << "PinholeCamera(fx=" << c.fx() << ", fy=" << c.fy() << ", cx=" << c.cx()
               << ", cy=" << c.cy() << ", width=" << c.width() << ", height=" << c.height()
               << ", exposure_s=" << c.exposure_s() << ")";
             return s.str();
           })
      .def(cffdi::bindings::checked_state_pickle(
          "PinholeCamera", 7,
          [](const PinholeCamera& c) {
            return py::make_tuple(c.fx(), c.fy(), c.cx(), c.cy(), c.width(), c.height(),
                                  c.exposure_s());
          },
          [](const py::tuple& t) {
            return PinholeCamera(t[0].cast<double>(), t[1].cast<double>(), t[2].cast<double>(),
                                 t[3].cast<double>(), t[4].cast<int>(), t[5].cast<int>(),
                                 t[6].cast<double>());
          }));
}
