#include "anacal/sim/noise.h"

#include <algorithm>
#include <cmath>
#include <thread>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/core/fast_normal.h"
#include "anacal/core/random.h"
#include "anacal/core/threads.h"

namespace anacal::sim {

const char* noise_generator_name(NoiseGenerator generator) {
  return generator == NoiseGenerator::kBoxMuller ? "boxmuller" : "polar";
}

NoiseGenerator parse_noise_generator(const std::string& name) {
  if (name == "polar") return NoiseGenerator::kPolar;
  if (name == "boxmuller") return NoiseGenerator::kBoxMuller;
  core::fail(core::ErrorCode::kInvalidArgument, "noise generator must be polar or boxmuller, got '" + name + "'");
}

std::uint64_t noise_stream_key(const NoiseSpec& spec) {
  const core::CounterRng rng(core::stream_key(spec.seed, spec.rotation), static_cast<std::uint64_t>(spec.field));
  // Box-Muller: its own key, so that the two generators' fields are unrelated.
  return spec.generator == NoiseGenerator::kBoxMuller ? core::mix64(rng.key() ^ 0x426f784d756c6c72ULL) : rng.key();
}

void add_white_noise(core::ImageD& image, const NoiseSpec& spec, int threads) {
  if (!(spec.sigma >= 0) || !std::isfinite(spec.sigma))
    core::fail(core::ErrorCode::kInvalidArgument, "noise sigma must be finite and >= 0");
  if (spec.sigma == 0 || image.empty()) return;
  const core::CounterRng rng(core::stream_key(spec.seed, spec.rotation), static_cast<std::uint64_t>(spec.field));
  double* data = image.data();
  if (spec.generator == NoiseGenerator::kBoxMuller) {
    const std::uint64_t key = noise_stream_key(spec);  // pixel i is deviate i
    const std::uint64_t n = image.size();
    const int workers = std::max(1, std::min<int>(core::resolve_threads(threads), static_cast<int>(n / 131072) + 1));
    const std::uint64_t chunk = ((n + workers - 1) / workers + 1) / 2 * 2;  // even: whole pairs per worker
    const auto fill = [&](std::uint64_t begin) {
      const std::uint64_t end = std::min(n, begin + chunk);
      if (begin < end) core::add_fast_normals(key, begin, end - begin, spec.sigma, data + begin);
    };
    std::vector<std::jthread> pool;
    for (int w = 1; w < workers; ++w) pool.emplace_back(fill, static_cast<std::uint64_t>(w) * chunk);
    fill(0);
    return;
  }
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
