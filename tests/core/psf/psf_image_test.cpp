#include "anacal/psf/psf_image.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "anacal/core/error.h"
#include "psf_test_util.h"

namespace anacal::psf {
namespace {

std::string error_message(const core::ImageD& raw, int size = 64) {
  try {
    prepare_psf_image(raw, size);
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return {};
}

TEST(PreparePsfImage, Pads49To64AboutTheCentre) {
  core::ImageD raw(49, 49);
  raw(24, 24) = 6.0;  // the centre, pixel 49/2 = 24
  raw(0, 0) = 1.0;    // corners mark the placement
  raw(48, 48) = 1.0;
  raw(0, 48) = 2.0;
  const PreparedPsf p = prepare_psf_image(raw, 64);
  ASSERT_EQ(p.image.nx(), 64);
  ASSERT_EQ(p.image.ny(), 64);
  EXPECT_EQ(p.input_centre_x, 24);
  EXPECT_EQ(p.input_centre_y, 24);
  EXPECT_DOUBLE_EQ(p.input_sum, 10.0);
  EXPECT_EQ(p.cropped_flux_fraction, 0.0);
  EXPECT_DOUBLE_EQ(p.image(32, 32), 0.6);  // 8 pixels of padding before ...
  EXPECT_DOUBLE_EQ(p.image(8, 8), 0.1);
  EXPECT_DOUBLE_EQ(p.image(56, 56), 0.1);  // ... and 7 after
  EXPECT_DOUBLE_EQ(p.image(8, 56), 0.2);
  for (int k = 0; k < 64; ++k) {
    for (int pad : {0, 7, 57, 63}) {
      EXPECT_EQ(p.image(pad, k), 0.0);
      EXPECT_EQ(p.image(k, pad), 0.0);
    }
  }
  EXPECT_NEAR(testing::sum(p.image), 1.0, 1e-15);
  EXPECT_NEAR(p.centroid_x, 0.6 * 32 + 0.1 * 8 + 0.1 * 56 + 0.2 * 56, 1e-12);
  EXPECT_NEAR(p.centroid_y, 0.6 * 32 + 0.1 * 8 + 0.1 * 56 + 0.2 * 8, 1e-12);
}

TEST(PreparePsfImage, Crops80To64AndReportsTheLostFlux) {
  core::ImageD raw(80, 80);
  raw(40, 40) = 8.0;  // centre 80/2 = 40 -> 32; output i takes input i + 8
  raw(40, 71) = 1.0;  // kept: output x = 63
  raw(40, 72) = 1.0;  // cropped
  raw(5, 40) = -1.0;  // cropped (negative pixels count by |flux|)
  const PreparedPsf p = prepare_psf_image(raw, 64);
  EXPECT_DOUBLE_EQ(p.input_sum, 9.0);
  EXPECT_NEAR(p.cropped_flux_fraction, 2.0 / 11.0, 1e-15);
  EXPECT_DOUBLE_EQ(p.image(32, 32), 8.0 / 9.0);  // normalised by the kept sum
  EXPECT_DOUBLE_EQ(p.image(32, 63), 1.0 / 9.0);
  EXPECT_NEAR(testing::sum(p.image), 1.0, 1e-15);
}

TEST(PreparePsfImage, SameSizeIsOnlyNormalised) {
  core::ImageD raw(64, 64);
  for (int j = 0; j < 64; ++j)
    for (int i = 0; i < 64; ++i) raw(j, i) = std::exp(-0.1 * ((i - 32) * (i - 32) + (j - 32) * (j - 32)));
  const double s = testing::sum(raw);
  const PreparedPsf p = prepare_psf_image(raw, 64);
  for (std::size_t k = 0; k < raw.size(); ++k) EXPECT_DOUBLE_EQ(p.image.values()[k], raw.values()[k] / s);
  EXPECT_NEAR(p.centroid_x, 32.0, 1e-9);
  // Odd output sizes centre on N/2 too.
  const PreparedPsf odd = prepare_psf_image(raw, 33);
  EXPECT_DOUBLE_EQ(odd.image(16, 16) / odd.image(16, 15), raw(32, 32) / raw(32, 31));
}

TEST(PreparePsfImage, RejectsBadInputsClearly) {
  EXPECT_NE(error_message(core::ImageD()).find("empty"), std::string::npos);
  EXPECT_NE(error_message(core::ImageD(7, 20, 1.0)).find("7x20"), std::string::npos);
  core::ImageD nan(16, 16, 1.0);
  nan(3, 4) = NAN;
  nan(5, 5) = INFINITY;
  EXPECT_NE(error_message(nan).find("2 non-finite"), std::string::npos);
  EXPECT_NE(error_message(core::ImageD(16, 16, 0.0)).find("sum must be > 0"), std::string::npos);
  EXPECT_NE(error_message(core::ImageD(16, 16, -1.0)).find("sum must be > 0"), std::string::npos);
  core::ImageD outside(100, 100);
  outside(0, 0) = 1.0;  // all flux cropped by the 64 window
  EXPECT_NE(error_message(outside).find("window"), std::string::npos);
  EXPECT_NE(error_message(core::ImageD(16, 16, 1.0), 4).find("output size"), std::string::npos);
}

}  // namespace
}  // namespace anacal::psf
