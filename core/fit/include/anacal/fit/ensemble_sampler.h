#pragma once
// The affine-invariant ensemble sampler of Goodman & Weare (2010) with the stretch move, as emcee 3
// runs it (docs/design/lensing.md §8.3): each step re-shuffles the walkers into two halves; the first half is
// moved against the second, then the second against the already moved first. Within a half the
// walkers are independent, so they run in parallel; every walker draws from its own stream keyed
// by (seed, step, walker), which makes the chain identical for any thread count.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace anacal::fit {

// ln p(x) up to a constant; -inf (or NaN, treated as -inf) outside the support. Called
// concurrently from several threads when threads > 1, so it must be thread-safe.
using LogProbability = std::function<double(std::span<const double> x)>;

struct SamplerOptions {
  int walkers = 32;     // even, >= 2 * dimension
  int steps = 10000;    // total steps per walker, burn-in included
  int burn = 5000;      // leading steps dropped from the kept chain
  int thin = 1;         // keep every thin-th step after burn-in
  std::uint64_t seed = 1;
  double stretch_a = 2.0;
  int threads = 1;      // 0 = all available CPUs
};

struct SamplerResult {
  int dimension = 0, walkers = 0, kept_steps = 0;
  // Kept samples, [step][walker][parameter] flattened, and their ln p, [step][walker].
  std::vector<double> chain;
  std::vector<double> log_prob;
  std::vector<double> acceptance;  // per walker, over all steps (burn-in included, as emcee)
  std::vector<double> final_position;  // [walker][parameter] after the last step
  double sample(int step, int walker, int parameter) const {
    return chain[(static_cast<std::size_t>(step) * walkers + walker) * dimension + parameter];
  }
  double mean_acceptance() const;
};

// kInvalidArgument for bad options (messages name walkers/steps/burn/thin/stretch_a), an initial
// ensemble whose size is not walkers × dimension, or an initial walker with ln p = -inf.
SamplerResult run_ensemble_sampler(const LogProbability& log_prob, int dimension,
                                   std::span<const double> initial, const SamplerOptions& options);

// Walkers in a Gaussian ball of per-parameter widths around `centre`, each redrawn (up to 1000
// times) until ln p is finite. kInvalidArgument if a walker cannot be placed.
std::vector<double> initial_ball(const LogProbability& log_prob, std::span<const double> centre,
                                 std::span<const double> widths, int walkers, std::uint64_t seed);

// emcee's integrated autocorrelation time of each parameter: the normalised autocorrelation
// function of every walker's chain (by FFT), averaged over walkers; τ(M) = 1 + 2 Σ_{t=1}^{M} ρ(t),
// with the first window M >= c τ(M) (Sokal, c = 5). Uses the kept (thinned) steps, so τ is in
// kept-step units.
std::vector<double> autocorrelation_time(const SamplerResult& result, double window_c = 5.0);

// The same for one series, [time][series] flattened with `series` columns (walkers).
double autocorrelation_time(std::span<const double> samples, int series, double window_c = 5.0);

}  // namespace anacal::fit
