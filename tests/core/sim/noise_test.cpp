#include <gtest/gtest.h>

#include <cmath>

#include "anacal/core/error.h"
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

TEST(WhiteNoise, RejectsNegativeSigma) {
  core::ImageD im(4, 4);
  NoiseSpec spec;
  spec.sigma = -1;
  EXPECT_THROW(add_white_noise(im, spec), core::Error);
}

}  // namespace
}  // namespace anacal::sim
