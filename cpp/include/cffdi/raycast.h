// Ray casting on the shape model with Intel Embree 3: which landmarks the mesh hides from the
// camera (self-occlusion) and which lie in its cast shadow.
//
// The mesh is the body's triangle model in the asteroid frame A of geometry.h (metres, origin at
// the centre of mass), faces as vertex index triples. It is the same body for the truth, which
// decides what the camera can see, and for the counterfactual model, which predicts it: the
// shape model is part of what the flight system knows of its target, as the landmark map is.
//
// Rays. Embree traces in single precision: origins, directions and distances are rounded to
// float after they are formed in double. A ray is blocked when any triangle lies on its segment
// (tnear = 0, tfar); hits within about float round-off of either end may go either way, so a
// ray that must not see its own surface starts a little off it.
//
// Landmark visibility (MeshVisibility, below, which the detection of detection.h reads). For
// landmark i with surface point q_i and unit outward normal n_i, the rays start at the lifted
// point
//   o_i = q_i + surface_offset_m n_i,
// so that a landmark's own facet does not hide it, and
//   occluded_i: a triangle lies between o_i and the camera position p
//               (direction (p - o_i) / |p - o_i|, tfar = |p - o_i|);
//   shadowed_i: a triangle lies on the ray from o_i towards the sun (unit s, tfar = infinity).
// A landmark facing away from the camera or the sun is usually blocked by its own body; the
// detection rejects it for facing or brightness anyway. The default surface offset is 1e-4 of
// the bounding radius (the largest vertex distance from the origin): three orders above float
// rounding of points on the body, two below a pixel's footprint at typical range, the same
// offset the image renderer lifts its shadow rays by.
//
// Threads and errors. The scene is built once and committed in the constructor; every query is
// const and may run from any number of threads at once (Embree's queries on a committed scene
// are thread-safe, and the caster keeps no scratch state). Bad input throws InvalidArgument;
// an error that Embree reports while building (out of memory, an unsupported CPU) throws
// cffdi::Error with Embree's message, instead of being printed.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

namespace cffdi {

// Per-landmark answers of the mesh; empty vectors mean "use the fast approximation" of the
// detection (detection.h).
struct MeshVisibility {
  std::vector<bool> occluded;  // line of sight from the camera blocked
  std::vector<bool> shadowed;  // in a cast shadow
};

class MeshRayCaster {
 public:
  using Vertices = Eigen::Matrix<double, Eigen::Dynamic, 3>;
  using Faces = Eigen::Matrix<int, Eigen::Dynamic, 3>;
  using Points = Eigen::Matrix<double, Eigen::Dynamic, 3>;
  using Flags = Eigen::Array<bool, Eigen::Dynamic, 1>;

  // Throws InvalidArgument for no vertices or no faces, a vertex that is not finite, a face
  // index outside [0, vertices), or a surface offset that is negative or not finite.
  MeshRayCaster(const Vertices& vertices, const Faces& faces);
  MeshRayCaster(const Vertices& vertices, const Faces& faces, double surface_offset_m);
  ~MeshRayCaster();
  MeshRayCaster(MeshRayCaster&& other) noexcept;
  MeshRayCaster& operator=(MeshRayCaster&& other) noexcept;
  MeshRayCaster(const MeshRayCaster&) = delete;
  MeshRayCaster& operator=(const MeshRayCaster&) = delete;

  Eigen::Index vertex_count() const { return vertex_count_; }
  Eigen::Index face_count() const { return face_count_; }
  double bounding_radius_m() const { return bounding_radius_m_; }
  double surface_offset_m() const { return surface_offset_m_; }

  // Per ray: does a triangle lie on the segment origin + t direction, t in [0, tfar]? The
  // directions need not be unit (tfar is in units of their length) but must be non-zero;
  // tfar >= 0, +infinity for an unbounded ray. Throws InvalidArgument for mismatched sizes or
  // non-finite values.
  Flags occluded(const Points& origins, const Points& directions,
                 const Eigen::VectorXd& tfar) const;

  // The mesh's answers for landmarks (points, unit normals) seen from camera_position under
  // sun_direction (any non-zero length), see above. Throws InvalidArgument for mismatched
  // sizes, non-finite values, a normal that is not unit (within 1e-6) or a zero sun direction.
  MeshVisibility landmark_visibility(const Points& points, const Points& normals,
                                     const Eigen::Vector3d& camera_position,
                                     const Eigen::Vector3d& sun_direction) const;
  // The two halves, each filling `out` with one flag per landmark and reusing its storage, for
  // callers that see the same landmarks from several positions under one sun.
  void occluded_from(const Points& points, const Points& normals,
                     const Eigen::Vector3d& camera_position, std::vector<bool>& out) const;
  void shadowed(const Points& points, const Points& normals,
                const Eigen::Vector3d& sun_direction, std::vector<bool>& out) const;

 private:
  struct Scene;  // the Embree device and scene, and the device's error message

  std::unique_ptr<Scene> scene_;
  Eigen::Index vertex_count_ = 0;
  Eigen::Index face_count_ = 0;
  double bounding_radius_m_ = 0.0;
  double surface_offset_m_ = 0.0;
};

}  // namespace cffdi
