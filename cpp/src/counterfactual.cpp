#include "cffdi/counterfactual.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>
#include <utility>

#include "cffdi/error.h"

namespace cffdi {

namespace {

using Covariance = Eigen::Matrix<double, 12, 12>;

// A square root L (L L^T = P) of a symmetric positive semi-definite covariance. Cholesky first
// (the usual, strictly positive-definite EKF covariance); a semi-definite P, such as the point
// belief P = 0 or a filter that is certain of some block, falls back to the eigen-decomposition.
Covariance covariance_root(const Covariance& p, const char* name) {
  CFFDI_CHECK(p.allFinite(), name << " contains NaN or infinity");
  const double scale = std::max(1.0, p.cwiseAbs().maxCoeff());
  CFFDI_CHECK((p - p.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * scale,
              name << " must be symmetric (to 1e-9 relative)");
  const Covariance sym = 0.5 * (p + p.transpose());
  const Eigen::LLT<Covariance> llt(sym);
  if (llt.info() == Eigen::Success) return llt.matrixL();
  const Eigen::SelfAdjointEigenSolver<Covariance> eig(sym);
  const auto& lambda = eig.eigenvalues();
  // Round-off makes the zero eigenvalues of a semi-definite P slightly negative; a clearly
  // negative one is a caller's error.
  CFFDI_CHECK(lambda.minCoeff() >= -1e-12 * scale,
              name << " must be positive semi-definite, its smallest eigenvalue is "
                  << lambda.minCoeff());
  return eig.eigenvectors() * lambda.cwiseMax(0.0).cwiseSqrt().asDiagonal();
}

}  // namespace

void CounterfactualConfig::validate() const {
  CFFDI_CHECK(samples >= 1, "samples must be >= 1, got " << samples);
  CFFDI_CHECK(steps_per_frame >= 1, "steps_per_frame must be >= 1, got " << steps_per_frame);
  CFFDI_CHECK(std::isfinite(dt) && dt > 0.0, "dt must be positive and finite, got " << dt);
  CFFDI_CHECK(std::isfinite(severity_low) && std::isfinite(severity_high) &&
                  severity_low >= 0.0 && severity_high <= 1.0,
              "the severity prior [severity_low, severity_high] must lie in [0, 1], got ["
                  << severity_low << ", " << severity_high << "]");
  CFFDI_CHECK(severity_low <= severity_high,
              "the severity prior is empty: severity_low " << severity_low
                                                           << " > severity_high " << severity_high);
  CFFDI_CHECK(severity_high > 0.0,
              "the severity prior [0, 0] holds no fault: severity_high must be > 0");
}

CounterfactualSampler::CounterfactualSampler(LandmarkMap map, const PinholeCamera& camera,
                                             const Dynamics& dynamics,
                                             const PipelineConfig& pipeline,
                                             ReliabilityRegistry registry,
                                             const IlluminationWindow& healthy,
                                             const CounterfactualConfig& config,
                                             std::shared_ptr<const MeshRayCaster> caster)
    : map_(std::move(map)),
      camera_(camera),
      dynamics_(dynamics),
      pipeline_(pipeline),
      registry_(std::move(registry)),
      healthy_(healthy),
      config_(config),
      caster_(std::move(caster)) {
  config_.validate();
  // The belief is of frame k-1 and the prediction gives frame k: the model is the paper's W = 2.
  CFFDI_CHECK(registry_.window() == 2,
              "the counterfactual model samples windows of 2 frames [x_{k-1}, x_k], the "
              "registry's window is "
                  << registry_.window());
  CFFDI_CHECK(registry_.size() >= 1, "the reliability registry has no tests");
  if (const auto stationary = registry_.stationary_pixels()) {
    stationary_tolerance_px_ = stationary->tolerance_px;
  }
  CFFDI_CHECK(map_.size() >= 1, "the landmark map is empty");
  CFFDI_CHECK(std::isfinite(healthy_.low) && std::isfinite(healthy_.high) &&
                  healthy_.low < healthy_.high,
              "the healthy illumination window must be finite with low < high, got ["
                  << healthy_.low << ", " << healthy_.high << "]");
  CFFDI_CHECK(pipeline_.pnp.min_inliers >= 1,
              "pnp.min_inliers must be >= 1, got " << pipeline_.pnp.min_inliers);
  CFFDI_CHECK(std::isfinite(pipeline_.pnp.pixel_sigma_px) && pipeline_.pnp.pixel_sigma_px > 0.0,
              "pnp.pixel_sigma_px must be positive and finite, got "
                  << pipeline_.pnp.pixel_sigma_px);
  // The filter's own checks, once, instead of at the first FDI step.
  Ekf check(dynamics_, pipeline_.ekf);
  const auto n = static_cast<std::size_t>(config_.samples);
  belief_.resize(n);
  healthy_next_.resize(n);
  projected_prev_.resize(n);
  projected_next_.resize(n);
  pose_terms_.resize(n);
  pose_terms_ready_.assign(n, 0);
  pose_points_.resize(map_.size(), 3);
  window_.resize(2);
}

State CounterfactualSampler::propagate(const State& x, const Eigen::Vector3d& wheel_torque,
                                       const FaultScenario* spin) const {
  State y = x;
  if (spin == nullptr) {
    for (int s = 0; s < config_.steps_per_frame; ++s) y = dynamics_.step(y, wheel_torque, config_.dt);
    return y;
  }
  // The wheels' actual torque, saturated, is what the disturbance cancels (as in the truth).
  const Eigen::Vector3d u = dynamics_.saturate(wheel_torque);
  const Eigen::Matrix3d& inertia = dynamics_.spacecraft().inertia_kg_m2;
  const StateTangent no_noise = StateTangent::Zero();
  for (int s = 0; s < config_.steps_per_frame; ++s) {
    const Eigen::Vector3d tau = dynamic_scene_torque(*spin, y.segment<3>(kRate), u, inertia);
    y = dynamics_.step(y, u, config_.dt, no_noise, tau);
  }
  return y;
}

void CounterfactualSampler::fill_record(FrameRecord& record, Detections detections,
                                        std::vector<int>& associated, const State& estimate,
                                        double time_s) const {
  record.time_s = time_s;
  record.estimate = estimate;
  record.pixels = std::move(detections.pixels);
  record.landmarks.swap(associated);
  record.pose_status = PoseStatus::Ok;
}

bool CounterfactualSampler::pose_supported(const Detections& detections,
                                           const std::vector<int>& associated) const {
  int matched = 0;
  int correct = 0;
  for (std::size_t j = 0; j < associated.size(); ++j) {
    if (associated[j] < 0) continue;
    ++matched;
    if (associated[j] == detections.truth_landmark[j]) ++correct;
  }
  return correct >= pipeline_.pnp.min_inliers && supported_by_associations(correct, matched);
}

bool CounterfactualSampler::associate_frame(const Detections& detections,
                                            const PredictedLandmarks& predicted,
                                            std::vector<int>& associated) {
  const double gate = pipeline_.association.gate_px;
  if (predicted.associate_own(detections.pixels, detections.truth_landmark, gate, associated)) {
    if (pose_supported(detections, associated)) return true;
    // Without detections of no landmark the wider gate pairs the same; a spurious one far from
    // every prediction at this gate may be near one at the wider gate.
    const auto& own = detections.truth_landmark;
    if (std::find(own.begin(), own.end(), -1) == own.end()) return false;
  } else {
    predicted.associate(detections.pixels, gate, associated);
    if (pose_supported(detections, associated)) return true;
  }
  if (pipeline_.recovery.gate_px <= pipeline_.association.gate_px) return false;
  predicted.associate(detections.pixels, pipeline_.recovery.gate_px, wide_associated_);
  if (!pose_supported(detections, wide_associated_)) return false;
  associated.swap(wide_associated_);
  return true;
}

void CounterfactualSampler::add_clutter(const PredictedLandmarks& predicted,
                                        const PredictedLandmarks* previous,
                                        const State* truth_prev, const State* truth_next,
                                        Detections& detections, std::vector<int>& associated,
                                        std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_real_distribution<double> symmetric(-1.0, 1.0);
  const double gate = pipeline_.association.gate_px;
  const bool first = previous == nullptr;
  const Eigen::Vector2d none = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  if (clutter_corner_.size() != static_cast<std::size_t>(candidate_.size())) {
    clutter_corner_.assign(static_cast<std::size_t>(candidate_.size()), none);
    clutter_ids_.clear();
  }
  if (first) {
    for (const int id : clutter_ids_) clutter_corner_[static_cast<std::size_t>(id)] = none;
    clutter_ids_.clear();
  }
  Eigen::Matrix3d dcm_prev, dcm_next;
  if (!first) {
    dcm_prev = quat_to_dcm(quat_normalize(truth_prev->segment<4>(kAttitude)));
    dcm_next = quat_to_dcm(quat_normalize(truth_next->segment<4>(kAttitude)));
  }
  // The chance that a corner falls in the part of a gate the gate did not cover at k-1, when
  // the prediction has moved by `relative` against the scene: the whole gate for a landmark
  // just predicted or a motion of two gates, nothing for a prediction that follows the scene.
  const double gate_area = M_PI * gate * gate;
  const auto new_corner_probability = [&](const Eigen::Vector2d& relative) {
    const double d = relative.norm();
    if (!(d < 2.0 * gate)) return clutter_probability_;
    const double overlap = 2.0 * gate * gate * std::acos(d / (2.0 * gate)) -
                           0.5 * d * std::sqrt(4.0 * gate * gate - d * d);
    return -std::expm1(-clutter_density_ * (gate_area - overlap));
  };
  // The image motion of landmark `id` from the draw's k-1 to its k (NaN behind the camera).
  const auto scene_motion = [&](int id) -> Eigen::Vector2d {
    const Eigen::Vector3d q = candidate_.points.row(id).transpose();
    const Eigen::Vector3d a = dcm_prev * (q - truth_prev->segment<3>(kPosition));
    const Eigen::Vector3d b = dcm_next * (q - truth_next->segment<3>(kPosition));
    if (a.z() <= 0.0 || b.z() <= 0.0) return none;
    return camera_.project(b) - camera_.project(a);
  };
  std::vector<Eigen::Vector2d> pixels;
  std::vector<int> ids;
  matched_ids_.clear();
  for (const int id : associated) {
    if (id >= 0) matched_ids_.push_back(id);
  }
  std::sort(matched_ids_.begin(), matched_ids_.end());
  for (const PredictedLandmarks::Point& p : predicted.predictions()) {
    if (std::binary_search(matched_ids_.begin(), matched_ids_.end(), p.id)) continue;
    const Eigen::Vector2d prediction(p.u, p.v);
    const auto slot = static_cast<std::size_t>(p.id);
    double chance = clutter_probability_;
    if (!first) {
      const Eigen::Vector2d motion = scene_motion(p.id);
      // A NaN motion (behind the camera, or a landmark not predicted at k-1) keeps no corner
      // and gives the whole gate's chance.
      if (clutter_corner_[slot].allFinite()) {
        const Eigen::Vector2d moved = clutter_corner_[slot] + motion;
        if ((moved - prediction).norm() <= gate) {
          pixels.push_back(moved);
          ids.push_back(p.id);
          continue;
        }
      }
      chance = new_corner_probability(motion - (prediction - previous->pixel(p.id)));
    }
    if (unit(rng) >= chance) continue;
    Eigen::Vector2d offset;
    do {
      offset = {symmetric(rng), symmetric(rng)};
    } while (offset.squaredNorm() > 1.0);
    pixels.push_back(prediction + gate * offset);
    ids.push_back(p.id);
    if (first) {
      clutter_corner_[slot] = pixels.back();
      clutter_ids_.push_back(p.id);
    }
  }
  if (ids.empty()) return;
  const Eigen::Index n = detections.pixels.rows();
  detections.pixels.conservativeResize(n + static_cast<Eigen::Index>(ids.size()), 2);
  for (std::size_t j = 0; j < ids.size(); ++j) {
    detections.pixels.row(n + static_cast<Eigen::Index>(j)) = pixels[j].transpose();
    detections.truth_landmark.push_back(-1);
    associated.push_back(ids[j]);
  }
}

void CounterfactualSampler::select_candidates(const Eigen::Vector3d& sun) {
  // The bounding ball of every camera position the draws use.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < belief_.size(); ++i) {
    centre += belief_[i].segment<3>(kPosition) + healthy_next_[i].segment<3>(kPosition);
  }
  centre /= 2.0 * static_cast<double>(belief_.size());
  double radius = 0.0;
  for (std::size_t i = 0; i < belief_.size(); ++i) {
    radius = std::max({radius, (belief_[i].segment<3>(kPosition) - centre).norm(),
                       (healthy_next_[i].segment<3>(kPosition) - centre).norm()});
  }
  const double cos_max = std::cos(pipeline_.detection.max_view_angle_rad);
  const double predicted_cos_max = std::cos(pipeline_.association.max_view_angle_rad);
  const double brightness_scale = pipeline_.detection.gain / 255.0;
  // The landmarks the association predicts at the filter's states, whatever their light, so
  // that the model pairs the draws' detections with the very predictions the pipeline would
  // (a dark landmark's prediction takes a blurred or drifted detection's match).
  const State* const filter_states[] = {&estimate_prev_, &prior_next_};
  Eigen::Matrix3d filter_dcm[2];
  for (int f = 0; f < 2; ++f) {
    filter_dcm[f] = quat_to_dcm(quat_normalize(filter_states[f]->segment<4>(kAttitude)));
  }
  const auto predicted_by_filter = [&](Eigen::Index i) {
    const Eigen::Vector3d q = map_.points.row(i).transpose();
    const Eigen::Vector3d normal = map_.normals.row(i).transpose();
    for (int f = 0; f < 2; ++f) {
      const Eigen::Vector3d d = q - filter_states[f]->segment<3>(kPosition);
      if (faces_camera(normal, d, predicted_cos_max) && camera_.in_fov(filter_dcm[f] * d)) {
        return true;
      }
    }
    return false;
  };
  const Eigen::Vector3d sun_unit = sun.normalized();
  // Margins far above round-off, so that a landmark the detection would keep is never dropped
  // for a last-bit difference in the same formula.
  constexpr double kMargin = 1e-9;
  std::vector<Eigen::Index> keep;
  keep.reserve(static_cast<std::size_t>(map_.size()));
  for (Eigen::Index i = 0; i < map_.size(); ++i) {
    const Eigen::Vector3d normal = map_.normals.row(i).transpose();
    const double b = brightness_scale * map_.albedo[i] * std::max(0.0, normal.dot(sun_unit));
    if (predicted_by_filter(i)) {
      keep.push_back(i);
      continue;
    }
    if (clutter_probability_ == 0.0 && b < healthy_.low - kMargin) continue;
    // For |p - c| <= R, the unit vector from q_i to p moves by at most 2 R / |c - q_i|, so
    // n · (p - q) / |p - q| stays below cos_max for every such p when this bound does.
    const Eigen::Vector3d to_centre = centre - map_.points.row(i).transpose();
    const double dist = to_centre.norm();
    if (dist > radius) {
      const double facing = normal.dot(to_centre) / dist;
      if (facing + 2.0 * radius / (dist - radius) + kMargin <= cos_max) continue;
    }
    keep.push_back(i);
  }
  const auto n = static_cast<Eigen::Index>(keep.size());
  candidate_.points.resize(n, 3);
  candidate_.normals.resize(n, 3);
  candidate_.albedo.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Index i = keep[static_cast<std::size_t>(k)];
    candidate_.points.row(k) = map_.points.row(i);
    candidate_.normals.row(k) = map_.normals.row(i);
    candidate_.albedo[k] = map_.albedo[i];
  }
}

void CounterfactualSampler::draw_belief(const State& x_prev_estimate, const Covariance& covariance,
                                        const Eigen::Vector3d& torque,
                                        const Eigen::Vector3d& sun,
                                        const PipelineHistory& history, std::mt19937_64& rng) {
  CFFDI_CHECK(x_prev_estimate.allFinite(), "x_prev_estimate contains NaN or infinity");
  CFFDI_CHECK(torque.allFinite(), "torque contains NaN or infinity");
  CFFDI_CHECK(sun.allFinite() && sun.norm() > 0.0, "sun direction must be finite and non-zero");
  history.validate();
  State mean = x_prev_estimate;
  mean.segment<4>(kAttitude) = quat_normalize(mean.segment<4>(kAttitude));
  // Checked whichever covariance spreads the draws: the filter's sets the emulated gain and gate.
  const Covariance filter_root = covariance_root(covariance, "covariance");
  // The truth lies about the estimate by the estimate's error, which the filter's covariance
  // overstates after a restart (PipelineHistory::error_covariance).
  const Covariance root = history.error_covariance
                              ? covariance_root(*history.error_covariance, "error_covariance")
                              : filter_root;
  estimate_prev_ = mean;
  consecutive_rejections_ = history.consecutive_rejections;
  frames_since_correction_ = history.frames_since_correction;
  const double gate = pipeline_.association.gate_px;
  clutter_density_ = history.clutter_density_per_px2;
  clutter_probability_ = -std::expm1(-clutter_density_ * M_PI * gate * gate);
  std::tie(prior_next_, prior_covariance_) = predict_belief(mean, covariance, {torque});
  std::normal_distribution<double> normal(0.0, 1.0);
  StateTangent xi;
  for (std::size_t i = 0; i < belief_.size(); ++i) {
    for (int d = 0; d < 12; ++d) xi[d] = normal(rng);
    belief_[i] = state_plus(mean, root * xi);
    healthy_next_[i] = propagate(belief_[i], torque, nullptr);
  }
  select_candidates(sun);
  association_prev_ = PredictedLandmarks(candidate_, camera_, estimate_prev_, pipeline_.association);
  association_next_ = PredictedLandmarks(candidate_, camera_, prior_next_, pipeline_.association);
  cast_visibility(mean.segment<3>(kPosition), sun);
  // Every hypothesis but δ1 detects at these very states: their geometry is computed once.
  std::fill(pose_terms_ready_.begin(), pose_terms_ready_.end(), 0);
  const GeometricDetectionConfig& detection = pipeline_.detection;
  for (std::size_t i = 0; i < belief_.size(); ++i) {
    project_landmarks(candidate_, camera_, belief_[i], sun, detection, projected_prev_[i],
                      visibility_prev_);
    project_landmarks(candidate_, camera_, healthy_next_[i], sun, detection, projected_next_[i],
                      visibility_next_);
  }
}

void CounterfactualSampler::cast_visibility(const Eigen::Vector3d& mean_position,
                                            const Eigen::Vector3d& sun) {
  if (!caster_) return;
  // δ1's spin turns the camera, not its path, so these positions hold under every hypothesis.
  Eigen::Vector3d next_position = Eigen::Vector3d::Zero();
  for (const State& x : healthy_next_) next_position += x.segment<3>(kPosition);
  next_position /= static_cast<double>(healthy_next_.size());
  caster_->occluded_from(candidate_.points, candidate_.normals, mean_position,
                         visibility_prev_.occluded);
  caster_->occluded_from(candidate_.points, candidate_.normals, next_position,
                         visibility_next_.occluded);
  caster_->shadowed(candidate_.points, candidate_.normals, sun, visibility_prev_.shadowed);
  visibility_next_.shadowed = visibility_prev_.shadowed;
}

std::pair<State, Covariance> CounterfactualSampler::predict_belief(
    const State& x_estimate, const Covariance& covariance,
    const std::vector<Eigen::Vector3d>& torques) const {
  CFFDI_CHECK(x_estimate.allFinite(), "x_estimate contains NaN or infinity");
  for (const auto& u : torques) CFFDI_CHECK(u.allFinite(), "torques contain NaN or infinity");
  // The filter needs a positive-definite P; a semi-definite belief (a point belief, or one
  // certain of a block) gets a floor far below any real uncertainty on its diagonal.
  Covariance p = 0.5 * (covariance + covariance.transpose());
  if (Eigen::LLT<Covariance>(p).info() != Eigen::Success) p.diagonal().array() += 1e-12;
  Ekf filter(dynamics_, pipeline_.ekf);
  filter.initialize(x_estimate, p);
  for (const auto& u : torques) {
    for (int s = 0; s < config_.steps_per_frame; ++s) filter.predict(u, config_.dt);
  }
  return {filter.state(), filter.covariance()};
}

const Eigen::Matrix<double, 36, Eigen::Dynamic>& CounterfactualSampler::pose_terms(
    std::size_t draw) {
  Eigen::Matrix<double, 36, Eigen::Dynamic>& terms = pose_terms_[draw];
  if (pose_terms_ready_[draw]) return terms;
  const ProjectedLandmarks& projected = projected_next_[draw];
  const Eigen::Matrix3d dcm =
      quat_to_dcm(quat_normalize(projected.state.segment<4>(kAttitude)));
  const auto n = static_cast<Eigen::Index>(projected.ids.size());
  terms.resize(36, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    Eigen::Map<Eigen::Matrix<double, 6, 6>>(terms.col(k).data()) =
        pose_information_term(projected.camera_points.row(k).transpose(), dcm, camera_);
  }
  pose_terms_ready_[draw] = 1;
  return terms;
}

State CounterfactualSampler::estimate_next(const ProjectedLandmarks& truth,
                                           const Detections& detections,
                                           const std::vector<int>& associated, bool pose_ok,
                                           const IlluminationWindow& window,
                                           const Eigen::Matrix<double, 36, Eigen::Dynamic>* terms,
                                           std::mt19937_64& rng, UpdateStatus& verdict) {
  verdict = UpdateStatus::Skipped;
  if (!pose_ok) return prior_next_;
  // The pose rests on the correctly associated landmarks (RANSAC's inliers); detections of
  // landmarks come first, in the increasing order of truth.ids (detection.h), so one walk finds
  // their camera-frame points.
  Eigen::Index n = 0;
  std::size_t row = 0;
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();
  for (std::size_t j = 0; j < detections.truth_landmark.size(); ++j) {
    const int id = detections.truth_landmark[j];
    if (id < 0 || associated[j] != id) continue;
    while (row < truth.ids.size() && truth.ids[row] != id) ++row;
    if (row == truth.ids.size()) break;
    const auto r = static_cast<Eigen::Index>(row);
    pose_points_.row(n++) = truth.camera_points.row(r);
    // Summed in detection order, as pose_information sums its points.
    if (terms != nullptr) {
      information += Eigen::Map<const Eigen::Matrix<double, 6, 6>>(terms->col(r).data());
    }
  }
  const PnpConfig& pnp = pipeline_.pnp;
  if (n < pnp.min_inliers) return prior_next_;
  const State& x = truth.state;
  const auto points = pose_points_.topRows(n);
  if (terms == nullptr) {
    const Eigen::Matrix3d dcm = quat_to_dcm(quat_normalize(x.segment<4>(kAttitude)));
    information = pose_information(points, dcm, camera_, pnp.pixel_sigma_px);
  } else {
    information /= pnp.pixel_sigma_px * pnp.pixel_sigma_px;
  }
  PoseEstimate pose;
  if (!pose_covariance(information, points, pose.covariance)) return prior_next_;
  const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(pose.covariance);
  if (llt.info() != Eigen::Success) return prior_next_;
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Matrix<double, 6, 1> eta;
  for (int d = 0; d < 6; ++d) eta[d] = normal(rng);
  const double sigma_ratio =
      pipeline_.detection.localisation_noise_px(window.low, window.high) / pnp.pixel_sigma_px;
  const Eigen::Matrix<double, 6, 1> error =
      sigma_ratio * Eigen::Matrix<double, 6, 1>(llt.matrixL() * eta);
  pose.status = PoseStatus::Ok;
  pose.position = x.segment<3>(kPosition) + error.head<3>();
  pose.attitude = quat_multiply(quat_normalize(x.segment<4>(kAttitude)), quat_exp(error.tail<3>()));
  const PoseCorrection update =
      correct_with_pose(prior_next_, prior_covariance_, pose, pipeline_.ekf.gate_chi2);
  verdict = update.status;
  if (update.status == UpdateStatus::Rejected &&
      consecutive_rejections_ + 1 >= pipeline_.recovery.max_rejections) {
    return make_state(pose.position, prior_next_.segment<3>(kVelocity), pose.attitude,
                      prior_next_.segment<3>(kRate));
  }
  return update.state;
}

void CounterfactualSampler::record_count(bool own, const Detections& detections,
                                         const std::vector<int>& associated,
                                         FeatureCount& count) const {
  count.lost = 0;
  count.loss_probability.clear();
  if (!own) return;
  // Every detected landmark went to its own prediction. A kept landmark that the association
  // does not predict is never associated, blurred or not: only the predicted ones' odds count.
  std::vector<double>& odds = count.loss_probability;
  int predicted = 0;
  for (std::size_t k = 0; k < exposed_.ids.size(); ++k) {
    if (!association_next_.pixel(exposed_.ids[k]).allFinite()) continue;
    ++predicted;
    odds.push_back(exposed_.loss_probability[k]);
  }
  if (std::all_of(odds.begin(), odds.end(), [](double q) { return q == 0.0; })) {
    odds.clear();
    return;
  }
  // A predicted landmark the blur took counts only when no clutter or spurious detection took
  // its place (exposed_.ids is in increasing order).
  int detected = 0;
  int replaced = 0;
  for (std::size_t j = 0; j < detections.truth_landmark.size(); ++j) {
    if (detections.truth_landmark[j] >= 0) {
      ++detected;
    } else if (associated[j] >= 0 && std::binary_search(exposed_.ids.begin(), exposed_.ids.end(),
                                                        associated[j])) {
      ++replaced;
    }
  }
  count.lost = predicted - detected - replaced;
}

double CounterfactualSampler::coincidence_chance(const ProjectedLandmarks& prev,
                                                 const ProjectedLandmarks& next,
                                                 const Detections& detected_prev,
                                                 const Detections& detected_next,
                                                 double sigma_px) const {
  if (!(sigma_px > 0.0)) return 0.0;
  // The difference of two detections is N(d, 2 σ² I): its density at 0 times the disc's area.
  const double variance = 2.0 * sigma_px * sigma_px;
  const double tol = stationary_tolerance_px_;
  const double peak = tol * tol / (2.0 * variance);
  // Detected landmarks come in projected order (increasing id), spurious ones (-1) after, so
  // one merge walks the detections of both frames and the rows of both projections.
  const auto row = [](const ProjectedLandmarks& p, int id, std::size_t& from) -> Eigen::Index {
    while (from < p.ids.size() && p.ids[from] < id) ++from;
    return from < p.ids.size() && p.ids[from] == id ? static_cast<Eigen::Index>(from) : -1;
  };
  double chance = 0.0;
  std::size_t j = 0, row_prev = 0, row_next = 0;
  const std::vector<int>& before = detected_prev.truth_landmark;
  for (const int id : detected_next.truth_landmark) {
    if (id < 0) continue;
    while (j < before.size() && before[j] >= 0 && before[j] < id) ++j;
    if (j >= before.size() || before[j] != id) continue;
    const Eigen::Index a = row(prev, id, row_prev);
    const Eigen::Index b = row(next, id, row_next);
    if (a < 0 || b < 0) continue;
    const double d2 = (next.pixels.row(b) - prev.pixels.row(a)).squaredNorm();
    chance += peak * std::exp(-0.5 * d2 / variance);
  }
  return chance;
}

const ProjectedLandmarks* CounterfactualSampler::spin_frame_prev(
    std::size_t draw, State& spun, double drift, double believed, const Eigen::Vector3d& sun,
    const GeometricDetectionConfig& detection) {
  if (drift != 0.0) {
    spun.segment<4>(kAttitude) = quat_multiply(quat_normalize(spun.segment<4>(kAttitude)),
                                               quat_exp(Eigen::Vector3d(0.0, 0.0, drift)));
    project_landmarks(candidate_, camera_, spun, sun, detection, spun_prev_, visibility_prev_);
    return &spun_prev_;
  }
  if (spun[kRate + 2] != believed) {
    // The spin changes the rate at k-1 alone: the geometry of frame k-1 is the draw's, and
    // when the filter has learned the spin, so is its blur.
    spun_prev_ = projected_prev_[draw];
    set_projected_rate(spun_prev_, spun, camera_, detection);
    return &spun_prev_;
  }
  return &projected_prev_[draw];
}

void CounterfactualSampler::evaluate(FaultKind kind, const Eigen::Vector3d& torque,
                                     const Eigen::Vector3d& sun, std::mt19937_64& rng,
                                     Eigen::MatrixXd& out, Eigen::VectorXi& verdicts,
                                     std::vector<FeatureCount>& counts,
                                     Eigen::VectorXd& coincidences, const Eigen::VectorXd& given,
                                     Eigen::VectorXd& severities) {
  const int n = config_.samples;
  const ReliabilityContext context{&candidate_, &camera_};
  // Set here rather than once, so that a copied sampler reads its own records.
  window_[0] = &records_[0];
  window_[1] = &records_[1];
  const GeometricDetectionConfig& detection = pipeline_.detection;
  const double t1 = frame_dt();
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double severity_span = config_.severity_high - config_.severity_low;
  // The spins δ1 can drive over the whole severity prior: a believed rate in this range is one
  // the fault holds at some severity, whatever severity a draw takes (the severity is a
  // nuisance; the filter's rate says which spin it would be).
  const double slowest_spin = kSlowestSpinFraction * config_.severity_low * kSevereSpinRate;
  const double fastest_spin = config_.severity_high * kSevereSpinRate;
  out.resize(n, registry_.size());
  verdicts.resize(n);
  counts.resize(static_cast<std::size_t>(n));
  coincidences.setZero(n);
  severities.setZero(n);
  for (int i = 0; i < n; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    const double severity =
        kind == FaultKind::None ? 0.0
        : given.size() > 0      ? given[i]
                                : config_.severity_low + severity_span *
                                                             (static_cast<double>(i) + unit(rng)) /
                                                             static_cast<double>(n);
    severities[i] = severity;
    const FaultScenario fault = sample_fault_scenario(kind, severity, camera_, healthy_, rng);
    const ProjectedLandmarks* prev = &projected_prev_[iu];
    const ProjectedLandmarks* next = &projected_next_[iu];
    Detections detected_prev;
    bool prev_detected = false;  // detected_prev and associated_prev_ already hold frame k-1
    if (fault.kind == FaultKind::DynamicScene && fault.severity > 0.0) {
      State spun = belief_[iu];
      const double believed = spun[kRate + 2];
      double drift = 0.0;  // rad about z_C between the truth and the estimate at k-1
      FaultScenario drive = fault;
      // A believed rate beyond the slowest spin came from the poses of the spinning scene: it
      // turns the way the spin does.
      if (std::abs(believed) >= slowest_spin) {
        drive.spin_rate_rad_s = std::copysign(drive.spin_rate_rad_s, believed);
      }
      bool learned = std::abs(believed) >= slowest_spin && std::abs(believed) <= fastest_spin &&
                     unit(rng) < kSpinLearnedProbability;
      if (learned && frames_since_correction_ > 0) {
        // A learned spin keeps the truth on the estimate, so frame k-1 corrected the filter
        // unless its detections left PnP without a supported pose: when the pipeline reports
        // k-1 uncorrected, a learned draw whose k-1 detections support one contradicts it, and
        // the spin is still building up instead.
        detected_prev = detect_projected(*prev, camera_, detection, fault, rng);
        learned = !associate_frame(detected_prev, association_prev_, associated_prev_);
        prev_detected = learned;
      }
      if (learned) {
        // The filter has learned the spin already: the disturbance holds the believed rate, which
        // must then be one the fault can drive.
        drive.spin_rate_rad_s = believed;
      } else {
        // At the filter's last correction the rate had gone a fraction of the way from the
        // belief's towards ω_s; since, the disturbance has driven it on, and the truth has turned
        // away from the estimate by the rate it lagged, over that time. When the pipeline
        // reports every frame since its last correction without a pose (no rejection among
        // them), a draw whose k-1 detections support one contradicts it and is drawn again
        // (the last of kUncorrectedDraws stands); a drifted truth's pose may have been rejected.
        const double spin = drive.spin_rate_rad_s;
        const int draws =
            frames_since_correction_ > 0 && consecutive_rejections_ == 0 ? kUncorrectedDraws : 1;
        for (int attempt = 0; attempt < draws; ++attempt) {
          spun = belief_[iu];
          drift = 0.0;
          const double fraction = unit(rng);
          const double start = believed + fraction * (spin - believed);
          spun[kRate + 2] = start;
          if (frames_since_correction_ > 0 && std::abs(believed) >= slowest_spin) {
            // A filter that has learned part of the spin says that the spin was there at its
            // last correction.
            const double elapsed = frame_dt() * frames_since_correction_;
            const double decay = std::exp(-elapsed / kSpinTimeConstant);
            spun[kRate + 2] = spin + (start - spin) * decay;
            drift =
                (spin - believed) * elapsed + (start - spin) * kSpinTimeConstant * (1.0 - decay);
          } else if (frames_since_correction_ > 0) {
            // A slower belief leaves the onset anywhere: the rate at k-1 has gone `fraction`
            // of the way since it, e = -τ ln(1 - fraction) ago, and the part of that spin-up
            // since the last correction, which put the estimate on the truth, turned the truth
            // away.
            const double since_onset = -kSpinTimeConstant * std::log1p(-fraction);
            const double uncorrected = frame_dt() * frames_since_correction_;
            const double corrected_until = std::max(0.0, since_onset - uncorrected);
            drift = (spin - believed) *
                    ((since_onset - corrected_until) -
                     kSpinTimeConstant * (std::exp(-corrected_until / kSpinTimeConstant) -
                                          std::exp(-since_onset / kSpinTimeConstant)));
          }
          if (frames_since_correction_ == 0) break;
          prev = spin_frame_prev(iu, spun, drift, believed, sun, detection);
          detected_prev = detect_projected(*prev, camera_, detection, fault, rng);
          prev_detected = true;
          if (!associate_frame(detected_prev, association_prev_, associated_prev_)) break;
        }
      }
      if (!prev_detected) prev = spin_frame_prev(iu, spun, drift, believed, sun, detection);
      project_landmarks(candidate_, camera_, propagate(spun, torque, &drive), sun, detection,
                        spun_next_, visibility_next_);
      next = &spun_next_;
    }
    if (!prev_detected) detected_prev = detect_projected(*prev, camera_, detection, fault, rng);
    Detections detected_next = detect_projected(*next, camera_, detection, fault, rng, &exposed_);
    if (stationary_tolerance_px_ > 0.0) {
      coincidences[i] = coincidence_chance(
          *prev, *next, detected_prev, detected_next,
          detection.localisation_noise_px(fault.window.low, fault.window.high));
    }
    if (!prev_detected) associate_frame(detected_prev, association_prev_, associated_prev_);
    const bool pose_ok = associate_frame(detected_next, association_next_, associated_next_);
    UpdateStatus verdict = UpdateStatus::Skipped;
    const State estimate = estimate_next(
        *next, detected_next, associated_next_, pose_ok, fault.window,
        next == &projected_next_[iu] ? &pose_terms(iu) : nullptr, rng, verdict);
    verdicts[i] = static_cast<int>(verdict);
    // Before the clutter joins: whether every detected landmark went to its own prediction.
    const bool own = std::equal(detected_next.truth_landmark.begin(),
                                detected_next.truth_landmark.end(), associated_next_.begin(),
                                [](int truth, int match) { return truth < 0 || truth == match; });
    if (clutter_probability_ > 0.0) {
      add_clutter(association_prev_, nullptr, nullptr, nullptr, detected_prev, associated_prev_,
                  rng);
      add_clutter(association_next_, &association_prev_, &prev->state, &next->state,
                  detected_next, associated_next_, rng);
    }
    fill_record(records_[0], std::move(detected_prev), associated_prev_, estimate_prev_, 0.0);
    record_count(own, detected_next, associated_next_, counts[iu]);
    fill_record(records_[1], std::move(detected_next), associated_next_, estimate, t1);
    out.row(i) = registry_.evaluate(window_, context).transpose();
  }
}

Eigen::MatrixXd CounterfactualSampler::sample(const State& x_prev_estimate,
                                              const Covariance& covariance,
                                              const Eigen::Vector3d& torque, FaultKind kind,
                                              const Eigen::Vector3d& sun, std::mt19937_64& rng,
                                              const PipelineHistory& history) {
  draw_belief(x_prev_estimate, covariance, torque, sun, history, rng);
  Eigen::MatrixXd out;
  verdicts_.resize(1);
  counts_.resize(1);
  coincidences_.resize(1);
  severities_.resize(1);
  evaluate(kind, torque, sun, rng, out, verdicts_[0], counts_[0], coincidences_[0],
           Eigen::VectorXd(), severities_[0]);
  return out;
}

std::vector<Eigen::MatrixXd> CounterfactualSampler::sample_all(
    const State& x_prev_estimate, const Covariance& covariance, const Eigen::Vector3d& torque,
    const std::vector<FaultKind>& hypotheses, const Eigen::Vector3d& sun, std::mt19937_64& rng,
    const PipelineHistory& history, const std::vector<Eigen::VectorXd>& severities) {
  CFFDI_CHECK(!hypotheses.empty(), "hypotheses is empty");
  CFFDI_CHECK(severities.empty() || severities.size() == hypotheses.size(),
              "severities: expected one vector per hypothesis (" << hypotheses.size() << "), got "
                                                                << severities.size());
  for (std::size_t h = 0; h < severities.size(); ++h) {
    const Eigen::VectorXd& given = severities[h];
    if (given.size() == 0) continue;
    CFFDI_CHECK(hypotheses[h] != FaultKind::None,
                "severities[" << h << "]: δ0 takes no severity, got " << given.size() << " values");
    CFFDI_CHECK(given.size() == config_.samples,
                "severities[" << h << "]: expected " << config_.samples
                              << " values (one per draw), got " << given.size());
    CFFDI_CHECK(given.allFinite() && given.minCoeff() >= 0.0 && given.maxCoeff() <= 1.0,
                "severities[" << h << "]: every value must lie in [0, 1]");
  }
  draw_belief(x_prev_estimate, covariance, torque, sun, history, rng);
  std::vector<Eigen::MatrixXd> out(hypotheses.size());
  verdicts_.resize(hypotheses.size());
  counts_.resize(hypotheses.size());
  coincidences_.resize(hypotheses.size());
  severities_.resize(hypotheses.size());
  const Eigen::VectorXd from_prior;
  for (std::size_t h = 0; h < hypotheses.size(); ++h) {
    evaluate(hypotheses[h], torque, sun, rng, out[h], verdicts_[h], counts_[h], coincidences_[h],
             severities.empty() ? from_prior : severities[h], severities_[h]);
  }
  return out;
}

}  // namespace cffdi
