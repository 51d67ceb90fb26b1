#include <gtest/gtest.h>

#include <cmath>

#include <vector>

#include "anacal/core/error.h"
#include "anacal/core/fast_normal.h"
#include "anacal/core/random.h"
#include "anacal/sim/noise.h"

namespace anacal::sim {
namespace {

core::ImageD noisy(std::int64_t nx, std::int64_t ny, const NoiseSpec& spec, int threads) {
  core::ImageD im(nx, ny);
  add_white_noise(im, spec, threads);
  return im;
}

TEST(WhiteNoise, HasTheRequestedVarianceAndNoPixelCorrelation) {
  NoiseSpec spec;
  spec.seed = 11;
  const core::ImageD im = noisy(501, 400, spec, 2);  // odd width: the last pixel of a pair row
  double s = 0, s2 = 0, sxy = 0;
  for (std::int64_t y = 0; y < im.ny(); ++y)
    for (std::int64_t x = 0; x < im.nx(); ++x) {
      s += im(y, x);
      s2 += im(y, x) * im(y, x);
      if (x + 1 < im.nx()) sxy += im(y, x) * im(y, x + 1);
    }
  const double n = static_cast<double>(im.size());
  EXPECT_NEAR(s / n, 0.0, 5 * spec.sigma / std::sqrt(n));
  EXPECT_NEAR(s2 / n / (spec.sigma * spec.sigma), 1.0, 0.01);
  EXPECT_NEAR(sxy / n / (spec.sigma * spec.sigma), 0.0, 0.01);
}

TEST(WhiteNoise, DeterministicForAnyThreadCountAndIndependentAcrossIds) {
  NoiseSpec spec;
  spec.seed = 5;
  const core::ImageD one = noisy(700, 500, spec, 1);
  const core::ImageD three = noisy(700, 500, spec, 3);
  EXPECT_EQ(one.values(), three.values());
  NoiseSpec twin = spec;
  twin.rotation = 1;
  NoiseSpec renoise = spec;
  renoise.field = NoiseField::kRenoise;
  const core::ImageD a = noisy(200, 200, twin, 1), b = noisy(200, 200, renoise, 1), c = noisy(200, 200, spec, 1);
  double ab = 0, ac = 0, aa = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ab += a.values()[i] * b.values()[i];
    ac += a.values()[i] * c.values()[i];
    aa += a.values()[i] * a.values()[i];
  }
  EXPECT_LT(std::fabs(ab / aa), 0.02);
  EXPECT_LT(std::fabs(ac / aa), 0.02);
}

TEST(WhiteNoise, PolarIsTheDefaultAndItsPairsAreTheCounterStreams) {
  NoiseSpec spec;
  spec.seed = 9;
  EXPECT_EQ(spec.generator, NoiseGenerator::kPolar);
  const core::ImageD im = noisy(31, 3, spec, 2);
  const core::CounterRng rng(core::stream_key(9, 0), 0);
  for (std::uint64_t p = 0; p < 46; ++p) {
    double a, b;
    rng.normal_pair(p, a, b);
    EXPECT_EQ(im.values()[2 * p], spec.sigma * a);
    EXPECT_EQ(im.values()[2 * p + 1], spec.sigma * b);
  }
  EXPECT_EQ(noise_stream_key(spec), rng.key());
}

TEST(WhiteNoise, BoxMullerIsThreadCountAndFillOrderIndependent) {
  NoiseSpec spec;
  spec.seed = 5;
  spec.generator = NoiseGenerator::kBoxMuller;
  // 1201 x 700: odd width, and big enough that 2 and 3 workers each take a share.
  const core::ImageD one = noisy(1201, 700, spec, 1);
  EXPECT_EQ(one.values(), noisy(1201, 700, spec, 2).values());
  EXPECT_EQ(one.values(), noisy(1201, 700, spec, 3).values());
  // A sub-rectangle filled row by row from the stream: the same pixels.
  const std::uint64_t key = noise_stream_key(spec);
  for (std::int64_t y = 333; y < 351; ++y) {
    std::vector<double> row(77);
    core::fast_normals(key, static_cast<std::uint64_t>(y * 1201 + 101), row.size(), row.data());
    for (std::int64_t x = 0; x < 77; ++x) ASSERT_EQ(one(y, 101 + x), spec.sigma * row[x]) << x << "," << y;
  }
  // The variance, and a field unrelated to the polar one and to the other ids.
  double s2 = 0, cross = 0;
  NoiseSpec polar = spec;
  polar.generator = NoiseGenerator::kPolar;
  NoiseSpec renoise = spec;
  renoise.field = NoiseField::kRenoise;
  const core::ImageD p = noisy(1201, 700, polar, 2), r = noisy(1201, 700, renoise, 2);
  double pr = 0;
  for (std::size_t i = 0; i < one.size(); ++i) {
    s2 += one.values()[i] * one.values()[i];
    cross += one.values()[i] * p.values()[i];
    pr += one.values()[i] * r.values()[i];
  }
  const double n = static_cast<double>(one.size()), var = spec.sigma * spec.sigma;
  EXPECT_NEAR(s2 / n / var, 1.0, 5 * std::sqrt(2 / n));
  EXPECT_LT(std::fabs(cross / n / var), 5 / std::sqrt(n));
  EXPECT_LT(std::fabs(pr / n / var), 5 / std::sqrt(n));
  EXPECT_EQ(parse_noise_generator("boxmuller"), NoiseGenerator::kBoxMuller);
  EXPECT_STREQ(noise_generator_name(NoiseGenerator::kPolar), "polar");
  EXPECT_THROW(parse_noise_generator("ziggurat"), core::Error);
}

TEST(WhiteNoise, RejectsNegativeSigma) {
  core::ImageD im(4, 4);
  NoiseSpec spec;
  spec.sigma = -1;
  EXPECT_THROW(add_white_noise(im, spec), core::Error);
}

}  // namespace
}  // namespace anacal::sim
