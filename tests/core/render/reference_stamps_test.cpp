// The 30 GalSim 2.8.4 exponential stamps of reference/galsim (exponential (x) Moffat (x) pixel,
// intrinsic shapes, lensing, sub-pixel offsets), drawn as GalSim's drawImage(image=64x64,
// center=(x0, y0)) does: every pixel to <= 1e-5 of the peak, the manifest's moments, maxk/stepk
// and automatic stamp sizes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <string>

#include "anacal/psf/draw.h"
#include "anacal/render/galaxy.h"
#include "anacal/render/renderer.h"
#include "render_test_util.h"

namespace anacal::render {
namespace {

using testing::galsim_manifest;
using testing::max_rel_peak_diff;
using testing::read_reference;

constexpr double kPixelTolerance = 1e-5;  // of the peak (docs/design/simulation.md §4.3)

GalaxySpec spec_of(const nlohmann::json& s) {
  GalaxySpec g;
  g.x = s["x0"].get<double>();
  g.y = s["y0"].get<double>();
  g.flux_disk = s["flux_intrinsic"].get<double>();
  g.hlr_disk = s["hlr"].get<double>();
  g.e1_disk = s["e1"].get<double>();
  g.e2_disk = s["e2"].get<double>();
  g.g1 = s["g1"].get<double>();
  g.g2 = s["g2"].get<double>();
  g.mu = s["mu"].get<double>();
  return g;
}

TEST(ReferenceStamps, AllExponentialsMatchGalSimPixelsAndMoments) {
  const nlohmann::json manifest = galsim_manifest();
  const Renderer renderer(testing::reference_psf(), {0.2, psf::DrawMethod::kAuto});
  std::map<double, double> worst;  // per hlr
  int count = 0;
  for (const auto& s : manifest["stamps"]) {
    if (s.value("profile", "") != "exp") continue;
    ++count;
    const std::string file = s["file"].get<std::string>();
    SCOPED_TRACE(file);
    const GalaxySpec spec = spec_of(s);
    const KProfilePtr gal = make_galaxy(spec);
    ASSERT_NE(gal, nullptr);
    core::ImageD mine(s["nx"].get<int>(), s["ny"].get<int>());
    renderer.draw_full(*gal, spec.x, spec.y, mine);
    const core::ImageD ref = read_reference("galsim/" + file);
    const double diff = max_rel_peak_diff(mine, ref);
    EXPECT_LE(diff, kPixelTolerance);
    double& w = worst[spec.hlr_disk];
    w = std::max(w, diff);

    const auto& m = s["moments"];
    const testing::Moments got = testing::moments(mine);
    EXPECT_NEAR(got.sum, m["sum"].get<double>(), 1e-5 * m["sum"].get<double>());
    EXPECT_NEAR(got.cx, m["cx"].get<double>(), 1e-4);
    EXPECT_NEAR(got.cy, m["cy"].get<double>(), 1e-4);
    const double qxx = m["qxx"].get<double>();
    EXPECT_NEAR(got.qxx, qxx, 1e-4 * qxx);
    EXPECT_NEAR(got.qyy, m["qyy"].get<double>(), 1e-4 * m["qyy"].get<double>());
    EXPECT_NEAR(got.qxy, m["qxy"].get<double>(), 1e-4 * qxx);

    // maxk/stepk of the galaxy and of galaxy (x) PSF as GalSim reports them.
    const Convolution conv({gal, as_kprofile(testing::reference_psf())});
    EXPECT_NEAR(gal->maxk(), s["maxk_gal"].get<double>(), 1e-12 * gal->maxk());
    EXPECT_NEAR(gal->stepk(), s["stepk_gal"].get<double>(), 1e-12 * gal->stepk());
    // PSF-limited; psf::Moffat's maxk root agrees with GalSim's to ~1e-11 relative.
    EXPECT_NEAR(conv.maxk(), s["maxk_conv"].get<double>(), 1e-9 * conv.maxk());
    EXPECT_NEAR(conv.stepk(), s["stepk_conv"].get<double>(), 1e-12 * conv.stepk());
    // The manifest's size is getGoodImageSize(0.2) of galaxy (x) PSF ...
    EXPECT_EQ(psf::good_image_size(conv.stepk(), 0.2), s["galsim_good_stamp_size"].get<int>());
    // ... while drawImage(center=) sizes the shifted, pixel-convolved profile (GalSim's
    // _setup_image after profileToImage(offset) and Convolve(Pixel)), never smaller.
    const StampLayout auto_stamp = renderer.auto_layout(*gal, spec.x, spec.y);
    const double pi = std::numbers::pi;
    double stepk = conv.stepk() * 0.2;
    const double shift = std::hypot(spec.x - std::ceil(spec.x), spec.y - std::ceil(spec.y));
    if (shift > 0) stepk = pi / (pi / stepk + shift);
    stepk = 1.0 / std::sqrt(1.0 / (stepk * stepk) + 1.0 / (pi * pi));
    EXPECT_EQ(auto_stamp.good_size, psf::good_image_size(stepk, 1.0));
    EXPECT_EQ(auto_stamp.nx, auto_stamp.good_size);
    EXPECT_GE(auto_stamp.nx, s["galsim_good_stamp_size"].get<int>());
    EXPECT_EQ(auto_stamp.x0, static_cast<long>(std::ceil(spec.x)) - auto_stamp.nx / 2);
    EXPECT_EQ(auto_stamp.fft_size, 128);
  }
  EXPECT_EQ(count, 30);
  for (const auto& [hlr, w] : worst) std::printf("exponential hlr %.1f\": worst max |mine - GalSim| / peak = %.3e\n", hlr, w);
}

// The fast renderer and the generic psf::draw of Convolution(galaxy, PSF) are two codings of the
// same GalSim recipe; they agree to round-off.
TEST(ReferenceStamps, RendererAgreesWithGenericDrawOfTheConvolution) {
  const Renderer renderer(testing::reference_psf(), {0.2, psf::DrawMethod::kAuto});
  GalaxySpec spec;
  spec.x = 30.37;
  spec.y = 33.81;
  spec.flux_disk = 700;
  spec.hlr_disk = 0.45;
  spec.e1_disk = 0.2;
  spec.e2_disk = -0.3;
  spec.flux_bulge = 300;
  spec.hlr_bulge = 0.2;
  spec.e1_bulge = -0.1;
  spec.flux_point = 50;
  spec.g1 = 0.07;
  spec.g2 = 0.04;
  spec.mu = 1.2;
  const KProfilePtr gal = make_galaxy(spec);
  for (const auto method : {psf::DrawMethod::kAuto, psf::DrawMethod::kNoPixel}) {
    const Renderer r(testing::reference_psf(), {0.2, method});
    core::ImageD mine(64, 64);
    r.draw_full(*gal, spec.x, spec.y, mine);
    const Convolution conv({gal, as_kprofile(testing::reference_psf())});
    psf::DrawOptions o;
    o.nx = o.ny = 64;
    o.method = method;
    o.centre = psf::StampCentre::kIndex;
    o.offset_x = spec.x - 32;
    o.offset_y = spec.y - 32;
    const core::ImageD generic = psf::draw(conv, o);
    EXPECT_LE(max_rel_peak_diff(mine, generic), 1e-13);
  }
}

}  // namespace
}  // namespace anacal::render
