// The rendered Moffat(beta 2.5, FWHM 0.8") against GalSim 2.8.4's stamps (reference/galsim) and
// against the FPFS reference psf.fits: every pixel to <= 1e-6 of the peak.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "anacal/psf/draw.h"
#include "anacal/psf/moffat.h"
#include "anacal/psf/psf_image.h"
#include "psf_test_util.h"

namespace anacal::psf {
namespace {

using testing::galsim_manifest;
using testing::max_rel_peak_diff;
using testing::read_reference;

constexpr double kPixelTolerance = 1e-6;  // of the peak

struct StampCase {
  std::string file;
  DrawMethod method;
  double offset_x, offset_y;
};

class ReferenceStamp : public ::testing::TestWithParam<StampCase> {};

TEST_P(ReferenceStamp, MatchesGalSimPixelsAndMoments) {
  const StampCase& c = GetParam();
  const core::ImageD ref = read_reference("galsim/" + c.file);
  ASSERT_EQ(ref.nx(), 64);
  ASSERT_EQ(ref.ny(), 64);

  const Moffat psf = Moffat::from_fwhm(2.5, 0.8);
  const core::ImageD mine = draw(psf, {64, 64, 0.2, c.method, StampCentre::kGeometric, c.offset_x, c.offset_y});
  const double diff = max_rel_peak_diff(mine, ref);
  std::printf("%s: max |mine - GalSim| / peak = %.3e\n", c.file.c_str(), diff);
  EXPECT_LE(diff, kPixelTolerance);

  // The manifest's moments of the stamp.
  const nlohmann::json manifest = galsim_manifest();
  const nlohmann::json* entry = nullptr;
  for (const auto& e : manifest["psf"])
    if (e["file"] == c.file) entry = &e;
  ASSERT_NE(entry, nullptr) << c.file << " not in manifest.json";
  EXPECT_DOUBLE_EQ((*entry)["x0"].get<double>(), 31.5 + c.offset_x);
  EXPECT_DOUBLE_EQ((*entry)["y0"].get<double>(), 31.5 + c.offset_y);
  const auto& m = (*entry)["moments"];
  const testing::Moments got = testing::moments(mine);
  std::printf("  sum rel %.2e, centroid %.2e %.2e px, qxx rel %.2e\n", got.sum / m["sum"].get<double>() - 1,
              got.cx - m["cx"].get<double>(), got.cy - m["cy"].get<double>(), got.qxx / m["qxx"].get<double>() - 1);
  EXPECT_NEAR(got.sum, m["sum"].get<double>(), 1e-5 * m["sum"].get<double>());
  EXPECT_NEAR(got.sum, m["sum"].get<double>(), 1e-10);  // better than the spec's 1e-5 is expected
  EXPECT_NEAR(got.cx, m["cx"].get<double>(), 1e-4);
  EXPECT_NEAR(got.cy, m["cy"].get<double>(), 1e-4);
  const double qxx = m["qxx"].get<double>();
  EXPECT_NEAR(got.qxx, qxx, 1e-4 * qxx);
  EXPECT_NEAR(got.qyy, m["qyy"].get<double>(), 1e-4 * m["qyy"].get<double>());
  EXPECT_NEAR(got.qxy, m["qxy"].get<double>(), 1e-4 * qxx);  // qxy ~ 0: relative to qxx

  // The profile's maxk/stepk as GalSim reports them.
  EXPECT_NEAR(psf.maxk(), (*entry)["maxk"].get<double>(), 1e-9 * psf.maxk());
  EXPECT_NEAR(psf.stepk(), (*entry)["stepk"].get<double>(), 1e-12 * psf.stepk());
  EXPECT_NEAR(psf.scale_radius(), (*entry)["scale_radius"].get<double>(), 1e-14);
  EXPECT_NEAR(psf.half_light_radius(), (*entry)["hlr"].get<double>(), 1e-14);
}

INSTANTIATE_TEST_SUITE_P(GalSim, ReferenceStamp,
                         ::testing::Values(StampCase{"stamps/psf_auto_centered.fits", DrawMethod::kAuto, 0.0, 0.0},
                                           StampCase{"stamps/psf_auto_offset.fits", DrawMethod::kAuto, 0.3, -0.2},
                                           StampCase{"stamps/psf_no_pixel_centered.fits", DrawMethod::kNoPixel, 0.0, 0.0},
                                           StampCase{"stamps/psf_no_pixel_offset.fits", DrawMethod::kNoPixel, 0.3, -0.2}),
                         [](const auto& info) {
                           std::string name = info.param.file.substr(11);  // after "stamps/psf_"
                           return name.substr(0, name.size() - 5);         // drop ".fits"
                         });

// The FPFS reference psf.fits is GalSim's 'auto' Moffat centred on pixel (32, 32), divided by its sum.
TEST(FpfsReferencePsf, EqualsIndexCentredAutoDrawNormalised) {
  const core::ImageD ref = read_reference("fpfs/isolated_exp/psf.fits");
  ASSERT_EQ(ref.nx(), 64);
  ASSERT_EQ(ref.ny(), 64);
  core::ImageD mine = draw(Moffat::from_fwhm(2.5, 0.8), {64, 64, 0.2, DrawMethod::kAuto, StampCentre::kIndex});
  const double s = testing::sum(mine);
  EXPECT_NEAR(s, 0.99902, 1e-5);
  for (double& v : mine.values()) v /= s;
  const double diff = max_rel_peak_diff(mine, ref);
  std::printf("fpfs psf.fits: max |mine - ref| / peak = %.3e\n", diff);
  EXPECT_LE(diff, kPixelTolerance);

  const PreparedPsf prepared = prepare_psf_image(ref, 64);
  EXPECT_LE(max_rel_peak_diff(prepared.image, ref), 1e-14);  // divided by a sum of 1 - 1 ulp
  EXPECT_EQ(prepared.input_centre_x, 32);
  EXPECT_EQ(prepared.input_centre_y, 32);
  EXPECT_NEAR(prepared.input_sum, 1.0, 1e-12);
  EXPECT_EQ(prepared.cropped_flux_fraction, 0.0);
  // The 64-pixel window has 32 pixels left of the centre and 31 right: the centroid sits just below 32.
  const testing::Moments m = testing::moments(ref);
  EXPECT_NEAR(prepared.centroid_x, m.cx, 1e-12);
  EXPECT_NEAR(prepared.centroid_y, m.cy, 1e-12);
  EXPECT_NEAR(prepared.centroid_x, 32.0, 1e-3);
}

}  // namespace
}  // namespace anacal::psf
