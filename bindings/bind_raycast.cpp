// Ray casting on the shape model and the mesh's per-landmark answers (raycast.h).
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "arguments.h"
#include "cffdi/raycast.h"

namespace py = pybind11;
using cffdi::InvalidArgument;
using cffdi::MeshRayCaster;
using cffdi::MeshVisibility;
using cffdi::bindings::ArrayLike;
using cffdi::bindings::dynamic_vector_arg;
using cffdi::bindings::index_triples_arg;
using cffdi::bindings::non_negative_arg;
using cffdi::bindings::rows_arg;
using cffdi::bindings::vector_arg;

namespace {

// A 1-D boolean (or 0/1 integer) array as std::vector<bool>; None gives an empty vector.
std::vector<bool> bool_vector_arg(const py::handle& obj, const char* name) {
  if (obj.is_none()) return {};
  const py::array raw = py::array::ensure(obj);
  if (!raw) {
    throw InvalidArgument(std::string("argument '") + name + "': expected a boolean array, got " +
                          std::string(py::str(py::type::of(obj).attr("__name__"))));
  }
  const char kind = raw.dtype().kind();
  if (kind != 'b' && kind != 'i' && kind != 'u') {
    throw InvalidArgument(std::string("argument '") + name +
                          "': expected a boolean dtype, got " + std::string(py::str(raw.dtype())));
  }
  if (raw.ndim() != 1) {
    throw InvalidArgument(std::string("argument '") + name + "': expected shape (N,), got " +
                          cffdi::bindings::shape_string(raw));
  }
  const auto a = py::array_t<bool, py::array::c_style | py::array::forcecast>::ensure(raw);
  const bool* data = a.data();
  return std::vector<bool>(data, data + a.shape(0));
}

py::array_t<bool> bool_array(const std::vector<bool>& v) {
  py::array_t<bool> out(static_cast<py::ssize_t>(v.size()));
  auto o = out.mutable_unchecked<1>();
  for (std::size_t i = 0; i < v.size(); ++i) o(static_cast<py::ssize_t>(i)) = v[i];
  return out;
}

// tfar may be +inf (an unbounded ray), never NaN or negative.
Eigen::VectorXd tfar_arg(const py::handle& obj, py::ssize_t rays) {
  Eigen::VectorXd tfar = dynamic_vector_arg(obj, "tfar", false);
  if (tfar.size() != rays) {
    throw cffdi::InvalidArgument("argument 'tfar': expected shape (" + std::to_string(rays) +
                                 ",), one per ray, got (" + std::to_string(tfar.size()) + ",)");
  }
  for (Eigen::Index i = 0; i < tfar.size(); ++i) {
    if (!(tfar[i] >= 0.0)) {
      throw cffdi::InvalidArgument("argument 'tfar': must be >= 0 (inf for no bound), got " +
                                   std::to_string(tfar[i]) + " at " + std::to_string(i));
    }
  }
  return tfar;
}

// The same number of rows in two (N, 3) arguments.
void same_rows(const MeshRayCaster::Points& a, const char* a_name,
               const MeshRayCaster::Points& b, const char* b_name) {
  if (a.rows() != b.rows()) {
    throw cffdi::InvalidArgument(std::string("argument '") + b_name + "': expected shape (" +
                                 std::to_string(a.rows()) + ", 3) like '" + a_name + "', got (" +
                                 std::to_string(b.rows()) + ", 3)");
  }
}

}  // namespace

void bind_raycast(py::module_& m) {
  py::class_<MeshVisibility>(m, "MeshVisibility", R"doc(The mesh's per-landmark answers (MeshRayCaster.landmark_visibility).

Empty arrays mean "use the fast approximation" (facing implies visible, no cast shadows).
)doc")
      .def(py::init([](const ArrayLike& occluded, const ArrayLike& shadowed) {
             MeshVisibility v;
             v.occluded = bool_vector_arg(occluded, "occluded");
             v.shadowed = bool_vector_arg(shadowed, "shadowed");
             return v;
           }),
           py::arg("occluded") = py::none(), py::arg("shadowed") = py::none(),
           R"doc(Parameters
----------
occluded : (N,) array_like of bool, optional
    Line of sight from the camera blocked, per landmark of the map.
shadowed : (N,) array_like of bool, optional
    In a cast shadow, per landmark.
)doc")
      .def_property_readonly(
          "occluded", [](const MeshVisibility& v) { return bool_array(v.occluded); },
          "Per landmark: line of sight blocked (empty: not given).")
      .def_property_readonly(
          "shadowed", [](const MeshVisibility& v) { return bool_array(v.shadowed); },
          "Per landmark: in a cast shadow (empty: not given).");

  py::class_<MeshRayCaster, std::shared_ptr<MeshRayCaster>>(m, "MeshRayCaster", R"doc(Ray casting on the shape model with Embree 3: occlusion and cast shadows of landmarks.

The mesh is the body's triangle model in the asteroid frame (metres). Rays are traced in single
precision; landmark rays start surface_offset_m off the surface along the normal so that a
landmark's own facet does not hide it. Queries release the GIL and may run from several
threads at once. See raycast.h.
)doc")
      .def(py::init([](const ArrayLike& vertices, const ArrayLike& faces,
                       std::optional<double> surface_offset_m) {
             const auto v = rows_arg<3>(vertices, "vertices");
             const auto f = index_triples_arg(faces, "faces");
             if (!surface_offset_m) {
               py::gil_scoped_release release;
               return std::make_shared<MeshRayCaster>(v, f);
             }
             const double offset = non_negative_arg(*surface_offset_m, "surface_offset_m");
             py::gil_scoped_release release;
             return std::make_shared<MeshRayCaster>(v, f, offset);
           }),
           py::arg("vertices"), py::arg("faces"), py::arg("surface_offset_m") = py::none(),
           R"doc(Builds the Embree scene (releases the GIL).

Parameters
----------
vertices : (N, 3) array_like
    Vertex positions, asteroid frame, m.
faces : (M, 3) array_like of int
    Vertex indices of each triangle, in [0, N).
surface_offset_m : float, optional
    How far landmark rays start off the surface along the normal (>= 0); by default 1e-4 of
    the bounding radius, the renderer's shadow offset.
)doc")
      .def_property_readonly("vertex_count", &MeshRayCaster::vertex_count, "Vertices N.")
      .def_property_readonly("face_count", &MeshRayCaster::face_count, "Triangles M.")
      .def_property_readonly("bounding_radius_m", &MeshRayCaster::bounding_radius_m,
                             "Largest vertex distance from the origin, m.")
      .def_property_readonly("surface_offset_m", &MeshRayCaster::surface_offset_m,
                             "Offset of landmark rays along the normal, m.")
      .def(
          "occluded",
          [](const MeshRayCaster& caster, const ArrayLike& origins, const ArrayLike& directions,
             const ArrayLike& tfar) {
            const auto o = rows_arg<3>(origins, "origins");
            const auto d = rows_arg<3>(directions, "directions");
            same_rows(o, "origins", d, "directions");
            const Eigen::VectorXd t = tfar_arg(tfar, o.rows());
            py::gil_scoped_release release;
            return caster.occluded(o, d, t);
          },
          py::arg("origins"), py::arg("directions"), py::arg("tfar"),
          R"doc(Whether a triangle lies on each ray segment origin + t direction, t in [0, tfar].

Releases the GIL.

Parameters
----------
origins : (N, 3) array_like
    Ray origins, asteroid frame, m.
directions : (N, 3) array_like
    Non-zero ray directions (need not be unit).
tfar : (N,) array_like
    Segment ends in units of the direction's length, >= 0; inf for an unbounded ray.

Returns
-------
(N,) ndarray of bool
    True where the segment is blocked.
)doc")
      .def(
          "landmark_visibility",
          [](const MeshRayCaster& caster, const ArrayLike& points, const ArrayLike& normals,
             const ArrayLike& camera_position, const ArrayLike& sun_direction) {
            const auto p = rows_arg<3>(points, "points");
            const auto n = rows_arg<3>(normals, "normals");
            same_rows(p, "points", n, "normals");
            const auto camera = vector_arg<3>(camera_position, "camera_position");
            const auto sun = vector_arg<3>(sun_direction, "sun_direction");
            py::gil_scoped_release release;
            return caster.landmark_visibility(p, n, camera, sun);
          },
          py::arg("points"), py::arg("normals"), py::arg("camera_position"),
          py::arg("sun_direction"),
          R"doc(The mesh's answers for landmarks: occluded from the camera, in a cast shadow.

What the truth passes to detect_geometric; releases the GIL.

Parameters
----------
points : (N, 3) array_like
    Landmark surface points, asteroid frame, m.
normals : (N, 3) array_like
    Their outward unit normals.
camera_position : (3,) array_like
    Asteroid frame, m.
sun_direction : (3,) array_like
    Towards the sun, asteroid frame (any non-zero length).

Returns
-------
MeshVisibility
    Per landmark: line of sight to the camera blocked, ray to the sun blocked.
)doc")
      .def("__repr__", [](const MeshRayCaster& c) {
        std::ostringstream s;
        s << "MeshRayCaster(vertices=" << c.vertex_count() << ", faces=" << c.face_count()
          << ", surface_offset_m=" << c.surface_offset_m() << ")";
        return s.str();
      });
}
