// The pixel scale from the image's celestial WCS (issue 15 item 1): every standard form gives the
// scale of its Jacobian at the image centre (the issue's PC + CDELT header was read as 3600"/px);
// explicit values must agree with it; WCS cards without celestial axes are refused, not guessed;
// a scale that varies more than 1 % across the image is refused; --ignore-wcs uses PIXSCALE.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "anacal/core/error.h"
#include "anacal/pipeline/observation.h"
#include "anacal/pipeline/sky_frame.h"
#include "error_code.h"

namespace anacal::pipeline {
namespace {

using core::ErrorCode;
using testing::code_of;

constexpr double kScale = 0.2;
constexpr std::int64_t kSide = 200;

io::Header celestial(const char* form, double rot_deg = 20.0) {
  io::Header h;
  h.set("CTYPE1", "RA---TAN");
  h.set("CTYPE2", "DEC--TAN");
  h.set("CRVAL1", 10.0);
  h.set("CRVAL2", -45.0);
  h.set("CRPIX1", 100.5);
  h.set("CRPIX2", 100.5);
  h.set("NOISEVAR", 1.0);
  const double s = kScale / 3600.0, t = rot_deg * std::numbers::pi / 180.0;
  const std::string f = form;
  if (f == "cd") {
    h.set("CD1_1", -s * std::cos(t));
    h.set("CD1_2", s * std::sin(t));
    h.set("CD2_1", s * std::sin(t));
    h.set("CD2_2", s * std::cos(t));
  } else if (f == "pc") {  // astropy's WCS.to_header()
    h.set("CDELT1", -s);
    h.set("CDELT2", s);
    h.set("PC1_1", std::cos(t));
    h.set("PC1_2", -std::sin(t));
    h.set("PC2_1", std::sin(t));
    h.set("PC2_2", std::cos(t));
    h.set("CUNIT1", "deg");
    h.set("CUNIT2", "deg");
  } else {  // AIPS CROTA2
    h.set("CDELT1", -s);
    h.set("CDELT2", s);
    h.set("CROTA2", rot_deg);
  }
  return h;
}

ResolvedObservation resolve(const io::Header& h, config::ObservationSettings s = {}, WcsOptions o = {}) {
  const ImageWcs w = resolve_image_wcs(h, kSide, kSide, "img.fits", o);
  return resolve_observation(s, h, core::ImageD(kSide, kSide), "img.fits", nullptr, &w);
}

TEST(ImageWcs, EveryStandardFormGivesTheJacobianScale) {
  for (const char* form : {"cd", "pc", "crota"}) {
    const ResolvedObservation r = resolve(celestial(form));
    EXPECT_NEAR(r.pixel_scale, kScale, 1e-9) << form;  // not 3600 x CDELT
    EXPECT_EQ(r.pixel_scale_source, "WCS Jacobian at the image centre") << form;
  }
}

TEST(ImageWcs, ExplicitScalesMustAgreeWithTheWcs) {
  config::ObservationSettings s;
  s.pixel_scale = kScale * (1 + 5e-4);  // within 1e-3: used
  EXPECT_EQ(resolve(celestial("pc"), s).pixel_scale, *s.pixel_scale);
  s.pixel_scale = kScale * 1.01;
  std::string message;
  try {
    resolve(celestial("pc"), s);
  } catch (const core::Error& e) {
    message = e.what();
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
  }
  EXPECT_NE(message.find("0.202"), std::string::npos) << message;
  EXPECT_NE(message.find("--ignore-wcs"), std::string::npos) << message;
  io::Header h = celestial("cd");
  h.set("PIXSCALE", 0.3);
  EXPECT_EQ(code_of([&] { resolve(h); }), ErrorCode::kInvalidArgument);
  // --ignore-wcs: the header's PIXSCALE, no WCS checks.
  WcsOptions ignore;
  ignore.ignore = true;
  EXPECT_EQ(resolve(h, {}, ignore).pixel_scale, 0.3);
}

TEST(ImageWcs, WcsCardsWithoutCelestialAxesAreNotGuessed) {
  io::Header h;
  h.set("CDELT1", -kScale / 3600.0);
  h.set("CDELT2", kScale / 3600.0);
  h.set("NOISEVAR", 1.0);
  std::string message;
  try {
    resolve(h);
  } catch (const core::Error& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("no celestial axes"), std::string::npos) << message;
  h.set("PIXSCALE", 0.2);  // PIXSCALE without a WCS still works
  EXPECT_EQ(resolve(h).pixel_scale, 0.2);
  EXPECT_EQ(resolve(h).pixel_scale_source, "header PIXSCALE");
}

TEST(ImageWcs, ScaleVaryingAcrossTheImageAndNonSquarePixelsAreRefused) {
  io::Header distorted = celestial("cd", 0.0);
  distorted.set("CTYPE1", "RA---TAN-SIP");
  distorted.set("CTYPE2", "DEC--TAN-SIP");
  distorted.set("A_ORDER", 2);
  distorted.set("B_ORDER", 2);
  distorted.set("A_2_0", 2e-4);  // d(dx)/dx = 4e-4 (x - 100): 4 % at the corners
  std::string message;
  try {
    resolve(distorted);
  } catch (const core::Error& e) {
    message = e.what();
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
  }
  EXPECT_NE(message.find("varies across the image"), std::string::npos) << message;
  distorted.set("A_2_0", 1e-6);  // 0.02 %: accepted
  EXPECT_NEAR(resolve(distorted).pixel_scale, kScale, 1e-6);
  io::Header rect = celestial("pc");
  rect.set("CDELT2", 1.01 * kScale / 3600.0);
  EXPECT_EQ(code_of([&] { resolve(rect); }), ErrorCode::kInvalidArgument);
}

TEST(ImageWcs, SkyShearFrameNeedsAWcs) {
  WcsOptions sky;
  sky.shear_frame = ShearFrame::kSky;
  io::Header plain;
  plain.set("PIXSCALE", 0.2);
  EXPECT_EQ(code_of([&] { resolve_image_wcs(plain, kSide, kSide, "img.fits", sky); }), ErrorCode::kInvalidArgument);
  EXPECT_TRUE(resolve_image_wcs(celestial("cd"), kSide, kSide, "img.fits", sky).wcs != nullptr);
  EXPECT_EQ(code_of([] { parse_shear_frame("radec"); }), ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace anacal::pipeline
