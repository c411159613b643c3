// The counterfactual model p(r | do(u), do(δ_j)) of the paper's eq. (intervention), by sampling:
//
//   abduction   the EKF belief at frame k-1, N(x̂_{k-1}, P) with P over the tangent space
//               [δp, δv, δθ, δω] of geometry.h;
//   action      the torque u (body frame, N m) held over the frame, and do(δ_j);
//   prediction  for each of N draws:
//                 x_{k-1} = x̂_{k-1} ⊕ L ξ, ξ ~ N(0, I_12), L L^T = P;
//                 a fresh fault scenario from sample_fault_scenario(δ_j, severity) (faults.h);
//                 under δ1 a fraction h ~ U(0, 1) of the scenario's spin ω_s is added to the
//                 rate about +z_C of x_{k-1};
//                 x_k = steps_per_frame RK4 steps of dt under u (Dynamics::step) and, under δ1,
//                 the fault's disturbance torque towards ω̂_z + ω_s;
//                 detections at x_{k-1} and x_k on the geometric perception model, with the
//                 mesh's occlusion and cast shadows when the sampler has a ray caster (see
//                 "Visibility" below) and frontend.h's fast approximation otherwise;
//                 FrameRecords with the sampled states as the estimates (under δ1 the lagging
//                 estimates below) and the detections'
//                 truth landmark ids as the association;
//                 r = the registry's normalised tests of the window [x_{k-1}, x_k].
//
// δ1 and the disturbance torque. The spin is added to the belief's rate (the hypothesis is
// "the scene turns about the optical axis on top of what the estimator believes"). In the truth
// the spin builds up with the time constant of faults.h from an onset the hypothesis does not
// know, so at x_{k-1} it has reached a fraction h ~ U(0, 1) of ω_s, one h per draw; over the
// frame the disturbance drives the rate towards ω̂_z + ω_s, as the truth's drives it towards ω_s
// from a healthy ω̂_z ≈ 0. The disturbance overpowers the wheels about z, so u_z does not move
// the spinning truth under δ1, as in the truth (where τ_d cancels u_z). Without the spin-up the
// hypothesis predicts the full blur and motion from the first faulty frame, which the truth
// shows only a few frames later, and δ1 loses those frames to δ3.
// The detected features move with the truth, but the tests that read the pipeline's estimate
// (ego motion, sharpness, optical flow, inter-frame) see the EKF, which does not model the
// disturbance and whose gate rejects the poses that show it: the estimates lie a fraction g of
// the way from the fault-free prediction (the belief at k-1, its propagation under u at k) to
// the spinning truth, x̂ = x_free ⊕ g (x ⊖ x_free), one g per draw: g = 0 with probability
// kGateRejectionProbability (the gate rejected the frame's pose, so the estimate is the
// prediction and shows no spin at all), otherwise g ~ U(0, 1). Without the rejected frames the
// hypothesis cannot explain a first faulty frame that has lost features to the blur while the
// estimate reports no motion, and δ1 loses it to δ3.
// The prediction carries no process noise: the belief's P, not Q, is the uncertainty that
// matters over one frame.
//
// Common random numbers. sample_all draws the N belief samples ξ once and uses them under every
// hypothesis, so that the differences between the hypotheses' distributions (the EI's KL terms)
// come from the faults, not from different state draws.
//
// The candidate map. Before the draws are scored, the landmarks that no draw can detect are set
// aside: those that face away from every sampled camera position (a bound over the positions'
// spread, exact as a superset since translation does not depend on the fault) and those darker
// than the healthy window's low end (no fault lowers it). The geometric detection visits
// landmarks in increasing index, and the dropped ones fail before any random draw, so the
// numbers are the same as on the full map, at a fraction of the cost. Reliability tests see this
// candidate map in their context, and the records' landmark ids index it.
//
// Shared geometry. Under δ0, δ2 and δ3 the draws detect at the same states x_{k-1}, x_k, so
// their fault-independent geometry (frontend.h's project_landmarks) is computed once per draw
// and only the faults' selection and random effects run per hypothesis, with the same numbers
// as a full detection.
//
// Visibility. With a ray caster (raycast.h) the sampler casts the candidate landmarks' rays once
// per call, after the candidates are chosen: occlusion from the belief's mean position for
// frame k-1 and from the mean of the propagated positions for frame k, cast shadows once under
// the sun; every draw of every hypothesis then detects with these answers. This is the one
// approximation of the mesh: the belief spreads the camera over metres while the body and the
// range are hundreds of metres, so a landmark's line of sight from a draw is the one from the
// mean except within a few metres of a silhouette edge, and a cast shadow does not depend on
// the camera at all. Without the caster, facing the camera implies visible and no landmark lies
// in a cast shadow, which over-predicts the features of a non-convex body.
//
// Cost and threads. The sampler owns its buffers (belief draws, propagated states, projections,
// frame records, the mesh's answers) and reuses them across calls, so `sample` and `sample_all`
// are not const: use one sampler per thread. Samplers may share one ray caster, whose queries
// are const and thread-safe. The planner calls them at every tree node.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <random>
#include <vector>

#include "cffdi/dynamics.h"
#include "cffdi/faults.h"
#include "cffdi/frontend.h"
#include "cffdi/geometry.h"
#include "cffdi/raycast.h"
#include "cffdi/reliability.h"

namespace cffdi {

// The share of δ1's frames whose pose the EKF's chi-square gate rejects (see above): in the
// closed loop (Case 1 severe, 10 seeds) 40 % of the frames of the fault's first second and two
// thirds of its first three frames are rejected.
inline constexpr double kGateRejectionProbability = 0.5;

struct CounterfactualConfig {
  int samples = 30;         // N draws per hypothesis (the paper's 30 fault scenarios)
  int steps_per_frame = 5;  // RK4 steps from frame k-1 to frame k
  double dt = 0.02;         // s per step
  double severity = 1.0;    // of the hypothesised faults, in [0, 1]
};

class CounterfactualSampler {
 public:
  // Throws InvalidArgument for samples < 1, steps_per_frame < 1, dt <= 0, a severity outside
  // [0, 1], a registry without tests or whose window is not 2 frames, an empty map or a healthy
  // window with low >= high. `caster`, if given, is the shape model the detections see (see
  // "Visibility"); without it the fast approximation of frontend.h is used.
  CounterfactualSampler(LandmarkMap map, const PinholeCamera& camera, const Dynamics& dynamics,
                        const GeometricDetectionConfig& detection, ReliabilityRegistry registry,
                        const IlluminationWindow& healthy, const CounterfactualConfig& config,
                        std::shared_ptr<const MeshRayCaster> caster = nullptr);

  // N x D draws of r under do(u), do(kind), D = registry().size(). Throws InvalidArgument for a
  // non-finite state or torque, a zero sun direction, or a covariance that is not finite,
  // symmetric (to 1e-9 relative) and positive semi-definite (a zero covariance is a point
  // belief).
  Eigen::MatrixXd sample(const State& x_prev_estimate,
                         const Eigen::Matrix<double, 12, 12>& covariance,
                         const Eigen::Vector3d& torque, FaultKind kind,
                         const Eigen::Vector3d& sun, std::mt19937_64& rng);

  // One N x D matrix per hypothesis, in order, with common belief draws (see above).
  std::vector<Eigen::MatrixXd> sample_all(const State& x_prev_estimate,
                                          const Eigen::Matrix<double, 12, 12>& covariance,
                                          const Eigen::Vector3d& torque,
                                          const std::vector<FaultKind>& hypotheses,
                                          const Eigen::Vector3d& sun, std::mt19937_64& rng);

  const LandmarkMap& map() const { return map_; }
  const PinholeCamera& camera() const { return camera_; }
  const Dynamics& dynamics() const { return dynamics_; }
  const GeometricDetectionConfig& detection() const { return detection_; }
  const ReliabilityRegistry& registry() const { return registry_; }
  const IlluminationWindow& healthy_window() const { return healthy_; }
  const CounterfactualConfig& config() const { return config_; }
  // The shape model's ray caster, or null.
  const std::shared_ptr<const MeshRayCaster>& caster() const { return caster_; }
  double frame_dt() const { return config_.steps_per_frame * config_.dt; }

 private:
  // Checks the inputs and fills belief_ (N states x_{k-1}) and healthy_next_ (their x_k under u
  // without a fault) from fresh draws.
  void draw_belief(const State& x_prev_estimate, const Eigen::Matrix<double, 12, 12>& covariance,
                   const Eigen::Vector3d& torque, const Eigen::Vector3d& sun,
                   std::mt19937_64& rng);
  // N x D draws under `kind` from the current belief_ / healthy_next_.
  void evaluate(FaultKind kind, const Eigen::Vector3d& torque, const Eigen::Vector3d& sun,
                std::mt19937_64& rng, Eigen::MatrixXd& out);
  // Fills candidate_ from map_ for the current belief_ / healthy_next_.
  void select_candidates(const Eigen::Vector3d& sun);
  // Fills visibility_prev_ / visibility_next_ for candidate_ from the caster, if there is one.
  void cast_visibility(const Eigen::Vector3d& mean_position, const Eigen::Vector3d& sun);
  State propagate(const State& x, const Eigen::Vector3d& wheel_torque,
                  const FaultScenario* spin) const;
  void fill_record(FrameRecord& record, Detections detections, const State& estimate,
                   double time_s) const;

  LandmarkMap map_;
  PinholeCamera camera_;
  Dynamics dynamics_;
  GeometricDetectionConfig detection_;
  ReliabilityRegistry registry_;
  IlluminationWindow healthy_;
  CounterfactualConfig config_;
  std::shared_ptr<const MeshRayCaster> caster_;

  // Reused buffers (see "Cost and threads").
  LandmarkMap candidate_;
  std::vector<State> belief_;
  std::vector<State> healthy_next_;
  // The fault-independent half of the detection at belief_ and healthy_next_ (frontend.h).
  std::vector<ProjectedLandmarks> projected_prev_;
  std::vector<ProjectedLandmarks> projected_next_;
  // The mesh's answers for candidate_ at frames k-1 and k, shared by every draw; empty without a
  // caster.
  MeshVisibility visibility_prev_;
  MeshVisibility visibility_next_;
  FrameRecord records_[2];
  std::vector<const FrameRecord*> window_;
};

}  // namespace cffdi
