// The perception pipeline of one camera frame, as flight software runs it:
//
//   detections (geometric model or OpenCV corners on the image)
//     -> association with the map through the EKF's predicted pose   (association.h)
//     -> PnP RANSAC + Ceres refinement on the correspondences          (pnp.h)
//     -> EKF update with the pose                                       (ekf.h)
//     -> reliability tests over the last W frames                      (reliability.h)
//
// Between frames the caller runs predict() with the torques it commanded, so the EKF carries
// the dynamics model and the control input, as in the paper's predicted belief
// p(x_k | x_{k-1}, u). The pipeline owns its buffers; process() allocates only its outputs.
// A frame the back-end cannot use (too few correspondences, a failed PnP, a rejected update)
// is reported in the FrameResult and still enters the reliability window.
//
// Recovery, for when the motion outruns the filter (the dynamic-scene fault spins the camera
// faster than the EKF's model expects): if PnP fails on the correspondences of the normal gate,
// the detections are associated again with the wider recovery gate and PnP runs once more
// (RANSAC sorts out the extra mismatches); and after max_rejections consecutive good poses that
// the EKF's gate rejected, the filter restarts at the PnP pose, keeping its velocity and rate
// but with the rate's uncertainty reset to reset_rate_sigma, so it can learn the new motion.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "cffdi/association.h"
#include "cffdi/camera.h"
#include "cffdi/corners.h"
#include "cffdi/dynamics.h"
#include "cffdi/ekf.h"
#include "cffdi/landmarks.h"
#include "cffdi/pnp.h"
#include "cffdi/reliability.h"

namespace cffdi {

struct RecoveryConfig {
  double gate_px = 30.0;
  int max_rejections = 2;
  double reset_rate_sigma = 0.3;  // rad/s

  // Throws InvalidArgument for a non-positive gate or rate sigma, or max_rejections < 1.
  void validate() const;
};

struct PipelineConfig {
  // The detection model that the counterfactual model (counterfactual.h) predicts this
  // pipeline's detections with; the pipeline itself reads none of it (landmarks.h).
  GeometricDetectionConfig detection;
  AssociationConfig association;
  PnpConfig pnp;
  EkfConfig ekf;
  ImageDetectionConfig image;
  RecoveryConfig recovery;

  // Validates every stage's config.
  void validate() const;
};

// Whether an Ok pose is supported by the associations it was solved from: its inliers must be
// at least kMinInlierFraction of them, or the pipeline reports the pose as RansacFailed. The
// associations come through the predicted pose's gate, so wrong ones sit near their landmarks'
// predictions, and a wrong pose near the prediction agrees with a part of them; RANSAC's best
// consensus over mostly wrong associations is such a chance agreement. Measured: image mode at
// 128 x 128 px (its corners are not accurate to the 1 px threshold) gave consensus of 6-10 of
// 20-40 associations (0.17-0.36) on poses 150-320 m off, whose covariance claimed 5-14 m
// (0.6-1.9 % of the range), so no bound on the pose covariance separates them; so did image
// mode under severe δ3 (6 of 13-35, up to 0.46, 100-160 m off). Accurate poses reach 0.73 or
// more in the default image and geometric runs and 0.69 under δ1 in image mode; under δ2 in
// image mode the stuck and spurious pixels take part of the associations and accurate poses
// reach 0.44. (A binomial test against chance agreement within the gate disc, (1 px / 6 px)^2
// a pair, was tried first: it accepts every one of those poses.)
inline constexpr double kMinInlierFraction = 0.4;
bool supported_by_associations(int inliers, int associated);

struct FrameResult {
  double time_s = 0.0;
  int detections = 0;
  int associated = 0;
  PoseEstimate pose;
  UpdateStatus update = UpdateStatus::Skipped;
  State prior = State::Zero();     // the EKF's prediction for this frame
  State estimate = State::Zero();  // the EKF's state after the update
  Eigen::Matrix<double, 12, 12> covariance = Eigen::Matrix<double, 12, 12>::Identity();
  // The covariance of the estimate's actual error (Ekf::error_covariance): `covariance` without
  // the restarts' reset rate sigma.
  Eigen::Matrix<double, 12, 12> error_covariance = Eigen::Matrix<double, 12, 12>::Identity();
  std::vector<int> landmarks;  // per detection: associated landmark or -1
  bool recovery_gate = false;  // the association needed the recovery gate
  bool filter_reset = false;   // the EKF restarted at this frame's pose
  // The reliability tests of the window ending at this frame; empty until W frames were seen.
  Eigen::VectorXd statistics;
  Eigen::VectorXd reliability;
};

// What the pipeline reported of its frames so far that the counterfactual model
// (counterfactual.h) conditions on: PerceptionPipeline::history() after frame k-1.
struct PipelineHistory {
  // Poses the EKF's gate rejected in a row up to k-1 (the restart counter).
  int consecutive_rejections = 0;
  // The detections at k-1 that the association left unmatched, per square pixel: the density of
  // the image's corners that belong to no landmark (counterfactual.h, "Association clutter").
  double clutter_density_per_px2 = 0.0;
  // Frames in a row up to k-1 at which no pose corrected the filter (no accepted update, no
  // restart): 0 when frame k-1 was corrected. Meanwhile the filter only predicted, so under a
  // disturbance it does not model (δ1's spin) the truth has drifted from its estimate.
  int frames_since_correction = 0;
  // The covariance of the estimate's error at k-1 (Ekf::error_covariance), where the truth
  // lies about the estimate; the filter's own covariance, which sets its gains and gate, is the
  // belief's. They differ after a restart, whose reset rate sigma lets the filter learn a new
  // motion but says nothing of how far the truth's rate is from the kept one. Empty: the
  // belief's covariance.
  std::optional<Eigen::Matrix<double, 12, 12>> error_covariance = std::nullopt;
  // Throws InvalidArgument for a negative count or a density that is negative or not finite.
  void validate() const;
};

class PerceptionPipeline {
 public:
  PerceptionPipeline(LandmarkMap map, const PinholeCamera& camera, const Dynamics& dynamics,
                     const PipelineConfig& config, ReliabilityRegistry registry);

  // Starts the EKF at x0 with covariance p0 and empties the reliability window.
  void initialize(const State& x0, const Eigen::Matrix<double, 12, 12>& p0);
  // Propagates the EKF over dt under the commanded torque.
  void predict(const Eigen::Vector3d& torque, double dt);
  // Runs one frame on detected pixels (N x 2).
  FrameResult process(const Eigen::Matrix<double, Eigen::Dynamic, 2>& pixels, double time_s);
  // Detects corners on a grey row-major image (height x width bytes), then process().
  FrameResult process_image(const std::uint8_t* image, int height, int width, double time_s);

  const State& estimate() const { return ekf_.state(); }
  const Eigen::Matrix<double, 12, 12>& covariance() const { return ekf_.covariance(); }
  // Poses the EKF's gate rejected in a row up to the last frame (the restart counter).
  int consecutive_rejections() const { return consecutive_rejections_; }
  // Frames in a row without a pose correcting the filter, up to the last frame.
  int frames_since_correction() const { return frames_since_correction_; }
  // The restart counter, the last frame's unmatched detections per square pixel, the frames
  // since the filter's last correction and the estimate's error covariance.
  PipelineHistory history() const {
    return {consecutive_rejections_, clutter_density_, frames_since_correction_,
            ekf_.error_covariance()};
  }
  // The covariance of the estimate's actual error (Ekf::error_covariance).
  const Eigen::Matrix<double, 12, 12>& error_covariance() const { return ekf_.error_covariance(); }
  const LandmarkMap& map() const { return map_; }
  const PinholeCamera& camera() const { return camera_; }
  const ReliabilityRegistry& registry() const { return registry_; }
  const PipelineConfig& config() const { return config_; }

 private:
  // Associates with the given gate and runs PnP on the matches; fills out.landmarks,
  // out.associated and out.pose.
  void associate_and_solve(const Eigen::Matrix<double, Eigen::Dynamic, 2>& pixels,
                           const PredictedLandmarks& predicted, double gate_px, FrameResult& out);
  void reset_filter(const PoseEstimate& pose);

  LandmarkMap map_;
  PinholeCamera camera_;
  PipelineConfig config_;
  ReliabilityRegistry registry_;
  Ekf ekf_;
  std::deque<FrameRecord> window_;
  int consecutive_rejections_ = 0;
  int frames_since_correction_ = 0;
  double clutter_density_ = 0.0;
  Eigen::Matrix<double, Eigen::Dynamic, 3> points_;   // correspondence buffers, reused
  Eigen::Matrix<double, Eigen::Dynamic, 2> matched_;
};

}  // namespace cffdi
