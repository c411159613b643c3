// Shared fixtures of the C++ tests: small triangle meshes whose occlusion and shadows are known
// by hand, and a spherical body of landmarks with a camera pointing at it.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <random>

#include "cffdi/dynamics.h"
#include "cffdi/frontend.h"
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

}  // namespace cffdi::testing
