#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>

#include "anacal/core/error.h"
#include "anacal/pipeline/observation.h"

namespace anacal::pipeline {
namespace {

core::ImageD noise_image(std::int64_t n, double sigma, std::uint64_t seed) {
  core::ImageD im(n, n);
  std::uint64_t s = seed;
  auto uniform = [&] {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  };
  for (double& v : im.values()) {
    const double u1 = 1 - uniform(), u2 = uniform();
    v = sigma * std::sqrt(-2 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
  }
  return im;
}

TEST(RobustNoiseVariance, RecoversWhiteNoiseDespiteSources) {
  core::ImageD im = noise_image(400, 0.6, 7);
  // A few bright compact sources and a smooth gradient barely move the estimate.
  for (int k = 0; k < 40; ++k) {
    const int cx = 20 + (k * 37) % 360, cy = 20 + (k * 53) % 360;
    for (int dy = -4; dy <= 4; ++dy)
      for (int dx = -4; dx <= 4; ++dx) im(cy + dy, cx + dx) += 100 * std::exp(-(dx * dx + dy * dy) / 4.0);
  }
  for (std::int64_t y = 0; y < im.ny(); ++y)
    for (std::int64_t x = 0; x < im.nx(); ++x) im(y, x) += 1e-3 * static_cast<double>(x + y);
  EXPECT_NEAR(robust_noise_variance(im) / 0.36, 1.0, 0.03);
}

TEST(RobustNoiseVariance, NoiselessImageIsAnError) {
  core::ImageD im(64, 64, 1.0);
  EXPECT_THROW(robust_noise_variance(im), core::Error);
}

TEST(ResolveObservation, SettingsWinOverHeaderWhichWinsOverEstimate) {
  const core::ImageD im = noise_image(128, 0.5, 3);
  io::Header header;
  header.set("PIXSCALE", 0.25);
  header.set("NOISEVAR", 0.3);
  config::ObservationSettings s;
  auto r = resolve_observation(s, header, im, "img.fits");
  EXPECT_EQ(r.pixel_scale, 0.25);
  EXPECT_EQ(r.pixel_scale_source, "header PIXSCALE");
  EXPECT_EQ(r.noise_variance, 0.3);
  EXPECT_EQ(r.noise_variance_source, "header NOISEVAR");
  EXPECT_TRUE(r.warnings.empty());
  s.pixel_scale = 0.2;
  s.noise_variance = 0.35;
  r = resolve_observation(s, header, im, "img.fits");
  EXPECT_EQ(r.pixel_scale, 0.2);
  EXPECT_EQ(r.noise_variance, 0.35);
  EXPECT_EQ(r.noise_variance_source, "settings");
  io::Header bare;
  bare.set("VARIANCE", 0.4);
  s = {};
  s.pixel_scale = 0.2;
  EXPECT_EQ(resolve_observation(s, bare, im, "img.fits").noise_variance_source, "header VARIANCE");
  r = resolve_observation(s, io::Header{}, im, "img.fits");
  EXPECT_NEAR(r.noise_variance / 0.25, 1.0, 0.08);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("img.fits"), std::string::npos);
}

TEST(ResolveObservation, MissingPixelScaleOrBadVarianceAreClearErrors) {
  const core::ImageD im = noise_image(32, 0.5, 1);
  config::ObservationSettings s;
  try {
    resolve_observation(s, io::Header{}, im, "img.fits");
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("--pixel-scale"), std::string::npos);
  }
  io::Header header;
  header.set("PIXSCALE", 0.2);
  header.set("NOISEVAR", -1.0);
  EXPECT_THROW(resolve_observation(s, header, im, "img.fits"), core::Error);
}

}  // namespace
}  // namespace anacal::pipeline
