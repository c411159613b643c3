#include "cffdi/reliability.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "cffdi/error.h"

namespace cffdi {

namespace {

// Checks the frame's ids against the map, and says whether those >= 0 strictly increase, as
// the geometric detection and the counterfactual sampler write them: then they are distinct
// and the tests need no scratch to find the distinct ones.
bool check_frame(const FrameRecord& frame, const LandmarkMap& map) {
  CFFDI_CHECK(frame.landmarks.size() == static_cast<std::size_t>(frame.pixels.rows()),
              "frame at t = " << frame.time_s << " has " << frame.pixels.rows()
                              << " pixels but " << frame.landmarks.size() << " landmark ids");
  bool increasing = true;
  int last = -1;
  for (const int id : frame.landmarks) {
    CFFDI_CHECK(id >= -1 && id < map.size(),
                "frame at t = " << frame.time_s << " names landmark " << id << ", the map has "
                                << map.size());
    if (id < 0) continue;
    increasing = increasing && id > last;
    last = id;
  }
  return increasing;
}

const FrameRecord& current(const std::vector<const FrameRecord*>& window) {
  CFFDI_CHECK(!window.empty() && window.back() != nullptr, "the window has no current frame");
  return *window.back();
}

const FrameRecord& previous(const std::vector<const FrameRecord*>& window, const char* test) {
  CFFDI_CHECK(window.size() >= 2 && window[window.size() - 2] != nullptr,
              "reliability test " << test << " needs a window of at least 2 frames, got "
                                  << window.size());
  return *window[window.size() - 2];
}

// Calls visit(id) once per distinct landmark of the frame (ids >= 0), in detection order.
// `increasing` is check_frame's answer for the frame; otherwise a scratch of the map's size
// marks the ids already visited.
template <class Visit>
void for_each_landmark(const FrameRecord& frame, const LandmarkMap& map, bool increasing,
                       Visit&& visit) {
  if (increasing) {
    for (const int id : frame.landmarks) {
      if (id >= 0) visit(id);
    }
    return;
  }
  std::vector<unsigned char> seen(static_cast<std::size_t>(map.size()), 0);
  for (const int id : frame.landmarks) {
    if (id < 0 || seen[static_cast<std::size_t>(id)]) continue;
    seen[static_cast<std::size_t>(id)] = 1;
    visit(id);
  }
}

// The tests are public, so they may be called outside a registry, which checks the context.
const LandmarkMap& map_of(const ReliabilityContext& context) {
  CFFDI_CHECK(context.map != nullptr, "the reliability context has no landmark map");
  return *context.map;
}

const PinholeCamera& camera_of(const ReliabilityContext& context) {
  CFFDI_CHECK(context.camera != nullptr, "the reliability context has no camera");
  return *context.camera;
}

Eigen::Vector3d camera_point(const LandmarkMap& map, int id, const Eigen::Matrix3d& dcm,
                             const State& x) {
  return dcm * (map.points.row(id).transpose() - x.segment<3>(kPosition));
}

Eigen::Matrix3d dcm_of(const State& x) {
  return quat_to_dcm(quat_normalize(x.segment<4>(kAttitude)));
}

class FeatureCountTest final : public ReliabilityTest {
 public:
  std::string name() const override { return "feature_count"; }
  bool higher_is_healthy() const override { return true; }
  double statistic(const std::vector<const FrameRecord*>& window,
                   const ReliabilityContext& context) const override {
    const FrameRecord& k = current(window);
    const LandmarkMap& map = map_of(context);
    std::size_t n = 0;
    for_each_landmark(k, map, check_frame(k, map), [&n](int) { ++n; });
    return static_cast<double>(n);
  }
};

class StationaryPixelsTest final : public ReliabilityTest {
  // Up to this many detection pairs every pair is compared; beyond, a sorted sweep. The sweep
  // wins from a few dozen detections a frame (a counterfactual draw's): the tolerance is a
  // fraction of a pixel, so each detection's band holds almost nothing.
  static constexpr Eigen::Index kBruteForcePairs = 64;

 public:
  explicit StationaryPixelsTest(double tolerance_px) : tolerance_(tolerance_px) {}
  std::string name() const override { return "stationary_pixels"; }
  double tolerance_px() const { return tolerance_; }
  double statistic(const std::vector<const FrameRecord*>& window,
                   const ReliabilityContext&) const override {
    const FrameRecord& k = current(window);
    const FrameRecord& km1 = previous(window, "stationary_pixels");
    const Eigen::Index n_before = km1.pixels.rows();
    const double tol2 = tolerance_ * tolerance_;
    int count = 0;
    if (n_before * k.pixels.rows() <= kBruteForcePairs) {
      // A handful of detections: every pair. A non-finite pixel is never within the
      // tolerance.
      const auto u = km1.pixels.col(0).array();
      const auto v = km1.pixels.col(1).array();
      for (Eigen::Index i = 0; i < k.pixels.rows(); ++i) {
        const double d2 = n_before == 0 ? tol2 + 1.0
                                        : ((u - k.pixels(i, 0)).square() +
                                           (v - k.pixels(i, 1)).square())
                                              .minCoeff();
        if (d2 <= tol2) ++count;
      }
      return count;
    }
    // The previous frame's detections sorted by u; each current detection then looks only at
    // the band |Δu| <= tolerance: O((N + M) log M).
    std::vector<Eigen::Vector2d> before;
    before.reserve(static_cast<std::size_t>(n_before));
    for (Eigen::Index j = 0; j < n_before; ++j) {
      if (km1.pixels.row(j).allFinite()) before.emplace_back(km1.pixels(j, 0), km1.pixels(j, 1));
    }
    std::sort(before.begin(), before.end(),
              [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() < b.x(); });
    for (Eigen::Index i = 0; i < k.pixels.rows(); ++i) {
      const Eigen::Vector2d p(k.pixels(i, 0), k.pixels(i, 1));
      auto it = std::lower_bound(before.begin(), before.end(), p.x() - tolerance_,
                                 [](const Eigen::Vector2d& q, double u) { return q.x() < u; });
      for (; it != before.end() && it->x() <= p.x() + tolerance_; ++it) {
        if ((*it - p).squaredNorm() <= tol2) {
          ++count;
          break;
        }
      }
    }
    return count;
  }

 private:
  double tolerance_;
};

class EgoMotionTest final : public ReliabilityTest {
 public:
  std::string name() const override { return "ego_motion"; }
  double statistic(const std::vector<const FrameRecord*>& window,
                   const ReliabilityContext& context) const override {
    const State& x = current(window).estimate;
    return x.segment<3>(kVelocity).norm() +
           std::sqrt(2.0) * camera_of(context).height() * x.segment<3>(kRate).norm();
  }
};

class SharpnessTest final : public ReliabilityTest {
 public:
  std::string name() const override { return "sharpness"; }
  double statistic(const std::vector<const FrameRecord*>& window,
                   const ReliabilityContext& context) const override {
    const FrameRecord& k = current(window);
    const LandmarkMap& map = map_of(context);
    const PinholeCamera& camera = camera_of(context);
    const bool increasing = check_frame(k, map);
    const State& x = k.estimate;
    const Eigen::Matrix3d dcm = dcm_of(x);
    const Eigen::Vector3d v_camera = dcm * x.segment<3>(kVelocity);
    const Eigen::Vector3d rate = x.segment<3>(kRate);
    std::size_t s1 = 0;
    double sum = 0.0;
    for_each_landmark(k, map, increasing, [&](int id) {
      ++s1;
      const Eigen::Vector3d p = camera_point(map, id, dcm, x);
      // A landmark behind the estimated camera has no image motion to speak of (it can only be
      // a wrong association); it counts in s1 and adds no streak.
      if (p.z() <= 0.0) return;
      const Eigen::Vector3d v_app = -v_camera - rate.cross(p);
      sum += camera.blur_streak(p, v_app);
    });
    return s1 == 0 ? 0.0 : sum / static_cast<double>(s1);
  }
};

class OpticalFlowTest final : public ReliabilityTest {
 public:
  std::string name() const override { return "optical_flow"; }
  double statistic(const std::vector<const FrameRecord*>& window,
                   const ReliabilityContext& context) const override {
    const FrameRecord& k = current(window);
    const FrameRecord& km1 = previous(window, "optical_flow");
    const LandmarkMap& map = map_of(context);
    const PinholeCamera& camera = camera_of(context);
    const bool increasing = check_frame(k, map);
    const bool increasing_before = check_frame(km1, map);
    const Eigen::Matrix3d dcm_k = dcm_of(k.estimate);
    const Eigen::Matrix3d dcm_km1 = dcm_of(km1.estimate);
    // Whether a landmark of Q_k is in Q_{k-1}: with both frames' ids increasing, Q_k visits
    // them in increasing order and one walk over Q_{k-1} answers; otherwise in_before[id]
    // marks Q_{k-1}.
    std::vector<unsigned char> in_before;
    const bool walk = increasing && increasing_before;
    if (!walk) {
      in_before.assign(static_cast<std::size_t>(map.size()), 0);
      for (const int id : km1.landmarks) {
        if (id >= 0) in_before[static_cast<std::size_t>(id)] = 1;
      }
    }
    std::size_t next_before = 0;
    const auto seen_before = [&](int id) {
      if (!walk) return in_before[static_cast<std::size_t>(id)] != 0;
      const std::vector<int>& before = km1.landmarks;
      while (next_before < before.size() && before[next_before] < id) ++next_before;
      return next_before < before.size() && before[next_before] == id;
    };
    std::size_t s1 = 0;
    double sum = 0.0;
    for_each_landmark(k, map, increasing, [&](int id) {
      ++s1;
      if (!seen_before(id)) return;
      const Eigen::Vector3d p_k = camera_point(map, id, dcm_k, k.estimate);
      const Eigen::Vector3d p_km1 = camera_point(map, id, dcm_km1, km1.estimate);
      // As in the sharpness test: a landmark behind either estimated camera adds nothing.
      if (p_k.z() <= 0.0 || p_km1.z() <= 0.0) return;
      sum += (camera.project(p_k) - camera.project(p_km1)).norm();
    });
    return s1 == 0 ? 0.0 : sum / static_cast<double>(s1);
  }
};

class InterframeTest final : public ReliabilityTest {
 public:
  explicit InterframeTest(const Eigen::Vector4d& block_weights) {
    for (int b = 0; b < 4; ++b) weights_.segment<3>(3 * b).setConstant(block_weights[b]);
  }
  std::string name() const override { return "interframe"; }
  double statistic(const std::vector<const FrameRecord*>& window,
                   const ReliabilityContext&) const override {
    const FrameRecord& k = current(window);
    const FrameRecord& km1 = previous(window, "interframe");
    return state_difference(k.estimate, km1.estimate).cwiseProduct(weights_).norm();
  }

 private:
  StateTangent weights_;
};

}  // namespace

void FrameRecord::validate() const {
  CFFDI_CHECK(std::isfinite(time_s), "time_s must be finite, got " << time_s);
  CFFDI_CHECK(estimate.allFinite(), "estimate contains NaN or infinity");
  CFFDI_CHECK(pixels.allFinite(), "pixels contain NaN or infinity");
  check_landmark_ids(landmarks, pixels.rows(), "landmarks");
  const int status = static_cast<int>(pose_status);
  CFFDI_CHECK(status >= static_cast<int>(PoseStatus::Ok) &&
                  status <= static_cast<int>(PoseStatus::NonFinite),
              "pose_status: unknown PoseStatus value " << status);
}

void ReliabilityConfig::validate() const {
  CFFDI_CHECK(scales.allFinite() && (scales.array() > 0.0).all(),
              "scales: every scale must be positive and finite");
  CFFDI_CHECK(std::isfinite(stationary_tolerance_px) && stationary_tolerance_px >= 0.0,
              "stationary_tolerance_px must be finite and >= 0, got " << stationary_tolerance_px);
  CFFDI_CHECK(interframe_weights.allFinite() && interframe_weights.minCoeff() >= 0.0 &&
                  interframe_weights.maxCoeff() > 0.0,
              "interframe_weights must be finite, >= 0 and not all zero");
}

std::shared_ptr<ReliabilityTest> make_feature_count_test() {
  return std::make_shared<FeatureCountTest>();
}

std::shared_ptr<ReliabilityTest> make_stationary_pixels_test(double tolerance_px) {
  CFFDI_CHECK(std::isfinite(tolerance_px) && tolerance_px >= 0.0,
              "stationary tolerance must be finite and >= 0, got " << tolerance_px);
  return std::make_shared<StationaryPixelsTest>(tolerance_px);
}

std::shared_ptr<ReliabilityTest> make_ego_motion_test() {
  return std::make_shared<EgoMotionTest>();
}

std::shared_ptr<ReliabilityTest> make_sharpness_test() {
  return std::make_shared<SharpnessTest>();
}

std::shared_ptr<ReliabilityTest> make_optical_flow_test() {
  return std::make_shared<OpticalFlowTest>();
}

std::shared_ptr<ReliabilityTest> make_interframe_test(const Eigen::Vector4d& block_weights) {
  CFFDI_CHECK(block_weights.allFinite() && block_weights.minCoeff() >= 0.0 &&
                  block_weights.maxCoeff() > 0.0,
              "interframe block weights must be finite, >= 0 and not all zero");
  return std::make_shared<InterframeTest>(block_weights);
}

ReliabilityRegistry::ReliabilityRegistry(int window) : window_(window), scales_(0) {
  CFFDI_CHECK(window >= 1, "the reliability window must hold at least 1 frame, got " << window);
}

ReliabilityRegistry ReliabilityRegistry::paper(const ReliabilityConfig& config) {
  config.validate();
  ReliabilityRegistry registry(2);
  registry.add(make_feature_count_test(), config.scales[0]);
  registry.add(make_stationary_pixels_test(config.stationary_tolerance_px), config.scales[1]);
  registry.add(make_ego_motion_test(), config.scales[2]);
  registry.add(make_sharpness_test(), config.scales[3]);
  registry.add(make_optical_flow_test(), config.scales[4]);
  registry.add(make_interframe_test(config.interframe_weights), config.scales[5]);
  return registry;
}

void ReliabilityRegistry::add(std::shared_ptr<ReliabilityTest> test, double scale) {
  CFFDI_CHECK(test != nullptr, "cannot add a null reliability test");
  const std::string name = test->name();
  CFFDI_CHECK(std::isfinite(scale) && scale > 0.0,
              "the scale of reliability test '" << name << "' must be positive and finite, got "
                                                << scale);
  for (const auto& t : tests_) {
    CFFDI_CHECK(t->name() != name, "a reliability test named '" << name << "' is registered");
  }
  tests_.push_back(std::move(test));
  scales_.conservativeResize(scales_.size() + 1);
  scales_[scales_.size() - 1] = scale;
}

std::vector<std::string> ReliabilityRegistry::names() const {
  std::vector<std::string> out;
  out.reserve(tests_.size());
  for (const auto& t : tests_) out.push_back(t->name());
  return out;
}

std::optional<ReliabilityRegistry::StationaryPixels> ReliabilityRegistry::stationary_pixels()
    const {
  for (std::size_t t = 0; t < tests_.size(); ++t) {
    if (const auto* test = dynamic_cast<const StationaryPixelsTest*>(tests_[t].get())) {
      return StationaryPixels{static_cast<int>(t), test->tolerance_px()};
    }
  }
  return std::nullopt;
}

Eigen::VectorXd ReliabilityRegistry::statistics(const std::vector<const FrameRecord*>& window,
                                                const ReliabilityContext& context) const {
  CFFDI_CHECK(static_cast<int>(window.size()) == window_,
              "the window holds " << window.size() << " frames, the registry's is " << window_);
  for (const FrameRecord* f : window) CFFDI_CHECK(f != nullptr, "the window holds a null frame");
  CFFDI_CHECK(context.map != nullptr, "the reliability context has no landmark map");
  CFFDI_CHECK(context.camera != nullptr, "the reliability context has no camera");
  Eigen::VectorXd s(size());
  for (int j = 0; j < size(); ++j) {
    const ReliabilityTest& test = *tests_[static_cast<std::size_t>(j)];
    s[j] = test.statistic(window, context);
    // A NaN would pass tanh and every density unnoticed; a negative value leaves [0, 1].
    if (!(s[j] >= 0.0)) {
      throw Error("reliability test '" + test.name() + "' returned " + std::to_string(s[j]) +
                  "; a statistic must be >= 0 (not NaN)");
    }
  }
  return s;
}

Eigen::VectorXd ReliabilityRegistry::normalise(const Eigen::VectorXd& statistics) const {
  CFFDI_CHECK(statistics.size() == size(),
              "expected " << size() << " statistics, got " << statistics.size());
  Eigen::VectorXd r(size());
  for (int j = 0; j < size(); ++j) {
    // r lies in [0, 1] only for s >= 0, which every test's statistic is (counts and norms).
    CFFDI_CHECK(statistics[j] >= 0.0, "statistic " << j << " ('" << tests_[static_cast<std::size_t>(j)]->name()
                                                   << "') must be >= 0 (not NaN), got "
                                                   << statistics[j]);
    const double t = std::tanh(statistics[j] / scales_[j]);
    r[j] = tests_[static_cast<std::size_t>(j)]->higher_is_healthy() ? 1.0 - t : t;
  }
  return r;
}

Eigen::VectorXd ReliabilityRegistry::evaluate(const std::vector<const FrameRecord*>& window,
                                              const ReliabilityContext& context) const {
  return normalise(statistics(window, context));
}

}  // namespace cffdi
