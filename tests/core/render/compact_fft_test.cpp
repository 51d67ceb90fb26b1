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
// small: the sizes whose stamps can go compact (exponentials to 0.5", de Vaucouleurs 0.02" to
// 0.12", disks of bulge + disk to 0.25"), as most of a cluster field's faint sources are.
std::vector<Case> spread(int n, std::uint64_t seed, bool small = false) {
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
      s.hlr_disk = small ? 0.05 * std::pow(kind == 0 ? 10.0 : 5.0, rng.uniform()) : 0.05 * std::pow(40.0, rng.uniform());
      s.flux_disk = kind == 0 ? flux : 0.7 * flux;
      s.e1_disk = e * std::cos(phi);
      s.e2_disk = e * std::sin(phi);
    }
    if (kind == 1 || kind == 2) {
      const double dev_hlr = small ? 0.02 * std::pow(6.0, rng.uniform()) : 0.05 * std::pow(12.0, rng.uniform());
      s.hlr_bulge = kind == 1 ? dev_hlr : 0.5 * s.hlr_disk;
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

struct SpreadResult {
  double worst[3] = {0, 0, 0};  // exp, deV, bulge + disk: max |compact - galsim| / peak
  int compact[3] = {0, 0, 0}, total[3] = {0, 0, 0};
  std::string histogram;
};

SpreadResult compare(const std::vector<Case>& cases) {
  const Renderer exact(reference_psf());
  const Renderer compact(reference_psf(), compact_settings());
  SpreadResult out;
  std::map<int, int> sizes;
  int i = 0;
  for (const Case& c : cases) {
    const int kind = i++ % 3;
    const auto gal = make_galaxy(c.spec);
    const Stamp a = exact.draw_stamp(*gal, c.spec.x, c.spec.y);
    const Stamp b = compact.draw_stamp(*gal, c.spec.x, c.spec.y);
    EXPECT_EQ(a.x0, b.x0);
    EXPECT_EQ(a.y0, b.y0);
    EXPECT_EQ(a.image.nx(), b.image.nx());
    EXPECT_EQ(a.image.ny(), b.image.ny());
    EXPECT_LE(b.fft_size, a.fft_size);
    EXPECT_GE(b.fft_size, std::max(b.image.nx(), b.image.ny()));
    ++sizes[b.fft_size];
    double diff = 0;
    for (std::size_t k = 0; k < a.image.size(); ++k) diff = std::max(diff, std::abs(a.image.values()[k] - b.image.values()[k]));
    out.worst[kind] = std::max(out.worst[kind], diff / max_abs(a.image));
    ++out.total[kind];
    if (b.fft_size < a.fft_size) ++out.compact[kind];
    if (b.fft_size == a.fft_size) {
      EXPECT_EQ(diff, 0.0) << "same size, same bits";
    }
  }
  for (const auto& [n, count] : sizes) out.histogram += " " + std::to_string(n) + ":" + std::to_string(count);
  return out;
}

void report(const char* name, const SpreadResult& r) {
  std::printf("%s: fft sizes%s\n  compact exp %d/%d deV %d/%d bd %d/%d; worst |compact - galsim| / peak: exp %.3g, deV %.3g, bd %.3g\n",
              name, r.histogram.c_str(), r.compact[0], r.total[0], r.compact[1], r.total[1], r.compact[2], r.total[2],
              r.worst[0], r.worst[1], r.worst[2]);
}

TEST(CompactFft, StampsMatchTheGalSimRule) {
  // The broad spread: compact where it can be, GalSim's size (and bits) elsewhere.
  const SpreadResult broad = compare(spread(450, 11));
  report("broad spread", broad);
  for (int k = 0; k < 3; ++k) EXPECT_LT(broad.worst[k], 1e-5) << k;
  EXPECT_GT(broad.compact[0], broad.total[0] / 5);
  // The small ones: the exponentials go compact most of the time. (De Vaucouleurs profiles ring
  // more at Nyquist: their folding needs >= 80^2, where FFTW's estimated plans are slower than at
  // 128^2, so the rule keeps them on 128^2; see the next test for their accuracy.)
  const SpreadResult small = compare(spread(450, 12, true));
  report("small spread", small);
  for (int k = 0; k < 3; ++k) EXPECT_LT(small.worst[k], 1e-5) << k;
  EXPECT_GT(small.compact[0], small.total[0] / 2);
}

// The estimate the rule relies on also bounds de Vaucouleurs and bulge + disk stamps: on the
// smallest of 72, 80, 90, 96, 100, 108, 120 it accepts, the stamp is within 1e-5 of its peak.
TEST(CompactFft, FoldingEstimateBoundsDeVaucouleursAndBulgeDisk) {
  const Renderer exact(reference_psf());
  double worst = 0;
  int used = 0;
  for (const Case& c : spread(300, 13, true)) {
    if (c.exponential) continue;
    const auto gal = make_galaxy(c.spec);
    const Stamp a = exact.draw_stamp(*gal, c.spec.x, c.spec.y);
    const StampLayout l = exact.auto_layout(*gal, c.spec.x, c.spec.y);
    const double peak = max_abs(a.image);
    for (const int n : {72, 80, 90, 96, 100, 108, 120}) {
      if (n < std::max(l.nx, l.ny) || n >= a.fft_size || !(exact.folding_estimate(*gal, l, n) < 1e-5 * peak)) continue;
      const Stamp b = exact.draw_stamp_on(*gal, c.spec.x, c.spec.y, n);
      double diff = 0;
      for (std::size_t k = 0; k < a.image.size(); ++k) diff = std::max(diff, std::abs(a.image.values()[k] - b.image.values()[k]));
      worst = std::max(worst, diff / peak);
      ++used;
      break;
    }
  }
  std::printf("de Vaucouleurs and bulge + disk on the accepted size: %d stamps, worst %.3g of the peak\n", used, worst);
  EXPECT_GT(used, 100);
  EXPECT_LT(worst, 1e-5);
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
  for (const Case& c : spread(700, 21, true)) {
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
