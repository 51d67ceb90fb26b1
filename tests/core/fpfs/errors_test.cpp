// Bad input gets a clear core::Error (kInvalidArgument) naming the problem; nothing crashes.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "anacal/core/error.h"
#include "anacal/fpfs/estimator.h"
#include "anacal/fpfs/psf_fourier.h"
#include "fpfs_test_util.h"

namespace anacal::fpfs {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void expect_invalid(const std::function<void()>& f, const std::string& fragment) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one mentioning \"" << fragment << "\"";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << "message: " << e.what();
  }
}

EstimatorOptions good_options() {
  EstimatorOptions opt;
  opt.psf = testing::gaussian_psf(64, 1.5);
  opt.pixel_scale = 0.2;
  opt.noise_variance = 0.1;
  return opt;
}

TEST(BadInput, Psf) {
  auto with_psf = [](core::ImageD psf) {
    EstimatorOptions opt = good_options();
    opt.psf = std::move(psf);
    return [opt] { Estimator e(opt); };
  };
  expect_invalid(with_psf(core::ImageD(64, 62, 0.01)), "square");
  expect_invalid(with_psf(core::ImageD(63, 63, 0.01)), "even");
  expect_invalid(with_psf(testing::gaussian_psf(48, 1.5)), "npix x npix = 64x64, got 48x48");
  expect_invalid(with_psf(core::ImageD(64, 64, 0.0)), "sum must be > 0");
  core::ImageD negative = testing::gaussian_psf(64, 1.5);
  for (double& v : negative.values()) v = -v;
  expect_invalid(with_psf(negative), "sum must be > 0");
  core::ImageD nan = testing::gaussian_psf(64, 1.5);
  nan(3, 4) = kNaN;
  nan(5, 6) = std::numeric_limits<double>::infinity();
  expect_invalid(with_psf(nan), "2 non-finite");
  // P(0) must be real: not reachable from a real PSF image, checked where the factors are made.
  HalfPlane p(8, 8);
  for (Complex& v : p.values) v = 1.0;
  p(0, 0) = Complex(1.0, 1e-6);
  expect_invalid([&] { deconvolution_factors(p, 0.2, 10.0); }, "must be real");
}

TEST(BadInput, SettingsScaleAndVariance) {
  for (double v : {0.0, -0.1, kNaN, std::numeric_limits<double>::infinity()}) {
    EstimatorOptions opt = good_options();
    opt.noise_variance = v;
    expect_invalid([opt] { Estimator e(opt); }, "noise variance");
  }
  EstimatorOptions opt = good_options();
  opt.pixel_scale = 0;
  expect_invalid([opt] { Estimator e(opt); }, "pixel scale");
  opt = good_options();
  opt.fpfs.pthres = 0.05;
  expect_invalid([opt] { Estimator e(opt); }, "pthres");
  opt = good_options();
  opt.fpfs.npix = 512;
  expect_invalid([opt] { Estimator e(opt); }, "npix");
  opt = good_options();
  opt.fpfs.sigma_shapelets = -1;
  expect_invalid([opt] { Estimator e(opt); }, "sigma_shapelets");
}

TEST(BadInput, Images) {
  const Estimator est(good_options());
  expect_invalid([&] { est.process(core::ImageD(50, 200)); }, "50x200");
  EstimatorOptions wide = good_options();
  wide.fpfs.bound = 40;
  const Estimator bounded(wide);
  expect_invalid([&] { bounded.process(core::ImageD(80, 80)); }, "2 bound + 1 = 81");
  core::ImageD image(128, 128, 0.0), other(128, 127, 0.0);
  expect_invalid([&] { est.process(image, Renoising::image(other)); }, "noise image is 128x127 but the image is 128x128");
  core::ImageD bad = image;
  bad(1, 1) = kNaN;
  bad(2, 2) = kNaN;
  bad(3, 3) = -std::numeric_limits<double>::infinity();
  expect_invalid([&] { est.process(bad); }, "image has 3 non-finite pixels");
  expect_invalid([&] { est.process(image, Renoising::image(bad)); }, "noise image has 3 non-finite pixels");
  expect_invalid([&] { est.detect(bad, nullptr); }, "non-finite");
}

TEST(BadInput, ForcedPositions) {
  const Estimator est(good_options());
  const core::ImageD image(128, 100, 0.0);
  for (const Position& p : {Position{-0.6, 10}, Position{10, 127.5}, Position{100, 5}, Position{kNaN, 5}}) {
    const std::vector<Position> at = {{50, 50}, p};
    expect_invalid([&] { est.process(image, Renoising::none(), &at); }, "forced position 1");
  }
  // Edges (after rounding) are inside; empty lists are fine.
  const std::vector<Position> edges = {{-0.4, 0}, {99.4, 127.4}};
  EXPECT_EQ(est.process(image, Renoising::none(), &edges).rows.size(), 2u);
  const std::vector<Position> none;
  EXPECT_TRUE(est.process(image, Renoising::none(), &none).rows.empty());
}

TEST(PsfFourier, Rotate90IsTheRealSpaceRotation) {
  // rotate90(DFT f) = DFT g with g(x, y) = f(y, -x) (indices mod N): (x, y) -> (-y, x).
  const int n = 16;
  core::ImageD f(n, n), g(n, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) f(j, i) = std::sin(0.7 * i + 1.3 * j * j) + 0.1 * i * j;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) g(y, x) = f((n - x) % n, y);
  const HalfPlane a = rotate90(psf_transform(f)), b = psf_transform(g);
  for (std::size_t k = 0; k < a.values.size(); ++k) {
    EXPECT_NEAR(a.values[k].real(), b.values[k].real(), 1e-12);
    EXPECT_NEAR(a.values[k].imag(), b.values[k].imag(), 1e-12);
  }
}

TEST(PsfFourier, KmaxRoundingClippingAndFloor) {
  const core::ImageD psf = testing::read_reference_image("isolated_exp/psf.fits");
  const HalfPlane power = power_spectrum(psf_transform(psf));
  EXPECT_EQ(find_kmax(power, 0.2, 0.52, 1e-12).steps, 25);
  EXPECT_EQ(find_kmax(power, 0.2, 0.45, 1e-12).steps, 30);
  EXPECT_EQ(find_kmax(power, 0.2, 0.55, 1e-12).steps, 23);
  EXPECT_EQ(find_kmax(power, 0.2, 0.52, 1e-20).steps, 31);  // clipped at N/2 - 1
  const Kmax huge = find_kmax(power, 0.2, 5.0, 1e-12);        // crossing at tiny k: clipped at N/5
  EXPECT_TRUE(huge.crossed);
  EXPECT_EQ(huge.steps, 12);
  const Kmax never = find_kmax(power, 0.2, 0.01, 1e-12);
  EXPECT_FALSE(never.crossed);
  EXPECT_EQ(never.steps, 31);
  // The deconvolution floor: |P| < 1e-5 P(0) is replaced by 1e-5 P(0); beyond k_lim the factor is 0.
  HalfPlane p(8, 8);
  for (Complex& v : p.values) v = 0.5;
  p(0, 0) = 2.0;
  p(1, 1) = Complex(1e-6, 1e-6);
  const HalfPlane d = deconvolution_factors(p, 1.0, 2 * std::numbers::pi / 8 * 2.5);
  EXPECT_DOUBLE_EQ(d(0, 0).real(), 0.5);
  EXPECT_DOUBLE_EQ(d(1, 1).real(), 1.0 / 2e-5);
  EXPECT_DOUBLE_EQ(d(1, 1).imag(), 0.0);
  EXPECT_DOUBLE_EQ(d(0, 2).real(), 2.0);
  EXPECT_EQ(d(0, 3), Complex(0.0, 0.0));  // |k| = 3 steps > 2.5
  EXPECT_EQ(d(2, 2), Complex(0.0, 0.0));  // sqrt(8) steps
}

}  // namespace
}  // namespace anacal::fpfs
