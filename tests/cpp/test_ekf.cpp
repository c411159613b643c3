#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "cffdi/ekf.h"
#include "cffdi/error.h"

namespace cffdi {
namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix12d = Eigen::Matrix<double, 12, 12>;

constexpr double kGm = 3.5;  // the default 340 m body at 2.6 g/cm^3

TEST(EkfStatus, NamesAreStable) {
  EXPECT_EQ(update_status_name(UpdateStatus::Accepted), "accepted");
  EXPECT_EQ(update_status_name(UpdateStatus::Rejected), "rejected");
  EXPECT_EQ(update_status_name(UpdateStatus::Skipped), "skipped");
}

Dynamics make_dynamics() {
  Environment env;
  env.gm_m3_s2 = kGm;
  return Dynamics(SpacecraftParams{}, env);
}

State orbit_state() {
  const double r = 1000.0;
  return make_state({r, 0.0, 0.0}, {0.0, std::sqrt(kGm / r), 0.0},
                    quat_exp(Eigen::Vector3d(0.3, -1.2, 0.4)), {0.002, -0.001, 0.003});
}

Eigen::Vector3d torque_at(double t) {
  return {2e-4 * std::sin(0.3 * t), -1e-4 * std::cos(0.2 * t), 1.5e-4 * std::sin(0.1 * t + 1.0)};
}

PoseEstimate measure(const State& truth, double sigma_p, double sigma_q, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  PoseEstimate m;
  m.status = PoseStatus::Ok;
  m.position = truth.segment<3>(kPosition) + sigma_p * Eigen::Vector3d(n(rng), n(rng), n(rng));
  m.attitude = quat_multiply(truth.segment<4>(kAttitude),
                             quat_exp(sigma_q * Eigen::Vector3d(n(rng), n(rng), n(rng))));
  m.covariance.setZero();
  m.covariance.diagonal() << Eigen::Vector3d::Constant(sigma_p * sigma_p),
      Eigen::Vector3d::Constant(sigma_q * sigma_q);
  return m;
}

Matrix12d initial_covariance() {
  Eigen::Matrix<double, 12, 1> sd;
  sd << Eigen::Vector3d::Constant(30.0), Eigen::Vector3d::Constant(0.05),
      Eigen::Vector3d::Constant(0.05), Eigen::Vector3d::Constant(0.01);
  return sd.cwiseProduct(sd).asDiagonal();
}

State perturbed(const State& x, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  StateTangent d;
  for (int i = 0; i < 12; ++i) d[i] = n(rng);
  d.segment<3>(kTangentPosition) *= 20.0;
  d.segment<3>(kTangentVelocity) *= 0.03;
  d.segment<3>(kTangentAttitude) *= 0.03;
  d.segment<3>(kTangentRate) *= 0.005;
  return state_plus(x, d);
}

bool spd(const Matrix12d& p) {
  if (!p.allFinite() || (p - p.transpose()).cwiseAbs().maxCoeff() != 0.0) return false;
  const Eigen::SelfAdjointEigenSolver<Matrix12d> eig(p);
  return eig.eigenvalues().minCoeff() > 0.0;
}

TEST(Ekf, TransitionIsTheTangentJacobianOfTheStep) {
  const Dynamics d = make_dynamics();
  EkfConfig config;
  config.process_noise_density.setZero();
  Ekf ekf(d, config);
  const State x = orbit_state();
  const Eigen::Vector3d u = torque_at(3.0);
  const double dt = 0.1;
  ekf.initialize(x, Matrix12d::Identity());
  ekf.predict(u, dt);
  // Central differences of step(x ⊕ δ) ⊖ step(x) with steps scaled to each block.
  const State y = d.step(x, u, dt);
  Matrix12d phi;
  for (int k = 0; k < 12; ++k) {
    const double h = k < 3 ? 1e-2 : (k < 6 ? 1e-5 : 1e-6);
    StateTangent e = StateTangent::Zero();
    e[k] = h;
    phi.col(k) = (state_difference(d.step(state_plus(x, e), u, dt), y) -
                  state_difference(d.step(state_plus(x, -e), u, dt), y)) /
                 (2.0 * h);
  }
  const Matrix12d expected = phi * phi.transpose();
  EXPECT_LT((ekf.covariance() - expected).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((ekf.state() - y).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Ekf, ConvergesOnAnOrbitWithNoisyPoses) {
  const Dynamics d = make_dynamics();
  Ekf ekf(d, EkfConfig{});
  std::mt19937_64 rng(20);
  State truth = orbit_state();
  ekf.initialize(perturbed(truth, rng), initial_covariance());
  const double sigma_p = 2.0, sigma_q = 2e-3, dt = 0.02;
  double sum_p = 0.0, sum_q = 0.0;
  int counted = 0, accepted = 0;
  const int frames = 600;  // 60 s at 10 Hz
  for (int frame = 0; frame < frames; ++frame) {
    for (int k = 0; k < 5; ++k) {
      const Eigen::Vector3d u = torque_at((frame * 5 + k) * dt);
      truth = d.step(truth, u, dt);
      ekf.predict(u, dt);
    }
    accepted += ekf.update_pose(measure(truth, sigma_p, sigma_q, rng)) == UpdateStatus::Accepted;
    if (frame >= frames - 200) {
      const StateTangent e = state_difference(ekf.state(), truth);
      sum_p += e.segment<3>(kTangentPosition).squaredNorm();
      sum_q += e.segment<3>(kTangentAttitude).squaredNorm();
      ++counted;
    }
  }
  EXPECT_GE(accepted, frames - 5);  // a 0.999 gate rejects about one good measurement in 1000
  const double rms_p = std::sqrt(sum_p / counted);
  const double rms_q = std::sqrt(sum_q / counted);
  // The measurement's own 3-D error is sqrt(3) sigma = 3.5 m and 3.5e-3 rad.
  EXPECT_LT(rms_p, sigma_p);
  EXPECT_LT(rms_q, sigma_q);
  EXPECT_LT((ekf.state().segment<3>(kVelocity) - truth.segment<3>(kVelocity)).norm(), 0.05);
}

TEST(Ekf, ErrorCovarianceIsTheSpreadOfTheErrorOfAnInflatedFilter) {
  // A filter started with its rate sigma inflated (as a restart does) spreads its attitude
  // while it only predicts, and takes larger gains than the truth's spread warrants when a pose
  // comes; error_covariance follows both from the truth's spread. Over many truths drawn from
  // it, the estimate's errors have that covariance, not the filter's: after two frames without
  // a pose, and after three more with one.
  const Dynamics d = make_dynamics();
  EkfConfig config;
  config.process_noise_density.setZero();  // the truths below have no process noise
  config.gate_chi2 = 1e12;                 // every pose is fused: the gate is not under test
  const State start = orbit_state();
  Eigen::Matrix<double, 12, 1> sd;
  sd << Eigen::Vector3d::Constant(2.0), Eigen::Vector3d::Constant(0.01),
      Eigen::Vector3d::Constant(2e-3), Eigen::Vector3d::Constant(1e-3);
  const Matrix12d error = sd.cwiseProduct(sd).asDiagonal();
  Matrix12d inflated = error;
  inflated.diagonal().segment<3>(kTangentRate).setConstant(0.3 * 0.3);
  const Matrix12d root = error.llt().matrixL();
  std::mt19937_64 rng(31);
  std::normal_distribution<double> n(0.0, 1.0);
  const int trials = 2000;
  const int checks[2] = {2, 5};  // frames flown when the errors are compared
  Matrix12d spread[2] = {Matrix12d::Zero(), Matrix12d::Zero()};
  Matrix12d predicted[2], filter[2];
  for (int trial = 0; trial < trials; ++trial) {
    StateTangent xi;
    for (int i = 0; i < 12; ++i) xi[i] = n(rng);
    State truth = state_plus(start, root * xi);
    Ekf ekf(d, config);
    ekf.initialize(start, inflated, error);
    int check = 0;
    for (int frame = 0; frame < checks[1]; ++frame) {
      for (int k = 0; k < 5; ++k) {
        const Eigen::Vector3d u = torque_at((frame * 5 + k) * 0.02);
        truth = d.step(truth, u, 0.02);
        ekf.predict(u, 0.02);
      }
      if (frame >= checks[0]) {
        ASSERT_EQ(ekf.update_pose(measure(truth, 2.0, 2e-3, rng)), UpdateStatus::Accepted);
      }
      if (frame + 1 == checks[check]) {
        const StateTangent e = state_difference(truth, ekf.state());
        spread[check] += e * e.transpose() / trials;
        // The same in every trial: the covariances depend on no draw.
        predicted[check] = ekf.error_covariance();
        filter[check] = ekf.covariance();
        ++check;
      }
    }
  }
  for (int c = 0; c < 2; ++c) {
    for (int i = 0; i < 12; ++i) {
      // 2000 draws estimate a variance to 3 %; 15 % is 5 standard errors.
      EXPECT_NEAR(spread[c](i, i) / predicted[c](i, i), 1.0, 0.15)
          << "after " << checks[c] << " frames, tangent component " << i;
    }
    EXPECT_TRUE(spd(predicted[c]));
  }
  // Without a pose the filter's attitude spreads with its inflated rate; the truth's does not.
  EXPECT_GT(filter[0](kTangentAttitude, kTangentAttitude),
            100.0 * spread[0](kTangentAttitude, kTangentAttitude));
  Ekf ekf(d, config);
  Matrix12d asym = error;
  asym(0, 1) = 1.0;
  EXPECT_THROW(ekf.initialize(start, inflated, asym), InvalidArgument);
}

TEST(Ekf, CovarianceStaysSymmetricPositiveDefiniteOver2000Frames) {
  const Dynamics d = make_dynamics();
  Ekf ekf(d, EkfConfig{});
  std::mt19937_64 rng(21);
  State truth = orbit_state();
  ekf.initialize(perturbed(truth, rng), initial_covariance());
  int rejected = 0, skipped = 0, accepted = 0;
  for (int frame = 0; frame < 2000; ++frame) {
    for (int k = 0; k < 5; ++k) {
      const Eigen::Vector3d u = torque_at((frame * 5 + k) * 0.02);
      truth = d.step(truth, u, 0.02);
      ekf.predict(u, 0.02);
    }
    PoseEstimate m = measure(truth, 1.0, 1e-3, rng);
    if (frame % 13 == 6) m = measure(truth, 1e-3, 1e-6, rng);  // near-singular innovation
    if (frame % 17 == 8) m.covariance *= 1e4;                  // nearly uninformative
    // A 100 m jump is consistent with a 100 m sigma, so the weak frames carry no outlier.
    const bool outlier = frame % 7 == 3 && frame % 17 != 8;
    if (outlier) m.position += Eigen::Vector3d(100.0, -50.0, 30.0);
    bool bad = false;
    if (frame % 11 == 5) m.status = PoseStatus::RansacFailed, bad = true;
    if (frame % 19 == 9) m.covariance(0, 0) = -1.0, bad = true;  // not positive definite
    if (frame % 23 == 10) m.position.x() = std::numeric_limits<double>::quiet_NaN(), bad = true;
    const UpdateStatus status = ekf.update_pose(m);
    if (bad) {
      ASSERT_EQ(status, UpdateStatus::Skipped) << "frame " << frame;
      ++skipped;
    } else if (outlier) {
      ASSERT_EQ(status, UpdateStatus::Rejected) << "frame " << frame;
      ++rejected;
    } else {
      accepted += status == UpdateStatus::Accepted ? 1 : 0;
    }
    ASSERT_TRUE(spd(ekf.covariance())) << "frame " << frame;
    ASSERT_TRUE(ekf.state().allFinite());
  }
  EXPECT_GT(rejected, 200);
  EXPECT_GT(skipped, 250);
  EXPECT_GT(accepted, 1200);  // of ~1300 good measurements; the 0.999 gate drops a few
  EXPECT_LT(state_difference(ekf.state(), truth).segment<3>(kTangentPosition).norm(), 3.0);
}

TEST(Ekf, GateRejectsA100mJumpAndLeavesTheState) {
  const Dynamics d = make_dynamics();
  Ekf ekf(d, EkfConfig{});
  std::mt19937_64 rng(22);
  State truth = orbit_state();
  ekf.initialize(perturbed(truth, rng), initial_covariance());
  for (int frame = 0; frame < 100; ++frame) {
    truth = d.step(truth, Eigen::Vector3d::Zero(), 0.1);
    ekf.predict(Eigen::Vector3d::Zero(), 0.1);
    ekf.update_pose(measure(truth, 1.0, 1e-3, rng));
  }
  truth = d.step(truth, Eigen::Vector3d::Zero(), 0.1);
  ekf.predict(Eigen::Vector3d::Zero(), 0.1);
  const State before = ekf.state();
  const Matrix12d p_before = ekf.covariance();
  PoseEstimate jump = measure(truth, 1.0, 1e-3, rng);
  jump.position += Eigen::Vector3d(0.0, 100.0, 0.0);
  EXPECT_EQ(ekf.update_pose(jump), UpdateStatus::Rejected);
  EXPECT_GT(ekf.last_innovation_chi2(), EkfConfig{}.gate_chi2);
  EXPECT_EQ(ekf.state(), before);
  EXPECT_EQ(ekf.covariance(), p_before);
  // The same measurement without the jump passes.
  jump.position -= Eigen::Vector3d(0.0, 100.0, 0.0);
  EXPECT_EQ(ekf.update_pose(jump), UpdateStatus::Accepted);
  EXPECT_LT(ekf.last_innovation_chi2(), EkfConfig{}.gate_chi2);
}

TEST(Ekf, SkippedLeavesTheStateAsPredicted) {
  const Dynamics d = make_dynamics();
  Ekf ekf(d, EkfConfig{});
  std::mt19937_64 rng(23);
  const State truth = orbit_state();
  ekf.initialize(truth, initial_covariance());
  ekf.predict(torque_at(0.0), 0.1);
  const State predicted = ekf.state();
  const Matrix12d p = ekf.covariance();
  for (const PoseStatus status : {PoseStatus::TooFewCorrespondences, PoseStatus::RansacFailed,
                                  PoseStatus::RefinementFailed, PoseStatus::NonFinite}) {
    PoseEstimate m = measure(truth, 1.0, 1e-3, rng);
    m.status = status;
    EXPECT_EQ(ekf.update_pose(m), UpdateStatus::Skipped);
    EXPECT_EQ(ekf.state(), predicted);
    EXPECT_EQ(ekf.covariance(), p);
    EXPECT_TRUE(std::isnan(ekf.last_innovation_chi2()));
  }
}

TEST(Ekf, UpdateMovesTowardsTheMeasurementByTheGain) {
  const Dynamics d = make_dynamics();
  Ekf ekf(d, EkfConfig{});
  const State x = orbit_state();
  Matrix12d p0 = Matrix12d::Identity() * 1e-2;
  p0.block<3, 3>(0, 0) = Eigen::Matrix3d::Identity() * 4.0;
  ekf.initialize(x, p0);
  PoseEstimate m;
  m.status = PoseStatus::Ok;
  m.position = x.segment<3>(kPosition) + Eigen::Vector3d(3.0, 0.0, 0.0);
  m.attitude = quat_multiply(x.segment<4>(kAttitude), quat_exp(Eigen::Vector3d(0.0, 0.1, 0.0)));
  m.covariance = Matrix6d::Identity() * 1e-2;
  m.covariance.block<3, 3>(0, 0) = Eigen::Matrix3d::Identity() * 4.0;
  ASSERT_EQ(ekf.update_pose(m), UpdateStatus::Accepted);
  // Equal prior and measurement variances, no cross terms: the estimate goes half way.
  const StateTangent e = state_difference(ekf.state(), x);
  EXPECT_NEAR(e[0], 1.5, 1e-12);
  EXPECT_NEAR(e[kTangentAttitude + 1], 0.05, 1e-12);
  EXPECT_NEAR(ekf.covariance()(0, 0), 2.0, 1e-12);
  // The attitude block, halved, then rotated by the reset Jacobian (which keeps the variance
  // along the correction and mixes the other two by a rotation of about 0.05 rad).
  EXPECT_NEAR(ekf.covariance()(kTangentAttitude + 1, kTangentAttitude + 1), 5e-3, 1e-12);
  const Eigen::Matrix3d p_att = ekf.covariance().block<3, 3>(kTangentAttitude, kTangentAttitude);
  EXPECT_NEAR(p_att.trace(), 1.5e-2, 1e-5);
  EXPECT_NEAR(ekf.last_innovation_chi2(), 9.0 / 8.0 + 0.01 / 0.02, 1e-9);
}

TEST(Ekf, CallerErrorsThrow) {
  const Dynamics d = make_dynamics();
  Ekf ekf(d, EkfConfig{});
  EXPECT_FALSE(ekf.initialized());
  EXPECT_THROW(ekf.predict(Eigen::Vector3d::Zero(), 0.1), InvalidArgument);
  EXPECT_THROW(ekf.update_pose(PoseEstimate{}), InvalidArgument);
  State x = orbit_state();
  Matrix12d not_spd = Matrix12d::Identity();
  not_spd(3, 3) = -1.0;
  EXPECT_THROW(ekf.initialize(x, not_spd), InvalidArgument);
  Matrix12d asym = Matrix12d::Identity();
  asym(0, 1) = 0.5;
  EXPECT_THROW(ekf.initialize(x, asym), InvalidArgument);
  State nan = x;
  nan[4] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(ekf.initialize(nan, Matrix12d::Identity()), InvalidArgument);
  ekf.initialize(x, Matrix12d::Identity());
  EXPECT_TRUE(ekf.initialized());
  EXPECT_THROW(ekf.predict(Eigen::Vector3d::Zero(), 0.0), InvalidArgument);
  EXPECT_THROW(ekf.predict(Eigen::Vector3d::Constant(std::nan("")), 0.1), InvalidArgument);
  EkfConfig bad;
  bad.gate_chi2 = 0.0;
  EXPECT_THROW(Ekf(d, bad), InvalidArgument);
  bad = EkfConfig{};
  bad.process_noise_density[2] = -1.0;
  EXPECT_THROW(Ekf(d, bad), InvalidArgument);
}

}  // namespace
}  // namespace cffdi
