// A PSF given as an image (the documented approximation of Renderer::with_psf_image): the
// galaxy's k values times the DFT of the pixelised PSF image, instead of GalSim's interpolated
// image. Measured here against the analytic rendering with the same Moffat.
#include <gtest/gtest.h>

#include <cstdio>

#include "anacal/core/error.h"
#include "anacal/psf/draw.h"
#include "anacal/render/galaxy.h"
#include "anacal/render/renderer.h"
#include "render_test_util.h"

namespace anacal::render {
namespace {

core::ImageD moffat_image(int size) {
  psf::DrawOptions o;
  o.nx = o.ny = size;
  o.method = psf::DrawMethod::kAuto;
  o.centre = psf::StampCentre::kIndex;
  return psf::draw(*testing::reference_psf(), o);
}

TEST(ImagePsf, CloseToTheAnalyticPsfRendering) {
  const Renderer analytic(testing::reference_psf());
  double worst = 0;
  for (int size : {64, 128}) {
    const Renderer from_image = Renderer::with_psf_image(moffat_image(size));
    for (double hlr : {0.2, 0.5, 1.0}) {
      GalaxySpec g;
      g.x = 31.6;
      g.y = 32.3;
      g.flux_disk = 1000;
      g.hlr_disk = hlr;
      g.e1_disk = 0.2;
      g.g2 = 0.05;
      g.mu = 1.1;
      const KProfilePtr gal = make_galaxy(g);
      core::ImageD a(64, 64), b(64, 64);
      analytic.draw_full(*gal, g.x, g.y, a);
      from_image.draw_full(*gal, g.x, g.y, b);
      const double diff = testing::max_rel_peak_diff(b, a);
      std::printf("image PSF %dx%d, exponential hlr %.1f\": max |image - analytic| / peak = %.2e\n", size, size, hlr, diff);
      worst = std::max(worst, diff);
      EXPECT_NEAR(testing::moments(b).sum, testing::moments(a).sum, 2e-3 * testing::moments(a).sum);
    }
  }
  EXPECT_LE(worst, 2e-3);
}

TEST(ImagePsf, NeedsMethodAutoAndAValidImage) {
  EXPECT_THROW(Renderer::with_psf_image(moffat_image(64), {0.2, psf::DrawMethod::kNoPixel}), core::Error);
  EXPECT_THROW(Renderer::with_psf_image(core::ImageD(4, 4, 1.0)), core::Error);
  EXPECT_THROW(Renderer::with_psf_image(core::ImageD(16, 16, 0.0)), core::Error);
}

}  // namespace
}  // namespace anacal::render
