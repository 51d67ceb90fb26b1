// core/wcs: headers in every standard form give the sky positions astropy gives (1e-9 deg), the
// local frame (scale, position angle, parity) is what the CD matrix says, the shear rotation follows
// the documented sky frame, bad WCS are refused with kInvalidArgument, and one Wcs is safe to share
// between threads.
#include "anacal/wcs/wcs.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <thread>

#include <nlohmann/json.hpp>

#include "anacal/io/fits_image.h"
#include "error_code.h"
#include "temp_dir.h"

namespace anacal::wcs {
namespace {

using core::ErrorCode;
using testing::code_of;

constexpr double kDeg = std::numbers::pi / 180.0;

// A north-up, east-left TAN header (CD1_1 < 0) at 0.2 arcsec, optionally rotated by `rot` degrees.
io::Header tan_cd(double rot_deg = 0, double scale = 0.2, bool mirrored = false) {
  io::Header h;
  h.set("CTYPE1", "RA---TAN");
  h.set("CTYPE2", "DEC--TAN");
  h.set("CRVAL1", 150.0);
  h.set("CRVAL2", 2.0);
  h.set("CRPIX1", 101.0);
  h.set("CRPIX2", 51.0);
  const double s = scale / 3600.0, t = rot_deg * kDeg;
  const double sx = mirrored ? s : -s;
  h.set("CD1_1", sx * std::cos(t));
  h.set("CD1_2", -s * std::sin(t));
  h.set("CD2_1", sx * std::sin(t));
  h.set("CD2_2", s * std::cos(t));
  return h;
}

Wcs parse(const io::Header& h) {
  auto w = Wcs::from_header(h, "test.fits");
  if (!w) throw std::runtime_error("no celestial WCS");
  return std::move(*w);
}

TEST(Wcs, ReferencePixelIsCrvalAndFitsOriginIsConvertedOnce) {
  const Wcs w = parse(tan_cd());
  // CRPIX (101, 51) is 1-based: the 0-based pixel (100, 50).
  const SkyPosition s = w.pixel_to_sky({100.0, 50.0});
  EXPECT_NEAR(s.ra, 150.0, 1e-12);
  EXPECT_NEAR(s.dec, 2.0, 1e-12);
  const PixelPosition p = w.sky_to_pixel({150.0, 2.0});
  EXPECT_NEAR(p.x, 100.0, 1e-9);
  EXPECT_NEAR(p.y, 50.0, 1e-9);
  // East left: one pixel towards +x decreases RA.
  EXPECT_LT(w.pixel_to_sky({101.0, 50.0}).ra, 150.0);
  EXPECT_GT(w.pixel_to_sky({100.0, 51.0}).dec, 2.0);
}

TEST(Wcs, LocalFrameOfNorthUpEastLeft) {
  const LocalFrame f = parse(tan_cd()).local_frame({100.0, 50.0});
  EXPECT_NEAR(f.pixel_scale, 0.2, 1e-9);
  EXPECT_NEAR(f.position_angle, 0.0, 1e-7);
  EXPECT_EQ(f.parity, +1);
  EXPECT_LT(f.anisotropy, 1e-9);
  EXPECT_NEAR(f.jacobian[0], -0.2, 1e-9);  // dxi/dx: east is -x
  EXPECT_NEAR(f.jacobian[3], 0.2, 1e-9);   // deta/dy: north is +y
}

TEST(Wcs, PositionAngleAndParityOfRotatedAndMirroredFrames) {
  // CD = s R(t) diag(-1, 1): the +y axis points to (xi, eta) = (-sin t, cos t), east of north = -t.
  const LocalFrame f = parse(tan_cd(30.0)).local_frame({100.0, 50.0});
  EXPECT_NEAR(f.position_angle, -30.0, 1e-6);
  EXPECT_EQ(f.parity, +1);
  const LocalFrame m = parse(tan_cd(30.0, 0.2, true)).local_frame({100.0, 50.0});
  EXPECT_NEAR(m.position_angle, -30.0, 1e-6);
  EXPECT_EQ(m.parity, -1);
  EXPECT_NEAR(m.pixel_scale, 0.2, 1e-9);
}

TEST(Wcs, NoCelestialAxesIsNotAWcs) {
  io::Header only_scale;
  only_scale.set("PIXSCALE", 0.2);
  EXPECT_FALSE(Wcs::from_header(only_scale, "x").has_value());
  EXPECT_FALSE(Wcs::has_wcs_cards(only_scale));
  io::Header linear;  // CDELT without CTYPE: linear axes, units unknown
  linear.set("CDELT1", 1.0);
  linear.set("CDELT2", 1.0);
  EXPECT_FALSE(Wcs::from_header(linear, "x").has_value());
  EXPECT_TRUE(Wcs::has_wcs_cards(linear));
}

TEST(Wcs, RejectedHeadersAreInvalidArgument) {
  io::Header unknown = tan_cd();
  unknown.set("CTYPE1", "RA---XYZ");
  unknown.set("CTYPE2", "DEC--XYZ");
  EXPECT_EQ(code_of([&] { Wcs::from_header(unknown, "bad.fits"); }), ErrorCode::kInvalidArgument);
  io::Header singular = tan_cd();
  singular.set("CD1_1", 0.0);
  singular.set("CD1_2", 0.0);
  try {
    Wcs::from_header(singular, "singular.fits");
    FAIL() << "a singular CD matrix was accepted";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("singular.fits"), std::string::npos) << e.what();
  }
  io::Header paper4 = tan_cd();
  paper4.set("CPDIS1", "TPD");
  EXPECT_EQ(code_of([&] { Wcs::from_header(paper4, "x"); }), ErrorCode::kInvalidArgument);
}

TEST(Wcs, PositionOutsideTheProjectionIsAnError) {
  io::Header sin = tan_cd(0.0, 3600.0);  // SIN at 1 deg / pixel: pixel 200 away is beyond 90 deg
  sin.set("CTYPE1", "RA---SIN");
  sin.set("CTYPE2", "DEC--SIN");
  const Wcs w = parse(sin);
  EXPECT_EQ(code_of([&] { w.pixel_to_sky({300.0, 50.0}); }), ErrorCode::kInvalidArgument);
  const PixelPosition far[1] = {{300.0, 50.0}};
  EXPECT_TRUE(std::isnan(w.pixel_to_sky_or_nan(far)[0].ra));
}

TEST(Wcs, ShearRotationOfTheStandardFrameFlipsE2Only) {
  const ShearRotation r = shear_rotation(parse(tan_cd()).local_frame({100.0, 50.0}));
  double e1 = 0.1, e2 = 0.05;
  r.apply(e1, e2);
  // x = west: elongation along x is east-west (e1 > 0 stays); along x = y (north-west) is e2 < 0.
  EXPECT_NEAR(e1, 0.1, 1e-9);
  EXPECT_NEAR(e2, -0.05, 1e-9);
}

// The sky-frame ellipticity of a shape elongated along pixel direction beta: map the direction with
// the Jacobian and take its angle in (east, north).
void expect_rotation_matches_geometry(const Wcs& w) {
  const LocalFrame f = w.local_frame({100.0, 50.0});
  const ShearRotation r = shear_rotation(f);
  for (double beta : {0.0, 0.3, 1.1, 2.0}) {
    const double ux = std::cos(beta), uy = std::sin(beta);
    const double xi = f.jacobian[0] * ux + f.jacobian[1] * uy, eta = f.jacobian[2] * ux + f.jacobian[3] * uy;
    const double sky_angle = std::atan2(eta, xi);
    double e1 = 0.2 * std::cos(2 * beta), e2 = 0.2 * std::sin(2 * beta);
    r.apply(e1, e2);
    EXPECT_NEAR(e1, 0.2 * std::cos(2 * sky_angle), 1e-7) << beta;
    EXPECT_NEAR(e2, 0.2 * std::sin(2 * sky_angle), 1e-7) << beta;
  }
}

TEST(Wcs, ShearRotationFollowsTheGeometryOfRotatedAndMirroredImages) {
  expect_rotation_matches_geometry(parse(tan_cd(0.0)));
  expect_rotation_matches_geometry(parse(tan_cd(37.0)));
  expect_rotation_matches_geometry(parse(tan_cd(-120.0, 0.3, true)));
}

TEST(Wcs, DiagonalResponsesRotateAsATensorWithoutOffDiagonal) {
  ShearRotation r;
  r.cos2phi = 0.0;
  r.sin2phi = 1.0;  // 45 degrees: R11 and R22 swap
  double r11 = 0.4, r22 = 0.6;
  r.apply_diagonal(r11, r22);
  EXPECT_NEAR(r11, 0.6, 1e-15);
  EXPECT_NEAR(r22, 0.4, 1e-15);
}

TEST(Wcs, KeepsTheCardsThatDefineIt) {
  io::Header h = tan_cd();
  h.set("EXPTIME", 30.0);
  h.set("RADESYS", "ICRS");
  const Wcs w = parse(h);
  EXPECT_TRUE(w.cards().contains("CD1_1"));
  EXPECT_TRUE(w.cards().contains("RADESYS"));
  EXPECT_FALSE(w.cards().contains("EXPTIME"));
  EXPECT_EQ(w.radesys(), "ICRS");
  EXPECT_TRUE(w.equatorial());
  // The kept cards alone define the same WCS.
  const Wcs again = parse(w.cards());
  EXPECT_NEAR(again.pixel_to_sky({3.0, 7.0}).ra, w.pixel_to_sky({3.0, 7.0}).ra, 1e-13);
}

TEST(Wcs, GalacticAxesAreNotEquatorial) {
  io::Header h = tan_cd();
  h.set("CTYPE1", "GLON-TAN");
  h.set("CTYPE2", "GLAT-TAN");
  EXPECT_FALSE(parse(h).equatorial());
}

TEST(Wcs, OneWcsIsSafeToShareBetweenThreads) {
  io::Header h = tan_cd(12.0);
  h.set("CTYPE1", "RA---TAN-SIP");
  h.set("CTYPE2", "DEC--TAN-SIP");
  h.set("A_ORDER", 2);
  h.set("B_ORDER", 2);
  h.set("A_2_0", 1e-5);
  h.set("B_0_2", -2e-5);
  const Wcs w = parse(h);
  EXPECT_TRUE(w.has_distortion());
  std::vector<PixelPosition> pix;
  for (int k = 0; k < 400; ++k) pix.push_back({0.5 * k, 0.25 * k});
  const std::vector<SkyPosition> serial = w.pixel_to_sky(pix);
  std::vector<std::thread> threads;
  std::vector<int> mismatches(4, 0);
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (int rep = 0; rep < 20; ++rep)
        for (std::size_t k = 0; k < pix.size(); ++k) {
          const SkyPosition s = w.pixel_to_sky(pix[k]);
          const PixelPosition back = w.sky_to_pixel(s);
          if (s.ra != serial[k].ra || s.dec != serial[k].dec || std::fabs(back.x - pix[k].x) > 1e-6) ++mismatches[t];
        }
    });
  for (auto& t : threads) t.join();
  for (int m : mismatches) EXPECT_EQ(m, 0);
}

// Header text as a header-only FITS file, read back through io (the path measure_image takes).
io::Header header_through_fits(const std::string& text, const testing::TempDir& dir) {
  auto card = [](std::string s) {
    s.resize(80, ' ');
    return s;
  };
  std::string body = card("SIMPLE  =                    T") + card("BITPIX  =                    8") +
                     card("NAXIS   =                    0") + text;
  body += card("END");
  body.resize((body.size() + 2879) / 2880 * 2880, ' ');
  const std::string path = dir.file("header.fits");
  std::ofstream(path, std::ios::binary) << body;
  return io::read_header(path, io::HduSelector::index(0));
}

TEST(Wcs, AgreesWithAstropyOnEveryStandardForm) {
  std::ifstream in(std::string(ANACAL_REFERENCE_DIR) + "/wcs/astropy_wcs.json");
  ASSERT_TRUE(in) << "tests/data/reference/wcs/astropy_wcs.json";
  const auto ref = nlohmann::json::parse(in);
  testing::TempDir dir;
  int compared = 0;
  for (const auto& c : ref["cases"]) {
    const std::string name = c["name"];
    const std::string text = c["header"];
    for (bool through_io : {false, true}) {
      std::optional<Wcs> w = through_io ? Wcs::from_header(header_through_fits(text, dir), name)
                                        : Wcs::from_header_text(text + std::string("END") + std::string(77, ' '), name);
      ASSERT_TRUE(w.has_value()) << name;
      for (std::size_t k = 0; k < c["pixels"].size(); ++k) {
        const PixelPosition p{c["pixels"][k][0], c["pixels"][k][1]};
        const SkyPosition s = w->pixel_to_sky(p);
        const double ra = c["sky"][k][0], dec = c["sky"][k][1];
        EXPECT_NEAR(std::remainder(s.ra - ra, 360.0), 0.0, 1e-9) << name << " pixel " << k;
        EXPECT_NEAR(s.dec, dec, 1e-9) << name << " pixel " << k;
        const PixelPosition back = w->sky_to_pixel(s);
        EXPECT_NEAR(back.x, p.x, 1e-6) << name;
        EXPECT_NEAR(back.y, p.y, 1e-6) << name;
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 2 * 10 * 17);
}

TEST(Wcs, HeaderTextIsEightyCharacterCards) {
  io::Header h;
  h.set("CTYPE1", "RA---TAN");
  h.set("CRVAL1", 1.5e-300);
  h.set("WCSAXES", 2);
  h.set("QUOTE", "it's");
  const std::string text = header_text(h);
  ASSERT_EQ(text.size() % 80, 0u);
  EXPECT_EQ(text.size(), 5u * 80);
  EXPECT_NE(text.find("'it''s   '"), std::string::npos) << text;
  EXPECT_EQ(text.substr(text.size() - 80, 3), "END");
}

}  // namespace
}  // namespace anacal::wcs
