#pragma once
// Reproducible Gaussian noise for renoising from a 64-bit seed (no std:: distribution, whose
// algorithms differ between standard libraries).
//
// Deviate number c (0-based) of stream `seed` depends only on (seed, c): with SplitMix64
// (state_n = seed + n * 0x9E3779B97F4A7C15 mod 2^64, output = its finaliser), pair p = c / 2 uses
// outputs a = out(2p + 1) and b = out(2p + 2);
//   u1 = (floor(a / 2^11) + 1) 2^-53 in (0, 1],  u2 = floor(b / 2^11) 2^-53 in [0, 1),
//   r = sqrt(-2 ln u1),  z_2p = r cos(2 pi u2),  z_2p+1 = r sin(2 pi u2)   (Box-Muller).
// Pixel (y, x) of an ny x nx noise image is sqrt(variance) * z_{y nx + x}. The integer part is exact
// everywhere; log/cos/sin come from the C library (glibc's are correctly rounded in practice, so
// other platforms agree to about an ulp).
#include <cstdint>

#include "anacal/core/image.h"

namespace anacal::fpfs {

double standard_normal(std::uint64_t seed, std::uint64_t index);

// Rows are filled on `threads` workers (0 = all available CPUs); the result does not depend on it.
// kInvalidArgument for non-positive sizes or a non-positive / non-finite variance.
core::ImageD generate_noise_image(std::int64_t ny, std::int64_t nx, double variance, std::uint64_t seed,
                                  int threads = 1);

}  // namespace anacal::fpfs
