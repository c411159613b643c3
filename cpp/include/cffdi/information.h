// The information metrics of the paper's section "Information-Theoretic Diagnostic Metrics", from
// the density models and KL divergences of density.h.
//
// Metrics, with p_j = p(r | do(u), do(delta_j)), j = 0 the fault-free hypothesis delta_0:
//   ED(r)           = E_{u ~ U} p(r | do(u), do(delta_0))            (eq. ED, Remark 1)
//   D_detect^i(u)   = KL(p_i || ED)                                  (eq. detect)
//   D_isolate^i(u)  = sum_{j = 1..M, j != i} KL(p_i || p_j)          (eq. isolate)
//   EI(u | delta_i) = D_detect^i(u) + D_isolate^i(u),  i = 1..M      (eq. EI)
//   EI_w(u)         = sum_{i = 1..M} w_i EI(u | delta_i)             (eq. EI_weighted)
//
// When the ED is a single Gaussian (one admissible control) D_detect is closed-form; otherwise
// it is a Monte Carlo KL (density.h).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <random>
#include <vector>

#include "cffdi/density.h"
#include "cffdi/error.h"

namespace cffdi {

// Draws of r under each hypothesis at one control u: index 0 is delta_0, 1..M the faults.
struct HypothesisSamples {
  std::vector<Eigen::MatrixXd> samples;
};

enum class DensityModel { Gaussian, Kde };

struct InformationConfig {
  DensityModel model = DensityModel::Gaussian;
  int kl_draws = 200;  // Monte Carlo draws of each KL without a closed form
  double regularization = kDefaultRegularization;

  // Throws InvalidArgument for kl_draws < 1, a negative or non-finite regularisation or an
  // unknown model.
  void validate() const {
    CFFDI_CHECK(model == DensityModel::Gaussian || model == DensityModel::Kde,
                "model must be DensityModel.Gaussian or DensityModel.Kde");
    CFFDI_CHECK(kl_draws >= 1, "kl_draws must be >= 1, got " << kl_draws);
    CFFDI_CHECK(std::isfinite(regularization) && regularization >= 0.0,
                "regularization must be finite and >= 0, got " << regularization);
  }
};

// The baseline ED: under DensityModel::Gaussian the equal-weight mixture of the Gaussians
// fitted to the fault-free draws at each admissible control (Remark 1); under Kde one KDE of
// all those draws pooled (Remark 1's alternative).
struct EffectDistribution {
  DensityModel model = DensityModel::Gaussian;
  GaussianMixture mixture;  // model == Gaussian
  KernelDensity kde;        // model == Kde
  int dimension() const;
  Eigen::VectorXd log_density(const Eigen::MatrixXd& points) const;
};

// healthy_per_control[k]: draws of r under delta_0 at admissible control k (at least one).
EffectDistribution effect_distribution(const std::vector<Eigen::MatrixXd>& healthy_per_control,
                                       const InformationConfig& config = {});
// ed_mixture: ED from the fault-free Gaussians per admissible control (Remark 1).
GaussianMixture ed_mixture(const std::vector<GaussianModel>& healthy_per_control);

// D_detect = KL(p_i || ED); closed form when the ED is a single Gaussian.
double detectability(const GaussianModel& p_i, const GaussianMixture& ed, int draws,
                     std::mt19937_64& rng);
// models[0] = delta_0, models[1..M] the faults; i in 1..M.
double isolability(int i, const std::vector<GaussianModel>& models);

// Per fault i = 1..M, at index i - 1.
struct InformationMetrics {
  Eigen::VectorXd detect;
  Eigen::VectorXd isolate;
  Eigen::VectorXd ei;  // detect + isolate
};

// From fitted Gaussians (the hot path: closed-form isolation KLs, Monte Carlo detection KLs
// against a multi-component ED, all faults mapping one set of kl_draws standard-normal draws,
// i.e. common random numbers). models.size() >= 2.
InformationMetrics information_metrics(const std::vector<GaussianModel>& models,
                                       const GaussianMixture& ed, int kl_draws,
                                       std::mt19937_64& rng);
// From draws: fits config.model to every hypothesis and compares against `ed`.
InformationMetrics information_metrics(const HypothesisSamples& at_control,
                                       const EffectDistribution& ed,
                                       const InformationConfig& config, std::mt19937_64& rng);
// Same, with the ED from at_control.samples[0] alone (a single admissible control u).
InformationMetrics information_metrics(const HypothesisSamples& at_control,
                                       const InformationConfig& config, std::mt19937_64& rng);

Eigen::VectorXd effective_information(const HypothesisSamples& at_control,
                                      const EffectDistribution& ed,
                                      const InformationConfig& config, std::mt19937_64& rng);

// sum_i w_i EI_i; weights of ei's length, >= 0, summing to 1 within 1e-9.
double weighted_ei(const Eigen::VectorXd& ei, const Eigen::VectorXd& weights);

}  // namespace cffdi
