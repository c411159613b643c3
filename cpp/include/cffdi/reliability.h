// Perception reliability tests (the paper's Definition 2 and its table of reliability tests)
// over a window of W frames, their tanh normalisation, and a registry that takes tests written
// in C++ or, through the bindings, in Python.
//
// With x̂_k the perception's state estimate at frame k, Q_k the landmarks associated with a
// detection at frame k, H the image height in pixels:
//   s1 = |Q_k|                                            number of feature points
//   s2 = #{detections at k within stationary_tolerance_px of a detection at k-1}
//        Stationary pixels: a feature of the scene moves in the image with the camera's motion
//        and jitters with the detector's noise (pixel noise 0.2 px in the geometric mode; in the
//        image mode the sensor noise moves refined corners by a median 0.07 px), so two
//        detections of one true feature in consecutive frames essentially never coincide within
//        the default 1e-3 px, even when the camera holds still; a stuck pixel of a damaged
//        sensor is detected at the same place to 1e-6 px, every frame.
//   s3 = |v̂_k| + sqrt(2) H |ω̂_k|                         ego motion
//   s4 = (1 / s1) Σ_{i ∈ Q_k} |H_blur,i v_app,i|           sharpness: the mean blur streak in
//        pixels, v_app,i = -T(q̂) v̂ - ω̂ × p_C,i the velocity of landmark i in the camera frame
//   s5 = (1 / s1) Σ_{i ∈ Q_{k-1} ∩ Q_k} |Π(x̂_k) q_i - Π(x̂_{k-1}) q_i|   optical flow, pixels
//   s6 = |W (x̂_k ⊖ x̂_{k-1})|                              inter-frame transformation
//        W weighs the tangent blocks [δp, δv, δθ, δω]; with W = I this is the paper's norm.
//        The default (0.01 /m, 1 s/m, 1 /rad, 0.1 s/rad) keeps the test on the camera's motion:
//        unweighted, a metre of PnP depth noise counts as much as a radian of rotation, and at
//        1 km the filtered position still moves by centimetres per frame when the camera does
//        not move at all.
// (s4 = s5 = 0 when s1 = 0; a landmark behind an estimated camera counts in s1 and adds nothing
// to s4 or s5.) Normalisation: r1 = 1 - tanh(s1 / c1), rj = tanh(sj / cj) for
// j = 2..6, so that every r_j rises under a fault. The window is W = 2, as in the paper; tests
// see the frames oldest first.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cffdi/camera.h"
#include "cffdi/geometry.h"
#include "cffdi/landmarks.h"
#include "cffdi/pnp.h"

namespace cffdi {

// What the reliability tests read of one frame of the pipeline.
struct FrameRecord {
  double time_s = 0.0;
  State estimate = State::Zero();
  Eigen::Matrix<double, Eigen::Dynamic, 2> pixels;  // every detection of the frame
  std::vector<int> landmarks;                       // per detection: landmark index or -1
  PoseStatus pose_status = PoseStatus::Ok;

  // Throws InvalidArgument for a non-finite time, estimate or pixel, a landmark id < -1, ids
  // that are not one per pixel row, or an unknown pose status.
  void validate() const;
};

struct ReliabilityContext {
  const LandmarkMap* map = nullptr;
  const PinholeCamera* camera = nullptr;
};

class ReliabilityTest {
 public:
  virtual ~ReliabilityTest() = default;
  virtual std::string name() const = 0;
  // s_j of the window (window.size() == the registry's window length, oldest first).
  virtual double statistic(const std::vector<const FrameRecord*>& window,
                           const ReliabilityContext& context) const = 0;
  // True for tests whose high values are healthy (normalised 1 - tanh(s / c)).
  virtual bool higher_is_healthy() const { return false; }
};

struct ReliabilityConfig {
  // c1..c6 of the paper's normalisation.
  Eigen::Matrix<double, 6, 1> scales =
      (Eigen::Matrix<double, 6, 1>() << 15.0, 5.0, 20.0, 1.0, 2.0, 0.02).finished();
  double stationary_tolerance_px = 1e-3;
  Eigen::Vector4d interframe_weights = Eigen::Vector4d(0.01, 1.0, 1.0, 0.1);

  // Throws InvalidArgument for a non-positive scale, a negative tolerance or interframe weights
  // that are negative or all zero.
  void validate() const;
};

// The six tests of the paper, as registry entries (exposed so users can reuse them).
std::shared_ptr<ReliabilityTest> make_feature_count_test();
std::shared_ptr<ReliabilityTest> make_stationary_pixels_test(double tolerance_px);
std::shared_ptr<ReliabilityTest> make_ego_motion_test();
std::shared_ptr<ReliabilityTest> make_sharpness_test();
std::shared_ptr<ReliabilityTest> make_optical_flow_test();
// block_weights: W of s6 for [δp, δv, δθ, δω] (all >= 0, not all zero).
std::shared_ptr<ReliabilityTest> make_interframe_test(
    const Eigen::Vector4d& block_weights = Eigen::Vector4d::Ones());

class ReliabilityRegistry {
 public:
  explicit ReliabilityRegistry(int window = 2);
  // s1..s6 of the paper with the config's scales and tolerance.
  static ReliabilityRegistry paper(const ReliabilityConfig& config = {});

  // Throws InvalidArgument for a null test, a non-positive scale or a duplicate name.
  void add(std::shared_ptr<ReliabilityTest> test, double scale);
  int window() const { return window_; }
  int size() const { return static_cast<int>(tests_.size()); }
  std::vector<std::string> names() const;
  const Eigen::VectorXd& scales() const { return scales_; }
  // The registry's stationary-pixels test (make_stationary_pixels_test), if it holds one: its
  // index and tolerance, which the counterfactual model needs to weigh the detector's chance
  // coincidences (counterfactual.h).
  struct StationaryPixels {
    int index = -1;
    double tolerance_px = 0.0;
  };
  std::optional<StationaryPixels> stationary_pixels() const;

  // Raw statistics s and normalised r of a window (throws InvalidArgument for a window of the
  // wrong length or a context without map or camera).
  Eigen::VectorXd statistics(const std::vector<const FrameRecord*>& window,
                             const ReliabilityContext& context) const;
  Eigen::VectorXd normalise(const Eigen::VectorXd& statistics) const;
  Eigen::VectorXd evaluate(const std::vector<const FrameRecord*>& window,
                           const ReliabilityContext& context) const;

 private:
  int window_;
  std::vector<std::shared_ptr<ReliabilityTest>> tests_;
  Eigen::VectorXd scales_;
};

}  // namespace cffdi
