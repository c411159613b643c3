#include "cffdi/raycast.h"

#include <embree3/rtcore.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <string>
#include <utility>

#include "cffdi/error.h"

namespace cffdi {

namespace {

// What the device's error function was told; Embree calls it on the thread whose API call
// failed, and the caster reads it after each building call.
struct ErrorLog {
  std::mutex mutex;
  std::string message;
};

void record_error(void* user, RTCError /*code*/, const char* text) {
  auto& log = *static_cast<ErrorLog*>(user);
  const std::lock_guard<std::mutex> lock(log.mutex);
  // The first message explains the failure; later ones are its consequences.
  if (log.message.empty()) log.message = text != nullptr ? text : "";
}

const char* error_name(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE: return "no error";
    case RTC_ERROR_UNKNOWN: return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
  }
  return "unrecognised error";
}

// One ray, formed in double and traced in float. A hit sets tfar to -infinity.
inline bool blocked(RTCScene scene, RTCIntersectContext& context, const Eigen::Vector3d& origin,
                    const Eigen::Vector3d& direction, float tfar) {
  RTCRay ray;
  ray.org_x = static_cast<float>(origin.x());
  ray.org_y = static_cast<float>(origin.y());
  ray.org_z = static_cast<float>(origin.z());
  ray.tnear = 0.0f;
  ray.dir_x = static_cast<float>(direction.x());
  ray.dir_y = static_cast<float>(direction.y());
  ray.dir_z = static_cast<float>(direction.z());
  ray.time = 0.0f;
  ray.tfar = tfar;
  ray.mask = std::numeric_limits<unsigned>::max();
  ray.id = 0;
  ray.flags = 0;
  rtcOccluded1(scene, &context, &ray);
  return ray.tfar < 0.0f;
}

void check_landmarks(const MeshRayCaster::Points& points, const MeshRayCaster::Points& normals) {
  CFFDI_CHECK(normals.rows() == points.rows(),
              "points and normals must have the same number of rows, got "
                  << points.rows() << " and " << normals.rows());
  CFFDI_CHECK(points.allFinite(), "points contain NaN or infinity");
  CFFDI_CHECK(normals.allFinite(), "normals contain NaN or infinity");
  for (Eigen::Index i = 0; i < normals.rows(); ++i) {
    const double norm = normals.row(i).norm();
    CFFDI_CHECK(std::abs(norm - 1.0) <= 1e-6,
                "normal " << i << " must be a unit vector (within 1e-6), its norm is " << norm);
  }
}

}  // namespace

struct MeshRayCaster::Scene {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ErrorLog errors;

  Scene() = default;
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;
  ~Scene() {
    if (scene != nullptr) rtcReleaseScene(scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }

  // Throws cffdi::Error when the last call on the device failed.
  void check(const char* step) {
    const RTCError code = rtcGetDeviceError(device);
    if (code == RTC_ERROR_NONE) return;
    std::string message;
    {
      const std::lock_guard<std::mutex> lock(errors.mutex);
      message.swap(errors.message);
    }
    throw Error(std::string("Embree failed ") + step + ": " + error_name(code) +
                (message.empty() ? std::string() : " (" + message + ")"));
  }
};

MeshRayCaster::MeshRayCaster(const Vertices& vertices, const Faces& faces)
    : MeshRayCaster(vertices, faces,
                    1e-4 * (vertices.rows() > 0 && vertices.allFinite()
                                ? vertices.rowwise().norm().maxCoeff()
                                : 0.0)) {}

MeshRayCaster::MeshRayCaster(const Vertices& vertices, const Faces& faces,
                             double surface_offset_m)
    : vertex_count_(vertices.rows()), face_count_(faces.rows()), surface_offset_m_(surface_offset_m) {
  CFFDI_CHECK(vertices.rows() >= 3, "the mesh needs at least 3 vertices, got " << vertices.rows());
  CFFDI_CHECK(faces.rows() >= 1, "the mesh has no faces");
  CFFDI_CHECK(vertices.allFinite(), "vertices contain NaN or infinity");
  // Embree indexes vertices with 32 bits.
  CFFDI_CHECK(vertices.rows() <= std::numeric_limits<std::int32_t>::max(),
              "the mesh has too many vertices for Embree: " << vertices.rows());
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      CFFDI_CHECK(faces(f, k) >= 0 && faces(f, k) < vertices.rows(),
                  "face " << f << " has vertex index " << faces(f, k) << ", outside [0, "
                          << vertices.rows() << ")");
    }
  }
  CFFDI_CHECK(std::isfinite(surface_offset_m) && surface_offset_m >= 0.0,
              "surface_offset_m must be finite and >= 0, got " << surface_offset_m);
  bounding_radius_m_ = vertices.rowwise().norm().maxCoeff();

  scene_ = std::make_unique<Scene>();
  scene_->device = rtcNewDevice(nullptr);
  if (scene_->device == nullptr) {
    throw Error(std::string("Embree could not create a device: ") +
                error_name(rtcGetDeviceError(nullptr)));
  }
  rtcSetDeviceErrorFunction(scene_->device, record_error, &scene_->errors);

  scene_->scene = rtcNewScene(scene_->device);
  scene_->check("creating the scene");
  // Robust traversal: a ray through an edge or vertex shared by two facets is never let
  // through the crack between them.
  rtcSetSceneFlags(scene_->scene, RTC_SCENE_FLAG_ROBUST);

  RTCGeometry geometry = rtcNewGeometry(scene_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  scene_->check("creating the triangle mesh");
  auto* vertex = static_cast<float*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
      static_cast<std::size_t>(vertices.rows())));
  auto* index = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(std::uint32_t),
      static_cast<std::size_t>(faces.rows())));
  if (vertex == nullptr || index == nullptr) {
    rtcReleaseGeometry(geometry);
    scene_->check("allocating the mesh buffers");
    throw Error("Embree could not allocate the mesh buffers");
  }
  for (Eigen::Index v = 0; v < vertices.rows(); ++v) {
    for (int k = 0; k < 3; ++k) vertex[3 * v + k] = static_cast<float>(vertices(v, k));
  }
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) index[3 * f + k] = static_cast<std::uint32_t>(faces(f, k));
  }
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(scene_->scene, geometry);
  // The scene holds its own reference.
  rtcReleaseGeometry(geometry);
  scene_->check("building the triangle mesh");
  rtcCommitScene(scene_->scene);
  scene_->check("building the scene");
}

MeshRayCaster::~MeshRayCaster() = default;
MeshRayCaster::MeshRayCaster(MeshRayCaster&& other) noexcept = default;
MeshRayCaster& MeshRayCaster::operator=(MeshRayCaster&& other) noexcept = default;

MeshRayCaster::Flags MeshRayCaster::occluded(const Points& origins, const Points& directions,
                                             const Eigen::VectorXd& tfar) const {
  CFFDI_CHECK(scene_ != nullptr, "the ray caster was moved from");
  CFFDI_CHECK(directions.rows() == origins.rows() && tfar.size() == origins.rows(),
              "origins, directions and tfar must have the same number of rows, got "
                  << origins.rows() << ", " << directions.rows() << " and " << tfar.size());
  CFFDI_CHECK(origins.allFinite(), "origins contain NaN or infinity");
  CFFDI_CHECK(directions.allFinite(), "directions contain NaN or infinity");
  for (Eigen::Index i = 0; i < origins.rows(); ++i) {
    CFFDI_CHECK(directions.row(i).squaredNorm() > 0.0, "direction " << i << " is zero");
    CFFDI_CHECK(tfar[i] >= 0.0, "tfar " << i << " must be >= 0 (+inf for no bound), got "
                                        << tfar[i]);
  }
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  Flags out(origins.rows());
  for (Eigen::Index i = 0; i < origins.rows(); ++i) {
    out[i] = blocked(scene_->scene, context, origins.row(i).transpose(),
                     directions.row(i).transpose(), static_cast<float>(tfar[i]));
  }
  return out;
}

void MeshRayCaster::occluded_from(const Points& points, const Points& normals,
                                  const Eigen::Vector3d& camera_position,
                                  std::vector<bool>& out) const {
  CFFDI_CHECK(scene_ != nullptr, "the ray caster was moved from");
  check_landmarks(points, normals);
  CFFDI_CHECK(camera_position.allFinite(), "camera_position contains NaN or infinity");
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  out.resize(static_cast<std::size_t>(points.rows()));
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d lifted =
        points.row(i).transpose() + surface_offset_m_ * normals.row(i).transpose();
    const Eigen::Vector3d to_camera = camera_position - lifted;
    const double distance = to_camera.norm();
    // A camera on the lifted point itself sees it.
    out[static_cast<std::size_t>(i)] =
        distance > 0.0 && blocked(scene_->scene, context, lifted, to_camera / distance,
                                  static_cast<float>(distance));
  }
}

void MeshRayCaster::shadowed(const Points& points, const Points& normals,
                             const Eigen::Vector3d& sun_direction, std::vector<bool>& out) const {
  CFFDI_CHECK(scene_ != nullptr, "the ray caster was moved from");
  check_landmarks(points, normals);
  CFFDI_CHECK(sun_direction.allFinite() && sun_direction.norm() > 0.0,
              "sun_direction must be finite and non-zero");
  const Eigen::Vector3d sun = sun_direction / sun_direction.norm();
  constexpr float kUnbounded = std::numeric_limits<float>::infinity();
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  out.resize(static_cast<std::size_t>(points.rows()));
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d lifted =
        points.row(i).transpose() + surface_offset_m_ * normals.row(i).transpose();
    out[static_cast<std::size_t>(i)] = blocked(scene_->scene, context, lifted, sun, kUnbounded);
  }
}

MeshVisibility MeshRayCaster::landmark_visibility(const Points& points, const Points& normals,
                                                  const Eigen::Vector3d& camera_position,
                                                  const Eigen::Vector3d& sun_direction) const {
  MeshVisibility out;
  occluded_from(points, normals, camera_position, out.occluded);
  shadowed(points, normals, sun_direction, out.shadowed);
  return out;
}

}  // namespace cffdi
