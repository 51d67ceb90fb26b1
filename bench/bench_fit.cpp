// The paper's MCMC mass fit (issue 5 item 7): 32 walkers x 10,000 steps (5,000 burn-in) of a
// 15-bin area-averaged NFW profile (15-495", z 0.25 -> 1) with M and c free, on 1 and 2 threads.
// emcee 3.1.4 needs ~150 s for the same fit in Python on this machine. Also: one model
// evaluation, and the optimiser alone.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include "anacal/fit/profile_fit.h"

namespace {

using namespace anacal;

struct Problem {
  fit::AreaAverageNfwModel model;
  fit::ProfileData data;
};

Problem make_problem() {
  std::vector<double> lo, hi;
  for (int b = 0; b < 15; ++b) {
    lo.push_back(15.0 + 32.0 * b);
    hi.push_back(15.0 + 32.0 * (b + 1));
  }
  Problem p{fit::AreaAverageNfwModel(fit::NfwScaling(0.25, 1.0), lo, hi), {}};
  p.data.theta_lo = lo;
  p.data.theta_hi = hi;
  p.data.g_t.resize(15);
  p.model.predict(15.0, 3.95, p.data.g_t);
  // A paper-like noise level: σ ≈ 0.1 g_T in the outer bins.
  for (int b = 0; b < 15; ++b) {
    p.data.sigma.push_back(0.003 + 0.05 * p.data.g_t[b]);
    p.data.g_t[b] += 0.3 * p.data.sigma[b] * std::sin(3.0 * b);  // deterministic "noise"
  }
  return p;
}

void BM_FitProfileFreeConcentration(benchmark::State& state) {
  const Problem p = make_problem();
  fit::ProfileFitOptions o;
  o.mode = fit::ConcentrationMode::kFree;
  o.sampler.walkers = 32;
  o.sampler.steps = 10000;
  o.sampler.burn = 5000;
  o.sampler.seed = 1;
  o.sampler.threads = static_cast<int>(state.range(0));
  fit::FitSummary s;
  for (auto _ : state) {
    s = fit::fit_profile(p.data, p.model, o);
    // (DoNotOptimize on a double member clobbers it with GCC 12 and benchmark 1.7: copy it out.)
    double median = s.log10_mass.median;
    benchmark::DoNotOptimize(median);
  }
  state.counters["log10M_median"] = s.log10_mass.median;
  state.counters["c_median"] = s.concentration.median;
  state.counters["acceptance"] = s.mean_acceptance;
  state.counters["tau_max"] = std::max(s.autocorr_time[0], s.autocorr_time[1]);
  state.counters["converged"] = s.converged;
  state.counters["evals_per_s"] =
      benchmark::Counter(static_cast<double>(32) * 10000, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_FitProfileFreeConcentration)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

void BM_ModelPredict(benchmark::State& state) {
  const Problem p = make_problem();
  std::vector<double> out(15);
  double lm = 14.9;
  for (auto _ : state) {
    p.model.predict(lm, 4.1, out);
    benchmark::DoNotOptimize(out.data());
    lm = lm == 14.9 ? 14.91 : 14.9;
  }
}
BENCHMARK(BM_ModelPredict);

void BM_OptimiserOnly(benchmark::State& state) {
  const Problem p = make_problem();
  fit::ProfileFitOptions o;
  o.run_sampler = false;
  for (auto _ : state) benchmark::DoNotOptimize(fit::fit_profile(p.data, p.model, o).chi2);
}
BENCHMARK(BM_OptimiserOnly)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
