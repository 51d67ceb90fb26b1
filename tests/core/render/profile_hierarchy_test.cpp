// One profile hierarchy for PSFs and galaxies (psf::Profile: kvalue, real_k, line evaluation,
// xvalue) and one drawing recipe (psf/draw_recipe.h) for psf::draw and the Renderer. Protects:
// every profile, PSF or galaxy, answers the base's contract itself (no adapter deciding real_k by
// type), the base's defaults refuse what a profile cannot do with the right code, and psf::draw and
// the Renderer size, fold and wrap the same way.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/psf/draw.h"
#include "anacal/psf/draw_recipe.h"
#include "anacal/psf/gaussian.h"
#include "anacal/psf/moffat.h"
#include "anacal/render/galaxy.h"
#include "anacal/render/profiles.h"
#include "anacal/render/renderer.h"
#include "reference_images.h"

namespace anacal::render {
namespace {

using anacal::testing::max_rel_peak_diff;

// Every kind of profile, through the base pointer only.
std::vector<psf::ProfilePtr> every_profile() {
  const auto moffat = std::make_shared<psf::Moffat>(psf::Moffat::from_fwhm(2.5, 0.8, 2.0));
  const auto gaussian = std::make_shared<psf::Gaussian>(0.3, 1.5);
  const auto disk = std::make_shared<Exponential>(0.6, 3.0);
  const auto bulge = std::make_shared<DeVaucouleurs>(0.3, 2.0);
  const psf::ProfilePtr sum = std::make_shared<Sum>(std::vector<psf::ProfilePtr>{disk, bulge, gaussian});
  return {moffat,
          gaussian,
          disk,
          bulge,
          sum,
          lens(shear(sum, 0.2, -0.1), 0.05, 0.02, 1.1),
          transform(disk, shear_matrix(0.1, 0.2), 0.3, -0.2),  // shifted: complex F(k)
          std::make_shared<Convolution>(std::vector<psf::ProfilePtr>{lens(disk, 0.1, 0.0, 1.0), moffat})};
}

TEST(ProfileHierarchy, LineEvaluationAgreesWithKvalueForPsfsAndGalaxies) {
  const psf::KLine line{0.3, -1.7, 0.41, 0.13, 23};
  for (const psf::ProfilePtr& p : every_profile()) {
    SCOPED_TRACE(p->describe());
    std::vector<std::complex<double>> bulk(line.n);
    p->add_k(line, 2.0, bulk.data());
    for (int i = 0; i < line.n; ++i) {
      const std::complex<double> one = 2.0 * p->kvalue(line.kx0 + i * line.dkx, line.ky0 + i * line.dky);
      EXPECT_NEAR(bulk[i].real(), one.real(), 1e-12 * std::abs(p->flux()));
      EXPECT_NEAR(bulk[i].imag(), one.imag(), 1e-12 * std::abs(p->flux()));
      if (p->real_k()) {
        EXPECT_EQ(one.imag(), 0.0);
      }
    }
    if (!p->real_k()) continue;
    std::vector<double> real(line.n, 0.0);
    p->add_k_real(line, 2.0, real.data());
    for (int i = 0; i < line.n; ++i) EXPECT_NEAR(real[i], bulk[i].real(), 1e-12 * std::abs(p->flux()));
  }
  // The PSFs say themselves that their transforms are real (the renderer's fast path needs it).
  EXPECT_TRUE(psf::Moffat(2.5, 0.5).real_k());
  EXPECT_TRUE(psf::Gaussian(0.5).real_k());
  const psf::ProfilePtr moffat = every_profile()[0];
  EXPECT_EQ(as_kprofile(moffat), moffat);  // no adapter: the PSF itself
  EXPECT_THROW(as_kprofile(nullptr), core::Error);
}

// A profile of the caller's own, with only what the base requires: complex in k, no x form.
class ShiftedGaussian final : public psf::Profile {
 public:
  ShiftedGaussian() : psf::Profile(psf::GSParams{}) {}
  std::complex<double> kvalue(double kx, double ky) const override {
    return std::exp(-0.5 * 0.09 * (kx * kx + ky * ky)) * std::polar(1.0, -0.2 * kx);
  }
  bool real_k() const override { return false; }
  double flux() const override { return 1.0; }
  double maxk() const override { return 12.0; }
  double stepk() const override { return 1.0; }
  std::string describe() const override { return "shifted gaussian"; }
};

TEST(ProfileHierarchy, BaseDefaultsRefuseWhatAProfileCannotDo) {
  const ShiftedGaussian p;
  std::vector<double> real(4, 0.0);
  try {
    p.add_k_real({0.0, 0.0, 0.5, 0.0, 4}, 1.0, real.data());
    ADD_FAILURE() << "add_k_real on a complex profile";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInternal);
    EXPECT_NE(std::string(e.what()).find("shifted gaussian"), std::string::npos) << e.what();
  }
  try {
    (void)p.xvalue(0.0, 0.0);
    ADD_FAILURE() << "xvalue without a real-space form";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kUnimplemented);
  }
  // ... while it draws by FFT like any other profile: 'no_pixel' falls back to FFT.
  psf::DrawOptions o;
  o.nx = o.ny = 32;
  o.method = psf::DrawMethod::kNoPixel;
  const core::ImageD image = psf::draw(p, o);
  double sum = 0;
  for (double v : image.values()) sum += v;
  EXPECT_NEAR(sum, 1.0, 1e-6);
}

// The same galaxy drawn by psf::draw (Convolution(galaxy, PSF), the lone-profile path) and by the
// Renderer: one recipe, so the same grid and folding, and the same pixels to round-off. The second
// case folds (a narrow PSF without the pixel reaches beyond Nyquist).
TEST(ProfileHierarchy, PsfDrawAndRendererShareTheRecipe) {
  GalaxySpec spec;
  spec.x = 20.3;
  spec.y = 17.8;
  spec.flux_disk = 10;
  spec.hlr_disk = 0.05;
  spec.e1_disk = 0.2;
  spec.g1 = 0.03;
  const psf::ProfilePtr gal = make_galaxy(spec);
  struct Case {
    psf::ProfilePtr psf;
    psf::DrawMethod method;
    bool folds;
  };
  const Case cases[] = {
      {std::make_shared<psf::Moffat>(psf::Moffat::from_fwhm(2.5, 0.8)), psf::DrawMethod::kAuto, false},
      {std::make_shared<psf::Gaussian>(psf::Gaussian::from_fwhm(0.05)), psf::DrawMethod::kNoPixel, true},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.psf->describe());
    const Renderer renderer(c.psf, {0.2, c.method});
    const StampLayout l = renderer.full_layout(*gal, spec.x, spec.y, 40, 36);
    const Convolution conv({gal, c.psf});
    psf::DrawOptions o;
    o.nx = 40;
    o.ny = 36;
    o.method = c.method;
    o.offset_x = spec.x - 20;
    o.offset_y = spec.y - 18;
    const psf::FftLayout generic_layout = psf::fft_layout(conv, o);
    EXPECT_EQ(l.fft_size, generic_layout.fft_size);
    EXPECT_EQ(l.k_size, generic_layout.k_size);
    EXPECT_EQ(l.k_size > l.fft_size, c.folds);
    core::ImageD mine(40, 36);
    renderer.draw_full(*gal, spec.x, spec.y, mine);
    EXPECT_LE(max_rel_peak_diff(mine, psf::draw(conv, o)), 1e-12);
  }
}

TEST(DrawRecipe, StepsFollowGalSim) {
  EXPECT_EQ(psf::pixel_sinc(0.0), 1.0);
  EXPECT_NEAR(psf::pixel_sinc(0.5), 2.0 / std::numbers::pi, 1e-16);
  EXPECT_EQ(psf::wrap_index(-1, 8), 7);
  EXPECT_EQ(psf::wrap_index(17, 8), 1);
  const double pi = std::numbers::pi;
  const psf::DrawnScales s = psf::drawn_scales(0.5, 3.0, 0.25, true, psf::GSParams{});
  EXPECT_EQ(s.stepk, psf::convolved_stepk(0.5, pi));
  EXPECT_EQ(s.shifted_stepk, psf::convolved_stepk(pi / (pi / 0.5 + 0.25), pi));
  EXPECT_EQ(s.maxk, 3.0);
  EXPECT_EQ(psf::drawn_scales(0.5, 3e4, 0.0, true, psf::GSParams{}).maxk, 2e3);  // the pixel's maxk
  EXPECT_EQ(psf::recentred_size(41, 40, 20, 20), 41);
  EXPECT_EQ(psf::recentred_size(10, 10, 2, 5), 14);
  const psf::Gaussian g(1.0);
  const psf::FftGrid grid = psf::fft_grid(130, 1.0, true, g.gsparams(), "draw", g, 130, 130);
  EXPECT_EQ(grid.n, 192);
  EXPECT_EQ(grid.nk, 192);
  EXPECT_EQ(psf::fft_grid(100, 2 * pi, true, g.gsparams(), "draw", g, 100, 100).nk, 2 * 128);
  EXPECT_EQ(psf::fft_grid(100, 2 * pi, false, g.gsparams(), "draw", g, 100, 100).nk, 128);
  try {
    (void)psf::fft_grid(9000, 1.0, true, g.gsparams(), "draw", g, 9000, 10, "; hint");
    ADD_FAILURE() << "no error for an FFT beyond the maximum";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kResourceExhausted);
    EXPECT_EQ(std::string(e.what()), "draw: FFT size 9000 exceeds gsparams.maximum_fft_size = 8192 for " + g.describe() +
                                         " on a 9000x10 stamp; hint");
  }
}

}  // namespace
}  // namespace anacal::render
