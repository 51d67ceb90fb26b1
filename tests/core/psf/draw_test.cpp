#include "anacal/psf/draw.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "anacal/core/error.h"
#include "anacal/psf/gaussian.h"
#include "anacal/psf/moffat.h"
#include "psf_test_util.h"

namespace anacal::psf {
namespace {

using testing::moments;

TEST(GoodFftSize, SmallestPowerOfTwoOrThreeTimesPowerOfTwo) {
  const std::pair<int, int> cases[] = {{1, 2},     {2, 2},     {3, 4},     {4, 4},     {5, 6},     {6, 6},
                                       {7, 8},     {9, 12},    {13, 16},   {42, 48},   {48, 48},   {49, 64},
                                       {64, 64},   {65, 96},   {97, 128},  {128, 128}, {129, 192}, {193, 256},
                                       {1000, 1024}, {1025, 1536}, {8192, 8192}};
  for (const auto& [n, expected] : cases) EXPECT_EQ(good_fft_size(n), expected) << "n = " << n;
}

TEST(GoodImageSize, GalSimAutomaticStampSize) {
  const Moffat psf = Moffat::from_fwhm(2.5, 0.8);
  const double pixel_stepk = std::numbers::pi / 0.2;
  const double conv = 1.0 / std::sqrt(1.0 / (psf.stepk() * psf.stepk()) + 1.0 / (pixel_stepk * pixel_stepk));
  EXPECT_EQ(good_image_size(conv, 0.2), 42);
  EXPECT_EQ(good_image_size(psf.stepk(), 0.2), 42);  // 41.4 -> 42 without the pixel too
  // Exact multiples do not gain a pixel from round-off; odd results round up to even.
  EXPECT_EQ(good_image_size(2 * std::numbers::pi / (0.2 * 40), 0.2), 40);
  EXPECT_EQ(good_image_size(2 * std::numbers::pi / (0.2 * 40.5), 0.2), 42);
  EXPECT_THROW(good_image_size(0.0, 0.2), core::Error);
  EXPECT_THROW(good_image_size(1.0, -0.2), core::Error);
}

TEST(FftLayout, ReferencePsfUsesTheMinimumFftSize) {
  const Moffat psf = Moffat::from_fwhm(2.5, 0.8);
  const FftLayout auto_layout = fft_layout(psf, {64, 64, 0.2, DrawMethod::kAuto, StampCentre::kGeometric, 0.3, -0.2});
  EXPECT_EQ(auto_layout.good_image_size, 42);
  EXPECT_EQ(auto_layout.fft_size, 128);
  EXPECT_EQ(auto_layout.k_size, 128);
  // 'no_pixel' for an analytic profile is drawn in real space: no FFT.
  const FftLayout real = fft_layout(psf, {64, 64, 0.2, DrawMethod::kNoPixel});
  EXPECT_EQ(real.fft_size, 0);
  // Large stamps: N covers 2 max|bounds|, rounded to a good size.
  EXPECT_EQ(fft_layout(psf, {130, 130, 0.2}).fft_size, 192);
  EXPECT_EQ(fft_layout(psf, {200, 100, 0.2}).fft_size, 256);
  // GSParams are the profile's.
  GSParams gs;
  gs.minimum_fft_size = 256;
  EXPECT_EQ(fft_layout(Moffat::from_fwhm(2.5, 0.8, 1.0, gs), {64, 64, 0.2}).fft_size, 256);
}

TEST(Draw, FluxIsConservedOnTheFullFftGrid) {
  // A 128 x 128 stamp is the whole periodic FFT grid: its sum is F(0) = flux exactly.
  const Moffat psf = Moffat::from_fwhm(2.5, 0.8, 2.5);
  for (auto centre : {StampCentre::kIndex, StampCentre::kGeometric}) {
    const core::ImageD image = draw(psf, {128, 128, 0.2, DrawMethod::kAuto, centre, 0.17, -0.41});
    EXPECT_NEAR(testing::sum(image), 2.5, 1e-12);
  }
  // 'no_pixel' of an analytic profile samples the surface brightness: the stamp misses only the tail.
  const core::ImageD sampled = draw(psf, {128, 128, 0.2, DrawMethod::kNoPixel});
  EXPECT_NEAR(testing::sum(sampled), 2.5, 2.5 * 2e-4);
}

TEST(Draw, OffsetsMoveTheCentroidByExactlyTheOffset) {
  const Gaussian gauss(0.5);  // 2.5 pixels: no flux near the stamp edges, F ~ 1e-13 at Nyquist
  for (auto method : {DrawMethod::kAuto, DrawMethod::kNoPixel}) {
    for (auto centre : {StampCentre::kIndex, StampCentre::kGeometric}) {
      const double base = centre == StampCentre::kIndex ? 32.0 : 31.5;
      for (auto [dx, dy] : {std::pair{0.0, 0.0}, {0.3, -0.2}, {-0.45, 0.37}, {0.5, 0.5}, {2.25, -3.75}}) {
        const core::ImageD image = draw(gauss, {64, 64, 0.2, method, centre, dx, dy});
        const testing::Moments m = moments(image);
        EXPECT_NEAR(m.cx, base + dx, 1e-9);
        EXPECT_NEAR(m.cy, base + dy, 1e-9);
      }
    }
  }
  // The Moffat's truncated tails bias the stamp centroid slightly, but the same way for every shift.
  const Moffat psf = Moffat::from_fwhm(2.5, 0.8);
  const testing::Moments m0 = moments(draw(psf, {64, 64, 0.2, DrawMethod::kAuto, StampCentre::kGeometric}));
  const testing::Moments m1 = moments(draw(psf, {64, 64, 0.2, DrawMethod::kAuto, StampCentre::kGeometric, 0.3, -0.2}));
  EXPECT_NEAR(m1.cx - m0.cx, 0.3, 1e-3);
  EXPECT_NEAR(m1.cy - m0.cy, -0.2, 1e-3);
}

TEST(Draw, OddSizedStampsCentreOnTheMiddlePixel) {
  const Moffat psf = Moffat::from_fwhm(2.5, 0.8);
  const core::ImageD index = draw(psf, {49, 49, 0.2, DrawMethod::kAuto, StampCentre::kIndex});
  const core::ImageD geometric = draw(psf, {49, 49, 0.2, DrawMethod::kAuto, StampCentre::kGeometric});
  EXPECT_EQ(fft_layout(psf, {49, 49, 0.2}).fft_size, 128);
  EXPECT_LE(testing::max_rel_peak_diff(index, geometric), 1e-15);  // (49-1)/2 = 49/2 = 24
  const testing::Moments m = moments(index);
  EXPECT_NEAR(m.cx, 24.0, 1e-12);
  EXPECT_NEAR(m.cy, 24.0, 1e-12);
  EXPECT_NEAR(m.qxx, m.qyy, 1e-12);
  // The same profile on a 64 stamp, centred on index 32, agrees pixel by pixel around the centre.
  const core::ImageD big = draw(psf, {64, 64, 0.2, DrawMethod::kAuto, StampCentre::kIndex});
  for (int j = 0; j < 49; ++j)
    for (int i = 0; i < 49; ++i) EXPECT_NEAR(index(j, i), big(j + 8, i + 8), 1e-17);
}

TEST(Draw, FoldsAKGridLargerThanNyquist) {
  // sigma = 0.05" = 0.25 pixel: maxk = 14.9 rad/pixel > pi, so the k grid is enlarged and folded.
  const double sigma = 0.05, s = 0.2;
  const Gaussian gauss(sigma, 3.0);
  const DrawOptions options{32, 32, s, DrawMethod::kAuto, StampCentre::kIndex, 0.2, -0.1};
  const FftLayout layout = fft_layout(gauss, options);
  EXPECT_EQ(layout.fft_size, 128);
  const double dk = 2 * std::numbers::pi / 128;
  EXPECT_EQ(layout.k_size, 2 * static_cast<int>(std::ceil(gauss.maxk() * s / dk)));
  EXPECT_GT(layout.k_size, 128);

  const core::ImageD image = draw(gauss, options);
  // The pixel-integrated Gaussian, from erf.
  const double sp = sigma / s, cx = 16.2, cy = 15.9;
  const auto cell = [&](double lo, double hi) { return 0.5 * (std::erf(hi / (sp * std::sqrt(2.0))) - std::erf(lo / (sp * std::sqrt(2.0)))); };
  core::ImageD exact(32, 32);
  for (int j = 0; j < 32; ++j)
    for (int i = 0; i < 32; ++i) exact(j, i) = 3.0 * cell(i - 0.5 - cx, i + 0.5 - cx) * cell(j - 0.5 - cy, j + 0.5 - cy);
  const double diff = testing::max_rel_peak_diff(image, exact);
  std::printf("folded k grid (Nk = %d): max |draw - erf| / peak = %.2e\n", layout.k_size, diff);
  EXPECT_LE(diff, 1e-4);
  // Folding is exact: each pixel is (1/N^2) sum of F(k) e^{i k.x} over the whole k grid
  // [-Nk/2, Nk/2]^2 (with the pixel's sinc and the centring phase), summed here directly.
  const int half_nk = layout.k_size / 2;
  for (auto [i, j] : {std::pair{16, 16}, {17, 15}, {0, 0}, {31, 5}}) {
    const double x = i - 16, y = j - 16;  // from the integer centre (16, 16)
    double direct = 0;
    for (int py = -half_nk; py <= half_nk; ++py) {
      for (int px = -half_nk; px <= half_nk; ++px) {
        const double kx = px * dk, ky = py * dk;
        const double sinc_x = px == 0 ? 1.0 : std::sin(kx / 2) / (kx / 2);
        const double sinc_y = py == 0 ? 1.0 : std::sin(ky / 2) / (ky / 2);
        const double f = gauss.kvalue(kx / s, ky / s).real() * sinc_x * sinc_y;
        direct += f * std::cos(kx * (x - 0.2) + ky * (y + 0.1));
      }
    }
    EXPECT_NEAR(image(j, i), direct / (128.0 * 128.0), 1e-13) << i << "," << j;
  }

  // The whole folded periodic grid keeps the flux (F at k = 2 pi m vanishes through the pixel's sinc).
  const core::ImageD full = draw(gauss, {128, 128, s, DrawMethod::kAuto, StampCentre::kIndex, 0.2, -0.1});
  EXPECT_NEAR(testing::sum(full), 3.0, 1e-12);
}

TEST(Draw, FftBeyondMaximumIsResourceExhausted) {
  GSParams gs;
  gs.maximum_fft_size = 64;
  const Moffat small_max = Moffat::from_fwhm(2.5, 0.8, 1.0, gs);
  try {
    draw(small_max, {64, 64, 0.2});
    FAIL() << "expected kResourceExhausted";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kResourceExhausted);
    const std::string what = e.what();
    EXPECT_NE(what.find("FFT size 128 exceeds gsparams.maximum_fft_size = 64"), std::string::npos) << what;
    EXPECT_NE(what.find("use a larger maximum or a smaller image"), std::string::npos) << what;
  }
  // A huge stamp, and a near point source whose maxk needs an enormous k grid.
  const Moffat psf = Moffat::from_fwhm(2.5, 0.8);
  EXPECT_THROW(
      {
        try {
          draw(psf, {9000, 9000, 0.2});
        } catch (const core::Error& e) {
          EXPECT_EQ(e.code(), core::ErrorCode::kResourceExhausted);
          throw;
        }
      },
      core::Error);
  try {
    draw(Gaussian(1e-4), {64, 64, 0.2});
    FAIL() << "expected kResourceExhausted";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kResourceExhausted);
  }
  // Real-space drawing needs no FFT, so the limit does not apply.
  EXPECT_NO_THROW(draw(small_max, {64, 64, 0.2, DrawMethod::kNoPixel}));
}

TEST(Draw, RejectsBadOptions) {
  const Moffat psf = Moffat::from_fwhm(2.5, 0.8);
  const auto code_of = [&](const DrawOptions& o) {
    try {
      draw(psf, o);
    } catch (const core::Error& e) {
      return e.code();
    }
    return core::ErrorCode::kOk;
  };
  EXPECT_EQ(code_of({0, 64, 0.2}), core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(code_of({64, -1, 0.2}), core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(code_of({64, 64, 0.0}), core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(code_of({64, 64, NAN}), core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(code_of({64, 64, 0.2, DrawMethod::kAuto, StampCentre::kIndex, INFINITY, 0}), core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(code_of({100000, 100000, 0.2, DrawMethod::kNoPixel}), core::ErrorCode::kResourceExhausted);
  GSParams gs;
  gs.minimum_fft_size = 127;
  EXPECT_THROW(draw(Moffat::from_fwhm(2.5, 0.8, 1.0, gs), {64, 64, 0.2}), core::Error);
}

}  // namespace
}  // namespace anacal::psf
