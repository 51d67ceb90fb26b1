#include "anacal/sim/noise.h"

#include <algorithm>
#include <cmath>
#include <thread>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/core/random.h"
#include "anacal/core/threads.h"

namespace anacal::sim {

void add_white_noise(core::ImageD& image, const NoiseSpec& spec, int threads) {
  if (!(spec.sigma >= 0) || !std::isfinite(spec.sigma))
    core::fail(core::ErrorCode::kInvalidArgument, "noise sigma must be finite and >= 0");
  if (spec.sigma == 0 || image.empty()) return;
  const core::CounterRng rng(core::stream_key(spec.seed, spec.rotation), static_cast<std::uint64_t>(spec.field));
  double* data = image.data();
  const std::uint64_t pairs = (image.size() + 1) / 2;
  const std::uint64_t n = image.size();
  auto fill = [&](std::uint64_t begin, std::uint64_t end) {
    for (std::uint64_t p = begin; p < end; ++p) {
      double a, b;
      rng.normal_pair(p, a, b);
      data[2 * p] += spec.sigma * a;
      if (2 * p + 1 < n) data[2 * p + 1] += spec.sigma * b;
    }
  };
  const int workers = std::max(1, std::min<int>(core::resolve_threads(threads), static_cast<int>(pairs / 65536) + 1));
  std::vector<std::jthread> pool;
  const std::uint64_t chunk = (pairs + workers - 1) / workers;
  for (int w = 1; w < workers; ++w)
    pool.emplace_back(fill, std::min(pairs, w * chunk), std::min(pairs, (w + 1) * chunk));
  fill(0, std::min(pairs, chunk));
}

}  // namespace anacal::sim
