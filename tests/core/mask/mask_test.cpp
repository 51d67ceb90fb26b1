// core/mask: AnaCal's star-disc rule (tests/data/reference/fpfs/MASKS_AND_PSF.md §2, checked pixel
// for pixel against the reference set's mask_effective.fits), mask bits, the pixel-mask plane, the
// masked-fraction aperture and the star catalogue reader.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "anacal/core/error.h"
#include "anacal/io/fits_image.h"
#include "anacal/io/table.h"
#include "anacal/mask/mask.h"
#include "error_code.h"
#include "reference_images.h"
#include "temp_dir.h"

namespace anacal::mask {
namespace {

using anacal::testing::code_of;
using anacal::testing::TempDir;

std::int64_t masked_pixels(const MaskImage& m) { return count(m).masked; }

TEST(StarDiscs, CoverTheReferenceSetsEffectiveMaskPixelForPixel) {
  const auto stars = read_star_catalog(anacal::testing::reference_path("fpfs/stars/stars.fits"));
  ASSERT_EQ(stars.size(), 15u);
  const core::ImageD expected = anacal::testing::read_reference("fpfs/stars/mask_effective.fits");
  MaskImage m(expected.nx(), expected.ny(), 0);
  const auto discs = add_star_discs(m, stars);
  EXPECT_EQ(discs.size(), 15u);
  std::int64_t differ = 0, masked = 0;
  for (std::int64_t y = 0; y < m.ny(); ++y)
    for (std::int64_t x = 0; x < m.nx(); ++x) {
      differ += (m(y, x) != 0) != (expected(y, x) != 0);
      masked += m(y, x) != 0;
    }
  EXPECT_EQ(differ, 0);
  EXPECT_EQ(masked, 15436);  // meta.json: n_star_disc_pixels
}

TEST(StarDiscs, FollowAnacalsRoundingAndStrictInequality) {
  // R = 1, 2, 3, 4, 7 cover 1, 9, 25, 45, 145 pixels (MASKS_AND_PSF.md §2).
  const std::pair<double, std::int64_t> cases[] = {{1, 1}, {2, 9}, {3, 25}, {4, 45}, {7, 145}, {0.3, 1}, {6.5, 145}, {0, 1}};
  for (const auto& [r, pixels] : cases) {
    MaskImage m(64, 64, 0);
    add_star_discs(m, {{32, 32, r}});
    EXPECT_EQ(masked_pixels(m), pixels) << "r = " << r;
  }
  // Centres: int(v + 0.5), truncating toward zero; half-integers round up.
  MaskImage m(16, 16, 0);
  auto discs = add_star_discs(m, {{-6.3, 3, 1}, {-0.7, 3, 1}, {4.5, 7.5, 1}, {2.49, 2.5, 1}});
  ASSERT_EQ(discs.size(), 4u);
  EXPECT_EQ(discs[0].xc, -5);
  EXPECT_EQ(discs[1].xc, 0);
  EXPECT_EQ(discs[2].xc, 5);
  EXPECT_EQ(discs[2].yc, 8);
  EXPECT_EQ(discs[3].xc, 2);
  EXPECT_EQ(discs[3].yc, 3);
  EXPECT_EQ(m(3, 0), kStarDisc);  // x = -0.7 -> column 0
  // Skipped: negative or non-finite r, non-finite centre. Off-image discs are clipped.
  MaskImage s(16, 16, 0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(add_star_discs(s, {{8, 8, -1}, {8, 8, nan}, {nan, 8, 3}}).empty());
  EXPECT_EQ(masked_pixels(s), 0);
  add_star_discs(s, {{-3, 8, 5}});  // xc = -2 (int(-2.5)), R = 5: columns 0..2 partly covered
  EXPECT_GT(masked_pixels(s), 0);
  EXPECT_EQ(s(8, 3), 0);
  EXPECT_EQ(s(8, 2), kStarDisc);
}

TEST(MaskBits, NumbersHexAndPlaneNames) {
  io::Header h;
  h.set("MP_BAD", 0, "");
  h.set("MP_SAT", 1, "");
  h.set("MP_CR", 3, "");
  h.set("MP_DETECTED", 5, "");
  EXPECT_FALSE(parse_mask_bits("", h).has_value());
  EXPECT_EQ(*parse_mask_bits("12", h), 12u);
  EXPECT_EQ(*parse_mask_bits("0x1F", h), 31u);
  EXPECT_EQ(*parse_mask_bits("bad, CR", h), 9u);
  EXPECT_EQ(code_of([&] { parse_mask_bits("0", h); }), core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(code_of([&] { parse_mask_bits("12abc", h); }), core::ErrorCode::kInvalidArgument);
  try {
    parse_mask_bits("BAD,STREAK", h);
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("STREAK"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("SAT=1"), std::string::npos) << e.what();
  }
  // The LSST preset: bad-pixel planes only, never DETECTED.
  EXPECT_EQ(*lsst_mask_bits(h), 0b1011u);
  EXPECT_EQ(*lsst_mask_bits(io::Header()), 0x19Fu);
  EXPECT_EQ(describe(lsst_mask_bits(io::Header())), "0x19f");
  EXPECT_EQ(describe(std::nullopt), "nonzero");
}

TEST(PixelMask, BitsSelectValuesAndOtherShapesAreRefused) {
  core::ImageD plane(4, 2, 0);
  plane(0, 0) = 1;
  plane(0, 1) = 2;
  plane(1, 3) = 32;  // DETECTED-like bit
  plane(1, 2) = -1;  // int16 bit patterns with the top bit set are nonzero
  MaskImage any(4, 2, 0), some(4, 2, 0);
  EXPECT_EQ(add_pixel_mask(any, plane, std::nullopt, "m"), 4);
  EXPECT_EQ(add_pixel_mask(some, plane, 3, "m"), 3);  // 1, 2 and -1 (all bits) but not 32
  EXPECT_EQ(some(1, 3), 0);
  MaskImage other(5, 2, 0);
  try {
    add_pixel_mask(other, plane, std::nullopt, "mask.fits");
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("4x2 but the image is 5x2"), std::string::npos) << e.what();
  }
  plane(0, 2) = 0.5;
  EXPECT_EQ(code_of([&] { add_pixel_mask(some, plane, 3, "m"); }), core::ErrorCode::kInvalidArgument);
  plane(0, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(code_of([&] { add_pixel_mask(any, plane, std::nullopt, "m"); }), core::ErrorCode::kInvalidArgument);
}

TEST(PixelMask, NonFinitePixelsAreMaskedAndZeroed) {
  core::ImageD image(3, 3, 1.0);
  image(1, 1) = std::numeric_limits<double>::quiet_NaN();
  image(2, 0) = -std::numeric_limits<double>::infinity();
  MaskImage m(3, 3, 0);
  EXPECT_EQ(mask_nonfinite(m, image), 2);
  EXPECT_EQ(image(1, 1), 0.0);
  EXPECT_EQ(m(2, 0), kNonFinite);
  m(0, 0) = kPixelMask;
  zero_masked(image, m);
  EXPECT_EQ(image(0, 0), 0.0);
  EXPECT_EQ(image(0, 1), 1.0);
  const MaskCounts c = count(m);
  EXPECT_EQ(c.masked, 3);
  EXPECT_EQ(c.non_finite, 2);
  EXPECT_EQ(c.pixel_mask, 1);
}

TEST(GaussianAperture, FractionIsZeroOneAndHalfWhereExpected) {
  const GaussianAperture a(2.6);  // sigma_h = 0.52", 0.2"/pixel
  EXPECT_EQ(a.half_width(), 8);
  MaskImage m(64, 64, 0);
  EXPECT_EQ(a.masked_fraction(m, 32, 32), 0.0);
  // Columns x > 32 masked: by symmetry half of what the centre column leaves.
  for (std::int64_t y = 0; y < 64; ++y)
    for (std::int64_t x = 33; x < 64; ++x) m(y, x) = kPixelMask;
  double centre_column = 0, total = 0;
  for (int dy = -8; dy <= 8; ++dy)
    for (int dx = -8; dx <= 8; ++dx) {
      const double w = std::exp(-(dx * dx + dy * dy) / (2 * 2.6 * 2.6));
      total += w;
      if (dx == 0) centre_column += w;
    }
  EXPECT_NEAR(a.masked_fraction(m, 32, 32), 0.5 * (1 - centre_column / total), 1e-14);
  EXPECT_EQ(a.masked_fraction(m, 50.2, 30), 1.0);  // nearest pixel (50, 30): all masked
  // Outside the image counts as masked; the fraction stays in [0, 1].
  MaskImage clear(64, 64, 0);
  const double edge = a.masked_fraction(clear, 0, 32);
  EXPECT_GT(edge, 0.4);
  EXPECT_LT(edge, 0.5);
  EXPECT_EQ(code_of([] { GaussianAperture(0); }), core::ErrorCode::kInvalidArgument);
}

TEST(StarCatalog, NeedsColumnsXYRAndReadsCsvToo) {
  TempDir dir;
  io::Table t;
  t.add("X", std::vector<double>{1, 2});
  t.add("y", std::vector<float>{3, 4});
  t.add("radius", std::vector<double>{5, 6});
  io::write_fits_table(dir.file("bad.fits"), t);
  try {
    read_star_catalog(dir.file("bad.fits"));
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("x, y, r"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("radius"), std::string::npos) << e.what();
  }
  io::Table good;
  good.add("X", std::vector<double>{1, 2});
  good.add("y", std::vector<float>{3, 4});
  good.add("R", std::vector<double>{5, 6});
  io::write_fits_table(dir.file("good.fits"), good);
  const auto stars = read_star_catalog(dir.file("good.fits"));
  ASSERT_EQ(stars.size(), 2u);
  EXPECT_EQ(stars[1].y, 4);
  EXPECT_EQ(stars[1].r, 6);
  std::ofstream(dir.file("stars.csv")) << "# bright stars\nmag,x,y,r\n12,10.5,20,3\n13,-4,5.5,0.3\n";
  const auto csv = read_star_catalog(dir.file("stars.csv"));
  ASSERT_EQ(csv.size(), 2u);
  EXPECT_EQ(csv[0].x, 10.5);
  EXPECT_EQ(csv[1].r, 0.3);
  std::ofstream(dir.file("stars.ecsv")) << "# %ECSV 1.0\n# ---\n# datatype:\n# - {name: x, datatype: float64}\n"
                                           "x y r mag\n1.5 2 3 12\n-4 5.5 0.3 13\n";
  const auto ecsv = read_star_catalog(dir.file("stars.ecsv"));
  ASSERT_EQ(ecsv.size(), 2u);
  EXPECT_EQ(ecsv[0].x, 1.5);
  EXPECT_EQ(ecsv[1].y, 5.5);
  EXPECT_EQ(ecsv[1].r, 0.3);
  std::ofstream(dir.file("nocols.csv")) << "a,b\n1,2\n";
  EXPECT_EQ(code_of([&] { read_star_catalog(dir.file("nocols.csv")); }), core::ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace anacal::mask
