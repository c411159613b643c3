// A closed loop as flight software would run it, with no Python: the spacecraft on a
// Sun-terminator orbit 1 km from an Apophis-sized body, the camera at 10 Hz, the nadir-pointing
// controller on the pipeline's estimate at 50 Hz, and passive FDI (the Diagnoser) at every frame
// from 1 s on. A fault strikes at 1.5 s (by default a severe sensor damage); the run ends with
// the detection and isolation times and the final weights.
//
//   closed_loop [--active] [--fault KIND] [--severity S] [seconds] [seed] [shape.obj [scale]]
//
// KIND is dynamic_scene, sensor_damage or visually_deprived, S in (0, 1] (1 severe, 0.35 mild).
// The Diagnoser does not know either: its hypotheses take the library's severity prior.
//
// With --active the FDI is active (AF): until a fault is declared and its weight has reached
// kConfident, the MCTS planner (planner.h) plans at every FDI step and its perturbation is
// added to the nominal torque over the next frame (a receding horizon: the plan holds each
// edge for hold_frames frames, the loop replans at the next frame).
//
// Without a shape file the body is an icosphere with a few broad bumps, which hide and shadow
// some landmarks as a real body does. A shape file (Wavefront OBJ, vertices in its units times
// `scale` in metres, the origin at the centre of mass; scenarios/shapes/*.obj) replaces it.
// Standing in for the universe here: the mesh, the truth dynamics with process noise, and the
// geometric detection on the truth state with the mesh's occlusion and shadows. Flight software:
// the pipeline, the controller and the Diagnoser, which know the map, the mesh and the belief.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "cffdi/control.h"
#include "cffdi/counterfactual.h"
#include "cffdi/detection.h"
#include "cffdi/diagnoser.h"
#include "cffdi/dynamics.h"
#include "cffdi/error.h"
#include "cffdi/faults.h"
#include "cffdi/pipeline.h"
#include "cffdi/planner.h"
#include "cffdi/raycast.h"

namespace {

using Vertices = cffdi::MeshRayCaster::Vertices;
using Faces = cffdi::MeshRayCaster::Faces;

constexpr double kDensity = 2600.0;     // kg/m^3
constexpr double kGravity = 6.67430e-11;
constexpr double kFrameDt = 0.1;        // camera period, s
constexpr int kStepsPerFrame = 5;       // dynamics and control at 50 Hz
constexpr double kFdiStart = 1.0;       // s, as in the paper
constexpr double kOnset = 1.5;          // s
constexpr int kLandmarks = 400;
constexpr unsigned kBodySeed = 7;  // the body and its map are the same for every run
constexpr double kConfident = 0.99;  // a weight that ends the active FDI's perturbations

struct Mesh {
  Vertices vertices;
  Faces faces;
};

// A subdivided icosahedron of radius `radius`, its vertices pushed out by Gaussian bumps.
Mesh bumpy_icosphere(double radius, int subdivisions, std::mt19937_64& rng) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0},  {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t},  {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int s = 0; s < subdivisions; ++s) {
    std::vector<Eigen::Vector3i> next;
    next.reserve(4 * f.size());
    std::map<std::pair<int, int>, int> midpoints;  // an edge's new vertex, shared by its faces
    const auto midpoint = [&](int a, int b) {
      const auto [at, added] =
          midpoints.try_emplace({std::min(a, b), std::max(a, b)}, static_cast<int>(v.size()));
      if (added) {
        v.push_back((v[static_cast<std::size_t>(a)] + v[static_cast<std::size_t>(b)]).normalized());
      }
      return at->second;
    };
    for (const auto& tri : f) {
      const int ab = midpoint(tri[0], tri[1]), bc = midpoint(tri[1], tri[2]),
                ca = midpoint(tri[2], tri[0]);
      next.push_back({tri[0], ab, ca});
      next.push_back({tri[1], bc, ab});
      next.push_back({tri[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    f = std::move(next);
  }
  // Broad bumps, a tenth to a fifth of the radius high: enough relief to hide landmarks behind
  // them and to cast shadows near the terminator.
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> height(0.1, 0.2), width(0.2, 0.4);
  std::vector<Eigen::Vector3d> centres;
  std::vector<double> heights, widths;
  for (int b = 0; b < 8; ++b) {
    centres.push_back(Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized());
    heights.push_back(height(rng));
    widths.push_back(width(rng));
  }
  Mesh mesh;
  mesh.vertices.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) {
    double scale = 1.0;
    for (std::size_t b = 0; b < centres.size(); ++b) {
      const double angle = std::acos(std::clamp(v[i].dot(centres[b]), -1.0, 1.0));
      scale += heights[b] * std::exp(-0.5 * angle * angle / (widths[b] * widths[b]));
    }
    mesh.vertices.row(static_cast<Eigen::Index>(i)) = (radius * scale * v[i]).transpose();
  }
  mesh.faces.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) mesh.faces.row(static_cast<Eigen::Index>(i)) = f[i];
  return mesh;
}

// Vertices and faces of a Wavefront OBJ (polygons as fans, "a/b/c" and negative indices).
Mesh load_obj(const std::string& path, double scale) {
  std::ifstream in(path);
  if (!in) throw cffdi::InvalidArgument("cannot open the shape file " + path);
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> f;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag == "v") {
      Eigen::Vector3d p;
      s >> p.x() >> p.y() >> p.z();
      v.push_back(scale * p);
    } else if (tag == "f") {
      std::vector<int> ids;
      std::string item;
      while (s >> item) {
        const int id = std::stoi(item.substr(0, item.find('/')));
        ids.push_back(id < 0 ? static_cast<int>(v.size()) + id : id - 1);
      }
      for (std::size_t k = 2; k < ids.size(); ++k) f.push_back({ids[0], ids[k - 1], ids[k]});
    }
  }
  Mesh mesh;
  mesh.vertices.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) {
    mesh.vertices.row(static_cast<Eigen::Index>(i)) = v[i].transpose();
  }
  mesh.faces.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) mesh.faces.row(static_cast<Eigen::Index>(i)) = f[i];
  return mesh;
}

Eigen::Vector3d vertex(const Mesh& m, Eigen::Index face, int corner) {
  return m.vertices.row(m.faces(face, corner)).transpose();
}

// Enclosed volume by the divergence theorem (outward winding gives a positive volume).
double volume(const Mesh& m) {
  double sum = 0.0;
  for (Eigen::Index i = 0; i < m.faces.rows(); ++i) {
    sum += vertex(m, i, 0).dot(vertex(m, i, 1).cross(vertex(m, i, 2)));
  }
  return sum / 6.0;
}

// Landmarks uniform over the surface area, with their facets' normals and a mark albedo.
cffdi::LandmarkMap sample_landmarks(const Mesh& m, int count, std::mt19937_64& rng) {
  std::vector<double> cumulative(static_cast<std::size_t>(m.faces.rows()));
  double total = 0.0;
  for (Eigen::Index i = 0; i < m.faces.rows(); ++i) {
    total += 0.5 * (vertex(m, i, 1) - vertex(m, i, 0)).cross(vertex(m, i, 2) - vertex(m, i, 0)).norm();
    cumulative[static_cast<std::size_t>(i)] = total;
  }
  std::uniform_real_distribution<double> uniform(0.0, 1.0), albedo(0.42, 0.5);
  Eigen::Matrix<double, Eigen::Dynamic, 3> points(count, 3), normals(count, 3);
  Eigen::VectorXd marks(count);
  for (int k = 0; k < count; ++k) {
    const auto at = std::upper_bound(cumulative.begin(), cumulative.end(), uniform(rng) * total);
    const auto face = static_cast<Eigen::Index>(
        std::min<std::ptrdiff_t>(at - cumulative.begin(), m.faces.rows() - 1));
    const Eigen::Vector3d a = vertex(m, face, 0), b = vertex(m, face, 1), c = vertex(m, face, 2);
    const double r1 = std::sqrt(uniform(rng)), r2 = uniform(rng);
    points.row(k) = ((1.0 - r1) * a + r1 * (1.0 - r2) * b + r1 * r2 * c).transpose();
    normals.row(k) = (b - a).cross(c - a).normalized().transpose();
    marks[k] = albedo(rng);
  }
  return cffdi::LandmarkMap(points, normals, marks);
}

// The default scenario's pipeline: the structs' defaults, with the PnP covariance scaled by
// the detector's 0.2 px noise.
cffdi::PipelineConfig pipeline_config() {
  cffdi::PipelineConfig c;
  c.pnp.pixel_sigma_px = c.detection.pixel_noise_px;
  return c;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

cffdi::FaultKind fault_kind(const std::string& name) {
  for (const cffdi::FaultKind kind :
       {cffdi::FaultKind::DynamicScene, cffdi::FaultKind::SensorDamage,
        cffdi::FaultKind::VisuallyDeprived}) {
    if (cffdi::fault_name(kind) == name) return kind;
  }
  throw cffdi::InvalidArgument("--fault must be dynamic_scene, sensor_damage or "
                               "visually_deprived, got '" + name + "'");
}

int main(int argc, char** argv) {
  bool active = false;
  std::string fault_arg = "sensor_damage";
  double severity = 1.0;
  std::vector<const char*> args;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--active") {
      active = true;
    } else if (a == "--fault" && i + 1 < argc) {
      fault_arg = argv[++i];
    } else if (a == "--severity" && i + 1 < argc) {
      severity = std::atof(argv[++i]);
    } else {
      args.push_back(argv[i]);
    }
  }
  const auto arg_count = args.size();
  const double duration_s = arg_count > 0 ? std::atof(args[0]) : 10.0;
  const unsigned long seed = arg_count > 1 ? std::strtoul(args[1], nullptr, 10) : 0UL;
  try {
    // Independent streams from one seed: the truth's noise, the detector, the fault, the FDI.
    std::seed_seq seeds{static_cast<unsigned long long>(seed), 0x5eedULL};
    std::vector<std::uint64_t> stream(4);
    seeds.generate(stream.begin(), stream.end());
    std::mt19937_64 world_rng(kBodySeed), noise_rng(stream[0]), sensor_rng(stream[1]),
        fault_rng(stream[2]), fdi_rng(stream[3]);

    const Mesh mesh = arg_count > 2
                          ? load_obj(args[2], arg_count > 3 ? std::atof(args[3]) : 1.0)
                          : bumpy_icosphere(150.0, 4, world_rng);
    const auto caster = std::make_shared<const cffdi::MeshRayCaster>(mesh.vertices, mesh.faces);
    const cffdi::LandmarkMap map = sample_landmarks(mesh, kLandmarks, world_rng);

    cffdi::Environment env;
    env.gm_m3_s2 = kGravity * kDensity * volume(mesh);
    env.sun_direction = Eigen::Vector3d::UnitX();
    const Eigen::Vector3d sun = env.sun_direction;
    const cffdi::Dynamics dynamics(cffdi::SpacecraftParams{}, env);
    const cffdi::NadirPointingController controller(dynamics, cffdi::AttitudeGains{});
    const cffdi::PinholeCamera camera =
        cffdi::PinholeCamera::from_fov(512, 512, 30.0 * M_PI / 180.0, 0.04);
    const cffdi::IlluminationWindow healthy;
    const cffdi::PipelineConfig config = pipeline_config();
    const double dt = kFrameDt / kStepsPerFrame;

    // Sun-terminator orbit: the orbit plane is normal to the sun direction.
    const double radius = 1000.0;
    cffdi::State x = controller.reference(cffdi::make_state(
        Eigen::Vector3d(0.0, radius, 0.0), Eigen::Vector3d(0.0, 0.0, std::sqrt(env.gm_m3_s2 / radius)),
        cffdi::quat_identity(), Eigen::Vector3d::Zero()));
    cffdi::StateTangent process = cffdi::StateTangent::Zero();
    process.segment<9>(cffdi::kTangentVelocity).setConstant(1e-5);

    cffdi::PerceptionPipeline pipeline(map, camera, dynamics, config,
                                       cffdi::ReliabilityRegistry::paper());
    cffdi::StateTangent sigma0;
    sigma0 << Eigen::Vector3d::Constant(1.0), Eigen::Vector3d::Constant(1e-3),
        Eigen::Vector3d::Constant(0.05 * M_PI / 180.0), Eigen::Vector3d::Constant(1e-4);
    pipeline.initialize(cffdi::state_plus(x, cffdi::sample_process_noise(sigma0, noise_rng)),
                        sigma0.array().square().matrix().asDiagonal());

    // The FDI's model: the same map, mesh and pipeline settings, the hypotheses with the library's
    // severity prior (the truth's severity is not the Diagnoser's to know).
    cffdi::CounterfactualConfig model;
    model.steps_per_frame = kStepsPerFrame;
    model.dt = dt;
    const std::vector<cffdi::FaultKind> hypotheses = {
        cffdi::FaultKind::None, cffdi::FaultKind::DynamicScene, cffdi::FaultKind::SensorDamage,
        cffdi::FaultKind::VisuallyDeprived};
    cffdi::Diagnoser diagnoser(
        cffdi::CounterfactualSampler(map, camera, dynamics, config,
                                     cffdi::ReliabilityRegistry::paper(), healthy, model, caster),
        hypotheses);

    const cffdi::FaultKind truth = fault_kind(fault_arg);
    if (!(severity > 0.0 && severity <= 1.0)) {
      throw cffdi::InvalidArgument("--severity must lie in (0, 1], got " + std::to_string(severity));
    }
    const cffdi::FaultScenario none =
        cffdi::sample_fault_scenario(cffdi::FaultKind::None, 0.0, camera, healthy, fault_rng);
    cffdi::FaultScenario fault = none;
    bool struck = false;

    cffdi::State belief = pipeline.estimate();
    Eigen::Matrix<double, 12, 12> belief_covariance = pipeline.covariance();
    cffdi::PipelineHistory history;
    Eigen::Vector3d mean_torque = Eigen::Vector3d::Zero();
    double detected_at = -1.0, isolated_at = -1.0;
    cffdi::DiagnosisStep last;
    std::vector<double> fdi_ms, plan_ms;
    cffdi::PlannerConfig planning;
    planning.seed = seed;
    cffdi::MctsPlanner planner(planning, controller);
    Eigen::Vector3d perturbation = Eigen::Vector3d::Zero();

    std::printf("%7s %12s %10s %9s %9s %26s\n", "t_s", "pointing_deg", "detections", "update",
                "isolated", "weights (δ1 δ2 δ3)");
    const int frames = static_cast<int>(std::lround(duration_s / kFrameDt)) + 1;
    for (int k = 0; k < frames; ++k) {
      const double t = k * kFrameDt;
      if (!struck && t >= kOnset - 1e-9) {
        fault = cffdi::sample_fault_scenario(truth, severity, camera, healthy, fault_rng);
        struck = true;
      }
      const cffdi::MeshVisibility visibility =
          caster->landmark_visibility(map.points, map.normals, x.segment<3>(cffdi::kPosition), sun);
      const cffdi::Detections seen =
          cffdi::detect_geometric(map, camera, x, sun, config.detection, fault, sensor_rng, visibility);
      const cffdi::FrameResult frame = pipeline.process(seen.pixels, t);

      if (t >= kFdiStart - 1e-9 && frame.reliability.size() > 0) {
        const auto t0 = std::chrono::steady_clock::now();
        last = diagnoser.step(belief, belief_covariance, mean_torque, frame.reliability, sun,
                              fdi_rng, history, frame.update);
        fdi_ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
        if (last.declared && detected_at < 0.0) detected_at = t;
        const bool right = hypotheses[static_cast<std::size_t>(last.isolated)] == truth;
        if (!right) isolated_at = -1.0;
        else if (isolated_at < 0.0) isolated_at = t;
      }
      if (k % 10 == 0 || k + 1 == frames) {
        const Eigen::Vector3d w = last.weights.size() == 3 ? Eigen::Vector3d(last.weights)
                                                           : Eigen::Vector3d::Constant(NAN);
        std::printf("%7.2f %12.4f %10d %9s %9s %8.4f %8.4f %8.4f\n", t,
                    cffdi::NadirPointingController::pointing_error(x) * 180.0 / M_PI,
                    frame.detections, cffdi::update_status_name(frame.update).c_str(),
                    cffdi::fault_name(hypotheses[static_cast<std::size_t>(last.isolated)]).c_str(),
                    w[0], w[1], w[2]);
      }
      belief = frame.estimate;
      belief_covariance = frame.covariance;
      history = pipeline.history();

      perturbation.setZero();
      const bool confident = last.weights.size() > 0 && last.weights.maxCoeff() >= kConfident;
      if (active && !(last.declared && confident)) {
        const auto t0 = std::chrono::steady_clock::now();
        perturbation =
            planner.plan(diagnoser, belief, belief_covariance, sun, history).perturbation;
        plan_ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      }

      mean_torque.setZero();
      for (int s = 0; s < kStepsPerFrame; ++s) {
        const Eigen::Vector3d u =
            dynamics.saturate(controller.torque(pipeline.estimate()) + perturbation);
        // The dynamic scene's spin: a disturbance that drives the rate about the optical axis.
        const Eigen::Vector3d disturbance =
            struck && truth == cffdi::FaultKind::DynamicScene
                ? cffdi::dynamic_scene_torque(fault, x.segment<3>(cffdi::kRate), u,
                                              dynamics.spacecraft().inertia_kg_m2)
                : Eigen::Vector3d::Zero();
        x = dynamics.step(x, u, dt, cffdi::sample_process_noise(process, noise_rng), disturbance);
        pipeline.predict(u, dt);
        mean_torque += u / kStepsPerFrame;
      }
    }

    std::printf("fault:    %s, severity %.2f, from %.2f s; %zu FDI steps of %.2f ms (median)\n",
                cffdi::fault_name(truth).c_str(), severity, kOnset, fdi_ms.size(),
                median(fdi_ms));
    if (active) {
      std::printf("active:   %zu plans of %.2f ms (median)\n", plan_ms.size(),
                  plan_ms.empty() ? 0.0 : median(plan_ms));
    }
    if (detected_at >= 0.0) {
      std::printf("detected: %.2f s", detected_at);
    } else {
      std::printf("detected: never");
    }
    if (isolated_at >= 0.0) {
      std::printf("; isolated: %.2f s, %.2f s after onset\n", isolated_at, isolated_at - kOnset);
    } else {
      std::printf("; isolated: never\n");
    }
    std::printf("weights: ");
    for (Eigen::Index j = 0; j < last.weights.size(); ++j) {
      std::printf(" %s %.4f", cffdi::fault_name(hypotheses[static_cast<std::size_t>(j + 1)]).c_str(),
                  last.weights[j]);
    }
    std::printf(" -> %s\n", isolated_at >= 0.0 ? "the fault is isolated" : "the fault is NOT isolated");
  } catch (const cffdi::InvalidArgument& e) {
    std::fprintf(stderr, "closed_loop: %s\n", e.what());
    return 1;
  } catch (const cffdi::Error& e) {
    std::fprintf(stderr, "closed_loop: %s\n", e.what());
    return 1;
  }
  return 0;
}
