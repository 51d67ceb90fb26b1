// See fast_normal.h. Compiled with -ffp-contract=off (core/core/CMakeLists.txt) so that every
// target_clones variant rounds the same operations the same way.
#include "anacal/core/fast_normal.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <numbers>

#include "anacal/core/random.h"

namespace anacal::core {
namespace {

constexpr std::uint64_t kOneBits = 0x3ff0000000000000ULL;  // 1.0
constexpr std::uint64_t kMantissa = 0x000fffffffffffffULL;
constexpr std::uint64_t kSqrt2Mantissa = 0x6a09e667f3bcdULL;  // of sqrt(2) = 1.4142135623730951
constexpr double kHalfPi = std::numbers::pi / 2;

// Plain loops with no branches so that g++ vectorises them (-fopt-info-vec: the pair loop is
// vectorised for each clone).
constexpr int kBlock = 4096;

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(ANACAL_NO_CLONES)
#define ANACAL_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#else
#define ANACAL_CLONES
#endif

// Pairs [p0, p0 + n) as deviates 2 p0 .. 2 (p0 + n) - 1: out[2j], out[2j + 1] = (or +=, with
// kAdd) scale z0, scale z1 of pair p0 + j.
template <bool kAdd>
ANACAL_CLONES void pair_block(std::uint64_t key, std::uint64_t p0, int n, double scale, double* __restrict out) {
  for (int j = 0; j < n; ++j) {
    const std::uint64_t c = 2 * (p0 + static_cast<std::uint64_t>(j));
    const std::uint64_t w0 = mix64(key + c * 0x9e3779b97f4a7c15ULL);
    const std::uint64_t w1 = mix64(key + (c + 1) * 0x9e3779b97f4a7c15ULL);
    // u in (0, 1]: exact, 2 - [1, 2).
    const double u = 2.0 - std::bit_cast<double>(kOneBits | (w0 >> 12));
    // ln u = e ln 2 + ln m, m in [sqrt(1/2), sqrt(2)).
    // Integer arithmetic only (selects and 64-bit compares block vectorisation on SSE2): big =
    // [mantissa > sqrt(2)'s] as the carry into bit 52, m halved through its exponent.
    const std::uint64_t ub = std::bit_cast<std::uint64_t>(u);
    const std::uint64_t big = ((ub & kMantissa) + (kMantissa - kSqrt2Mantissa)) >> 52;
    const double m = std::bit_cast<double>((ub & kMantissa) | (kOneBits - (big << 52)));
    const std::uint64_t ebits = (ub >> 52) + big;
    const double e = std::bit_cast<double>(0x4330000000000000ULL | ebits) - (4503599627370496.0 + 1023.0);
    const double s = (m - 1.0) / (m + 1.0), z = s * s;
    const double series =
        1.0 + z * (1.0 / 3 + z * (1.0 / 5 + z * (1.0 / 7 + z * (1.0 / 9 + z * (1.0 / 11 + z * (1.0 / 13 + z * (1.0 / 15 + z * (1.0 / 17 + z * (1.0 / 19 + z * (1.0 / 21))))))))));
    const double ln_u = e * std::numbers::ln2 + 2.0 * s * series;
    const double r = std::sqrt(-2.0 * ln_u);
    // theta in [-pi/4, pi/4), quadrant q.
    const double f = std::bit_cast<double>(kOneBits | ((w1 >> 10) & kMantissa)) - 1.0;
    const double t = (f - 0.5) * kHalfPi, t2 = t * t;
    const double sin_t =
        t * (1.0 + t2 * (-1.0 / 6 + t2 * (1.0 / 120 + t2 * (-1.0 / 5040 + t2 * (1.0 / 362880 + t2 * (-1.0 / 39916800 + t2 * (1.0 / 6227020800 + t2 * (-1.0 / 1307674368000))))))));
    const double cos_t =
        1.0 + t2 * (-0.5 + t2 * (1.0 / 24 + t2 * (-1.0 / 720 + t2 * (1.0 / 40320 + t2 * (-1.0 / 3628800 + t2 * (1.0 / 479001600 + t2 * (-1.0 / 87178291200 + t2 * (1.0 / 20922789888000))))))));
    // Rotate by q pi/2: q = 0 (c, s), 1 (-s, c), 2 (-c, -s), 3 (s, -c).
    const std::uint64_t q = w1 >> 62;
    const std::uint64_t swap = 0 - (q & 1), sin_bits = std::bit_cast<std::uint64_t>(sin_t),
                        cos_bits = std::bit_cast<std::uint64_t>(cos_t);
    const std::uint64_t a = (cos_bits & ~swap) | (sin_bits & swap), b = (sin_bits & ~swap) | (cos_bits & swap);
    const std::uint64_t sign_a = ((q ^ (q >> 1)) & 1) << 63, sign_b = (q >> 1) << 63;
    const double z0 = r * std::bit_cast<double>(a ^ sign_a), z1 = r * std::bit_cast<double>(b ^ sign_b);
    if constexpr (kAdd) {
      out[2 * j] += scale * z0;
      out[2 * j + 1] += scale * z1;
    } else {
      out[2 * j] = z0;
      out[2 * j + 1] = z1;
    }
  }
}

// Deviates [first, first + count) into out[0 ..): whole pairs straight into `out`, a partial pair
// at either end through a two-value buffer.
template <bool kAdd>
void fill(std::uint64_t key, std::uint64_t first, std::uint64_t count, double scale, double* out) {
  if (count == 0) return;
  const std::uint64_t end = first + count;
  const auto edge = [&](std::uint64_t i) {  // deviate i alone
    double pair[2];
    pair_block<false>(key, i / 2, 1, 1.0, pair);
    double& dst = out[i - first];
    dst = kAdd ? dst + scale * pair[i % 2] : pair[i % 2];
  };
  std::uint64_t i = first;
  if (i % 2 == 1) edge(i++);
  while (i + 1 < end) {
    const int n = static_cast<int>(std::min<std::uint64_t>(kBlock, (end - i) / 2));
    pair_block<kAdd>(key, i / 2, n, scale, out + (i - first));
    i += 2 * static_cast<std::uint64_t>(n);
  }
  if (i < end) edge(i);
}

}  // namespace

void fast_normals(std::uint64_t key, std::uint64_t first, std::uint64_t count, double* out) {
  fill<false>(key, first, count, 1.0, out);
}

void add_fast_normals(std::uint64_t key, std::uint64_t first, std::uint64_t count, double scale, double* out) {
  fill<true>(key, first, count, scale, out);
}

void reference_fast_normal_pair(std::uint64_t key, std::uint64_t p, double& z0, double& z1) {
  const std::uint64_t w0 = splitmix64(key, 2 * p + 1), w1 = splitmix64(key, 2 * p + 2);
  const double u = 2.0 - std::bit_cast<double>(kOneBits | (w0 >> 12));
  const double r = std::sqrt(-2.0 * std::log(u));
  const double f = std::bit_cast<double>(kOneBits | ((w1 >> 10) & kMantissa)) - 1.0;
  const double phi = (f - 0.5) * kHalfPi + static_cast<double>(w1 >> 62) * kHalfPi;
  z0 = r * std::cos(phi);
  z1 = r * std::sin(phi);
}

}  // namespace anacal::core
