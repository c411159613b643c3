// Shared fixtures of the C++ tests: small triangle meshes whose occlusion and shadows are known
// by hand, a spherical body of landmarks with a camera pointing at it, and the wall of landmarks
// that the detection and the association are tested on.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "cffdi/dynamics.h"
#include "cffdi/camera.h"
#include "cffdi/corners.h"
#include "cffdi/faults.h"
#include "cffdi/landmarks.h"
#include "cffdi/geometry.h"

namespace cffdi::testing {

struct Mesh {
  Eigen::Matrix<double, Eigen::Dynamic, 3> vertices;
  Eigen::Matrix<int, Eigen::Dynamic, 3> faces;
};

// Appends the axis-aligned box [lo, hi] (8 vertices, 12 triangles, outward winding).
inline void add_box(Mesh& mesh, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const auto v0 = static_cast<int>(mesh.vertices.rows());
  const auto f0 = mesh.faces.rows();
  mesh.vertices.conservativeResize(v0 + 8, 3);
  for (int i = 0; i < 8; ++i) {
    mesh.vertices.row(v0 + i) << ((i & 1) ? hi.x() : lo.x()), ((i & 2) ? hi.y() : lo.y()),
        ((i & 4) ? hi.z() : lo.z());
  }
  // Two triangles per side, vertex bits (x, y, z) as above.
  static const int kFaces[12][3] = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6},
                                    {0, 1, 5}, {0, 5, 4}, {2, 6, 7}, {2, 7, 3},
                                    {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  mesh.faces.conservativeResize(f0 + 12, 3);
  for (int f = 0; f < 12; ++f) {
    mesh.faces.row(f0 + f) << v0 + kFaces[f][0], v0 + kFaces[f][1], v0 + kFaces[f][2];
  }
}

// A UV sphere of radius r about the origin: `rings` latitude bands of `segments` quads, the
// poles as fans.
inline Mesh uv_sphere(double r, int rings, int segments) {
  Mesh mesh;
  const int n_vertices = 2 + (rings - 1) * segments;
  mesh.vertices.resize(n_vertices, 3);
  mesh.vertices.row(0) << 0.0, 0.0, r;
  mesh.vertices.row(n_vertices - 1) << 0.0, 0.0, -r;
  for (int i = 1; i < rings; ++i) {
    const double theta = M_PI * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double phi = 2.0 * M_PI * j / segments;
      mesh.vertices.row(1 + (i - 1) * segments + j) << r * std::sin(theta) * std::cos(phi),
          r * std::sin(theta) * std::sin(phi), r * std::cos(theta);
    }
  }
  const auto ring = [segments](int i, int j) { return 1 + (i - 1) * segments + (j % segments); };
  mesh.faces.resize(2 * segments * (rings - 1), 3);
  int f = 0;
  for (int j = 0; j < segments; ++j) {
    mesh.faces.row(f++) << 0, ring(1, j), ring(1, j + 1);
    mesh.faces.row(f++) << n_vertices - 1, ring(rings - 1, j + 1), ring(rings - 1, j);
  }
  for (int i = 1; i + 1 < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      mesh.faces.row(f++) << ring(i, j), ring(i + 1, j), ring(i + 1, j + 1);
      mesh.faces.row(f++) << ring(i, j), ring(i + 1, j + 1), ring(i, j + 1);
    }
  }
  return mesh;
}

// The centroids and outward unit normals of a mesh's faces (landmarks that lie on the surface).
inline void face_centres(const Mesh& mesh, Eigen::Matrix<double, Eigen::Dynamic, 3>& points,
                         Eigen::Matrix<double, Eigen::Dynamic, 3>& normals) {
  points.resize(mesh.faces.rows(), 3);
  normals.resize(mesh.faces.rows(), 3);
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)).transpose();
    const Eigen::Vector3d b = mesh.vertices.row(mesh.faces(f, 1)).transpose();
    const Eigen::Vector3d c = mesh.vertices.row(mesh.faces(f, 2)).transpose();
    points.row(f) = ((a + b + c) / 3.0).transpose();
    normals.row(f) = (b - a).cross(c - a).normalized().transpose();
  }
}

// n evenly spread (Fibonacci) landmarks on a sphere of radius r, with albedo U(0.2, 0.9) from
// a fixed seed.
inline LandmarkMap fibonacci_sphere_map(int n, double r) {
  Eigen::Matrix<double, Eigen::Dynamic, 3> p(n, 3), normals(n, 3);
  Eigen::VectorXd albedo(n);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> a(0.2, 0.9);
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n;
    const double rho = std::sqrt(1.0 - z * z);
    const Eigen::Vector3d u(rho * std::cos(golden * i), rho * std::sin(golden * i), z);
    normals.row(i) = u.transpose();
    p.row(i) = r * u.transpose();
    albedo[i] = a(rng);
  }
  return LandmarkMap(p, normals, albedo);
}

// At `range` on +x_A on a circular orbit along +y_A about a body of parameter gm, the camera
// looking at the centre.
inline State nadir_state_on_x(double range, double gm) {
  Eigen::Matrix3d rot;  // columns: the camera axes in A
  rot.col(2) = Eigen::Vector3d(-1, 0, 0);
  rot.col(0) = Eigen::Vector3d(0, 1, 0);
  rot.col(1) = rot.col(2).cross(rot.col(0));
  const double v = std::sqrt(gm / range);
  return make_state({range, 0, 0}, {0, v, 0}, rotation_to_quat(rot), {0, 0, 0});
}

// The default spacecraft about a body of parameter gm, with a fixed sun off every axis.
inline Dynamics small_body_dynamics(double gm) {
  Environment env;
  env.gm_m3_s2 = gm;
  env.sun_direction = Eigen::Vector3d(1.0, 0.5, 0.3).normalized();
  return Dynamics(SpacecraftParams{}, env);
}

// The camera at the origin with the identity attitude (camera frame = asteroid frame), looking
// along +z at a wall of landmarks at z = 1000 m whose normals face it; the sun is behind the
// camera, so n · s = 1 and b = gain albedo / 255.
inline PinholeCamera test_camera() {
  return PinholeCamera::from_fov(512, 512, 30.0 * M_PI / 180.0, 0.04);
}

inline State origin_state(const Eigen::Vector3d& velocity = Eigen::Vector3d::Zero(),
                          const Eigen::Vector3d& rate = Eigen::Vector3d::Zero()) {
  return make_state(Eigen::Vector3d::Zero(), velocity, quat_identity(), rate);
}

inline const Eigen::Vector3d kSun(0.0, 0.0, -1.0);

inline LandmarkMap single(const Eigen::Vector3d& point, const Eigen::Vector3d& normal,
                          double albedo) {
  Eigen::Matrix<double, Eigen::Dynamic, 3> p(1, 3), n(1, 3);
  p.row(0) = point.transpose();
  n.row(0) = normal.transpose();
  return LandmarkMap(p, n, Eigen::VectorXd::Constant(1, albedo));
}

// side x side landmarks spread over [-extent, extent]^2 at depth z, albedo 0.3 (b = 0.647).
inline LandmarkMap wall(int side, double extent, double z = 1000.0, double albedo = 0.3) {
  Eigen::Matrix<double, Eigen::Dynamic, 3> p(side * side, 3), n(side * side, 3);
  for (int i = 0; i < side; ++i) {
    for (int j = 0; j < side; ++j) {
      const int k = i * side + j;
      p.row(k) << -extent + 2.0 * extent * i / (side - 1),
          -extent + 2.0 * extent * j / (side - 1), z;
      n.row(k) << 0.0, 0.0, -1.0;
    }
  }
  return LandmarkMap(p, n, Eigen::VectorXd::Constant(side * side, albedo));
}

inline GeometricDetectionConfig noiseless() {
  GeometricDetectionConfig c;
  c.pixel_noise_px = 0.0;
  return c;
}

// The sensor damage of the wall tests: a lens disc left of and below the centre, three stuck
// pixels and `rate` spurious features a frame.
inline FaultScenario damage_scenario(const PinholeCamera& cam, double rate) {
  FaultScenario f;
  f.kind = FaultKind::SensorDamage;
  f.severity = 1.0;
  f.lens_centre_px = Eigen::Vector2d(cam.cx() - 60.0, cam.cy() + 40.0);
  f.lens_radius_px = 50.0;
  f.spurious_rate = rate;
  f.stuck_pixels.resize(3, 2);
  f.stuck_pixels << 200.0, 290.0, 170.0, 300.0, 210.0, 320.0;
  return f;
}

// The grey images of the corner detector and image effects tests, row-major bytes.
using Image = std::vector<std::uint8_t>;
using Corners = Eigen::Matrix<double, Eigen::Dynamic, 2>;

inline constexpr int kSize = 160;  // side of the test images, px

// The corners of a test image.
inline Corners detect(const Image& image, int height, int width,
                      const ImageDetectionConfig& config = ImageDetectionConfig()) {
  return detect_corners(image.data(), height, width, config);
}

// Distance from `point` to the nearest corner (infinity if there is none).
inline double nearest(const Corners& corners, const Eigen::Vector2d& point) {
  double best = INFINITY;
  for (Eigen::Index i = 0; i < corners.rows(); ++i) {
    best = std::min(best, (corners.row(i).transpose() - point).norm());
  }
  return best;
}

// Dark Gaussian dots (sigma 1.5 px, `depth` DN deep on `ground`) at sub-pixel centres, sampled
// at the pixel centres: a blob like a landmark's pit, whose centre the refinement must recover.
inline Image dots_image(const std::vector<Eigen::Vector2d>& centres, double ground = 200.0,
                        double depth = 150.0) {
  Image image(kSize * kSize);
  for (int v = 0; v < kSize; ++v) {
    for (int u = 0; u < kSize; ++u) {
      double value = ground;
      for (const auto& c : centres) {
        const double r2 = (Eigen::Vector2d(u, v) - c).squaredNorm();
        value -= depth * std::exp(-r2 / (2.0 * 1.5 * 1.5));
      }
      image[v * kSize + u] = static_cast<std::uint8_t>(std::lround(value));
    }
  }
  return image;
}

// 5 x 5 dot centres 30 px apart, each off the pixel grid by a fixed-seed random fraction.
inline std::vector<Eigen::Vector2d> dot_centres() {
  std::vector<Eigen::Vector2d> centres;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> frac(0.0, 1.0);
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      centres.emplace_back(20.0 + 30.0 * i + frac(rng), 20.0 + 30.0 * j + frac(rng));
    }
  }
  return centres;
}

}  // namespace cffdi::testing
