#pragma once
// White Gaussian pixel noise (docs/design/simulation.md §1.1, §1.3): deterministic from (seed, rotation,
// noise id) and independent of the thread count, because pixel pair p always takes counters
// 2p and 2p+1 of its stream.
#include <cstdint>
#include <string>

#include "anacal/core/image.h"

namespace anacal::sim {

// LSST 10-year i-band noise at zero point 30 (variance 0.35491).
inline constexpr double kLsstIBandNoiseSigma = 0.59574;

// Which noise field of a simulation; the image noise and the renoising noise are independent.
enum class NoiseField : std::uint64_t { kImage = 0, kRenoise = 1 };

// Which normal generator draws the pixels (docs/design/simulation.md §1.4). Both are counter
// based (pixel i is a pure function of the stream and i); they give different fields.
enum class NoiseGenerator {
  kPolar,      // Marsaglia's polar method (core/random.h): the default, every existing bit
  kBoxMuller,  // opt-in: the vectorised Box-Muller of core/fast_normal.h, ~5x faster
};

// "polar" / "boxmuller" (the CLI's and the FITS card's spelling).
const char* noise_generator_name(NoiseGenerator generator);
NoiseGenerator parse_noise_generator(const std::string& name);  // kInvalidArgument naming the accepted values

struct NoiseSpec {
  double sigma = kLsstIBandNoiseSigma;
  std::uint64_t seed = 0;
  std::uint64_t rotation = 0;  // 90-degree twin index: twins get independent noise
  NoiseField field = NoiseField::kImage;
  NoiseGenerator generator = NoiseGenerator::kPolar;
};

// The stream of spec's pixels: kPolar, CounterRng(stream_key(seed, rotation), field)'s key, pixel
// pair p = its normal_pair(p); kBoxMuller, a key of its own (mix64 of that key ^ a constant),
// pixel i = core::fast_normals deviate i (row-major index i = y nx + x).
std::uint64_t noise_stream_key(const NoiseSpec& spec);

// Adds N(0, sigma^2) to every pixel (kInvalidArgument for sigma < 0 or non-finite).
void add_white_noise(core::ImageD& image, const NoiseSpec& spec, int threads = 0);

}  // namespace anacal::sim
