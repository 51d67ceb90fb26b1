// Mode noise (sigma0, sigma_v) against a Monte Carlo on pure-noise images, the covariance with a
// supplied noise power spectrum, and the documented seeded noise generator.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>

#include "anacal/core/error.h"
#include "anacal/fpfs/estimator.h"
#include "anacal/fpfs/noise_image.h"
#include "fpfs_test_util.h"

namespace anacal::fpfs {
namespace {

TEST(ModeNoise, SigmasMatchMonteCarloOnPureNoise) {
  const double variance = 0.3549;
  EstimatorOptions opt = testing::reference_options(testing::read_reference_image("isolated_exp/psf.fits"));
  opt.noise_variance = variance;
  const Estimator est(opt);
  // Forced positions 24 px apart on pure-noise images.
  std::vector<Position> grid;
  for (int y = 40; y < 1000; y += 24)
    for (int x = 40; x < 1000; x += 24) grid.push_back({static_cast<double>(y), static_cast<double>(x)});
  double sum_m00 = 0, sum2_m00 = 0, sum2_v[4] = {};
  std::size_t n = 0;
  ProcessOptions po;
  po.keep_modes = true;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const core::ImageD noise = generate_noise_image(1024, 1024, variance, seed, 0);
    const Result r = est.process(noise, Renoising::none(), &grid, po);
    for (const Modes& m : r.modes) {
      sum_m00 += m[kM00];
      sum2_m00 += m[kM00] * m[kM00];
      for (int i = 0; i < 4; ++i) sum2_v[i] += m[kV0 + i] * m[kV0 + i];
      ++n;
    }
  }
  ASSERT_GT(n, 6000u);
  // The estimator's sigmas are for 2V (AnaCal's convention); one noise realisation has sigma / sqrt 2.
  const double expect0 = est.summary().sigmas.sigma0 / std::sqrt(2.0);
  const double expect_v = est.summary().sigmas.sigma_v / std::sqrt(2.0);
  const double mc0 = std::sqrt(sum2_m00 / n);
  double mc_v = 0;
  for (double s2 : sum2_v) mc_v += std::sqrt(s2 / n) / 4;
  std::printf("sigma0: MC %.5f vs %.5f; sigma_v: MC %.5f vs %.5f (%zu samples)\n", mc0, expect0, mc_v, expect_v, n);
  EXPECT_NEAR(mc0 / expect0, 1.0, 0.03);
  EXPECT_NEAR(mc_v / expect_v, 1.0, 0.03);
  EXPECT_NEAR(sum_m00 / n, 0.0, 4 * expect0 / std::sqrt(static_cast<double>(n)) * 3);
}

TEST(ModeNoise, FlatNoisePowerEqualsWhiteAndShapeMatters) {
  const core::ImageD psf = testing::read_reference_image("isolated_exp/psf.fits");
  const Estimator white(testing::reference_options(psf));
  EstimatorOptions opt = testing::reference_options(psf);
  opt.noise_power = HalfPlane(64, 64);
  for (Complex& v : opt.noise_power->values) v = 3.7;  // only the shape counts
  const Estimator flat(opt);
  EXPECT_NEAR(flat.summary().sigmas.sigma0, white.summary().sigmas.sigma0, 1e-12);
  EXPECT_NEAR(flat.summary().sigmas.sigma_v, white.summary().sigmas.sigma_v, 1e-12);
  EXPECT_FALSE(flat.summary().white_noise);
  // A red spectrum (more power at low k) raises sigma0 relative to sigma_v.
  for (int j = 0; j < 64; ++j)
    for (int i = 0; i <= 32; ++i) {
      const double ky = (j <= 32 ? j : j - 64) * 2 * std::numbers::pi / 64, kx = i * 2 * std::numbers::pi / 64;
      (*opt.noise_power)(j, i) = std::exp(-(kx * kx + ky * ky));
    }
  const Estimator red(opt);
  EXPECT_GT(red.summary().sigmas.sigma0 / red.summary().sigmas.sigma_v,
            white.summary().sigmas.sigma0 / white.summary().sigmas.sigma_v);
  // Wrong shape or a bad k = 0 value.
  opt.noise_power = HalfPlane(32, 32);
  EXPECT_THROW(Estimator{opt}, core::Error);
  opt.noise_power = HalfPlane(64, 64);
  EXPECT_THROW(Estimator{opt}, core::Error);
}

// An independent transcription of the generator documented in noise_image.h.
std::uint64_t out_of(std::uint64_t state, std::uint64_t n) {
  std::uint64_t z = state + n * 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double documented_normal(std::uint64_t seed, std::uint64_t c) {
  const std::uint64_t p = c / 2, key = out_of(seed, p + 1);
  for (std::uint64_t a = 0;; ++a) {
    const double u = 2.0 * static_cast<double>(out_of(key, 2 * a + 1) >> 11) / 9007199254740992.0 - 1.0;
    const double v = 2.0 * static_cast<double>(out_of(key, 2 * a + 2) >> 11) / 9007199254740992.0 - 1.0;
    const double q = u * u + v * v;
    if (q > 0 && q < 1) return (c % 2 == 0 ? u : v) * std::sqrt(-2.0 * std::log(q) / q);
  }
}

TEST(NoiseImage, FollowsTheDocumentedGeneratorForAnyThreadCount) {
  const std::uint64_t seed = 20261203;
  const core::ImageD a = generate_noise_image(131, 77, 0.25, seed, 1);  // odd sizes: pairs straddle rows
  const core::ImageD b = generate_noise_image(131, 77, 0.25, seed, 3);
  ASSERT_EQ(a.values(), b.values());
  for (std::uint64_t c : {0ull, 1ull, 76ull, 77ull, 5000ull, 131ull * 77 - 1}) {
    EXPECT_EQ(a.values()[c], 0.5 * documented_normal(seed, c)) << c;
    EXPECT_EQ(standard_normal(seed, c), documented_normal(seed, c)) << c;
  }
  EXPECT_NE(generate_noise_image(131, 77, 0.25, seed + 1, 1).values(), a.values());
  // Statistics of a larger image.
  const core::ImageD big = generate_noise_image(512, 512, 2.0, 7, 0);
  double s = 0, s2 = 0, s4 = 0;
  for (double v : big.values()) {
    s += v;
    s2 += v * v;
    s4 += v * v * v * v;
  }
  const double n = static_cast<double>(big.size());
  EXPECT_NEAR(s / n, 0.0, 4 * std::sqrt(2.0 / n));
  EXPECT_NEAR(s2 / n / 2.0, 1.0, 4 * std::sqrt(2.0 / n));
  EXPECT_NEAR(s4 / n / 4.0, 3.0, 0.05);  // Gaussian kurtosis
  EXPECT_THROW(generate_noise_image(0, 10, 1.0, 1), core::Error);
  EXPECT_THROW(generate_noise_image(10, 10, -1.0, 1), core::Error);
}

}  // namespace
}  // namespace anacal::fpfs
