#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>

#include "anacal/core/random.h"
#include "anacal/lensing/nfw.h"
#include "anacal/psf/moffat.h"
#include "anacal/render/renderer.h"
#include "anacal/sim/field.h"

namespace anacal::sim {
namespace {

render::Renderer lsst_renderer() {
  return render::Renderer(std::make_shared<psf::Moffat>(psf::Moffat::from_fwhm(2.5, 0.8)));
}

FieldOptions small_field() {
  FieldOptions o;
  o.nx = o.ny = 400;
  o.seed = 17;
  o.noise_sigma = 0.5957;
  o.threads = 2;
  return o;
}

TEST(Field, SameSeedSameFieldForAnyThreadCount) {
  const auto renderer = lsst_renderer();
  FieldOptions o = small_field();
  const FieldResult a = simulate_field(o, SourceLensingModel::none(), renderer);
  o.threads = 1;
  const FieldResult b = simulate_field(o, SourceLensingModel::none(), renderer);
  ASSERT_GT(a.truth.size(), 500u);
  EXPECT_EQ(a.image.values(), b.image.values());
  o.seed = 18;
  const FieldResult c = simulate_field(o, SourceLensingModel::none(), renderer);
  EXPECT_NE(a.truth.size(), c.truth.size());
}

TEST(Field, RotatedTwinTurnsPositionsAndShapesBeforeLensing) {
  const auto renderer = lsst_renderer();
  const lensing::NfwHalo halo(1e15, 3.95, 0.25, 1.0);
  const auto model = SourceLensingModel::nfw(halo.lens(), LensMode::kNfwExact, {});
  FieldOptions o = small_field();
  o.noise_sigma = 0;
  const FieldResult a = simulate_field(o, model, renderer);
  o.rotation = 1;
  const FieldResult b = simulate_field(o, model, renderer);
  ASSERT_EQ(a.truth.size(), b.truth.size());
  for (std::size_t i = 0; i < a.truth.size(); ++i) {
    const TruthSource &s = a.truth[i], &t = b.truth[i];
    ASSERT_NEAR(t.beta_x, -s.beta_y, 1e-12);
    ASSERT_NEAR(t.beta_y, s.beta_x, 1e-12);
    ASSERT_NEAR(t.profile.e1_disk, -s.profile.e1_disk, 1e-12);
    ASSERT_NEAR(t.profile.e2_disk, -s.profile.e2_disk, 1e-12);
    ASSERT_EQ(t.profile.flux(), s.profile.flux());
    // Lensed by the same halo: the same convergence at the turned position.
    if (s.flag == 0 && t.flag == 0) {
      ASSERT_NEAR(t.lensing.kappa, s.lensing.kappa, 1e-12);
    }
  }
}

TEST(Field, ImageFluxIsTheLensedFluxOfDrawnSources) {
  const auto renderer = lsst_renderer();
  FieldOptions o = small_field();
  o.noise_sigma = 0;
  o.layout.kind = LayoutKind::kGrid;
  o.layout.spacing_arcsec = 8;
  o.draw_padding_pixels = 0;
  o.layout.extend_ratio = 1.0;
  o.population.kind = PopulationKind::kFixed;
  o.population.fixed.mag = 21;
  ConstantShearOptions cs;
  cs.value = 0.05;
  cs.kappa = 0.05;
  const auto model = SourceLensingModel::constant_shear(cs);
  const FieldResult r = simulate_field(o, model, renderer);
  double expected = 0, sum = 0;
  for (const auto& t : r.truth)
    if (t.drawn) expected += t.profile.flux() * t.lensing.mu;
  for (double v : r.image.values()) sum += v;
  ASSERT_GT(r.drawn, 50u);
  // Grid sources near the edges lose light outside the field; the rest is within GalSim's
  // folding threshold.
  EXPECT_NEAR(sum / expected, 1.0, 0.03);
  EXPECT_LE(sum, expected);
}

TEST(Field, ExactLensingDepletesTheImageDensityAsOneOverMu) {
  // Sources uniform in the source plane appear with density n / mu in the image plane.
  const lensing::NfwHalo halo(1e15, 3.95, 0.25, 1.0);
  const auto model = SourceLensingModel::nfw(halo.lens(), LensMode::kNfwExact, {});
  LayoutOptions lo;
  lo.nx = lo.ny = 600;  // 120" field, sampled over 129.6"
  lo.density_arcmin2 = 40000;
  core::Rng rng(3);
  const auto positions = make_layout(lo, rng);
  // Annulus 20"-50" around the centre: expected count = n_src * integral of 2 pi theta / mu dtheta.
  const double n_per_arcsec2 = lo.density_arcmin2 / 3600;
  double expected = 0;
  const int steps = 3000;
  for (int i = 0; i < steps; ++i) {
    const double th = 20 + 30 * (i + 0.5) / steps;
    expected += 2 * std::numbers::pi * th * (30.0 / steps) / halo.lens().at(th, 0).mu * n_per_arcsec2;
  }
  std::size_t count = 0;
  for (const auto& p : positions) {
    const SourceLensing s = model.apply(p.dx, p.dy);
    const double th = std::hypot(s.theta_x, s.theta_y);
    count += th >= 20 && th < 50 && s.drop == DropReason::kDrawn;
  }
  const double without_lensing = std::numbers::pi * (50 * 50 - 20 * 20) * n_per_arcsec2;
  EXPECT_NEAR(count / expected, 1.0, 4 / std::sqrt(expected));
  EXPECT_LT(expected, 0.9 * without_lensing);  // the depletion is far beyond the counting noise
}

TEST(Field, TruthTableRoundTripsTheCatalogueColumns) {
  const auto renderer = lsst_renderer();
  FieldOptions o = small_field();
  o.nx = o.ny = 128;
  const FieldResult r = simulate_field(o, SourceLensingModel::none(), renderer);
  const io::Table t = truth_table(r.truth);
  ASSERT_EQ(t.num_rows(), r.truth.size());
  for (const char* c : {"x", "y", "flux_disk", "hlr_disk", "e1_disk", "e2_disk", "flux_bulge", "hlr_bulge", "e1_bulge",
                        "e2_bulge", "flux_point", "g1", "g2", "mu", "kappa", "drawn", "flag"})
    EXPECT_NE(t.find(c), nullptr) << c;
  io::Header h;
  describe_field(o, h);
  EXPECT_EQ(*h.get_int("SEED"), 17);
  EXPECT_NEAR(*h.get_double("NOISEVAR"), 0.5957 * 0.5957, 1e-12);
}

}  // namespace
}  // namespace anacal::sim
