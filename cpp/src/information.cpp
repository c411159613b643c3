#include "cffdi/information.h"

#include <string>
#include <utility>

#include "cffdi/error.h"
#include "density_detail.h"

namespace cffdi {

using detail::check_samples;
using detail::check_regularization;
using detail::check_model;
using detail::check_mixture;
using detail::check_kde;
using detail::check_draws;
using detail::check_same_dimension;
using detail::standard_normal;
using detail::kl_gaussian_mixture_draws;

int EffectDistribution::dimension() const {
  return model == DensityModel::Gaussian ? mixture.dimension() : kde.dimension();
}

Eigen::VectorXd EffectDistribution::log_density(const Eigen::MatrixXd& points) const {
  return model == DensityModel::Gaussian ? mixture.log_density(points) : kde.log_density(points);
}

namespace {

void check_config(const InformationConfig& config) {
  CFFDI_CHECK(config.kl_draws >= 1, "config.kl_draws must be >= 1, got " << config.kl_draws);
  check_regularization(config.regularization);
}

// Every set has >= 2 draws and the same number of tests; returns that number.
Eigen::Index check_sets(const std::vector<Eigen::MatrixXd>& sets, const char* name) {
  const Eigen::Index d = sets.front().cols();
  for (std::size_t k = 0; k < sets.size(); ++k) {
    const std::string label = std::string(name) + "[" + std::to_string(k) + "]";
    check_samples(sets[k], label.c_str());
    CFFDI_CHECK(sets[k].cols() == d, label << ": has " << sets[k].cols() << " tests, "
                                           << name << "[0] has " << d);
  }
  return d;
}

void check_hypotheses(const HypothesisSamples& h) {
  CFFDI_CHECK(!h.samples.empty(), "hypotheses: the hypothesis set is empty");
  CFFDI_CHECK(h.samples.size() >= 2,
              "hypotheses: needs delta_0 (index 0) and at least one fault, got "
                  << h.samples.size() << " entry");
  check_sets(h.samples, "hypotheses");
}

void check_models(const std::vector<GaussianModel>& models) {
  CFFDI_CHECK(!models.empty(), "models: the hypothesis set is empty");
  CFFDI_CHECK(models.size() >= 2, "models: needs delta_0 (index 0) and at least one fault, got "
                                      << models.size() << " entry");
  for (std::size_t j = 0; j < models.size(); ++j) {
    check_model(models[j], "models");
    CFFDI_CHECK(models[j].dimension() == models[0].dimension(),
                "models[" << j << "]: dimension " << models[j].dimension() << ", models[0] has "
                          << models[0].dimension());
  }
}

}  // namespace

GaussianMixture ed_mixture(const std::vector<GaussianModel>& healthy_per_control) {
  CFFDI_CHECK(!healthy_per_control.empty(),
              "healthy_per_control: needs at least one admissible control");
  return mixture_of(healthy_per_control);
}

EffectDistribution effect_distribution(const std::vector<Eigen::MatrixXd>& healthy_per_control,
                                       const InformationConfig& config) {
  check_config(config);
  CFFDI_CHECK(!healthy_per_control.empty(),
              "healthy_per_control: needs at least one admissible control");
  const Eigen::Index d = check_sets(healthy_per_control, "healthy_per_control");
  EffectDistribution ed;
  ed.model = config.model;
  if (config.model == DensityModel::Gaussian) {
    std::vector<GaussianModel> models;
    models.reserve(healthy_per_control.size());
    for (const auto& s : healthy_per_control) models.push_back(fit_gaussian(s, config.regularization));
    ed.mixture = mixture_of(std::move(models));
  } else {
    Eigen::Index total = 0;
    for (const auto& s : healthy_per_control) total += s.rows();
    Eigen::MatrixXd pooled(total, d);
    Eigen::Index row = 0;
    for (const auto& s : healthy_per_control) {
      pooled.middleRows(row, s.rows()) = s;
      row += s.rows();
    }
    ed.kde = fit_kde(pooled, BandwidthRule::Scott, config.regularization);
  }
  return ed;
}

double detectability(const GaussianModel& p_i, const GaussianMixture& ed, int draws,
                     std::mt19937_64& rng) {
  check_model(p_i, "p_i");
  check_mixture(ed, "ed");
  check_same_dimension(p_i.dimension(), ed.dimension());
  // One admissible control: the ED is that Gaussian, and the KL is exact.
  if (ed.components.size() == 1) return kl_gaussian(p_i, ed.components.front());
  return kl(p_i, ed, draws, rng);
}

double isolability(int i, const std::vector<GaussianModel>& models) {
  check_models(models);
  const int m = static_cast<int>(models.size()) - 1;
  CFFDI_CHECK(i >= 1 && i <= m, "i: must be a fault hypothesis in 1.." << m << ", got " << i);
  double sum = 0.0;
  for (int j = 1; j <= m; ++j) {
    if (j != i) {
      sum += kl_gaussian(models[static_cast<std::size_t>(i)], models[static_cast<std::size_t>(j)]);
    }
  }
  return sum;
}

InformationMetrics information_metrics(const std::vector<GaussianModel>& models,
                                       const GaussianMixture& ed, int kl_draws,
                                       std::mt19937_64& rng) {
  check_models(models);
  check_mixture(ed, "ed");
  check_draws(kl_draws);
  CFFDI_CHECK(ed.dimension() == models[0].dimension(),
              "ed: dimension " << ed.dimension() << ", the models have " << models[0].dimension());
  const Eigen::Index m = static_cast<Eigen::Index>(models.size()) - 1;
  InformationMetrics out;
  out.detect.resize(m);
  out.isolate.setZero(m);
  // Common random numbers: every fault's detection KL maps the same standard-normal draws,
  // which halves the cost and makes differences of EI between faults less noisy.
  Eigen::MatrixXd z;
  if (ed.components.size() > 1) z = standard_normal(models[0].mean.size(), kl_draws, rng);
  for (Eigen::Index i = 1; i <= m; ++i) {
    const GaussianModel& p = models[static_cast<std::size_t>(i)];
    out.detect(i - 1) = ed.components.size() == 1 ? kl_gaussian(p, ed.components.front())
                                                  : kl_gaussian_mixture_draws(p, ed, z);
    for (Eigen::Index j = 1; j <= m; ++j) {
      if (j == i) continue;
      out.isolate(i - 1) +=
          kl_gaussian(models[static_cast<std::size_t>(i)], models[static_cast<std::size_t>(j)]);
    }
  }
  out.ei = out.detect + out.isolate;
  return out;
}

InformationMetrics information_metrics(const HypothesisSamples& at_control,
                                       const EffectDistribution& ed,
                                       const InformationConfig& config, std::mt19937_64& rng) {
  check_config(config);
  check_hypotheses(at_control);
  const int d = static_cast<int>(at_control.samples.front().cols());
  CFFDI_CHECK(ed.dimension() == d,
              "ed: dimension " << ed.dimension() << ", the hypotheses have " << d << " tests");
  if (ed.model == DensityModel::Gaussian) check_mixture(ed.mixture, "ed");
  else check_kde(ed.kde, "ed");
  const std::size_t count = at_control.samples.size();
  const Eigen::Index m = static_cast<Eigen::Index>(count) - 1;

  if (config.model == DensityModel::Gaussian) {
    std::vector<GaussianModel> models;
    models.reserve(count);
    for (const auto& s : at_control.samples) models.push_back(fit_gaussian(s, config.regularization));
    if (ed.model == DensityModel::Gaussian) {
      return information_metrics(models, ed.mixture, config.kl_draws, rng);
    }
    InformationMetrics out;
    out.detect.resize(m);
    out.isolate.resize(m);
    for (Eigen::Index i = 1; i <= m; ++i) {
      out.detect(i - 1) = kl(models[static_cast<std::size_t>(i)], ed.kde, config.kl_draws, rng);
      out.isolate(i - 1) = isolability(static_cast<int>(i), models);
    }
    out.ei = out.detect + out.isolate;
    return out;
  }

  std::vector<KernelDensity> kdes;
  kdes.reserve(count);
  for (const auto& s : at_control.samples) {
    kdes.push_back(fit_kde(s, BandwidthRule::Scott, config.regularization));
  }
  InformationMetrics out;
  out.detect.resize(m);
  out.isolate.setZero(m);
  for (Eigen::Index i = 1; i <= m; ++i) {
    const KernelDensity& p = kdes[static_cast<std::size_t>(i)];
    // The leave-one-out log p at p's samples is shared by every KL from p.
    const Eigen::VectorXd log_p = p.log_density_leave_one_out();
    out.detect(i - 1) = kl_estimate(log_p, ed.log_density(p.samples));
    for (Eigen::Index j = 1; j <= m; ++j) {
      if (j == i) continue;
      out.isolate(i - 1) +=
          kl_estimate(log_p, kdes[static_cast<std::size_t>(j)].log_density(p.samples));
    }
  }
  out.ei = out.detect + out.isolate;
  return out;
}

InformationMetrics information_metrics(const HypothesisSamples& at_control,
                                       const InformationConfig& config, std::mt19937_64& rng) {
  check_hypotheses(at_control);
  return information_metrics(at_control, effect_distribution({at_control.samples.front()}, config),
                             config, rng);
}

Eigen::VectorXd effective_information(const HypothesisSamples& at_control,
                                      const EffectDistribution& ed,
                                      const InformationConfig& config, std::mt19937_64& rng) {
  return information_metrics(at_control, ed, config, rng).ei;
}

double weighted_ei(const Eigen::VectorXd& ei, const Eigen::VectorXd& weights) {
  CFFDI_CHECK(ei.size() >= 1, "ei: needs at least one fault hypothesis");
  CFFDI_CHECK(weights.size() == ei.size(),
              "weights: expected " << ei.size() << " values (one per fault), got "
                                   << weights.size());
  CFFDI_CHECK(weights.allFinite() && (weights.array() >= 0.0).all(),
              "weights: must be finite and >= 0");
  CFFDI_CHECK(std::abs(weights.sum() - 1.0) <= 1e-9,
              "weights: must sum to 1 (within 1e-9), sum is " << weights.sum());
  CFFDI_CHECK(!ei.array().isNaN().any(), "ei: contains NaN");
  return weights.dot(ei);
}

}  // namespace cffdi
