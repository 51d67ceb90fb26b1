#pragma once
// A vectorised counter-based standard normal generator (docs/design/simulation.md §1.4), the
// opt-in alternative to the polar method of random.h for image noise. Deviate i of the stream
// `key` is a pure function of (key, i), so any part of an image may be filled in any order by any
// number of threads with the same bits:
//   pair p = i / 2 takes w0 = splitmix64(key, 2p + 1), w1 = splitmix64(key, 2p + 2);
//   u = 2 - (1 + (w0 >> 12) 2^-52) in (0, 1]   (52 bits),   r = sqrt(-2 ln u);
//   quadrant q = w1 >> 62, theta = ((w1 >> 10 mod 2^52) 2^-52 - 1/2) pi/2 in [-pi/4, pi/4);
//   (z_2p, z_2p+1) = r (cos, sin)(theta + q pi/2), deviate i = member i % 2.
// Box-Muller with no rejection branch: ln from the exponent and a 2 atanh series of the mantissa
// (11 terms), sin and cos from their Taylor series on |theta| <= pi/4 (to theta^15, theta^16);
// each is within ~2 ulp of libm. The bits do not depend on the instruction set: the loops are
// plain C++ compiled without FMA contraction, for the baseline and, by runtime dispatch
// (target_clones), AVX2 and AVX-512.
#include <cstdint>

namespace anacal::core {

// out[j] = deviate first + j of the stream `key`, j = 0 .. count - 1.
void fast_normals(std::uint64_t key, std::uint64_t first, std::uint64_t count, double* out);

// out[j] += scale * deviate first + j, j = 0 .. count - 1 (image noise without a buffer).
void add_fast_normals(std::uint64_t key, std::uint64_t first, std::uint64_t count, double scale, double* out);

// Pair p by the same formulas, one at a time and through libm's log, sin and cos (for tests: the
// fast path must agree with it to a few ulp).
void reference_fast_normal_pair(std::uint64_t key, std::uint64_t p, double& z0, double& z1);

}  // namespace anacal::core
