// The ensemble sampler on targets with known answers: a correlated 2-D Gaussian (mean, covariance
// within Monte Carlo errors), the autocorrelation time of AR(1) chains with known τ, determinism
// across thread counts, and the optimiser.
#include <gtest/gtest.h>

#include <cmath>
#include <mutex>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/core/random.h"
#include "anacal/fit/ensemble_sampler.h"
#include "anacal/fit/optimizer.h"

namespace anacal::fit {
namespace {

// N((1, -2), [[1, 0.3], [0.3, 0.25]]): σ = (1, 0.5), ρ = 0.6.
constexpr double kMean[2] = {1.0, -2.0};
constexpr double kCov[2][2] = {{1.0, 0.3}, {0.3, 0.25}};

double gaussian_log_prob(std::span<const double> x) {
  const double det = kCov[0][0] * kCov[1][1] - kCov[0][1] * kCov[1][0];
  const double d0 = x[0] - kMean[0], d1 = x[1] - kMean[1];
  return -0.5 * (kCov[1][1] * d0 * d0 - 2 * kCov[0][1] * d0 * d1 + kCov[0][0] * d1 * d1) / det;
}

SamplerResult run_gaussian(int threads, std::uint64_t seed, int steps = 4000, int burn = 500) {
  SamplerOptions o;
  o.walkers = 32;
  o.steps = steps;
  o.burn = burn;
  o.seed = seed;
  o.threads = threads;
  const std::vector<double> centre{0.0, 0.0}, widths{0.1, 0.1};
  const std::vector<double> init = initial_ball(gaussian_log_prob, centre, widths, o.walkers, seed);
  return run_ensemble_sampler(gaussian_log_prob, 2, init, o);
}

TEST(EnsembleSampler, RecoversGaussianMeanAndCovariance) {
  const SamplerResult r = run_gaussian(2, 12345);
  const std::vector<double> tau = autocorrelation_time(r);
  const double n = static_cast<double>(r.kept_steps) * r.walkers;
  double mean[2] = {0, 0}, cov[2][2] = {{0, 0}, {0, 0}};
  for (int t = 0; t < r.kept_steps; ++t)
    for (int k = 0; k < r.walkers; ++k)
      for (int d = 0; d < 2; ++d) mean[d] += r.sample(t, k, d) / n;
  for (int t = 0; t < r.kept_steps; ++t)
    for (int k = 0; k < r.walkers; ++k)
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) cov[i][j] += (r.sample(t, k, i) - mean[i]) * (r.sample(t, k, j) - mean[j]) / (n - 1);
  for (int d = 0; d < 2; ++d) {
    const double n_eff = n / tau[d];
    const double sigma = std::sqrt(kCov[d][d]);
    EXPECT_NEAR(mean[d], kMean[d], 4.0 * sigma / std::sqrt(n_eff)) << "parameter " << d;
    // Var of a sample variance: 2σ⁴/N_eff.
    EXPECT_NEAR(cov[d][d], kCov[d][d], 4.0 * kCov[d][d] * std::sqrt(2.0 / n_eff)) << "parameter " << d;
  }
  const double n_eff = n / std::max(tau[0], tau[1]);
  const double rho = cov[0][1] / std::sqrt(cov[0][0] * cov[1][1]);
  EXPECT_NEAR(rho, 0.6, 4.0 * (1 - 0.36) / std::sqrt(n_eff));
  // emcee on a 2-D Gaussian: acceptance ≈ 0.6–0.7 and τ of a few tens of steps.
  EXPECT_GT(r.mean_acceptance(), 0.5);
  EXPECT_LT(r.mean_acceptance(), 0.8);
  for (double t : tau) {
    EXPECT_GT(t, 3.0);
    EXPECT_LT(t, 60.0);
  }
}

TEST(Autocorrelation, MatchesAr1ChainWithKnownTau) {
  // x_t = φ x_{t−1} + ε_t has ρ(t) = φ^t and τ = (1 + φ)/(1 − φ).
  for (double phi : {0.5, 0.9}) {
    const int n = 20000, series = 32;
    std::vector<double> x(static_cast<std::size_t>(n) * series);
    core::Rng rng(7, static_cast<std::uint64_t>(phi * 100));
    for (int s = 0; s < series; ++s) {
      double v = rng.normal() / std::sqrt(1 - phi * phi);
      for (int t = 0; t < n; ++t) {
        v = phi * v + rng.normal();
        x[static_cast<std::size_t>(t) * series + s] = v;
      }
    }
    const double expected = (1 + phi) / (1 - phi);
    EXPECT_NEAR(autocorrelation_time(x, series), expected, 0.05 * expected) << "phi " << phi;
  }
}

TEST(Autocorrelation, WhiteNoiseIsOne) {
  const int n = 8192, series = 8;
  std::vector<double> x(static_cast<std::size_t>(n) * series);
  core::Rng rng(3);
  for (double& v : x) v = rng.normal();
  EXPECT_NEAR(autocorrelation_time(x, series), 1.0, 0.1);
}

TEST(EnsembleSampler, IdenticalForAnyThreadCount) {
  const SamplerResult one = run_gaussian(1, 99, 300, 100);
  for (int threads : {2, 3, 5}) {
    const SamplerResult many = run_gaussian(threads, 99, 300, 100);
    ASSERT_EQ(one.chain.size(), many.chain.size());
    EXPECT_EQ(one.chain, many.chain) << threads << " threads";
    EXPECT_EQ(one.log_prob, many.log_prob) << threads << " threads";
    EXPECT_EQ(one.acceptance, many.acceptance) << threads << " threads";
  }
}

TEST(EnsembleSampler, SeedChangesTheChain) {
  const SamplerResult a = run_gaussian(1, 1, 200, 100), b = run_gaussian(1, 2, 200, 100);
  EXPECT_NE(a.chain, b.chain);
  const SamplerResult a2 = run_gaussian(1, 1, 200, 100);
  EXPECT_EQ(a.chain, a2.chain);
}

TEST(EnsembleSampler, BurnAndThinSetTheKeptSteps) {
  SamplerOptions o;
  o.walkers = 8;
  o.steps = 105;
  o.burn = 5;
  o.thin = 10;
  const std::vector<double> init = initial_ball(gaussian_log_prob, std::vector<double>{0, 0},
                                                std::vector<double>{0.1, 0.1}, o.walkers, 5);
  const SamplerResult r = run_ensemble_sampler(gaussian_log_prob, 2, init, o);
  EXPECT_EQ(r.kept_steps, 10);
  EXPECT_EQ(r.chain.size(), 10u * 8 * 2);
  EXPECT_EQ(r.log_prob.size(), 10u * 8);
}

TEST(EnsembleSampler, RespectsTheSupport) {
  // A uniform density on the unit square: no sample may leave it.
  const LogProbability box = [](std::span<const double> x) {
    return (x[0] > 0 && x[0] < 1 && x[1] > 0 && x[1] < 1) ? 0.0 : -INFINITY;
  };
  SamplerOptions o;
  o.walkers = 16;
  o.steps = 500;
  o.burn = 0;
  const auto init = initial_ball(box, std::vector<double>{0.5, 0.5}, std::vector<double>{0.1, 0.1}, 16, 3);
  const SamplerResult r = run_ensemble_sampler(box, 2, init, o);
  for (double v : r.chain) {
    ASSERT_GT(v, 0.0);
    ASSERT_LT(v, 1.0);
  }
}

TEST(EnsembleSampler, BadOptionsAreClearErrors) {
  const std::vector<double> init(32 * 2, 0.0);
  SamplerOptions o;
  o.walkers = 3;
  EXPECT_THROW(run_ensemble_sampler(gaussian_log_prob, 2, init, o), core::Error);
  o = {};
  o.burn = o.steps;
  EXPECT_THROW(run_ensemble_sampler(gaussian_log_prob, 2, init, o), core::Error);
  o = {};
  EXPECT_THROW(run_ensemble_sampler(gaussian_log_prob, 2, std::vector<double>(10, 0.0), o), core::Error);
  const LogProbability nowhere = [](std::span<const double>) { return -INFINITY; };
  try {
    run_ensemble_sampler(nowhere, 2, init, o);
    FAIL() << "expected an error";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("initial walker 0"), std::string::npos) << e.what();
  }
}

TEST(EnsembleSampler, ExceptionInLogProbReachesTheCaller) {
  int calls = 0;
  std::mutex mutex;
  const LogProbability flaky = [&](std::span<const double> x) {
    std::lock_guard lock(mutex);
    if (++calls > 200) throw std::runtime_error("model failed");
    return gaussian_log_prob(x);
  };
  SamplerOptions o;
  o.walkers = 16;
  o.steps = 100;
  o.burn = 0;
  o.threads = 2;
  const auto init = initial_ball(gaussian_log_prob, std::vector<double>{0, 0}, std::vector<double>{0.1, 0.1}, 16, 3);
  EXPECT_THROW(run_ensemble_sampler(flaky, 2, init, o), std::runtime_error);
}

TEST(Optimizer, FindsTheMaximumOfRosenbrock) {
  const LogProbability rosenbrock = [](std::span<const double> x) {
    return -(100 * std::pow(x[1] - x[0] * x[0], 2) + std::pow(1 - x[0], 2));
  };
  const OptimizerResult r = maximize_nelder_mead(rosenbrock, std::vector<double>{-1.2, 1.0},
                                                 std::vector<double>{0.1, 0.1});
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.x[0], 1.0, 1e-6);
  EXPECT_NEAR(r.x[1], 1.0, 1e-6);
}

TEST(Optimizer, OneDimensionalWithABound) {
  const LogProbability f = [](std::span<const double> x) { return x[0] > 0 ? -std::pow(std::log(x[0]) - 1, 2) : -INFINITY; };
  const OptimizerResult r = maximize_nelder_mead(f, std::vector<double>{0.5}, std::vector<double>{1.0});
  EXPECT_NEAR(r.x[0], std::exp(1.0), 1e-7);
}

}  // namespace
}  // namespace anacal::fit
