#include "anacal/fpfs/noise_image.h"

#include <cmath>
#include <sstream>
#include <stop_token>

#include "anacal/core/error.h"
#include "anacal/core/random.h"
#include "anacal/core/threads.h"
#include "parallel.h"

namespace anacal::fpfs {
namespace {

// The documented generator of noise_image.h is core::polar_normal_pair keyed by the seed itself.
void normal_pair(std::uint64_t seed, std::uint64_t p, double& z0, double& z1) { core::polar_normal_pair(seed, p, z0, z1); }
}  // namespace

double standard_normal(std::uint64_t seed, std::uint64_t index) {
  double z0, z1;
  normal_pair(seed, index / 2, z0, z1);
  return index % 2 == 0 ? z0 : z1;
}

core::ImageD generate_noise_image(std::int64_t ny, std::int64_t nx, double variance, std::uint64_t seed, int threads,
                                  core::Progress* progress) {
  if (ny <= 0 || nx <= 0) {
    core::fail(core::ErrorCode::kInvalidArgument,
               "noise image size must be positive, got " + std::to_string(nx) + "x" + std::to_string(ny));
  }
  if (!(variance > 0) || !std::isfinite(variance)) {
    std::ostringstream msg;
    msg << "noise variance must be positive and finite, got " << variance;
    core::fail(core::ErrorCode::kInvalidArgument, msg.str());
  }
  core::ImageD out(nx, ny);
  const double sigma = std::sqrt(variance);
  double* data = out.data();
  const auto total = static_cast<std::uint64_t>(nx * ny);
  constexpr std::uint64_t kRowsPerItem = 64;
  const auto items = (static_cast<std::uint64_t>(ny) + kRowsPerItem - 1) / kRowsPerItem;
  detail::parallel_for(items, core::resolve_threads(threads), std::stop_token{}, "noise generation", progress,
                       [&](std::size_t item, int) {
                         const std::uint64_t begin = item * kRowsPerItem * nx;
                         const std::uint64_t end = std::min(total, (item + 1) * kRowsPerItem * nx);
                         std::uint64_t c = begin;
                         double z0, z1;
                         if (c % 2 == 1 && c < end) {  // a pair split between items
                           normal_pair(seed, c / 2, z0, z1);
                           data[c++] = sigma * z1;
                         }
                         for (; c + 1 < end; c += 2) {
                           normal_pair(seed, c / 2, z0, z1);
                           data[c] = sigma * z0;
                           data[c + 1] = sigma * z1;
                         }
                         if (c < end) {
                           normal_pair(seed, c / 2, z0, z1);
                           data[c] = sigma * z0;
                         }
                       });
  return out;
}

}  // namespace anacal::fpfs
