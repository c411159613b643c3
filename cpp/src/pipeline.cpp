#include "cffdi/pipeline.h"

#include <cmath>
#include <utility>

#include "cffdi/error.h"

namespace cffdi {

void RecoveryConfig::validate() const {
  CFFDI_CHECK(std::isfinite(gate_px) && gate_px > 0.0, "gate_px must be positive, got " << gate_px);
  CFFDI_CHECK(max_rejections >= 1, "max_rejections must be at least 1, got " << max_rejections);
  CFFDI_CHECK(std::isfinite(reset_rate_sigma) && reset_rate_sigma > 0.0,
              "reset_rate_sigma must be positive, got " << reset_rate_sigma);
}

bool supported_by_associations(int inliers, int associated) {
  return static_cast<double>(inliers) >= kMinInlierFraction * static_cast<double>(associated);
}

void PipelineConfig::validate() const {
  detection.validate();
  association.validate();
  pnp.validate();
  ekf.validate();
  image.validate();
  recovery.validate();
}

PerceptionPipeline::PerceptionPipeline(LandmarkMap map, const PinholeCamera& camera,
                                       const Dynamics& dynamics, const PipelineConfig& config,
                                       ReliabilityRegistry registry)
    : map_(std::move(map)),
      camera_(camera),
      config_(config),
      registry_(std::move(registry)),
      ekf_(dynamics, config.ekf) {
  config_.validate();
  CFFDI_CHECK(map_.size() >= 4, "the landmark map needs at least 4 landmarks, got " << map_.size());
  points_.resize(map_.size(), 3);
  matched_.resize(map_.size(), 2);
}

void PipelineHistory::validate() const {
  CFFDI_CHECK(consecutive_rejections >= 0,
              "consecutive_rejections must be >= 0, got " << consecutive_rejections);
  CFFDI_CHECK(std::isfinite(clutter_density_per_px2) && clutter_density_per_px2 >= 0.0,
              "clutter_density_per_px2 must be finite and >= 0, got " << clutter_density_per_px2);
  CFFDI_CHECK(frames_since_correction >= 0,
              "frames_since_correction must be >= 0, got " << frames_since_correction);
}

void PerceptionPipeline::initialize(const State& x0, const Eigen::Matrix<double, 12, 12>& p0) {
  ekf_.initialize(x0, p0);
  window_.clear();
  consecutive_rejections_ = 0;
  frames_since_correction_ = 0;
  clutter_density_ = 0.0;
}

void PerceptionPipeline::predict(const Eigen::Vector3d& torque, double dt) {
  CFFDI_CHECK(ekf_.initialized(), "initialize the pipeline before predict");
  ekf_.predict(torque, dt);
}

void PerceptionPipeline::associate_and_solve(
    const Eigen::Matrix<double, Eigen::Dynamic, 2>& pixels, const PredictedLandmarks& predicted,
    double gate_px, FrameResult& out) {
  predicted.associate(pixels, gate_px, out.landmarks);
  Eigen::Index n = 0;
  for (Eigen::Index i = 0; i < pixels.rows(); ++i) {
    const int id = out.landmarks[static_cast<std::size_t>(i)];
    if (id < 0) continue;
    points_.row(n) = map_.points.row(id);
    matched_.row(n) = pixels.row(i);
    ++n;
  }
  out.associated = static_cast<int>(n);
  out.pose = estimate_pose(points_.topRows(n), matched_.topRows(n), camera_, config_.pnp,
                           &out.prior);
  if (out.pose.ok() &&
      !supported_by_associations(static_cast<int>(out.pose.inliers.size()), static_cast<int>(n))) {
    out.pose.status = PoseStatus::RansacFailed;
  }
}

void PerceptionPipeline::reset_filter(const PoseEstimate& pose) {
  const State& x = ekf_.state();
  const State restart = make_state(pose.position, x.segment<3>(kVelocity), pose.attitude,
                                   x.segment<3>(kRate));
  Eigen::Matrix<double, 12, 12> p = ekf_.covariance();
  p.block<3, 12>(kTangentPosition, 0).setZero();
  p.block<12, 3>(0, kTangentPosition).setZero();
  p.block<3, 12>(kTangentAttitude, 0).setZero();
  p.block<12, 3>(0, kTangentAttitude).setZero();
  p.block<3, 12>(kTangentRate, 0).setZero();
  p.block<12, 3>(0, kTangentRate).setZero();
  p.block<3, 3>(kTangentPosition, kTangentPosition) = pose.covariance.topLeftCorner<3, 3>();
  p.block<3, 3>(kTangentAttitude, kTangentAttitude) = pose.covariance.bottomRightCorner<3, 3>();
  // The restart keeps the rate, so the rate's error is what it was, and so are its correlations
  // with the velocity: only the filter's own covariance takes the reset sigma.
  Eigen::Matrix<double, 12, 12> error = p;
  error.block<3, 3>(kTangentRate, kTangentRate) =
      ekf_.error_covariance().block<3, 3>(kTangentRate, kTangentRate);
  error.block<3, 3>(kTangentRate, kTangentVelocity) =
      ekf_.error_covariance().block<3, 3>(kTangentRate, kTangentVelocity);
  error.block<3, 3>(kTangentVelocity, kTangentRate) =
      ekf_.error_covariance().block<3, 3>(kTangentVelocity, kTangentRate);
  error.block<3, 3>(kTangentVelocity, kTangentVelocity) =
      ekf_.error_covariance().block<3, 3>(kTangentVelocity, kTangentVelocity);
  const double s = config_.recovery.reset_rate_sigma;
  p.block<3, 3>(kTangentRate, kTangentRate) = Eigen::Matrix3d::Identity() * s * s;
  ekf_.initialize(restart, p, error);
  consecutive_rejections_ = 0;
}

FrameResult PerceptionPipeline::process(const Eigen::Matrix<double, Eigen::Dynamic, 2>& pixels,
                                        double time_s) {
  CFFDI_CHECK(ekf_.initialized(), "initialize the pipeline before process");
  FrameResult out;
  out.time_s = time_s;
  out.detections = static_cast<int>(pixels.rows());
  out.prior = ekf_.state();
  const PredictedLandmarks predicted(map_, camera_, out.prior, config_.association);
  associate_and_solve(pixels, predicted, config_.association.gate_px, out);
  if (!out.pose.ok() && config_.recovery.gate_px > config_.association.gate_px) {
    FrameResult wide = out;
    associate_and_solve(pixels, predicted, config_.recovery.gate_px, wide);
    if (wide.pose.ok()) {
      out = std::move(wide);
      out.recovery_gate = true;
    }
  }
  clutter_density_ = static_cast<double>(out.detections - out.associated) /
                     (static_cast<double>(camera_.width()) * camera_.height());
  out.update = ekf_.update_pose(out.pose);
  ++frames_since_correction_;
  if (out.update == UpdateStatus::Rejected) {
    if (++consecutive_rejections_ >= config_.recovery.max_rejections) {
      reset_filter(out.pose);
      out.filter_reset = true;
      frames_since_correction_ = 0;
    }
  } else if (out.update == UpdateStatus::Accepted) {
    consecutive_rejections_ = 0;
    frames_since_correction_ = 0;
  }
  out.estimate = ekf_.state();
  out.covariance = ekf_.covariance();
  out.error_covariance = ekf_.error_covariance();

  FrameRecord record;
  record.time_s = time_s;
  record.estimate = out.estimate;
  record.pixels = pixels;
  record.landmarks = out.landmarks;
  record.pose_status = out.pose.status;
  window_.push_back(std::move(record));
  while (static_cast<int>(window_.size()) > registry_.window()) window_.pop_front();
  if (static_cast<int>(window_.size()) == registry_.window()) {
    std::vector<const FrameRecord*> frames;
    frames.reserve(window_.size());
    for (const FrameRecord& f : window_) frames.push_back(&f);
    const ReliabilityContext context{&map_, &camera_};
    out.statistics = registry_.statistics(frames, context);
    out.reliability = registry_.normalise(out.statistics);
  }
  return out;
}

FrameResult PerceptionPipeline::process_image(const std::uint8_t* image, int height, int width,
                                              double time_s) {
  CFFDI_CHECK(image != nullptr, "image must not be null");
  CFFDI_CHECK(height == camera_.height() && width == camera_.width(),
              "image is " << height << " x " << width << ", the camera's is " << camera_.height()
                          << " x " << camera_.width());
  return process(detect_corners(image, height, width, config_.image), time_s);
}

}  // namespace cffdi
