#pragma once
// Portable, documented random numbers: the same seed gives the same values on every machine and
// for any thread count (std::normal_distribution is implementation-defined, so we do not use it).
//  - mix64: the splitmix64 finaliser, a bijective 64-bit mixer.
//  - CounterRng: value i of a stream is a pure function of (seed, stream, i): fills images in
//    parallel, e.g. noise pixel i, reproducibly.
//  - Rng: a sequential xoshiro256** generator seeded through splitmix64, for samplers.
// Normals of counter streams use Marsaglia's polar method (only ln and sqrt from libm, about twice
// as fast as Box-Muller); the sequential Rng uses Box-Muller.
#include <cmath>
#include <cstdint>
#include <numbers>

namespace anacal::core {

constexpr std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Combines identifiers (seed, rotation, noise id, ...) into one stream key.
constexpr std::uint64_t stream_key(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0) {
  return mix64(mix64(mix64(seed) ^ a) ^ (b + 0x632be59bd9b4e019ULL));
}

// 53-bit uniform in [0, 1) and in (0, 1] from 64 random bits.
constexpr double to_unit_closed_open(std::uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }
constexpr double to_unit_open_closed(std::uint64_t bits) {
  return static_cast<double>((bits >> 11) + 1) * 0x1.0p-53;
}

inline void box_muller(double u1_open_closed, double u2, double& a, double& b) {
  const double r = std::sqrt(-2.0 * std::log(u1_open_closed));
  const double phi = 2.0 * std::numbers::pi * u2;
  a = r * std::cos(phi);
  b = r * std::sin(phi);
}

// SplitMix64 output n (n = 1, 2, ...) of state s: mix of s + n * golden gamma, mod 2^64.
constexpr std::uint64_t splitmix64(std::uint64_t state, std::uint64_t n) {
  return mix64(state + (n - 1) * 0x9e3779b97f4a7c15ULL);
}

// Uniform in [-1, 1) from the top 53 bits.
constexpr double to_symmetric_unit(std::uint64_t bits) {
  return static_cast<double>(static_cast<std::int64_t>(bits >> 11)) * 0x1.0p-52 - 1.0;
}

// Standard normal pair p of the counter stream `key` (polar method): pair p has its own
// SplitMix64 stream of state k_p = splitmix64(key, p + 1); attempt a = 0, 1, ... draws
// u = to_symmetric_unit(splitmix64(k_p, 2a + 1)), v = likewise from 2a + 2, and the first attempt
// with 0 < q = u^2 + v^2 < 1 gives (u f, v f), f = sqrt(-2 ln q / q). Deviate c of a stream is
// member c % 2 of pair c / 2, so any part of an image can be filled in any order.
inline void polar_normal_pair(std::uint64_t key, std::uint64_t p, double& z0, double& z1) {
  const std::uint64_t kp = splitmix64(key, p + 1);
  for (std::uint64_t a = 0;; ++a) {
    const double u = to_symmetric_unit(splitmix64(kp, 2 * a + 1));
    const double v = to_symmetric_unit(splitmix64(kp, 2 * a + 2));
    const double q = u * u + v * v;
    if (q > 0 && q < 1) {
      const double f = std::sqrt(-2.0 * std::log(q) / q);
      z0 = u * f;
      z1 = v * f;
      return;
    }
  }
}

class CounterRng {
 public:
  constexpr CounterRng(std::uint64_t seed, std::uint64_t stream = 0) : key_(stream_key(seed, stream)) {}
  constexpr std::uint64_t bits(std::uint64_t counter) const { return mix64(key_ ^ mix64(counter)); }
  constexpr double uniform(std::uint64_t counter) const { return to_unit_closed_open(bits(counter)); }
  constexpr std::uint64_t key() const { return key_; }
  // Standard normals 2i and 2i + 1 of the stream (polar_normal_pair on this stream's key).
  void normal_pair(std::uint64_t i, double& a, double& b) const { polar_normal_pair(key_, i, a, b); }

 private:
  std::uint64_t key_;
};

class Rng {
 public:
  explicit Rng(std::uint64_t seed, std::uint64_t stream = 0) {
    std::uint64_t x = stream_key(seed, stream);
    for (auto& s : s_) s = x = mix64(x);
  }
  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  double uniform() { return to_unit_closed_open(next()); }  // [0, 1)
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double a, b;
    box_muller(to_unit_open_closed(next()), uniform(), a, b);
    spare_ = b;
    has_spare_ = true;
    return a;
  }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
  double spare_ = 0;
  bool has_spare_ = false;
};

}  // namespace anacal::core
