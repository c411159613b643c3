#include "cffdi/pnp.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "cffdi/error.h"

namespace cffdi {

std::string pose_status_name(PoseStatus status) {
  switch (status) {
    case PoseStatus::Ok:
      return "ok";
    case PoseStatus::TooFewCorrespondences:
      return "too_few_correspondences";
    case PoseStatus::RansacFailed:
      return "ransac_failed";
    case PoseStatus::RefinementFailed:
      return "refinement_failed";
    case PoseStatus::NonFinite:
      return "non_finite";
  }
  return "unknown";
}

namespace {

using Points = Eigen::Matrix<double, Eigen::Dynamic, 3>;
using Pixels = Eigen::Matrix<double, Eigen::Dynamic, 2>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// LM from the RANSAC pose converges in 2 (noise-free) to 7 (0.5 px noise) iterations on
// well-posed frames: it is Gauss-Newton on a small-residual problem started within a fraction of
// a pixel of the optimum. 15 bounds the worst case at about 1 ms for 300 points, and a frame that
// has not converged by then is badly conditioned, which the caller should hear about as a status
// rather than wait for.
constexpr int kRefinementIterations = 15;
// The information matrix of [δp / depth, δθ] (both in radians of image motion) is declared singular
// below this reciprocal condition number (Cholesky's 1-norm estimate): collinear or coincident
// landmarks leave a direction of the pose unobserved, and its eigenvalue is then round-off
// (~1e-16), while the narrowest healthy views (a 30 degree field of view, rotation and
// translation strongly correlated) stay above 1e-8.
constexpr double kMinReciprocalCondition = 1e-12;

// Asteroid-to-camera transform p_C = r p_A + t, the parametrisation of OpenCV and the refinement.
struct CameraPose {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d rotation_from_vector(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}

bool finite_pose(const CameraPose& pose) { return pose.r.allFinite() && pose.t.allFinite(); }

CameraPose from_state_pose(const Eigen::Vector3d& position, const Quaternion& attitude) {
  CameraPose pose;
  pose.r = quat_to_dcm(attitude);
  pose.t = -pose.r * position;
  return pose;
}

void check_sizes(const Points& points, const Pixels& pixels) {
  CFFDI_CHECK(points.rows() == pixels.rows(),
              "points (" << points.rows() << " x 3) and pixels (" << pixels.rows()
                         << " x 2) must have the same number of rows");
}

bool rows_finite(const Points& points, const Pixels& pixels) {
  return points.allFinite() && pixels.allFinite();
}


// Indices of the correspondences in front of the camera whose reprojection error is within the
// threshold, in double precision (OpenCV's RANSAC scores in float and ignores cheirality).
std::vector<int> consensus(const Points& points, const Pixels& pixels, const PinholeCamera& camera,
                           const CameraPose& pose, double threshold_px) {
  std::vector<int> inliers;
  inliers.reserve(static_cast<std::size_t>(points.rows()));
  const double t2 = threshold_px * threshold_px;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d pc = pose.r * points.row(i).transpose() + pose.t;
    if (!(pc.z() > 0.0)) continue;
    const Eigen::Vector2d e = camera.project(pc) - pixels.row(i).transpose();
    if (e.squaredNorm() <= t2) inliers.push_back(static_cast<int>(i));
  }
  return inliers;
}

// OpenCV wants row-major N x 3 / N x 2 matrices; the landmark coordinates are shifted to their
// centroid first, because solvePnPRansac scores and fits in float, and 1e3 m coordinates in float
// carry 1e-4 m of round-off where centred ones carry 1e-5 m.
struct CvInput {
  cv::Mat object;
  cv::Mat image;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
};

CvInput to_cv(const Points& points, const Pixels& pixels, bool centre) {
  CvInput in;
  const int n = static_cast<int>(points.rows());
  if (centre && n > 0) in.centroid = points.colwise().mean().transpose();
  in.object.create(n, 3, CV_64F);
  in.image.create(n, 2, CV_64F);
  for (int i = 0; i < n; ++i) {
    double* o = in.object.ptr<double>(i);
    double* p = in.image.ptr<double>(i);
    for (int k = 0; k < 3; ++k) o[k] = points(i, k) - in.centroid[k];
    p[0] = pixels(i, 0);
    p[1] = pixels(i, 1);
  }
  return in;
}

cv::Mat intrinsics(const PinholeCamera& camera) {
  cv::Mat k = cv::Mat::eye(3, 3, CV_64F);
  k.at<double>(0, 0) = camera.fx();
  k.at<double>(1, 1) = camera.fy();
  k.at<double>(0, 2) = camera.cx();
  k.at<double>(1, 2) = camera.cy();
  return k;
}

CameraPose from_cv(const cv::Mat& rvec, const cv::Mat& tvec, const Eigen::Vector3d& centroid) {
  CameraPose pose;
  const Eigen::Vector3d r(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  pose.r = rotation_from_vector(r);
  // OpenCV solved p_C = r (p_A - c) + t'; in the original coordinates t = t' - r c.
  pose.t = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)) -
           pose.r * centroid;
  return pose;
}

// The pinhole reprojection residual of one landmark, for Ceres' automatic differentiation.
struct ReprojectionResidual {
  ReprojectionResidual(const Eigen::Vector3d& point, const Eigen::Vector2d& pixel,
                       const PinholeCamera& camera)
      : point_(point),
        pixel_(pixel),
        fx_(camera.fx()),
        fy_(camera.fy()),
        cx_(camera.cx()),
        cy_(camera.cy()) {}

  template <typename T>
  bool operator()(const T* rotation, const T* translation, T* residual) const {
    const T p[3] = {T(point_.x()), T(point_.y()), T(point_.z())};
    T pc[3];
    ceres::AngleAxisRotatePoint(rotation, p, pc);
    pc[0] += translation[0];
    pc[1] += translation[1];
    pc[2] += translation[2];
    // A step that takes a landmark behind the camera is not a pose the image can come from:
    // rejecting it makes LM shorten the step.
    if (!(pc[2] > T(0.0))) return false;
    residual[0] = T(fx_) * pc[0] / pc[2] + T(cx_) - T(pixel_.x());
    residual[1] = T(fy_) * pc[1] / pc[2] + T(cy_) - T(pixel_.y());
    return true;
  }

  Eigen::Vector3d point_;
  Eigen::Vector2d pixel_;
  double fx_, fy_, cx_, cy_;
};

// LM over the inliers with the Huber loss; false unless it converged to a finite pose.
bool refine_pose(const Points& points, const Pixels& pixels, const std::vector<int>& inliers,
                 const PinholeCamera& camera, double huber_scale_px, CameraPose* pose) {
  Eigen::Vector3d rotation = rotation_vector(pose->r);
  Eigen::Vector3d translation = pose->t;

  ceres::Problem::Options problem_options;
  ceres::Problem problem(problem_options);
  // The problem owns and deletes the shared loss once.
  ceres::LossFunction* loss = new ceres::HuberLoss(huber_scale_px);
  for (const int i : inliers) {
    auto* cost = new ceres::AutoDiffCostFunction<ReprojectionResidual, 2, 3, 3>(
        new ReprojectionResidual(points.row(i).transpose(), pixels.row(i).transpose(), camera));
    problem.AddResidualBlock(cost, loss, rotation.data(), translation.data());
  }

  ceres::Solver::Options options;
  // Six parameters: the normal equations are 6 x 6 and a dense QR of the 2N x 6 Jacobian is the
  // cheapest exact solver (a Schur complement has nothing to eliminate with one pose block).
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = kRefinementIterations;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  // A step below 1e-10 of the parameters (1e-7 m at 1 km) ends it: with quadratic convergence
  // the noise-free optimum is then reached to ~1e-12 m; every iteration costs tens of microseconds.
  options.function_tolerance = 1e-10;
  options.gradient_tolerance = 1e-14;
  options.parameter_tolerance = 1e-10;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (summary.termination_type != ceres::CONVERGENCE) return false;
  if (!rotation.allFinite() || !translation.allFinite()) return false;
  pose->r = rotation_from_vector(rotation);
  pose->t = translation;
  return finite_pose(*pose);
}

// Reprojection statistics and the covariance of [δp, δθ] at the pose (pose_information), with
// the Huber weights ρ'(|r_i|^2) of the refinement, so landmarks the loss discounts count less.
struct Fit {
  double rms_px = 0.0;
  Matrix6d covariance = Matrix6d::Identity();
  bool observable = false;
};

Fit evaluate_fit(const Points& points, const Pixels& pixels, const std::vector<int>& inliers,
                 const PinholeCamera& camera, const CameraPose& pose, double huber_scale_px,
                 double sigma_px) {
  Fit fit;
  const auto n = static_cast<Eigen::Index>(inliers.size());
  if (n == 0) return fit;
  Points camera_points(n, 3);
  Eigen::VectorXd weights(n);
  double sum_sq = 0.0;
  const double b = huber_scale_px * huber_scale_px;
  for (Eigen::Index k = 0; k < n; ++k) {
    const int i = inliers[static_cast<std::size_t>(k)];
    const Eigen::Vector3d pc = pose.r * points.row(i).transpose() + pose.t;
    const double s = (camera.project(pc) - pixels.row(i).transpose()).squaredNorm();
    sum_sq += s;
    camera_points.row(k) = pc.transpose();
    weights[k] = s <= b ? 1.0 : std::sqrt(b / s);
  }
  fit.rms_px = std::sqrt(sum_sq / static_cast<double>(n));
  fit.observable = pose_covariance(pose_information(camera_points, pose.r, camera, sigma_px,
                                                    &weights),
                                   camera_points, fit.covariance);
  if (!fit.observable) fit.covariance = Matrix6d::Identity();
  return fit;
}

// Our pose (position in A, attitude camera -> A) from the asteroid-to-camera transform:
// R(q) = r^T and p = -r^T t.
void set_pose(const CameraPose& pose, PoseEstimate* out) {
  out->attitude = rotation_to_quat(pose.r.transpose());
  out->position = -pose.r.transpose() * pose.t;
}

// J_i = J_π(p_C,i) [-T, [p_C,i]x] of pose_information; `dpc` holds -T in its left columns.
Eigen::Matrix<double, 2, 6> pose_jacobian(const Eigen::Vector3d& pc, const PinholeCamera& camera,
                                          Eigen::Matrix<double, 3, 6>& dpc) {
  dpc.rightCols<3>() = skew(pc);
  return camera.projection_jacobian(pc) * dpc;
}

}  // namespace

Eigen::Matrix<double, 6, 6> pose_information(
    const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3>>& camera_points,
    const Eigen::Matrix3d& dcm, const PinholeCamera& camera, double sigma_px,
    const Eigen::VectorXd* weights) {
  CFFDI_CHECK(std::isfinite(sigma_px) && sigma_px > 0.0,
              "sigma_px must be positive and finite, got " << sigma_px);
  CFFDI_CHECK(weights == nullptr || weights->size() == camera_points.rows(),
              "weights has " << (weights ? weights->size() : 0) << " entries for "
                             << camera_points.rows() << " points");
  Matrix6d information = Matrix6d::Zero();
  Eigen::Matrix<double, 3, 6> dpc;
  dpc.leftCols<3>() = -dcm;
  for (Eigen::Index i = 0; i < camera_points.rows(); ++i) {
    const Eigen::Matrix<double, 2, 6> j =
        pose_jacobian(camera_points.row(i).transpose(), camera, dpc);
    const double w = weights == nullptr ? 1.0 : (*weights)[i];
    information.noalias() += w * j.transpose() * j;
  }
  return information / (sigma_px * sigma_px);
}

Eigen::Matrix<double, 6, 6> pose_information_term(const Eigen::Vector3d& camera_point,
                                                  const Eigen::Matrix3d& dcm,
                                                  const PinholeCamera& camera) {
  Eigen::Matrix<double, 3, 6> dpc;
  dpc.leftCols<3>() = -dcm;
  const Eigen::Matrix<double, 2, 6> j = pose_jacobian(camera_point, camera, dpc);
  return j.transpose() * j;
}

bool pose_covariance(const Eigen::Matrix<double, 6, 6>& information,
                     const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3>>& camera_points,
                     Eigen::Matrix<double, 6, 6>& covariance) {
  if (camera_points.rows() == 0 || !information.allFinite()) return false;
  // The conditioning test runs on [δp / depth, δθ], where both blocks move the image by the same
  // amount per unit; in metres and radians the blocks differ by depth^2 ~ 1e6 on their own.
  const double depth = camera_points.col(2).mean();
  Eigen::Matrix<double, 6, 1> scale;
  scale << Eigen::Vector3d::Constant(depth), Eigen::Vector3d::Ones();
  const Matrix6d scaled = scale.asDiagonal() * information * scale.asDiagonal();
  // Cholesky's estimate of the reciprocal condition number (1-norm) stands in for the
  // eigenvalue ratio: the same order of magnitude at a fraction of the cost, which matters to
  // the counterfactual sampler's thousands of calls per second.
  const Eigen::LLT<Matrix6d> llt(scaled);
  if (llt.info() != Eigen::Success || !(llt.rcond() > kMinReciprocalCondition)) return false;
  const Matrix6d scaled_cov = llt.solve(Matrix6d::Identity());
  Matrix6d c = scale.asDiagonal() * scaled_cov * scale.asDiagonal();
  c = 0.5 * (c + c.transpose()).eval();
  if (!c.allFinite()) return false;
  covariance = c;
  return true;
}

void PnpConfig::validate() const {
  CFFDI_CHECK(min_correspondences >= 4,
              "min_correspondences must be >= 4 (PnP needs 4 points), got " << min_correspondences);
  CFFDI_CHECK(min_inliers >= 3, "min_inliers must be >= 3 (6 pose parameters), got " << min_inliers);
  CFFDI_CHECK(ransac_iterations >= 1 && ransac_iterations <= kMaxRansacIterations,
              "ransac_iterations must lie in [1, " << kMaxRansacIterations << "], got "
                                                  << ransac_iterations);
  CFFDI_CHECK(std::isfinite(ransac_threshold_px) && ransac_threshold_px > 0.0,
              "ransac_threshold_px must be positive, got " << ransac_threshold_px);
  CFFDI_CHECK(std::isfinite(ransac_confidence) && ransac_confidence > 0.0 && ransac_confidence < 1.0,
              "ransac_confidence must lie in (0, 1), got " << ransac_confidence);
  CFFDI_CHECK(std::isfinite(huber_scale_px) && huber_scale_px > 0.0,
              "huber_scale_px must be positive, got " << huber_scale_px);
  CFFDI_CHECK(std::isfinite(pixel_sigma_px) && pixel_sigma_px > 0.0,
              "pixel_sigma_px must be positive, got " << pixel_sigma_px);
}

PoseEstimate estimate_pose(const Points& points, const Pixels& pixels, const PinholeCamera& camera,
                           const PnpConfig& config, const State* prior) {
  check_sizes(points, pixels);
  config.validate();
  PoseEstimate out;
  if (!rows_finite(points, pixels)) {
    out.status = PoseStatus::NonFinite;
    return out;
  }
  const Eigen::Index n = points.rows();
  if (n < config.min_correspondences || n < 4) {
    out.status = PoseStatus::TooFewCorrespondences;
    return out;
  }

  // The hypotheses come from OpenCV's RANSAC without an extrinsic guess. In OpenCV 4.x the flag
  // picks the minimal solver only for P3P/AP3P; with EPNP, SQPNP or ITERATIVE every sample is
  // solved by EPnP on 5 points and the flag only picks the final fit on the consensus set. AP3P
  // samples 4 points (3 to solve, 1 to choose among the roots), so with 30 % outliers a sample is
  // clean with probability 0.24 instead of 0.17 for 5, and each kernel call is cheaper: RANSAC
  // takes about half the time of the EPnP kernel for the same confidence. The consensus fit is
  // then EPnP (OpenCV's choice for P3P-family flags), closed form and start-free; its float-
  // precision pose is a start for the refinement, which reaches the optimum in 2-7 iterations.
  // The prior is not passed as an extrinsic guess with SOLVEPNP_ITERATIVE: OpenCV's EPnP kernel
  // overwrites the guess with each sample's model, so the final LM would start from the last
  // sample drawn, not from the prior; and a prior-seeded estimate would inherit the errors of the
  // filter it is meant to check (under a fault the EKF prediction is what is wrong). The prior
  // only competes below as one more hypothesis that the correspondences must confirm.
  CameraPose start;
  std::vector<int> inliers;
  {
    const CvInput in = to_cv(points, pixels, true);
    cv::Mat rvec, tvec;
    std::vector<int> cv_inliers;
    bool found = false;
    try {
      found = cv::solvePnPRansac(in.object, in.image, intrinsics(camera), cv::noArray(), rvec,
                                 tvec, false, config.ransac_iterations,
                                 static_cast<float>(config.ransac_threshold_px),
                                 config.ransac_confidence, cv_inliers, cv::SOLVEPNP_AP3P);
    } catch (const cv::Exception&) {
      found = false;  // degenerate samples (e.g. all collinear) can make OpenCV's solvers throw
    }
    if (found && rvec.total() == 3 && tvec.total() == 3) {
      const CameraPose candidate = from_cv(rvec, tvec, in.centroid);
      if (finite_pose(candidate)) {
        start = candidate;
        inliers = consensus(points, pixels, camera, start, config.ransac_threshold_px);
      }
    }
  }
  // The prior wins only by explaining strictly more correspondences than RANSAC's model: it
  // rescues frames where 100 samples missed an all-inlier set, and a wrong prior explains little.
  if (prior != nullptr && prior->allFinite()) {
    const Quaternion q = prior->segment<4>(kAttitude);
    const double qn = q.norm();
    if (qn > 0.5 && qn < 2.0) {
      const CameraPose candidate = from_state_pose(prior->segment<3>(kPosition), q / qn);
      std::vector<int> prior_inliers =
          consensus(points, pixels, camera, candidate, config.ransac_threshold_px);
      if (prior_inliers.size() > inliers.size()) {
        start = candidate;
        inliers = std::move(prior_inliers);
      }
    }
  }
  if (static_cast<int>(inliers.size()) < config.min_inliers || inliers.size() < 3) {
    out.status = PoseStatus::RansacFailed;
    return out;
  }

  CameraPose pose = start;
  if (config.refine) {
    if (!refine_pose(points, pixels, inliers, camera, config.huber_scale_px, &pose)) {
      out.status = PoseStatus::RefinementFailed;
      return out;
    }
  } else if (!finite_pose(pose)) {
    out.status = PoseStatus::NonFinite;
    return out;
  }

  const Fit fit = evaluate_fit(points, pixels, inliers, camera, pose, config.huber_scale_px,
                               config.pixel_sigma_px);
  if (!fit.observable) {
    // The inliers do not determine all six pose parameters (collinear or coincident landmarks).
    out.status = PoseStatus::RefinementFailed;
    return out;
  }
  set_pose(pose, &out);
  if (!out.position.allFinite() || !out.attitude.allFinite()) {
    out = PoseEstimate{};
    out.status = PoseStatus::NonFinite;
    return out;
  }
  out.covariance = fit.covariance;
  out.rms_reprojection_px = fit.rms_px;
  out.inliers = std::move(inliers);
  out.status = PoseStatus::Ok;
  return out;
}

PoseEstimate estimate_pose_opencv_only(const Points& points, const Pixels& pixels,
                                       const PinholeCamera& camera) {
  check_sizes(points, pixels);
  PoseEstimate out;
  if (!rows_finite(points, pixels)) {
    out.status = PoseStatus::NonFinite;
    return out;
  }
  const Eigen::Index n = points.rows();
  // The iterative solver's DLT start needs 6 points for a general (non-planar) configuration.
  if (n < 6) {
    out.status = PoseStatus::TooFewCorrespondences;
    return out;
  }
  // The raw coordinates, as a user calling OpenCV would pass them: this is the peer.
  const CvInput in = to_cv(points, pixels, false);
  cv::Mat rvec, tvec;
  bool solved = false;
  try {
    solved = cv::solvePnP(in.object, in.image, intrinsics(camera), cv::noArray(), rvec, tvec,
                          false, cv::SOLVEPNP_ITERATIVE);
  } catch (const cv::Exception&) {
    solved = false;
  }
  if (!solved || rvec.total() != 3 || tvec.total() != 3) {
    out.status = PoseStatus::RefinementFailed;
    return out;
  }
  const CameraPose pose = from_cv(rvec, tvec, in.centroid);
  if (!finite_pose(pose)) {
    out.status = PoseStatus::NonFinite;
    return out;
  }
  std::vector<int> all(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) all[static_cast<std::size_t>(i)] = static_cast<int>(i);
  // Without a configured pixel noise the peer's covariance uses the residuals' own scale,
  // σ^2 = Σ|r|^2 / (2N - 6) per coordinate, and no robust weights (an infinite Huber scale).
  const Fit unit = evaluate_fit(points, pixels, all, camera, pose,
                                std::numeric_limits<double>::infinity(), 1.0);
  if (!unit.observable) {
    out.status = PoseStatus::RefinementFailed;
    return out;
  }
  set_pose(pose, &out);
  // rms^2 is Σ|r|^2 / N over 2N scalar residuals, 6 of their degrees of freedom fitted.
  const double dof = 2.0 * static_cast<double>(n) - 6.0;
  const double sigma2 =
      std::max(unit.rms_px * unit.rms_px * static_cast<double>(n) / dof, 1e-12);
  out.covariance = unit.covariance * sigma2;
  out.rms_reprojection_px = unit.rms_px;
  out.inliers = std::move(all);
  out.status = PoseStatus::Ok;
  return out;
}

}  // namespace cffdi
