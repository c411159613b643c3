// The counterfactual model p(r | do(u), do(δ_j)) of the paper's eq. (intervention), by sampling.
// It predicts what the perception pipeline (pipeline.h) would report, knowing only what the
// flight system knows: the EKF belief, the applied control, the map, the pipeline's settings and
// the hypotheses with their severity prior.
//
//   abduction   the EKF belief at frame k-1, N(x̂_{k-1}, P) with P over the tangent space
//               [δp, δv, δθ, δω] of geometry.h; when the pipeline reports the covariance of
//               its estimate's error (PipelineHistory::error_covariance), the truth about
//               x̂_{k-1} is spread by that one while the filter keeps P for its gain and gate:
//               after a restart P carries the reset rate sigma, which lets the filter learn a
//               new motion, and a truth drawn from it would turn by degrees a frame that
//               nothing turns;
//   action      the torque u (body frame, N m) held over the frame, and do(δ_j);
//   prediction  for each of N draws:
//                 the true state x_{k-1} = x̂_{k-1} ⊕ L ξ, ξ ~ N(0, I_12), L L^T = P (or the
//                 error covariance);
//                 a severity s from the prior U(severity_low, severity_high), stratified: draw i
//                 of N takes its severity uniform in the i-th of N equal slices of the prior,
//                 so that both ends are always represented (a severe fault sits at the prior's
//                 edge, where 30 independent draws leave gaps), and a fresh fault scenario from
//                 sample_fault_scenario(δ_j, s) (faults.h);
//                 under δ1 the scene's spin about +z_C (below);
//                 x_k = steps_per_frame RK4 steps of dt under u (Dynamics::step) and, under δ1,
//                 the fault's disturbance torque;
//                 detections at x_{k-1} and x_k on the geometric perception model (detection.h),
//                 with the mesh's occlusion and cast shadows when the sampler has a ray caster
//                 (see "Visibility" below) and detection.h's fast approximation otherwise, the
//                 blur following the streak of each state's motion under every hypothesis;
//                 the pipeline's estimates (below): x̂_{k-1} itself at k-1, and at k the EKF's
//                 update of its prediction with the pose that PnP would return from the
//                 detections of x_k;
//                 the pipeline's association of each frame's detections (below);
//                 r = the registry's normalised tests of the window [k-1, k].
//
// Association. The draws' detections are associated as the pipeline associates its own
// (association.h): mutually nearest within association.gate_px of the landmarks predicted at the
// filter's state, x̂_{k-1} for frame k-1 (the pipeline's prediction there, exactly when k-1 was
// not corrected; within the correction otherwise) and x̂⁻_k for frame k, and again within
// recovery.gate_px when the normal gate leaves PnP without a supported pose. A pose is supported
// when the correct associations (RANSAC's inliers) number at least pnp.min_inliers and are the
// share of all associations that supported_by_associations (pipeline.h) asks; the wrong ones, a
// detection nearer another landmark's prediction than its own, count in s1, s4 and s5 as in the
// pipeline. So a truth that has turned away from the estimate by more than the gate loses its
// features, as the pipeline does; the association predicts every landmark of the map in view at
// the filter's states, dark ones included (the candidate map keeps them).
//
// The estimator. The tests that read the pipeline's estimate (ego motion, sharpness, optical
// flow, inter-frame) see the filter, not the state: the estimate at k-1 is the belief's mean
// (what the pipeline reported), and at k it is
//   x̂⁻_k, P⁻_k  the EKF's prediction from (x̂_{k-1}, P) under u (Ekf::predict, once per call);
//   z_k         the PnP pose of the draw's correctly associated detections at x_k (see
//               "Association"): the true pose of x_k with an error
//               N(0, R σ_d² / σ_p²), R = pose_information(...)^-1 of the detected landmarks at
//               the refinement's assumed pixel noise σ_p (pnp.pixel_sigma_px), σ_d the detector's
//               through the draw's brightness window (detection.localisation_noise_px,
//               which grows as the window clips the image): the Cramér-Rao bound, which the
//               Ceres refinement attains on inlier-only data. A pose the association does
//               not support, or an unobservable one, fails PnP like the pipeline's and the
//               update is skipped;
//   x̂_k         correct_with_pose(x̂⁻_k, P⁻_k, z_k, gate): the EKF's own update and gate. A
//               rejected pose leaves the prediction, or, when it is the pipeline's
//               recovery.max_rejections-th rejection in a row (`consecutive_rejections` counts
//               those before k), the filter restarts at the pose, keeping the predicted
//               velocity and rate, as PerceptionPipeline does.
// The gate's verdict on each draw's pose (accepted, rejected, skipped) is kept beside r
// (last_update_statuses): the pipeline reports its own verdict at k, which is what tells a spin
// the filter rejects from a scene that merely shows fewer features.
// The feature count at k with its blur losses left random. A draw's detections are one throw of
// each kept landmark's blur loss, and r1 is a function of the associated count alone. Scored by
// its one throw, a count has the spread that 30 draws show, with the tail that they miss: a
// healthy frame that loses three features to a chance of 1 % each (the pitted body: P = 0.4 %)
// lies beyond every δ0 draw, and δ3, whose windows spread the count, took it by 12 nats. So each
// draw also reports its loss odds (last_feature_counts): when its association paired every
// detected landmark with its own prediction, its count is s1 + lost - L, L the Poisson-binomial
// number of losses of the odds of the kept landmarks that the association predicts (one it
// does not predict is never associated, blurred or not), `lost` those its throw lost and no
// clutter replaced. Otherwise (a wrong match, a spin that has left the gates) the count is the
// draw's own, as before. Left out: the clutter that would have matched a landmark which the
// blur did not take (counted as in the draw's throw).
// The stationary detections at k with the detector's chance coincidences left random. A
// landmark detected in both frames lands within the stationary-pixels test's tolerance t of its
// k-1 detection when the two pixel noises, N(0, σ² I) each (σ the detector's through the draw's
// window), put their difference within t of minus its image motion d: a chance of
// t² / (4 σ²) exp(-|d|² / (4 σ²)) for t << σ, about 6e-6 a feature at σ = 0.2 px and t = 1e-3 px.
// The truth throws it about once in 3,000 frames of 30 features; 30 draws never do, and a
// healthy frame with one such coincidence lay beyond every δ0 draw (r2 = 0) and went to δ2, as a
// false alarm. So each draw also reports the sum of its landmarks' chances, the expected number
// of coincidences its throw did not make (last_coincidence_chances; 0 without a stationary-pixels
// test or without noise). Left out: coincidences between different landmarks' detections, and
// between a stuck pixel and a feature (a pair's chance falls with the square of their distance
// in units of σ).
// Left out, with their effect: RANSAC (the pose comes from the correctly associated detections,
// which RANSAC's inliers approximate, and the support test stands in for its consensus) and the
// per-step commanded torques (the filter here predicts under their mean over the frame).
//
// Association clutter. The pipeline associates detections with every landmark it predicts in
// view and facing (association.h's associate), mutually nearest within association.gate_px g. A
// corner of the image that is no landmark (texture, a δ2 spurious feature) is matched to a
// predicted landmark that was not detected (occluded, shadowed, outside the window, blurred)
// when it lies within g of its projection and nothing nearer claims it, and then counts in
// s1, s4 and s5 like a feature. The model draws it: each such landmark of a draw's frame gets a
// clutter match with probability 1 - exp(-ρ π g²), ρ the pipeline's density of unmatched
// detections at k-1 (PipelineHistory), at a pixel uniform in the gate around its prediction.
// A corner is a point of the scene: from k-1 to k it moves with the draw's true motion (the
// landmark's own image motion standing in for the scene's around it), and it stays the match
// of a landmark still undetected at k while it lies within the gate of the landmark's
// prediction there (the same corner, matched in both frames, is what the optical-flow test
// counts). A landmark without one at k gets a new corner only from the part of its gate that
// its prediction has moved into against the scene, 1 - exp(-ρ A) with A the gate's area outside
// its k-1 place: none while the filter follows the truth, the whole gate for a landmark just
// predicted or a filter that drifts by two gates a frame, whose predictions leave the corners.
// The matches join the records, not the pose (RANSAC rejects them). With ρ = 0, as in the
// geometric mode without spurious features, nothing is added and no number is drawn. Left out:
// clutter that takes the place of a detected landmark's own match (the landmark's detection is
// nearer, within the detector's noise), and the change of ρ within one frame.
//
// δ1 and the disturbance torque. In the truth the disturbance drives the body rate about the
// optical axis to the spin ω_s with the time constant of faults.h, from an onset the hypothesis
// does not know. A draw either has the filter already tracking the spin (odds
// kSpinLearnedProbability, when the believed rate about z is one the fault can drive: the
// disturbance holds it) or the rate at x_{k-1} has gone a fraction h ~ U(0, 1) of the way from
// the belief's towards ω_s, and over the frame the disturbance keeps driving it there. The spins
// the fault can drive are the prior's, |ω̂_z| in [kSlowestSpinFraction severity_low,
// severity_high] kSevereSpinRate, whatever severity the draw takes: the severity is a nuisance,
// and the filter's rate says which spin it is. The disturbance overpowers the wheels about z,
// so u_z does not move the spinning truth under δ1, as in the truth (where τ_d cancels u_z).
// Without the spin-up the hypothesis predicts the full blur and motion from the first faulty
// frame, which the truth shows only a few frames later.
// A believed rate beyond the slowest spin came from the poses of the spinning scene, so the
// spin turns its way. When the pipeline reports m = frames_since_correction > 0 frames without a
// pose correcting the filter (PipelineHistory), the building spin started from the last
// correction: the rate there had gone h of the way, and over t = m T since, the disturbance
// drove it on, ω(t) = ω_s + (ω_0 - ω_s) e^{-t/τ}, while the filter kept its believed rate; the
// truth at k-1 has that rate and has turned about z_C from the draw by ∫ (ω - ω̂_z) dt
// = (ω_s - ω̂_z) t + (ω_0 - ω_s) τ (1 - e^{-t/τ}). A slower belief says nothing of the onset:
// the rate at k-1 has gone h of the way from it, which the spin-up reaches e = -τ ln(1 - h) after
// the onset, and the part of that spin-up after the last correction (which put the estimate on
// the truth) turned the truth away, ∫ over [max(0, e - t), e] of (ω_s - ω̂_z)(1 - e^{-s/τ}) ds.
// With m > 0 frame k-1 did not correct the filter, and a draw whose k-1 detections support a
// pose contradicts the pipeline's report: a learned draw is then a building one instead; a
// building one, whose drift may have had its pose rejected, only when no rejection came since
// the last correction, and it is drawn again (h and the drift with it), up to
// kUncorrectedDraws times. The
// EKF, which does not model the disturbance, sees the spin through the poses its gate lets in.
// The prediction carries no process noise: the belief's P, not Q, is the uncertainty that
// matters over one frame.
//
// Severity. The diagnoser does not know how severe a fault is: each draw takes its own severity
// from the prior, by default uniform between the mild (kMildSeverity) and severe (1) ends,
// stratified over the draws (above), or the one its caller gives (sample_all's `severities`:
// the Diagnoser's posterior over the severity, diagnoser.h).
//
// Common random numbers. sample_all draws the N belief samples ξ once and uses them under every
// hypothesis, so that the differences between the hypotheses' distributions (the EI's KL terms)
// come from the faults, not from different state draws.
//
// The candidate map. Before the draws are scored, the landmarks that no draw can detect are set
// aside: those that face away from every sampled camera position (a bound over the positions'
// spread, exact as a superset since translation does not depend on the fault) and, without
// association clutter, those darker than the healthy window's low end (no fault lowers it;
// with clutter a dark landmark can still be matched); a landmark the association predicts at
// the filter's states is always kept. The geometric detection visits
// landmarks in increasing index, and the dropped ones fail before any random draw, so the
// numbers are the same as on the full map, at a fraction of the cost. Reliability tests see this
// candidate map in their context, and the records' landmark ids index it.
//
// Shared geometry. Under δ0, δ2 and δ3 the draws detect at the same states x_{k-1}, x_k, so
// their fault-independent geometry (detection.h's project_landmarks, the blur's survival odds
// included) and each landmark's term of the pose information at x_k (pnp.h's
// pose_information_term) are computed once per draw, and only the faults' selection, random
// effects and the sum of their detections' terms run per hypothesis, with the same numbers as a
// full detection and pose_information.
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
#include <utility>
#include <vector>

#include "cffdi/association.h"
#include "cffdi/detection.h"
#include "cffdi/dynamics.h"
#include "cffdi/ekf.h"
#include "cffdi/faults.h"
#include "cffdi/geometry.h"
#include "cffdi/landmarks.h"
#include "cffdi/pipeline.h"
#include "cffdi/raycast.h"
#include "cffdi/reliability.h"

namespace cffdi {

// Under δ1, the prior odds that the filter has already learned the spin (the disturbance holds
// the believed rate) rather than the spin still building up from an onset the hypothesis does
// not know, when the believed rate is a spin the fault can drive. Even odds: nothing in the
// belief says which.
inline constexpr double kSpinLearnedProbability = 0.5;
// Draws of a building spin per sample when the pipeline reports every frame since its last
// correction without a pose: each one whose k-1 detections support a pose contradicts the report
// and is drawn again.
inline constexpr int kUncorrectedDraws = 8;

struct CounterfactualConfig {
  int samples = 30;         // N draws per hypothesis (the paper's 30 fault scenarios)
  int steps_per_frame = 5;  // RK4 steps from frame k-1 to frame k
  double dt = 0.02;         // s per step
  // The hypotheses' severity prior: each draw's severity ~ U(severity_low, severity_high).
  double severity_low = kMildSeverity;
  double severity_high = 1.0;
  // Throws InvalidArgument naming the field that is out of range: samples < 1,
  // steps_per_frame < 1, dt <= 0, a severity prior outside [0, 1], empty (low > high) or
  // without any fault (high = 0).
  void validate() const;
};

class CounterfactualSampler {
 public:
  // `pipeline` is the configuration of the pipeline whose tests are predicted (its detection,
  // PnP, EKF and recovery settings). Throws InvalidArgument for an invalid config, a registry
  // without tests or whose window is not 2 frames, an empty map or a healthy window with
  // low >= high. `caster`, if given, is the shape model the detections see (see "Visibility");
  // without it the fast approximation of detection.h is used.
  CounterfactualSampler(LandmarkMap map, const PinholeCamera& camera, const Dynamics& dynamics,
                        const PipelineConfig& pipeline, ReliabilityRegistry registry,
                        const IlluminationWindow& healthy, const CounterfactualConfig& config,
                        std::shared_ptr<const MeshRayCaster> caster = nullptr);

  // N x D draws of r under do(u), do(kind), D = registry().size(), given the pipeline's
  // history. Throws InvalidArgument for a non-finite state or torque, a zero sun direction, an
  // invalid history, or a covariance that is not finite, symmetric (to 1e-9 relative) and positive
  // semi-definite (a zero covariance is a point belief).
  Eigen::MatrixXd sample(const State& x_prev_estimate,
                         const Eigen::Matrix<double, 12, 12>& covariance,
                         const Eigen::Vector3d& torque, FaultKind kind,
                         const Eigen::Vector3d& sun, std::mt19937_64& rng,
                         const PipelineHistory& history = {});

  // One N x D matrix per hypothesis, in order, with common belief draws (see above).
  // `severities`, if not empty, holds per hypothesis either no value (the draws take their
  // severities from the prior, stratified) or one per draw in [0, 1], which draw i takes instead
  // (the Diagnoser's severity posterior, diagnoser.h); δ0's must be empty. Throws
  // InvalidArgument for a `severities` of another length than the hypotheses, a vector of other
  // than N values, a value outside [0, 1] or one given for δ0.
  std::vector<Eigen::MatrixXd> sample_all(const State& x_prev_estimate,
                                          const Eigen::Matrix<double, 12, 12>& covariance,
                                          const Eigen::Vector3d& torque,
                                          const std::vector<FaultKind>& hypotheses,
                                          const Eigen::Vector3d& sun, std::mt19937_64& rng,
                                          const PipelineHistory& history = {},
                                          const std::vector<Eigen::VectorXd>& severities = {});

  // The belief the EKF predicts after holding each torque of `torques` (body frame, N m) for one
  // frame in turn, from (x̂, P): the abduction of a frame further ahead, for predictions of a
  // control sequence (sample_all at the result under the sequence's next torque). A
  // semi-definite P gets the floor of the estimator's prediction (see the estimator).
  std::pair<State, Eigen::Matrix<double, 12, 12>> predict_belief(
      const State& x_estimate, const Eigen::Matrix<double, 12, 12>& covariance,
      const std::vector<Eigen::Vector3d>& torques) const;

  // The EKF's verdict on each draw's pose at frame k (UpdateStatus as int), one vector per
  // hypothesis of the last sample / sample_all call: the back-end's own reliability signal,
  // observed by the pipeline alongside r (FrameResult::update).
  const std::vector<Eigen::VectorXi>& last_update_statuses() const { return verdicts_; }

  // Each draw's feature count at frame k with its blur losses left random (see "The feature
  // count" above), one vector per hypothesis of the last sample / sample_all call.
  struct FeatureCount {
    int lost = 0;  // kept landmarks this draw's blur took, without a clutter match
    // Per kept landmark that the association predicts, its chance of being lost to the blur;
    // empty when the draw's count is its own (a wrong match, or no blur).
    std::vector<double> loss_probability;
  };
  const std::vector<std::vector<FeatureCount>>& last_feature_counts() const { return counts_; }
  // Each draw's expected number of stationary coincidences at frame k beyond its own throw (see
  // "The stationary detections" above), one vector of N per hypothesis of the last sample /
  // sample_all call.
  const std::vector<Eigen::VectorXd>& last_coincidence_chances() const { return coincidences_; }
  // The severity each draw took, one vector of N per hypothesis of the last sample / sample_all
  // call (zeros under δ0).
  const std::vector<Eigen::VectorXd>& last_severities() const { return severities_; }

  const LandmarkMap& map() const { return map_; }
  const PinholeCamera& camera() const { return camera_; }
  const Dynamics& dynamics() const { return dynamics_; }
  const GeometricDetectionConfig& detection() const { return pipeline_.detection; }
  const PipelineConfig& pipeline() const { return pipeline_; }
  const ReliabilityRegistry& registry() const { return registry_; }
  const IlluminationWindow& healthy_window() const { return healthy_; }
  const CounterfactualConfig& config() const { return config_; }
  // The shape model's ray caster, or null.
  const std::shared_ptr<const MeshRayCaster>& caster() const { return caster_; }
  double frame_dt() const { return config_.steps_per_frame * config_.dt; }

 private:
  // Checks the inputs, fills belief_ (N states x_{k-1}) and healthy_next_ (their x_k under u
  // without a fault) from fresh draws, and the filter's prediction for frame k.
  void draw_belief(const State& x_prev_estimate, const Eigen::Matrix<double, 12, 12>& covariance,
                   const Eigen::Vector3d& torque, const Eigen::Vector3d& sun,
                   const PipelineHistory& history, std::mt19937_64& rng);
  // N x D draws under `kind` from the current belief_ / healthy_next_.
  void evaluate(FaultKind kind, const Eigen::Vector3d& torque, const Eigen::Vector3d& sun,
                std::mt19937_64& rng, Eigen::MatrixXd& out, Eigen::VectorXi& verdicts,
                std::vector<FeatureCount>& counts, Eigen::VectorXd& coincidences,
                const Eigen::VectorXd& given, Eigen::VectorXd& severities);
  // Frame k-1 of a spinning draw `draw` (truth `spun`, turned about z_C by `drift` from the
  // belief, whose rate about z is `believed`): the draw's own projection when neither differs,
  // else spun_prev_, reprojected. Rotates `spun` by the drift.
  const ProjectedLandmarks* spin_frame_prev(std::size_t draw, State& spun, double drift,
                                            double believed, const Eigen::Vector3d& sun,
                                            const GeometricDetectionConfig& detection);
  // The expected number of the detector's stationary coincidences of the landmarks detected in
  // both frames (see "The stationary detections"), from their noise-free projections.
  double coincidence_chance(const ProjectedLandmarks& prev, const ProjectedLandmarks& next,
                            const Detections& detected_prev, const Detections& detected_next,
                            double sigma_px) const;
  // The draw's count record at k (see "The feature count"), from exposed_, whether the
  // association paired every detected landmark with its own prediction (`own`), and the
  // frame's detections and associations, clutter included.
  void record_count(bool own, const Detections& detections, const std::vector<int>& associated,
                    FeatureCount& count) const;
  // Fills candidate_ from map_ for the current belief_ / healthy_next_.
  void select_candidates(const Eigen::Vector3d& sun);
  // Fills visibility_prev_ / visibility_next_ for candidate_ from the caster, if there is one.
  void cast_visibility(const Eigen::Vector3d& mean_position, const Eigen::Vector3d& sun);
  State propagate(const State& x, const Eigen::Vector3d& wheel_torque,
                  const FaultScenario* spin) const;
  // The pipeline's association of one frame's detections with the filter's predictions (see
  // "Association"): the normal gate, and the recovery gate when the normal one leaves PnP
  // without a supported pose. Returns whether the pose is supported.
  bool associate_frame(const Detections& detections, const PredictedLandmarks& predicted,
                       std::vector<int>& associated);
  // Whether PnP on these associations would return a pose: enough correct ones (RANSAC's
  // inliers), and a share of them that supported_by_associations (pipeline.h) accepts.
  bool pose_supported(const Detections& detections, const std::vector<int>& associated) const;
  // The pipeline's estimate at frame k from the draw's detections at its true state (see the
  // estimator in the header comment). `terms`, if given, holds truth's pose-information terms
  // (pose_terms).
  State estimate_next(const ProjectedLandmarks& truth, const Detections& detections,
                      const std::vector<int>& associated, bool pose_ok,
                      const IlluminationWindow& window,
                      const Eigen::Matrix<double, 36, Eigen::Dynamic>* terms,
                      std::mt19937_64& rng, UpdateStatus& verdict);
  // pnp.h's pose_information_term of every landmark of projected_next_[draw], one column each,
  // computed on the first call after draw_belief: the hypotheses that detect at healthy_next_
  // sum them over their detections.
  const Eigen::Matrix<double, 36, Eigen::Dynamic>& pose_terms(std::size_t draw);
  // Moves the frame's detections and associations into `record`.
  void fill_record(FrameRecord& record, Detections detections, std::vector<int>& associated,
                   const State& estimate, double time_s) const;
  // Appends the association clutter of one frame to its detections and associations (see
  // above): frame k-1 (`previous` null) keeps its corners in clutter_corner_; frame k moves
  // them with the scene from `truth_prev` to `truth_next`, against the predictions' motion from
  // `previous` to `predicted`.
  void add_clutter(const PredictedLandmarks& predicted, const PredictedLandmarks* previous,
                   const State* truth_prev, const State* truth_next, Detections& detections,
                   std::vector<int>& associated, std::mt19937_64& rng);

  LandmarkMap map_;
  PinholeCamera camera_;
  Dynamics dynamics_;
  PipelineConfig pipeline_;
  ReliabilityRegistry registry_;
  IlluminationWindow healthy_;
  CounterfactualConfig config_;
  std::shared_ptr<const MeshRayCaster> caster_;

  // Reused buffers (see "Cost and threads").
  LandmarkMap candidate_;
  std::vector<State> belief_;
  std::vector<State> healthy_next_;
  // The fault-independent half of the detection at belief_ and healthy_next_ (detection.h).
  std::vector<ProjectedLandmarks> projected_prev_;
  std::vector<ProjectedLandmarks> projected_next_;
  ProjectedLandmarks spun_prev_, spun_next_;  // δ1's own geometry, per draw
  std::vector<Eigen::Matrix<double, 36, Eigen::Dynamic>> pose_terms_;  // see pose_terms
  std::vector<char> pose_terms_ready_;
  // The mesh's answers for candidate_ at frames k-1 and k, shared by every draw; empty without a
  // caster.
  MeshVisibility visibility_prev_;
  MeshVisibility visibility_next_;
  // The filter at k-1 and its prediction for k (see the estimator).
  State estimate_prev_ = State::Zero();
  State prior_next_ = State::Zero();
  Eigen::Matrix<double, 12, 12> prior_covariance_ = Eigen::Matrix<double, 12, 12>::Identity();
  int consecutive_rejections_ = 0;
  int frames_since_correction_ = 0;
  double clutter_density_ = 0.0;      // ρ, the pipeline's unmatched detections per px² at k-1
  double clutter_probability_ = 0.0;  // a predicted landmark's chance of a clutter match
  // The association's predictions of candidate_ at the filter's states of k-1 and k, and the
  // draws' associations (per detection, a candidate index or -1).
  PredictedLandmarks association_prev_;
  PredictedLandmarks association_next_;
  std::vector<int> associated_prev_, associated_next_, wide_associated_, matched_ids_;
  // Frame k-1's clutter corners by candidate index (NaN: none), and the indices that hold one.
  std::vector<Eigen::Vector2d> clutter_corner_;
  std::vector<int> clutter_ids_;
  Eigen::Matrix<double, Eigen::Dynamic, 3> pose_points_;  // the detected landmarks' p_C
  std::vector<Eigen::VectorXi> verdicts_;
  std::vector<std::vector<FeatureCount>> counts_;
  std::vector<Eigen::VectorXd> coincidences_;
  std::vector<Eigen::VectorXd> severities_;
  double stationary_tolerance_px_ = 0.0;  // the registry's stationary-pixels test's; 0: none
  BlurExposed exposed_;  // the kept landmarks of the draw's frame k
  FrameRecord records_[2];
  std::vector<const FrameRecord*> window_;
};

}  // namespace cffdi
