// Automatic stamps: GalSim's size and placement rule, flux kept within the stamp's truncation,
// centroids, equality with the same galaxy drawn over a whole image, clipping at field edges,
// catalogue rendering independent of the thread count.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/render/galaxy.h"
#include "anacal/render/renderer.h"
#include "render_test_util.h"

namespace anacal::render {
namespace {

using testing::reference_psf;

GalaxySpec bulge_disk(double x, double y) {
  GalaxySpec s;
  s.x = x;
  s.y = y;
  s.flux_disk = 800;
  s.hlr_disk = 0.6;
  s.e1_disk = 0.3;
  s.e2_disk = 0.1;
  s.flux_bulge = 200;
  s.hlr_bulge = 0.25;
  s.e1_bulge = 0.05;
  s.flux_point = 20;
  s.g1 = 0.04;
  s.g2 = -0.06;
  s.mu = 1.15;
  return s;
}

TEST(AutoStamp, SizePlacementAndShiftFollowGalSim) {
  const Renderer renderer(reference_psf());
  GalaxySpec s;
  s.flux_disk = 100;
  s.hlr_disk = 0.5;
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{{10.3, 20.8}, {10.0, 20.0}, {-3.7, 5.01}, {99.99, 0.5}}) {
    s.x = x;
    s.y = y;
    const StampLayout l = renderer.auto_layout(*make_galaxy(s), x, y);
    EXPECT_EQ(l.nx % 2, 0);
    EXPECT_EQ(l.nx, l.ny);
    EXPECT_EQ(l.ix, l.nx / 2);
    EXPECT_DOUBLE_EQ(l.sx, x - std::ceil(x));
    EXPECT_DOUBLE_EQ(l.sy, y - std::ceil(y));
    EXPECT_GT(l.sx, -1.0);
    EXPECT_LE(l.sx, 0.0);
    EXPECT_EQ(l.x0 + l.ix, static_cast<long>(std::ceil(x)));
    EXPECT_EQ(l.y0 + l.iy, static_cast<long>(std::ceil(y)));
    EXPECT_EQ(l.fft_size, 128);
  }
  // An integer position has no shift, so GalSim's shift rule does not enlarge the stamp.
  s.x = s.y = 40;
  const StampLayout centred = renderer.auto_layout(*make_galaxy(s), 40, 40);
  s.x = s.y = 39.5;
  const StampLayout shifted = renderer.auto_layout(*make_galaxy(s), 39.5, 39.5);
  EXPECT_EQ(centred.nx, 50);  // docs/design/simulation.md §4.2: round hlr 0.5" -> 50
  EXPECT_GE(shifted.nx, centred.nx);
  // A big de Vaucouleurs needs R ~ 25 hlr: a larger stamp and FFT.
  GalaxySpec big;
  big.flux_bulge = 1000;
  big.hlr_bulge = 1.5;
  const StampLayout l = renderer.auto_layout(*make_galaxy(big), 0.0, 0.0);
  EXPECT_GT(l.nx, 370);
  EXPECT_EQ(l.fft_size, psf::good_fft_size(l.nx));
}

TEST(AutoStamp, FluxWithinTruncationAndCentroidOnTarget) {
  const Renderer renderer(reference_psf());
  for (const GalaxySpec& s : {bulge_disk(50.37, 49.81), bulge_disk(12.0, 12.5)}) {
    const KProfilePtr gal = make_galaxy(s);
    const Stamp stamp = renderer.draw_stamp(*gal, s.x, s.y);
    const testing::Moments m = testing::moments(stamp.image);
    const double total = s.mu * s.intrinsic_flux();
    EXPECT_NEAR(gal->flux(), total, 1e-12 * total);
    // The stamp keeps all but the folding_threshold-level tails (GalSim's 99.5% by design).
    EXPECT_LE(m.sum, total * (1 + 1e-12));
    EXPECT_GT(m.sum, 0.99 * total);
    EXPECT_NEAR(stamp.x0 + m.cx, s.x, 0.02);
    EXPECT_NEAR(stamp.y0 + m.cy, s.y, 0.02);
  }
}

// drawImage(center=) and drawImage(image, center=) share the FFT grid and phases when the full
// image is 128 x 128 and the target lies in (63, 64]: the stamp is a window of the same image.
TEST(AutoStamp, IsAWindowOfTheFullImageDrawing) {
  const Renderer renderer(reference_psf());
  GalaxySpec s = bulge_disk(63.6, 63.2);
  s.flux_bulge = 0;  // keep the stamp below 128 pixels
  const KProfilePtr gal = make_galaxy(s);
  const Stamp stamp = renderer.draw_stamp(*gal, s.x, s.y);
  ASSERT_EQ(stamp.fft_size, 128);
  core::ImageD full(128, 128);
  renderer.draw_full(*gal, s.x, s.y, full);
  double worst = 0, peak = testing::peak(full);
  for (std::int64_t j = 0; j < stamp.image.ny(); ++j)
    for (std::int64_t i = 0; i < stamp.image.nx(); ++i)
      worst = std::max(worst, std::abs(stamp.image(j, i) - full(stamp.y0 + j, stamp.x0 + i)));
  EXPECT_LE(worst, 1e-14 * peak);
}

TEST(AutoStamp, AddStampClipsAtTheFieldEdges) {
  const Renderer renderer(reference_psf());
  const GalaxySpec s = bulge_disk(1.3, 38.6);  // hangs off the left and top edges of 40 x 40
  const Stamp stamp = renderer.draw_stamp(*make_galaxy(s), s.x, s.y);
  core::ImageD field(40, 40, 1.0);
  add_stamp(field, stamp);
  double in_field = 0, added = 0;
  for (std::int64_t j = 0; j < stamp.image.ny(); ++j)
    for (std::int64_t i = 0; i < stamp.image.nx(); ++i) {
      const std::int64_t x = stamp.x0 + i, y = stamp.y0 + j;
      if (x >= 0 && y >= 0 && x < 40 && y < 40) in_field += stamp.image(j, i);
    }
  for (double v : field.values()) added += v - 1.0;
  EXPECT_NEAR(added, in_field, 1e-9 * in_field);
  EXPECT_GT(in_field, 0.2 * s.mu * s.intrinsic_flux());
  EXPECT_LT(in_field, 0.8 * s.mu * s.intrinsic_flux());
  // Entirely outside: nothing changes.
  Stamp away = stamp;
  away.x0 = 1000;
  const core::ImageD before = field;
  add_stamp(field, away);
  EXPECT_EQ(field.values(), before.values());
}

TEST(RenderCatalog, SameImageForAnyThreadCountAndCountsOutcomes) {
  const Renderer renderer(reference_psf());
  std::vector<GalaxySpec> cat;
  for (int i = 0; i < 40; ++i) {
    GalaxySpec s = bulge_disk(3.7 * i - 10, 2.9 * i - 5);
    s.flux_bulge = (i % 3 == 0) ? 100 : 0;
    s.flux_point = (i % 5 == 0) ? 10 : 0;
    s.e1_disk = 0.01 * (i % 7);
    cat.push_back(s);
  }
  GalaxySpec empty;  // every flux 0
  empty.x = 20;
  empty.y = 20;
  cat.push_back(empty);
  GalaxySpec far = bulge_disk(500, 500);
  cat.push_back(far);
  core::ImageD one(120, 90), two(120, 90);
  const CatalogRenderStats a = render_catalog(cat, renderer, StampMode::kAuto, one, 1);
  const CatalogRenderStats b = render_catalog(cat, renderer, StampMode::kAuto, two, 2);
  EXPECT_EQ(one.values(), two.values());
  EXPECT_EQ(a.no_flux, 1u);
  EXPECT_EQ(a.outside, b.outside);
  EXPECT_GE(a.outside, 1u);
  EXPECT_EQ(a.drawn + a.outside + a.no_flux, cat.size());
  // Full mode draws the same galaxies over the whole image.
  core::ImageD full1(48, 40), full2(48, 40);
  const std::vector<GalaxySpec> few(cat.begin() + 3, cat.begin() + 7);
  render_catalog(few, renderer, StampMode::kFull, full1, 1);
  render_catalog(few, renderer, StampMode::kFull, full2, 2);
  EXPECT_EQ(full1.values(), full2.values());
}

TEST(Renderer, RejectsBadSettingsAndHugeFfts) {
  EXPECT_THROW(Renderer(nullptr), core::Error);
  EXPECT_THROW(Renderer(reference_psf(), {0.0, psf::DrawMethod::kAuto}), core::Error);
  const Renderer renderer(reference_psf());
  GalaxySpec huge;
  huge.flux_bulge = 1;
  huge.hlr_bulge = 200;  // R ~ 5000" -> beyond maximum_fft_size
  try {
    renderer.draw_stamp(*make_galaxy(huge), 0, 0);
    FAIL() << "expected kResourceExhausted";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kResourceExhausted);
  }
  GalaxySpec s = bulge_disk(1, 1);
  EXPECT_THROW(renderer.draw_stamp(*make_galaxy(s), std::nan(""), 1.0), core::Error);
}

}  // namespace
}  // namespace anacal::render
