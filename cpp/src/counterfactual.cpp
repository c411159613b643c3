#include "cffdi/counterfactual.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <utility>

#include "cffdi/error.h"

namespace cffdi {

namespace {

using Covariance = Eigen::Matrix<double, 12, 12>;

// A square root L (L L^T = P) of a symmetric positive semi-definite covariance. Cholesky first
// (the usual, strictly positive-definite EKF covariance); a semi-definite P, such as the point
// belief P = 0 or a filter that is certain of some block, falls back to the eigen-decomposition.
Covariance covariance_root(const Covariance& p) {
  CFFDI_CHECK(p.allFinite(), "covariance contains NaN or infinity");
  const double scale = std::max(1.0, p.cwiseAbs().maxCoeff());
  CFFDI_CHECK((p - p.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * scale,
              "covariance must be symmetric (to 1e-9 relative)");
  const Covariance sym = 0.5 * (p + p.transpose());
  const Eigen::LLT<Covariance> llt(sym);
  if (llt.info() == Eigen::Success) return llt.matrixL();
  const Eigen::SelfAdjointEigenSolver<Covariance> eig(sym);
  const auto& lambda = eig.eigenvalues();
  // Round-off makes the zero eigenvalues of a semi-definite P slightly negative; a clearly
  // negative one is a caller's error.
  CFFDI_CHECK(lambda.minCoeff() >= -1e-12 * scale,
              "covariance must be positive semi-definite, its smallest eigenvalue is "
                  << lambda.minCoeff());
  return eig.eigenvectors() * lambda.cwiseMax(0.0).cwiseSqrt().asDiagonal();
}

}  // namespace

CounterfactualSampler::CounterfactualSampler(LandmarkMap map, const PinholeCamera& camera,
                                             const Dynamics& dynamics,
                                             const GeometricDetectionConfig& detection,
                                             ReliabilityRegistry registry,
                                             const IlluminationWindow& healthy,
                                             const CounterfactualConfig& config,
                                             std::shared_ptr<const MeshRayCaster> caster)
    : map_(std::move(map)),
      camera_(camera),
      dynamics_(dynamics),
      detection_(detection),
      registry_(std::move(registry)),
      healthy_(healthy),
      config_(config),
      caster_(std::move(caster)) {
  CFFDI_CHECK(config_.samples >= 1, "samples must be >= 1, got " << config_.samples);
  CFFDI_CHECK(config_.steps_per_frame >= 1,
              "steps_per_frame must be >= 1, got " << config_.steps_per_frame);
  CFFDI_CHECK(std::isfinite(config_.dt) && config_.dt > 0.0,
              "dt must be positive and finite, got " << config_.dt);
  CFFDI_CHECK(std::isfinite(config_.severity) && config_.severity >= 0.0 &&
                  config_.severity <= 1.0,
              "severity must lie in [0, 1], got " << config_.severity);
  // The belief is of frame k-1 and the prediction gives frame k: the model is the paper's W = 2.
  CFFDI_CHECK(registry_.window() == 2,
              "the counterfactual model samples windows of 2 frames [x_{k-1}, x_k], the "
              "registry's window is "
                  << registry_.window());
  CFFDI_CHECK(registry_.size() >= 1, "the reliability registry has no tests");
  CFFDI_CHECK(map_.size() >= 1, "the landmark map is empty");
  CFFDI_CHECK(std::isfinite(healthy_.low) && std::isfinite(healthy_.high) &&
                  healthy_.low < healthy_.high,
              "the healthy illumination window must be finite with low < high, got ["
                  << healthy_.low << ", " << healthy_.high << "]");
  const auto n = static_cast<std::size_t>(config_.samples);
  belief_.resize(n);
  healthy_next_.resize(n);
  projected_prev_.resize(n);
  projected_next_.resize(n);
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
                                        const State& estimate, double time_s) const {
  record.time_s = time_s;
  record.estimate = estimate;
  record.pixels = std::move(detections.pixels);
  record.landmarks = std::move(detections.truth_landmark);
  record.pose_status = PoseStatus::Ok;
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
  const double cos_max = std::cos(detection_.max_view_angle_rad);
  const double brightness_scale = detection_.gain / 255.0;
  const Eigen::Vector3d sun_unit = sun.normalized();
  // Margins far above round-off, so that a landmark the detection would keep is never dropped
  // for a last-bit difference in the same formula.
  constexpr double kMargin = 1e-9;
  std::vector<Eigen::Index> keep;
  keep.reserve(static_cast<std::size_t>(map_.size()));
  for (Eigen::Index i = 0; i < map_.size(); ++i) {
    const Eigen::Vector3d normal = map_.normals.row(i).transpose();
    const double b = brightness_scale * map_.albedo[i] * std::max(0.0, normal.dot(sun_unit));
    if (b < healthy_.low - kMargin) continue;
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
                                        const Eigen::Vector3d& sun, std::mt19937_64& rng) {
  CFFDI_CHECK(x_prev_estimate.allFinite(), "x_prev_estimate contains NaN or infinity");
  CFFDI_CHECK(torque.allFinite(), "torque contains NaN or infinity");
  CFFDI_CHECK(sun.allFinite() && sun.norm() > 0.0, "sun direction must be finite and non-zero");
  State mean = x_prev_estimate;
  mean.segment<4>(kAttitude) = quat_normalize(mean.segment<4>(kAttitude));
  const Covariance root = covariance_root(covariance);
  std::normal_distribution<double> normal(0.0, 1.0);
  StateTangent xi;
  for (std::size_t i = 0; i < belief_.size(); ++i) {
    for (int d = 0; d < 12; ++d) xi[d] = normal(rng);
    belief_[i] = state_plus(mean, root * xi);
    healthy_next_[i] = propagate(belief_[i], torque, nullptr);
  }
  select_candidates(sun);
  cast_visibility(mean.segment<3>(kPosition), sun);
  // Every hypothesis but δ1 detects at these very states: their geometry is computed once.
  for (std::size_t i = 0; i < belief_.size(); ++i) {
    project_landmarks(candidate_, camera_, belief_[i], sun, detection_, projected_prev_[i],
                      visibility_prev_);
    project_landmarks(candidate_, camera_, healthy_next_[i], sun, detection_, projected_next_[i],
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

void CounterfactualSampler::evaluate(FaultKind kind, const Eigen::Vector3d& torque,
                                     const Eigen::Vector3d& sun, std::mt19937_64& rng,
                                     Eigen::MatrixXd& out) {
  const int n = config_.samples;
  const ReliabilityContext context{&candidate_, &camera_};
  // Set here rather than once, so that a copied sampler reads its own records.
  window_[0] = &records_[0];
  window_[1] = &records_[1];
  const double t1 = frame_dt();
  out.resize(n, registry_.size());
  for (int i = 0; i < n; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    const FaultScenario fault =
        sample_fault_scenario(kind, config_.severity, camera_, healthy_, rng);
    const State* x0 = &belief_[iu];
    const State* x1 = &healthy_next_[iu];
    State spun0, spun1, seen0, seen1;
    const State* e0 = x0;
    const State* e1 = x1;
    const bool spinning = fault.kind == FaultKind::DynamicScene && fault.severity > 0.0;
    if (spinning) {
      // The spin builds up with the truth's time constant from an onset the hypothesis does not
      // know, so at k-1 it has reached a fraction h ~ U(0, 1) of ω_s, and the disturbance keeps
      // driving it towards ω_s over the frame (see the header).
      std::uniform_real_distribution<double> unit(0.0, 1.0);
      const double built = unit(rng);
      const double believed = belief_[iu][kRate + 2];
      spun0 = belief_[iu];
      spun0[kRate + 2] += built * fault.spin_rate_rad_s;
      FaultScenario drive;
      drive.kind = FaultKind::DynamicScene;
      drive.severity = fault.severity;
      drive.spin_rate_rad_s = believed + fault.spin_rate_rad_s;
      spun1 = propagate(spun0, torque, &drive);
      x0 = &spun0;
      x1 = &spun1;
      // The EKF's model does not know the disturbance and its gate rejects the poses that
      // show it, so the estimates lag the spin: they lie a fraction g of the way from the
      // fault-free prediction to the spinning truth, g = 0 when the gate rejected the frame and
      // g ~ U(0, 1) otherwise (see the header).
      const bool rejected = unit(rng) < kGateRejectionProbability;
      const double lag = rejected ? 0.0 : unit(rng);
      seen0 = state_plus(belief_[iu], lag * state_difference(spun0, belief_[iu]));
      seen1 = state_plus(healthy_next_[iu], lag * state_difference(spun1, healthy_next_[iu]));
      e0 = &seen0;
      e1 = &seen1;
    }
    if (!spinning) {
      fill_record(records_[0], detect_projected(projected_prev_[iu], camera_, detection_, fault, rng),
                  *e0, 0.0);
      fill_record(records_[1], detect_projected(projected_next_[iu], camera_, detection_, fault, rng),
                  *e1, t1);
    } else {
      fill_record(records_[0],
                  detect_geometric(candidate_, camera_, *x0, sun, detection_, fault, rng,
                                   visibility_prev_),
                  *e0, 0.0);
      fill_record(records_[1],
                  detect_geometric(candidate_, camera_, *x1, sun, detection_, fault, rng,
                                   visibility_next_),
                  *e1, t1);
    }
    out.row(i) = registry_.evaluate(window_, context).transpose();
  }
}

Eigen::MatrixXd CounterfactualSampler::sample(const State& x_prev_estimate,
                                              const Covariance& covariance,
                                              const Eigen::Vector3d& torque, FaultKind kind,
                                              const Eigen::Vector3d& sun, std::mt19937_64& rng) {
  draw_belief(x_prev_estimate, covariance, torque, sun, rng);
  Eigen::MatrixXd out;
  evaluate(kind, torque, sun, rng, out);
  return out;
}

std::vector<Eigen::MatrixXd> CounterfactualSampler::sample_all(
    const State& x_prev_estimate, const Covariance& covariance, const Eigen::Vector3d& torque,
    const std::vector<FaultKind>& hypotheses, const Eigen::Vector3d& sun, std::mt19937_64& rng) {
  CFFDI_CHECK(!hypotheses.empty(), "hypotheses is empty");
  draw_belief(x_prev_estimate, covariance, torque, sun, rng);
  std::vector<Eigen::MatrixXd> out(hypotheses.size());
  for (std::size_t h = 0; h < hypotheses.size(); ++h) evaluate(hypotheses[h], torque, sun, rng, out[h]);
  return out;
}

}  // namespace cffdi
