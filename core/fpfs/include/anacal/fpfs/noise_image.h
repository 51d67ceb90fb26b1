#pragma once
// Reproducible Gaussian noise for renoising from a 64-bit seed (no std:: distribution, whose
// algorithms differ between standard libraries).
//
// Deviate number c (0-based) of stream `seed` depends only on (seed, c), so any part of an image
// can be generated in any order. SplitMix64 with state s: out_n(s) = mix(s + n 0x9E3779B97F4A7C15),
// n = 1, 2, ..., mod 2^64, mix = its usual finaliser. Pair p = c / 2 has its own stream, of state
// k_p = out_{p+1}(seed) (core::polar_normal_pair, core/core random.h); attempt a = 0, 1, ... draws
//   u = 2 floor(out_{2a+1}(k_p) / 2^11) 2^-53 - 1,  v = likewise from out_{2a+2}(k_p)  (in [-1, 1)),
// and the first attempt with 0 < q = u^2 + v^2 < 1 gives (Marsaglia's polar method)
//   z_2p = u f,  z_2p+1 = v f,  f = sqrt(-2 ln q / q).
// Pixel (y, x) of an ny x nx noise image is sqrt(variance) * z_{y nx + x}. Everything is exact
// integer or IEEE arithmetic except ln, which comes from the C library (glibc's is correctly
// rounded in practice, so other platforms agree to about an ulp).
#include <cstdint>

#include "anacal/core/image.h"
#include "anacal/core/progress.h"

namespace anacal::fpfs {

double standard_normal(std::uint64_t seed, std::uint64_t index);

// Rows are filled on `threads` workers (0 = all available CPUs); the result does not depend on it.
// kInvalidArgument for non-positive sizes or a non-positive / non-finite variance. `progress`
// (optional) begins the stage "noise generation" and counts blocks of 64 rows.
core::ImageD generate_noise_image(std::int64_t ny, std::int64_t nx, double variance, std::uint64_t seed,
                                  int threads = 1, core::Progress* progress = nullptr);

}  // namespace anacal::fpfs
