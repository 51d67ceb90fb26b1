// The opt-in compact FFT rule (FftRule::kCompact, docs/design/simulation.md §4.4): stamps drawn on
// grids smaller than GalSim's 128^2 must match the GalSim-rule stamps to 1e-5 of the peak for
// exponentials (de Vaucouleurs and bulge + disk: 1e-4), a whole field to 1e-5 of its brightest
// pixel, and the default rule must stay GalSim's.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/core/random.h"
#include "anacal/render/galaxy.h"
#include "anacal/render/renderer.h"
#include "render_test_util.h"

namespace anacal::render {
namespace {

using testing::reference_psf;

RenderSettings compact_settings() {
  RenderSettings s;
  s.fft_rule = FftRule::kCompact;
  return s;
}

struct Case {
  GalaxySpec spec;
  bool exponential = true;  // pure disk
};

// A spread: exponentials from hlr 0.05" to 2", de Vaucouleurs from 0.05" to 0.6", bulge + disk,
// fluxes 1 .. 1e5, intrinsic |e| up to 0.6, lensing |g| up to 0.3 and mu up to 2, sub-pixel offsets.
std::vector<Case> spread(int n, std::uint64_t seed) {
  core::Rng rng(seed, 7);
  std::vector<Case> out;
  for (int i = 0; i < n; ++i) {
    Case c;
    GalaxySpec& s = c.spec;
    s.x = 200 + 100 * rng.uniform();
    s.y = 200 + 100 * rng.uniform();
    const double flux = std::pow(10.0, 5 * rng.uniform());
    const int kind = i % 3;  // exp, deV, bulge + disk
    const double e = 0.6 * rng.uniform(), phi = 2 * M_PI * rng.uniform();
    if (kind == 0 || kind == 2) {
      s.hlr_disk = 0.05 * std::pow(40.0, rng.uniform());  // 0.05" .. 2"
      s.flux_disk = kind == 0 ? flux : 0.7 * flux;
      s.e1_disk = e * std::cos(phi);
      s.e2_disk = e * std::sin(phi);
    }
    if (kind == 1 || kind == 2) {
      s.hlr_bulge = kind == 1 ? 0.05 * std::pow(12.0, rng.uniform()) : 0.5 * s.hlr_disk;
      s.flux_bulge = kind == 1 ? flux : 0.3 * flux;
      s.e1_bulge = 0.5 * e * std::cos(phi);
      s.e2_bulge = 0.5 * e * std::sin(phi);
    }
    const double g = 0.3 * rng.uniform(), gphi = 2 * M_PI * rng.uniform();
    s.g1 = g * std::cos(gphi);
    s.g2 = g * std::sin(gphi);
    s.mu = 1 + rng.uniform();
    c.exponential = kind == 0;
    out.push_back(c);
  }
  return out;
}

double max_abs(const core::ImageD& a) {
  double m = 0;
  for (const double v : a.values()) m = std::max(m, std::abs(v));
  return m;
}

TEST(CompactFft, DefaultRuleIsGalSims) {
  EXPECT_EQ(RenderSettings{}.fft_rule, FftRule::kGalSim);
  const Renderer exact(reference_psf());
  GalaxySpec s;
  s.flux_disk = 30;
  s.hlr_disk = 0.3;
  EXPECT_EQ(exact.draw_stamp(*make_galaxy(s), 10.3, 20.7).fft_size, 128);
  EXPECT_STREQ(fft_rule_name(FftRule::kGalSim), "galsim");
  EXPECT_STREQ(fft_rule_name(FftRule::kCompact), "compact");
  EXPECT_EQ(parse_fft_rule("compact"), FftRule::kCompact);
  try {
    parse_fft_rule("fast");
    ADD_FAILURE() << "no error";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("galsim or compact"), std::string::npos) << e.what();
  }
}

TEST(CompactFft, StampsMatchTheGalSimRule) {
  const Renderer exact(reference_psf());
  const Renderer compact(reference_psf(), compact_settings());
  double worst_exp = 0, worst_other = 0;
  std::map<int, int> sizes;
  for (const Case& c : spread(600, 11)) {
    const auto gal = make_galaxy(c.spec);
    const Stamp a = exact.draw_stamp(*gal, c.spec.x, c.spec.y);
    const Stamp b = compact.draw_stamp(*gal, c.spec.x, c.spec.y);
    ASSERT_EQ(a.x0, b.x0);
    ASSERT_EQ(a.y0, b.y0);
    ASSERT_EQ(a.image.nx(), b.image.nx());
    ASSERT_EQ(a.image.ny(), b.image.ny());
    ASSERT_LE(b.fft_size, a.fft_size);
    ASSERT_GE(b.fft_size, std::max(b.image.nx(), b.image.ny()));
    ++sizes[b.fft_size];
    double diff = 0;
    for (std::size_t i = 0; i < a.image.size(); ++i) diff = std::max(diff, std::abs(a.image.values()[i] - b.image.values()[i]));
    const double rel = diff / max_abs(a.image);
    (c.exponential ? worst_exp : worst_other) = std::max(c.exponential ? worst_exp : worst_other, rel);
    if (b.fft_size == a.fft_size) {
      EXPECT_EQ(diff, 0.0) << "same size, same bits";
    }
  }
  EXPECT_LT(worst_exp, 1e-5);
  EXPECT_LT(worst_other, 1e-5) << "de Vaucouleurs / bulge + disk";
  // The test has power only if most stamps really are compact.
  int smaller = 0, total = 0;
  for (const auto& [n, count] : sizes) {
    total += count;
    if (n < 128) smaller += count;
  }
  EXPECT_GT(smaller, total / 2);
  std::string histogram;
  for (const auto& [n, count] : sizes) histogram += " " + std::to_string(n) + ":" + std::to_string(count);
  RecordProperty("fft_sizes", histogram);
  RecordProperty("worst_exp", std::to_string(worst_exp));
  RecordProperty("worst_dev_bd", std::to_string(worst_other));
  std::printf("compact sizes:%s\nworst |compact - galsim| / peak: exp %.3g, deV/bd %.3g\n", histogram.c_str(), worst_exp,
              worst_other);
}

TEST(CompactFft, FaintTypicalDisksUseSmallGrids) {
  // The faint majority of a cluster field (hlr ~0.3", 48-px stamps) must leave the 128^2 grid
  // (64^2 folds 1.2e-5 of the peak in: too much).
  const Renderer compact(reference_psf(), compact_settings());
  GalaxySpec s;
  s.flux_disk = 30;
  s.hlr_disk = 0.3;
  s.e1_disk = 0.2;
  const Stamp st = compact.draw_stamp(*make_galaxy(s), 50.4, 60.8);
  EXPECT_LE(st.fft_size, 80);
  EXPECT_EQ(st.image.nx(), 48);
}

TEST(CompactFft, WholeFieldMatchesTheGalSimRule) {
  std::vector<GalaxySpec> specs;
  core::Rng rng(5, 1);
  for (const Case& c : spread(700, 21)) {
    GalaxySpec s = c.spec;
    s.x = -40 + 1080 * rng.uniform();  // some stamps cross the edges
    s.y = -40 + 1080 * rng.uniform();
    specs.push_back(s);
  }
  core::ImageD exact_field(1000, 1000), compact_field(1000, 1000);
  render_catalog(specs, Renderer(reference_psf()), StampMode::kAuto, exact_field, 2);
  render_catalog(specs, Renderer(reference_psf(), compact_settings()), StampMode::kAuto, compact_field, 2);
  double diff = 0;
  for (std::size_t i = 0; i < exact_field.size(); ++i)
    diff = std::max(diff, std::abs(exact_field.values()[i] - compact_field.values()[i]));
  EXPECT_LT(diff, 1e-5 * max_abs(exact_field));
  EXPECT_GT(diff, 0.0) << "the compact rule was not used";
}

TEST(CompactFft, ImagePsfFallsBackToGalSimsRule) {
  // A PSF image has no analytic wing to estimate folding from: the GalSim sizes, identical bits.
  core::ImageD psf_image(32, 32);
  for (int j = 0; j < 32; ++j)
    for (int i = 0; i < 32; ++i) psf_image(j, i) = std::exp(-0.5 * ((i - 16) * (i - 16) + (j - 16) * (j - 16)) / 4.0);
  const Renderer exact = Renderer::with_psf_image(psf_image);
  const Renderer compact = Renderer::with_psf_image(psf_image, compact_settings());
  GalaxySpec s;
  s.flux_disk = 10;
  s.hlr_disk = 0.3;
  const auto gal = make_galaxy(s);
  const Stamp a = exact.draw_stamp(*gal, 5.2, 7.9), b = compact.draw_stamp(*gal, 5.2, 7.9);
  EXPECT_EQ(a.fft_size, b.fft_size);
  EXPECT_EQ(a.image.values(), b.image.values());
}

}  // namespace
}  // namespace anacal::render
