#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <thread>
#include <utility>
#include <vector>

#include "cffdi/error.h"
#include "cffdi/raycast.h"
#include "support.h"

namespace {

using cffdi::InvalidArgument;
using cffdi::MeshRayCaster;
using cffdi::MeshVisibility;
using cffdi::testing::Mesh;
using Points = MeshRayCaster::Points;

constexpr double kInf = std::numeric_limits<double>::infinity();

// The body [-1, 1]^3 and a blocker [-0.5, 0.5]^2 x [4, 5] above its top face.
Mesh body_and_blocker() {
  Mesh mesh;
  cffdi::testing::add_box(mesh, Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 1, 1));
  cffdi::testing::add_box(mesh, Eigen::Vector3d(-0.5, -0.5, 4), Eigen::Vector3d(0.5, 0.5, 5));
  return mesh;
}

MeshRayCaster make_caster(const Mesh& mesh) { return MeshRayCaster(mesh.vertices, mesh.faces); }

Points rows(std::initializer_list<Eigen::Vector3d> vectors) {
  Points out(static_cast<Eigen::Index>(vectors.size()), 3);
  Eigen::Index i = 0;
  for (const auto& v : vectors) out.row(i++) = v.transpose();
  return out;
}

// Landmarks: the centre of the top face, a top-face point beside the blocker's shadow, the
// centre of the +x face.
const Points kPoints = rows({{0, 0, 1}, {0.8, 0.8, 1}, {1, 0, 0}});
const Points kNormals = rows({{0, 0, 1}, {0, 0, 1}, {1, 0, 0}});

TEST(MeshRayCaster, KnowsTheMesh) {
  const Mesh mesh = body_and_blocker();
  const MeshRayCaster caster = make_caster(mesh);
  EXPECT_EQ(caster.vertex_count(), 16);
  EXPECT_EQ(caster.face_count(), 24);
  const double radius = std::sqrt(0.5 * 0.5 * 2 + 25.0);
  EXPECT_DOUBLE_EQ(caster.bounding_radius_m(), radius);
  EXPECT_DOUBLE_EQ(caster.surface_offset_m(), 1e-4 * radius);
  EXPECT_DOUBLE_EQ(MeshRayCaster(mesh.vertices, mesh.faces, 0.01).surface_offset_m(), 0.01);
}

TEST(MeshRayCaster, BlockerHidesTheTopFromAboveAndCastsItsShadow) {
  const MeshRayCaster caster = make_caster(body_and_blocker());
  // High above: the blocker is in the way of the top centre, the body of its +x face.
  MeshVisibility v = caster.landmark_visibility(kPoints, kNormals, {0, 0, 100}, {0, 0, 1});
  EXPECT_EQ(v.occluded, (std::vector<bool>{true, false, true}));
  EXPECT_EQ(v.shadowed, (std::vector<bool>{true, false, false}));
  // Off to +x and a little up, under a sun along +x: nothing in the way.
  v = caster.landmark_visibility(kPoints, kNormals, {10, 0, 3}, {1, 0, 0});
  EXPECT_EQ(v.occluded, (std::vector<bool>{false, false, false}));
  EXPECT_EQ(v.shadowed, (std::vector<bool>{false, false, false}));
  // From below the body hides all three, and a sun from below and -x lights none.
  v = caster.landmark_visibility(kPoints, kNormals, {0, 0, -10}, {-0.1, 0.0, -1.0});
  EXPECT_EQ(v.occluded, (std::vector<bool>{true, true, true}));
  EXPECT_EQ(v.shadowed, (std::vector<bool>{true, true, true}));
}

TEST(MeshRayCaster, HalvesFillAndReuseTheirOutput) {
  const MeshRayCaster caster = make_caster(body_and_blocker());
  std::vector<bool> out(17, true);
  caster.occluded_from(kPoints, kNormals, {0, 0, 100}, out);
  EXPECT_EQ(out, (std::vector<bool>{true, false, true}));
  caster.shadowed(kPoints, kNormals, {0, 0, 5}, out);  // any length of the sun direction
  EXPECT_EQ(out, (std::vector<bool>{true, false, false}));
  caster.occluded_from(Points(0, 3), Points(0, 3), {0, 0, 100}, out);
  EXPECT_TRUE(out.empty());
}

TEST(MeshRayCaster, RaySegmentsStopAtTfar) {
  const MeshRayCaster caster = make_caster(body_and_blocker());
  // From (0, 0, 2) upwards the blocker starts 2 m away; sideways nothing is hit.
  const Points origins = rows({{0, 0, 2}, {0, 0, 2}, {0, 0, 2}, {0, 0, 2}, {0, 0, 2}});
  const Points directions = rows({{0, 0, 1}, {0, 0, 1}, {0, 0, 2}, {1, 0, 0}, {0, 0, -1}});
  Eigen::VectorXd tfar(5);
  tfar << 1.9, 2.1, 1.05, kInf, kInf;
  const MeshRayCaster::Flags hit = caster.occluded(origins, directions, tfar);
  ASSERT_EQ(hit.size(), 5);
  EXPECT_FALSE(hit[0]);
  EXPECT_TRUE(hit[1]);
  EXPECT_TRUE(hit[2]);  // tfar in units of the direction's length: 2.1 m
  EXPECT_FALSE(hit[3]);
  EXPECT_TRUE(hit[4]);
  EXPECT_EQ(caster.occluded(Points(0, 3), Points(0, 3), Eigen::VectorXd(0)).size(), 0);
}

// On a convex body, seen from outside, a landmark is hidden exactly when its facet faces away
// from the camera: the fast approximation of detection.h is exact there. Landmarks within 2
// degrees of grazing are left out, where float rounding decides.
TEST(MeshRayCaster, ConvexBodyHidesExactlyTheFacetsThatFaceAway) {
  const Mesh sphere = cffdi::testing::uv_sphere(100.0, 24, 48);
  const MeshRayCaster caster = make_caster(sphere);
  Points points, normals;
  cffdi::testing::face_centres(sphere, points, normals);
  const Eigen::Vector3d camera(300.0, -200.0, 400.0);
  std::vector<bool> occluded;
  caster.occluded_from(points, normals, camera, occluded);
  int checked = 0;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d to_camera = camera - points.row(i).transpose();
    const double cos_view = normals.row(i).dot(to_camera) / to_camera.norm();
    if (std::abs(cos_view) < std::sin(2.0 * M_PI / 180.0)) continue;
    EXPECT_EQ(occluded[static_cast<std::size_t>(i)], cos_view < 0.0) << "face " << i;
    ++checked;
  }
  EXPECT_GT(checked, 2000);
}

TEST(MeshRayCaster, ConstQueriesAgreeAcrossThreads) {
  const Mesh sphere = cffdi::testing::uv_sphere(100.0, 24, 48);
  Mesh mesh = sphere;
  cffdi::testing::add_box(mesh, Eigen::Vector3d(-20, -20, 150), Eigen::Vector3d(20, 20, 170));
  const auto caster = std::make_shared<const MeshRayCaster>(mesh.vertices, mesh.faces);
  Points points, normals;
  cffdi::testing::face_centres(sphere, points, normals);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<Eigen::Vector3d> cameras;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d d(normal(rng), normal(rng), normal(rng));
    cameras.push_back(500.0 * d.normalized());
  }
  std::vector<MeshVisibility> expected;
  for (const auto& c : cameras) {
    expected.push_back(caster->landmark_visibility(points, normals, c, c + Eigen::Vector3d(0, 0, 300)));
  }
  constexpr int kThreads = 4;
  std::vector<int> mismatches(kThreads, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      MeshVisibility v;
      for (int round = 0; round < 20; ++round) {
        const auto k = static_cast<std::size_t>((round + t) % 8);
        caster->occluded_from(points, normals, cameras[k], v.occluded);
        caster->shadowed(points, normals, cameras[k] + Eigen::Vector3d(0, 0, 300), v.shadowed);
        if (v.occluded != expected[k].occluded || v.shadowed != expected[k].shadowed) {
          ++mismatches[static_cast<std::size_t>(t)];
        }
      }
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(mismatches, std::vector<int>(kThreads, 0));
}

TEST(MeshRayCaster, MovesItsScene) {
  MeshRayCaster a = make_caster(body_and_blocker());
  MeshRayCaster b = std::move(a);
  EXPECT_EQ(b.landmark_visibility(kPoints, kNormals, {0, 0, 100}, {0, 0, 1}).occluded,
            (std::vector<bool>{true, false, true}));
  MeshRayCaster c = make_caster(body_and_blocker());
  c = std::move(b);
  EXPECT_EQ(c.face_count(), 24);
  std::vector<bool> out;
  // NOLINTNEXTLINE(bugprone-use-after-move): the moved-from state is what is tested.
  EXPECT_THROW(a.occluded_from(kPoints, kNormals, {0, 0, 100}, out), InvalidArgument);
}

TEST(MeshRayCaster, RejectsBadMeshes) {
  const Mesh mesh = body_and_blocker();
  EXPECT_THROW(MeshRayCaster(MeshRayCaster::Vertices(0, 3), mesh.faces), InvalidArgument);
  EXPECT_THROW(MeshRayCaster(mesh.vertices, MeshRayCaster::Faces(0, 3)), InvalidArgument);
  MeshRayCaster::Faces out_of_range = mesh.faces;
  out_of_range(3, 1) = 16;
  EXPECT_THROW(MeshRayCaster(mesh.vertices, out_of_range), InvalidArgument);
  out_of_range(3, 1) = -1;
  EXPECT_THROW(MeshRayCaster(mesh.vertices, out_of_range), InvalidArgument);
  MeshRayCaster::Vertices nan = mesh.vertices;
  nan(2, 0) = std::nan("");
  EXPECT_THROW(MeshRayCaster(nan, mesh.faces), InvalidArgument);
  EXPECT_THROW(MeshRayCaster(mesh.vertices, mesh.faces, -1.0), InvalidArgument);
  EXPECT_THROW(MeshRayCaster(mesh.vertices, mesh.faces, kInf), InvalidArgument);
  try {
    MeshRayCaster(mesh.vertices, out_of_range);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("face 3"), std::string::npos) << e.what();
  }
}

TEST(MeshRayCaster, RejectsBadQueries) {
  const MeshRayCaster caster = make_caster(body_and_blocker());
  std::vector<bool> out;
  const Eigen::Vector3d camera(0, 0, 100);
  EXPECT_THROW(caster.occluded_from(kPoints, kNormals.topRows(2), camera, out), InvalidArgument);
  Points bad = kPoints;
  bad(1, 2) = std::nan("");
  EXPECT_THROW(caster.occluded_from(bad, kNormals, camera, out), InvalidArgument);
  EXPECT_THROW(caster.shadowed(kPoints, 2.0 * kNormals, camera, out), InvalidArgument);
  EXPECT_THROW(caster.occluded_from(kPoints, kNormals, {0, kInf, 0}, out), InvalidArgument);
  EXPECT_THROW(caster.shadowed(kPoints, kNormals, Eigen::Vector3d::Zero(), out), InvalidArgument);
  EXPECT_THROW(caster.landmark_visibility(kPoints, kNormals, camera, {std::nan(""), 0, 1}),
               InvalidArgument);

  const Points origins = rows({{0, 0, 2}});
  const Points up = rows({{0, 0, 1}});
  const Eigen::VectorXd one = Eigen::VectorXd::Ones(1);
  EXPECT_THROW(caster.occluded(origins, rows({{0, 0, 0}}), one), InvalidArgument);
  EXPECT_THROW(caster.occluded(origins, up, -one), InvalidArgument);
  EXPECT_THROW(caster.occluded(origins, up, Eigen::VectorXd::Constant(1, std::nan(""))),
               InvalidArgument);
  EXPECT_THROW(caster.occluded(origins, up, Eigen::VectorXd::Ones(2)), InvalidArgument);
  EXPECT_THROW(caster.occluded(rows({{0, 0, kInf}}), up, one), InvalidArgument);
}

}  // namespace
