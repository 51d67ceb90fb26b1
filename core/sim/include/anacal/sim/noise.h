#pragma once
// White Gaussian pixel noise (docs/design/simulation.md §1.1, §1.3): deterministic from (seed, rotation,
// noise id) and independent of the thread count, because pixel pair p always takes counters
// 2p and 2p+1 of its stream.
#include <cstdint>

#include "anacal/core/image.h"

namespace anacal::sim {

// LSST 10-year i-band noise at zero point 30 (variance 0.35491).
inline constexpr double kLsstIBandNoiseSigma = 0.59574;

// Which noise field of a simulation; the image noise and the renoising noise are independent.
enum class NoiseField : std::uint64_t { kImage = 0, kRenoise = 1 };

struct NoiseSpec {
  double sigma = kLsstIBandNoiseSigma;
  std::uint64_t seed = 0;
  std::uint64_t rotation = 0;  // 90-degree twin index: twins get independent noise
  NoiseField field = NoiseField::kImage;
};

// Adds N(0, sigma^2) to every pixel (kInvalidArgument for sigma < 0 or non-finite).
void add_white_noise(core::ImageD& image, const NoiseSpec& spec, int threads = 0);

}  // namespace anacal::sim
