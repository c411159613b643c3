// The argument checks and Gaussian draws that density.cpp and information.cpp share, so that the
// information metrics check their models and draw their common random numbers exactly as the
// densities and KL divergences do. Private to the library: not installed.
#pragma once

#include <Eigen/Core>
#include <random>

#include "cffdi/density.h"

namespace cffdi::detail {

// Each throws InvalidArgument naming `name` (or the argument) unless its input is usable.
void check_samples(const Eigen::MatrixXd& samples, const char* name);
void check_regularization(double regularization);
void check_model(const GaussianModel& g, const char* name);
void check_mixture(const GaussianMixture& m, const char* name);
void check_kde(const KernelDensity& k, const char* name);
void check_draws(int draws);
void check_same_dimension(int p, int q);

// rows x cols standard normals: one batch of OpenCV's ziggurat normals seeded from `rng`.
Eigen::MatrixXd standard_normal(Eigen::Index rows, Eigen::Index cols, std::mt19937_64& rng);

// KL(p || q) over the draws x = mean + L z for the columns of `z` (D x M).
double kl_gaussian_mixture_draws(const GaussianModel& p, const GaussianMixture& q,
                                 const Eigen::MatrixXd& z);

}  // namespace cffdi::detail
