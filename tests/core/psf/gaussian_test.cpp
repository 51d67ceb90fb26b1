#include "anacal/psf/gaussian.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "anacal/core/error.h"
#include "anacal/psf/draw.h"
#include "psf_test_util.h"

namespace anacal::psf {
namespace {

TEST(Gaussian, FourierTransformIsTheAnalyticOne) {
  const Gaussian g(0.3, 2.0);
  EXPECT_EQ(g.kvalue(0, 0).real(), 2.0);
  for (double k = 0.01; k < 40; k *= 1.3) {
    const double exact = 2.0 * std::exp(-0.5 * k * k * 0.09);
    EXPECT_NEAR(g.kvalue(0.6 * k, 0.8 * k).real(), exact, 1e-13 * exact) << k;  // no clipping, no series
    EXPECT_EQ(g.kvalue(k, 0).imag(), 0.0);
  }
  EXPECT_NEAR(g.xvalue(0, 0), 2.0 / (2 * std::numbers::pi * 0.09), 1e-14);
  EXPECT_NEAR(g.xvalue(0.3, 0) / g.xvalue(0, 0), std::exp(-0.5), 1e-15);
}

TEST(Gaussian, SizesFollowGalSim) {
  const Gaussian g = Gaussian::from_fwhm(0.8);
  EXPECT_NEAR(g.sigma(), 0.8 / 2.3548200450309493, 1e-15);
  EXPECT_NEAR(g.fwhm(), 0.8, 1e-15);
  EXPECT_NEAR(g.maxk(), std::sqrt(-2 * std::log(1e-3)) / g.sigma(), 1e-13);
  const double r = std::max(std::sqrt(-2 * std::log(5e-3)), 5 * 1.177410022515475);  // 5 hlr wins
  EXPECT_NEAR(g.stepk(), std::numbers::pi / (r * g.sigma()), 1e-13);
  EXPECT_THROW(Gaussian(0.0), core::Error);
  EXPECT_THROW(Gaussian::from_fwhm(-1.0), core::Error);
  EXPECT_THROW(Gaussian(1.0, NAN), core::Error);
}

TEST(Gaussian, DrawnImagesHaveTheAnalyticFluxAndMoments) {
  const double sigma = 0.5, s = 0.2, sp = sigma / s;
  const Gaussian g(sigma, 7.0);
  // 'auto': the pixel adds the variance 1/12 of a unit box in each axis.
  const core::ImageD with_pixel = draw(g, {64, 64, s, DrawMethod::kAuto, StampCentre::kIndex, 0.1, 0.2});
  const testing::Moments a = testing::moments(with_pixel);
  EXPECT_NEAR(a.sum, 7.0, 7.0 * 1e-6);
  EXPECT_NEAR(a.qxx, sp * sp + 1.0 / 12, 1e-5 * a.qxx);
  EXPECT_NEAR(a.qyy, sp * sp + 1.0 / 12, 1e-5 * a.qyy);
  EXPECT_NEAR(a.qxy, 0.0, 1e-8);
  // 'no_pixel' samples the Gaussian at pixel centres (times the pixel area): sigma^2 exactly.
  const core::ImageD sampled = draw(g, {64, 64, s, DrawMethod::kNoPixel, StampCentre::kIndex, 0.1, 0.2});
  const testing::Moments b = testing::moments(sampled);
  EXPECT_NEAR(b.sum, 7.0, 1e-10);
  EXPECT_NEAR(b.qxx, sp * sp, 1e-10);
  EXPECT_NEAR(b.qyy, sp * sp, 1e-10);
  EXPECT_NEAR(b.cx, 32.1, 1e-10);
  EXPECT_NEAR(sampled(32, 32), 7.0 * s * s * g.xvalue(-0.1 * s, -0.2 * s) / 7.0, 1e-15);
}

}  // namespace
}  // namespace anacal::psf
