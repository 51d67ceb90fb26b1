#include "anacal/fit/ensemble_sampler.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cmath>
#include <complex>
#include <exception>
#include <limits>
#include <mutex>
#include <numbers>
#include <numeric>
#include <string>
#include <thread>

#include "anacal/core/error.h"
#include "anacal/core/random.h"
#include "anacal/core/threads.h"

namespace anacal::fit {
namespace {

constexpr double kMinusInf = -std::numeric_limits<double>::infinity();

[[noreturn]] void invalid(const std::string& message) { core::fail(core::ErrorCode::kInvalidArgument, message); }

double safe_log_prob(const LogProbability& f, std::span<const double> x) {
  const double v = f(x);
  return std::isnan(v) ? kMinusInf : v;
}

// Stream ids: the shuffle of step s uses (s, 0); walker k of step s uses (s, k + 1).
core::Rng walker_rng(std::uint64_t seed, int step, int walker) {
  return core::Rng(seed, core::stream_key(static_cast<std::uint64_t>(step), static_cast<std::uint64_t>(walker) + 1));
}

void validate(const SamplerOptions& o, int dimension, std::size_t initial_size) {
  if (dimension < 1) invalid("sampler dimension must be >= 1 (got " + std::to_string(dimension) + ")");
  if (o.walkers < 2 * dimension || o.walkers % 2 != 0)
    invalid("sampler walkers must be even and >= 2 x dimension = " + std::to_string(2 * dimension) + " (got " +
            std::to_string(o.walkers) + ")");
  if (o.steps < 1) invalid("sampler steps must be >= 1 (got " + std::to_string(o.steps) + ")");
  if (o.burn < 0 || o.burn >= o.steps)
    invalid("sampler burn must be in [0, steps) = [0, " + std::to_string(o.steps) + ") (got " + std::to_string(o.burn) + ")");
  if (o.thin < 1) invalid("sampler thin must be >= 1 (got " + std::to_string(o.thin) + ")");
  if (!(o.stretch_a > 1.0) || !std::isfinite(o.stretch_a))
    invalid("sampler stretch_a must be finite and > 1 (got " + std::to_string(o.stretch_a) + ")");
  if (o.threads < 0) invalid("sampler threads must be >= 0 (got " + std::to_string(o.threads) + ")");
  if (initial_size != static_cast<std::size_t>(o.walkers) * dimension)
    invalid("sampler initial ensemble has " + std::to_string(initial_size) + " values, expected walkers x dimension = " +
            std::to_string(o.walkers * dimension));
}

// Iterative radix-2 complex FFT (size a power of two), unnormalised in both directions: the ACF
// needs one short 1-D transform per walker, below the 2-D planner's minimum size.
void fft_in_place(std::vector<std::complex<double>>& a, bool inverse) {
  const std::size_t n = a.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const double angle = (inverse ? 2.0 : -2.0) * std::numbers::pi / static_cast<double>(len);
    const std::complex<double> w_len(std::cos(angle), std::sin(angle));
    for (std::size_t i = 0; i < n; i += len) {
      std::complex<double> w(1.0, 0.0);
      for (std::size_t k = 0; k < len / 2; ++k) {
        const std::complex<double> u = a[i + k], v = a[i + k + len / 2] * w;
        a[i + k] = u + v;
        a[i + k + len / 2] = u - v;
        w *= w_len;
      }
    }
  }
}

// A reusable barrier that spins briefly before sleeping: a half-step of 16 walkers takes tens of
// microseconds, comparable to a futex wake-up, and the sampler crosses 20,000 barriers per fit.
class SpinBarrier {
 public:
  explicit SpinBarrier(int count) : count_(count) {}
  void arrive_and_wait() {
    if (count_ == 1) return;
    const unsigned gen = generation_.load(std::memory_order_acquire);
    if (arrived_.fetch_add(1, std::memory_order_acq_rel) + 1 == count_) {
      arrived_.store(0, std::memory_order_relaxed);
      {
        std::lock_guard lock(mutex_);  // a sleeper checks the generation under the same mutex
        generation_.fetch_add(1, std::memory_order_acq_rel);
      }
      wake_.notify_all();
      return;
    }
    for (int spin = 0; spin < 1000; ++spin) {  // ~10 µs, then sleep (the machine may be oversubscribed)
      if (generation_.load(std::memory_order_acquire) != gen) return;
#if defined(__x86_64__) || defined(__i386__)
      __builtin_ia32_pause();
#endif
    }
    std::unique_lock lock(mutex_);
    wake_.wait(lock, [&] { return generation_.load(std::memory_order_acquire) != gen; });
  }

 private:
  const int count_;
  std::atomic<int> arrived_{0};
  std::atomic<unsigned> generation_{0};
  std::mutex mutex_;
  std::condition_variable wake_;
};

}  // namespace

double SamplerResult::mean_acceptance() const {
  if (acceptance.empty()) return 0.0;
  return std::accumulate(acceptance.begin(), acceptance.end(), 0.0) / static_cast<double>(acceptance.size());
}

SamplerResult run_ensemble_sampler(const LogProbability& log_prob, int dimension, std::span<const double> initial,
                                   const SamplerOptions& o) {
  validate(o, dimension, initial.size());
  const int nw = o.walkers, nd = dimension, half = nw / 2;
  std::vector<double> x(initial.begin(), initial.end());
  std::vector<double> lp(nw);
  for (int k = 0; k < nw; ++k) {
    lp[k] = safe_log_prob(log_prob, std::span<const double>(x.data() + k * nd, nd));
    if (!std::isfinite(lp[k]) || lp[k] == std::numeric_limits<double>::infinity())
      invalid("sampler initial walker " + std::to_string(k) + " has ln p = " + std::to_string(lp[k]) +
              " (outside the prior or support)");
  }

  SamplerResult r;
  r.dimension = nd;
  r.walkers = nw;
  r.kept_steps = (o.steps - o.burn + o.thin - 1) / o.thin;
  r.chain.resize(static_cast<std::size_t>(r.kept_steps) * nw * nd);
  r.log_prob.resize(static_cast<std::size_t>(r.kept_steps) * nw);
  std::vector<long> accepted(nw, 0);
  const double a = o.stretch_a;
  const int threads = std::min(core::resolve_threads(o.threads), half);

  // A throwing ln p must not terminate a worker thread: the first exception is kept, every
  // thread stops at the same barrier, and it is rethrown on the calling thread.
  std::exception_ptr error;
  std::mutex error_mutex;
  // The half-step (2 step + which) in which ln p threw. Only that half's threads write it, and
  // all threads test it after that half's barrier, so they all stop at the same barrier (a plain
  // flag could be set by a fast thread in the next half before a slow one tested it).
  constexpr long kNoFailure = std::numeric_limits<long>::max();
  std::atomic<long> failed_at{kNoFailure};
  SpinBarrier sync(threads);

  // Each thread keeps its own copy of the split (the same shuffles, so identical) and moves the
  // walkers i = tid, tid + threads, ... of each half. A walker is moved once per step, so its
  // state after the move is its state at the end of the step and is recorded right away.
  auto run_thread = [&](int tid) {
    std::vector<int> order(nw);  // order[0..half) is the first half of the split
    std::iota(order.begin(), order.end(), 0);
    std::vector<double> y(nd);
    for (int step = 0; step < o.steps; ++step) {
      core::Rng shuffle_rng(o.seed, core::stream_key(static_cast<std::uint64_t>(step), 0));
      for (int i = nw - 1; i > 0; --i) std::swap(order[i], order[std::min(i, static_cast<int>(shuffle_rng.uniform() * (i + 1)))]);
      const bool keep = step >= o.burn && (step - o.burn) % o.thin == 0;
      const std::size_t kept = keep ? static_cast<std::size_t>((step - o.burn) / o.thin) : 0;
      for (int which = 0; which < 2; ++which) {
        try {
          for (int i = tid; i < half && failed_at.load(std::memory_order_relaxed) == kNoFailure; i += threads) {
            // emcee's stretch move of walker k against the other half.
            const int k = order[which * half + i];
            const int* other = order.data() + (1 - which) * half;
            core::Rng rng = walker_rng(o.seed, step, k);
            const double u = rng.uniform();
            const double z = ((a - 1.0) * u + 1.0) * ((a - 1.0) * u + 1.0) / a;
            const int j = other[std::min(half - 1, static_cast<int>(rng.uniform() * half))];
            double* xk = x.data() + static_cast<std::size_t>(k) * nd;
            const double* xj = x.data() + static_cast<std::size_t>(j) * nd;
            for (int d = 0; d < nd; ++d) y[d] = xj[d] + z * (xk[d] - xj[d]);
            const double lp_new = safe_log_prob(log_prob, y);
            const double log_ratio = (nd - 1) * std::log(z) + lp_new - lp[k];
            // Accept if ln(1 − U) < ratio, U in [0, 1): emcee's ln(u) < ratio with u in (0, 1].
            if (log_ratio > std::log1p(-rng.uniform())) {
              std::copy(y.begin(), y.end(), xk);
              lp[k] = lp_new;
              ++accepted[k];
            }
            if (keep) {
              std::copy(xk, xk + nd, r.chain.data() + (kept * nw + k) * nd);
              r.log_prob[kept * nw + k] = lp[k];
            }
          }
        } catch (...) {
          std::lock_guard lock(error_mutex);
          if (!error) error = std::current_exception();
          failed_at.store(2L * step + which);
        }
        sync.arrive_and_wait();  // the next half reads the positions this half wrote
        if (failed_at.load() <= 2L * step + which) return;
      }
    }
  };

  {
    std::vector<std::jthread> team;
    for (int t = 1; t < threads; ++t) team.emplace_back(run_thread, t);
    run_thread(0);
  }  // joins
  if (error) std::rethrow_exception(error);

  r.acceptance.resize(nw);
  for (int k = 0; k < nw; ++k) r.acceptance[k] = static_cast<double>(accepted[k]) / o.steps;
  r.final_position = x;
  return r;
}

std::vector<double> initial_ball(const LogProbability& log_prob, std::span<const double> centre,
                                 std::span<const double> widths, int walkers, std::uint64_t seed) {
  if (centre.size() != widths.size() || centre.empty())
    invalid("initial ball: centre and widths must have the same non-zero length");
  if (walkers < 1) invalid("initial ball: walkers must be >= 1");
  const std::size_t nd = centre.size();
  std::vector<double> out(nd * walkers);
  core::Rng rng(seed, 0x1b0a11ULL);
  for (int k = 0; k < walkers; ++k) {
    std::span<double> w(out.data() + k * nd, nd);
    bool placed = false;
    for (int attempt = 0; attempt < 1000 && !placed; ++attempt) {
      for (std::size_t d = 0; d < nd; ++d) w[d] = centre[d] + widths[d] * rng.normal();
      placed = std::isfinite(safe_log_prob(log_prob, w));
    }
    if (!placed) invalid("initial ball: walker " + std::to_string(k) + " found no point with finite ln p near the centre");
  }
  return out;
}

double autocorrelation_time(std::span<const double> samples, int series, double window_c) {
  if (series < 1 || samples.size() % series != 0 || samples.empty())
    invalid("autocorrelation_time: samples must be [time][series] with series >= 1");
  const int n = static_cast<int>(samples.size() / series);
  std::size_t n2 = 1;
  while (n2 < static_cast<std::size_t>(n)) n2 <<= 1;
  // Zero-padded to 2 n2 so that the circular correlation equals the linear one (as emcee).
  std::vector<std::complex<double>> buf(2 * n2);
  std::vector<double> acf(n, 0.0);
  for (int s = 0; s < series; ++s) {
    double mean = 0;
    for (int t = 0; t < n; ++t) mean += samples[static_cast<std::size_t>(t) * series + s];
    mean /= n;
    std::fill(buf.begin(), buf.end(), std::complex<double>(0.0, 0.0));
    for (int t = 0; t < n; ++t) buf[t] = samples[static_cast<std::size_t>(t) * series + s] - mean;
    fft_in_place(buf, false);
    for (auto& v : buf) v = std::norm(v);
    fft_in_place(buf, true);
    const double zero_lag = buf[0].real();
    if (!(zero_lag > 0)) continue;  // a constant series has no defined ACF (emcee gives NaN)
    for (int t = 0; t < n; ++t) acf[t] += buf[t].real() / zero_lag;
  }
  for (double& v : acf) v /= series;
  // τ(M) = 2 Σ_{t=0}^{M} ρ(t) − 1; the first M with M >= c τ(M), else the last.
  double cumulative = 0;
  for (int m = 0; m < n; ++m) {
    cumulative += acf[m];
    const double tau = 2.0 * cumulative - 1.0;
    if (m >= window_c * tau) return tau;
  }
  return 2.0 * cumulative - 1.0;
}

std::vector<double> autocorrelation_time(const SamplerResult& r, double window_c) {
  std::vector<double> taus(r.dimension);
  std::vector<double> series(static_cast<std::size_t>(r.kept_steps) * r.walkers);
  for (int d = 0; d < r.dimension; ++d) {
    for (int t = 0; t < r.kept_steps; ++t)
      for (int k = 0; k < r.walkers; ++k) series[static_cast<std::size_t>(t) * r.walkers + k] = r.sample(t, k, d);
    taus[d] = autocorrelation_time(series, r.walkers, window_c);
  }
  return taus;
}

}  // namespace anacal::fit
