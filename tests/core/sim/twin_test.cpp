// The twin pairings of core/sim (field.h: FieldOptions::twin, rotation, shear_sign): per source,
// what each pairing keeps and what it turns or flips, and that the defaults reproduce the fields
// made before the pairings existed.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <string>

#include "anacal/core/error.h"
#include "anacal/core/sha256.h"
#include "anacal/lensing/nfw.h"
#include "anacal/psf/moffat.h"
#include "anacal/render/renderer.h"
#include "anacal/sim/field.h"

namespace anacal::sim {
namespace {

render::Renderer lsst_renderer() {
  return render::Renderer(std::make_shared<psf::Moffat>(psf::Moffat::from_fwhm(2.5, 0.8)));
}

SourceLensingModel nfw_model() {
  static const lensing::NfwHalo halo(1e15, 3.95, 0.25, 1.0);
  NfwLensingOptions lo;
  lo.centre_x = 3.0;  // off the patch centre, so a wrong rotation centre shows
  lo.centre_y = -2.0;
  return SourceLensingModel::nfw(halo.lens(), LensMode::kNfwExact, lo);
}

FieldOptions small_field() {
  FieldOptions o;
  o.nx = o.ny = 300;
  o.seed = 23;
  o.noise_sigma = 0.5957;
  o.renoise_image = true;
  o.threads = 2;
  return o;
}

// SHA-256 of everything simulate_field returns that a later step reads: pixels, noise pixels
// and the truth of every source.
std::string field_digest(const FieldResult& r) {
  core::Sha256 h;
  h.update(r.image.data(), r.image.size() * sizeof(double));
  if (r.noise_image) h.update(r.noise_image->data(), r.noise_image->size() * sizeof(double));
  for (const TruthSource& t : r.truth) {
    const double v[] = {t.beta_x, t.beta_y, t.x, t.y, t.angle, t.profile.e1_disk, t.profile.e2_disk,
                        t.profile.e1_bulge, t.profile.e2_bulge, t.profile.flux(), t.lensing.kappa,
                        t.lensing.gamma1, t.lensing.gamma2, t.lensing.g1, t.lensing.g2, t.lensing.mu};
    h.update(v, sizeof v);
    const std::int64_t f[] = {t.id, t.flag, t.drawn};
    h.update(f, sizeof f);
  }
  return h.hex_digest();
}

// Intrinsic (unlensed) tangential and cross ellipticity of a source's disk about (cx, cy) in the
// source plane: e_T = -(e1 cos 2phi + e2 sin 2phi), e_X = e1 sin 2phi - e2 cos 2phi.
struct Tangential {
  double t = 0, x = 0;
};
Tangential tangential(double e1, double e2, double dx, double dy) {
  const double phi = std::atan2(dy, dx);
  return {-(e1 * std::cos(2 * phi) + e2 * std::sin(2 * phi)), e1 * std::sin(2 * phi) - e2 * std::cos(2 * phi)};
}
Tangential disk_about_halo(const TruthSource& s, const SourceLensingModel& m) {
  return tangential(s.profile.e1_disk, s.profile.e2_disk, s.beta_x - m.rotation_centre_x(), s.beta_y - m.rotation_centre_y());
}
Tangential bulge_about_halo(const TruthSource& s, const SourceLensingModel& m) {
  return tangential(s.profile.e1_bulge, s.profile.e2_bulge, s.beta_x - m.rotation_centre_x(), s.beta_y - m.rotation_centre_y());
}

TEST(Twin, DefaultsReproduceTheFieldsMadeBeforeThePairings) {
  // Digests of rotation 0 and rotation 1 as the code before FieldOptions::twin and shear_sign
  // made them (commit 432873e): the scene twin and the +1 sign stay bit-identical.
  const auto renderer = lsst_renderer();
  const auto model = nfw_model();
  FieldOptions o = small_field();
  const FieldResult a = simulate_field(o, model, renderer);
  ASSERT_GT(a.drawn, 100u);
  EXPECT_EQ(field_digest(a), "65f80c52660c33c0d4404403b28d107c8584bd4d458c47f52a3733b8f9306981");
  o.rotation = 1;
  o.twin = TwinKind::kScene;
  o.shear_sign = 1;
  EXPECT_EQ(field_digest(simulate_field(o, model, renderer)),
            "580982d4a5ccdc0ac2471e5769ba54c80e443dedc1968da68f908b3563327e48");
}

TEST(Twin, SceneTwinKeepsEverySourcesIntrinsicTangentialShape) {
  // Positions and shapes turned together about the halo: each source keeps e_T and e_X, so the
  // scene twin cannot cancel shape noise in a tangential profile.
  const auto renderer = lsst_renderer();
  const auto model = nfw_model();
  FieldOptions o = small_field();
  o.noise_sigma = 0;
  const FieldResult a = simulate_field(o, model, renderer);
  o.rotation = 1;
  const FieldResult b = simulate_field(o, model, renderer);
  ASSERT_EQ(a.truth.size(), b.truth.size());
  ASSERT_GT(a.truth.size(), 200u);
  for (std::size_t i = 0; i < a.truth.size(); ++i) {
    const TruthSource &s = a.truth[i], &t = b.truth[i];
    const Tangential es = disk_about_halo(s, model), et = disk_about_halo(t, model);
    ASSERT_NEAR(et.t, es.t, 1e-12) << i;
    ASSERT_NEAR(et.x, es.x, 1e-12) << i;
    ASSERT_NEAR(t.beta_x - 3.0, -(s.beta_y + 2.0), 1e-12) << i;  // turned about the halo at (3, -2)
    ASSERT_NEAR(t.beta_y + 2.0, s.beta_x - 3.0, 1e-12) << i;
  }
}

TEST(Twin, ShapeTwinFlipsEverySourcesIntrinsicTangentialShapeInPlace) {
  // The shape twin turns each intrinsic shape by 90 degrees where it is: e_T -> -e_T and
  // e_X -> -e_X for disk and bulge, at the same source and image position with the same lensing.
  const auto renderer = lsst_renderer();
  const auto model = nfw_model();
  FieldOptions o = small_field();
  o.noise_sigma = 0;
  o.twin = TwinKind::kShape;
  const FieldResult a = simulate_field(o, model, renderer);
  o.rotation = 1;
  const FieldResult b = simulate_field(o, model, renderer);
  ASSERT_EQ(a.truth.size(), b.truth.size());
  std::size_t bulges = 0;
  for (std::size_t i = 0; i < a.truth.size(); ++i) {
    const TruthSource &s = a.truth[i], &t = b.truth[i];
    ASSERT_EQ(t.beta_x, s.beta_x);
    ASSERT_EQ(t.beta_y, s.beta_y);
    ASSERT_EQ(t.x, s.x);
    ASSERT_EQ(t.y, s.y);
    ASSERT_EQ(t.lensing.kappa, s.lensing.kappa);
    ASSERT_EQ(t.lensing.g1, s.lensing.g1);
    ASSERT_EQ(t.lensing.g2, s.lensing.g2);
    ASSERT_EQ(t.lensing.mu, s.lensing.mu);
    ASSERT_EQ(t.drawn, s.drawn);
    ASSERT_EQ(t.profile.flux(), s.profile.flux());
    ASSERT_EQ(t.profile.hlr_disk, s.profile.hlr_disk);
    ASSERT_NEAR(t.angle, s.angle + std::numbers::pi / 2, 1e-15);
    const Tangential ds = disk_about_halo(s, model), dt = disk_about_halo(t, model);
    ASSERT_EQ(dt.t, -ds.t) << i;
    ASSERT_EQ(dt.x, -ds.x) << i;
    const Tangential bs = bulge_about_halo(s, model), bt = bulge_about_halo(t, model);
    ASSERT_EQ(bt.t, -bs.t) << i;
    ASSERT_EQ(bt.x, -bs.x) << i;
    bulges += s.profile.flux_bulge > 0 && bs.t != 0;
  }
  EXPECT_GT(bulges, 20u);  // the bulge part was exercised
}

TEST(Twin, ShapeTwinPairSumsTheIntrinsicTangentialShapeToZero) {
  // Summed over both members of a pair, the intrinsic e_T vanishes exactly for the shape twin;
  // the scene twin (the only twin before) doubles the first member's sum instead.
  const auto renderer = lsst_renderer();
  const auto model = nfw_model();
  auto summed_e_t = [&](TwinKind twin, int rotation) {
    FieldOptions o = small_field();
    o.noise_sigma = 0;
    o.twin = twin;
    o.rotation = rotation;
    double sum = 0;
    for (const TruthSource& t : simulate_field(o, model, renderer).truth) sum += disk_about_halo(t, model).t;
    return sum;
  };
  const double first = summed_e_t(TwinKind::kShape, 0);
  ASSERT_GT(std::fabs(first), 0.1);  // ~0.2 sqrt(N) for N ~ 300 sources
  EXPECT_EQ(first + summed_e_t(TwinKind::kShape, 1), 0.0);
  EXPECT_NEAR(summed_e_t(TwinKind::kScene, 0) + summed_e_t(TwinKind::kScene, 1), 2 * first, 1e-9);
}

TEST(Twin, ShearFlipReversesTheShearAtTheSameImagePositions) {
  // shear_sign -1: the image positions of +gamma, identical kappa and mu, gamma and g reversed,
  // so each source's g_T and g_X flip.
  const auto renderer = lsst_renderer();
  const auto model = nfw_model();
  for (const TwinKind twin : {TwinKind::kScene, TwinKind::kShape}) {
    for (const int rotation : {0, 1}) {
      FieldOptions o = small_field();
      o.noise_sigma = 0;
      o.renoise_image = false;
      o.twin = twin;
      o.rotation = rotation;
      const FieldResult plus = simulate_field(o, model, renderer);
      o.shear_sign = -1;
      const FieldResult minus = simulate_field(o, model, renderer);
      ASSERT_EQ(plus.truth.size(), minus.truth.size());
      std::size_t lensed = 0;
      for (std::size_t i = 0; i < plus.truth.size(); ++i) {
        const TruthSource &p = plus.truth[i], &m = minus.truth[i];
        ASSERT_EQ(m.x, p.x);
        ASSERT_EQ(m.y, p.y);
        ASSERT_EQ(m.beta_x, p.beta_x);
        ASSERT_EQ(m.lensing.kappa, p.lensing.kappa);
        ASSERT_EQ(m.lensing.mu, p.lensing.mu);
        ASSERT_EQ(m.flag, p.flag);
        ASSERT_EQ(m.angle, p.angle);
        ASSERT_EQ(m.profile.e1_disk, p.profile.e1_disk);
        ASSERT_EQ(m.lensing.gamma1, -p.lensing.gamma1);
        ASSERT_EQ(m.lensing.gamma2, -p.lensing.gamma2);
        const double dx = p.lensing.theta_x - 3.0, dy = p.lensing.theta_y + 2.0;
        const Tangential gp = tangential(p.lensing.g1, p.lensing.g2, dx, dy);
        const Tangential gm = tangential(m.lensing.g1, m.lensing.g2, dx, dy);
        ASSERT_EQ(gm.t, -gp.t);
        ASSERT_EQ(gm.x, -gp.x);
        if (p.drawn) {
          ASSERT_GT(gp.t, 0) << i;  // tangential shear of the halo
          ++lensed;
        }
      }
      EXPECT_GT(lensed, 200u);
      EXPECT_NE(plus.image.values(), minus.image.values());  // the flip is rendered
    }
  }
}

TEST(Twin, ShearFlipSharesTheNoiseOfThePlusMember) {
  // Both signs get the same image noise and the same renoising noise: without sources the two
  // images are identical pixel for pixel, and with sources the noise fields still are.
  const auto renderer = lsst_renderer();
  const auto model = nfw_model();
  FieldOptions o = small_field();
  o.layout.density_arcmin2 = 0;
  const FieldResult plus = simulate_field(o, model, renderer);
  ASSERT_TRUE(plus.truth.empty());
  o.shear_sign = -1;
  const FieldResult minus = simulate_field(o, model, renderer);
  EXPECT_EQ(plus.image.values(), minus.image.values());
  ASSERT_TRUE(plus.noise_image && minus.noise_image);
  EXPECT_EQ(plus.noise_image->values(), minus.noise_image->values());

  o = small_field();
  o.twin = TwinKind::kShape;
  o.rotation = 1;
  const FieldResult a = simulate_field(o, model, renderer);
  o.shear_sign = -1;
  const FieldResult b = simulate_field(o, model, renderer);
  o.noise_sigma = 0;
  const FieldResult b_noiseless = simulate_field(o, model, renderer);
  o.shear_sign = 1;
  const FieldResult a_noiseless = simulate_field(o, model, renderer);
  ASSERT_GT(a.drawn, 100u);
  EXPECT_EQ(a.noise_image->values(), b.noise_image->values());
  double largest = 0;
  for (std::size_t k = 0; k < a.image.size(); ++k) {
    const double noise_a = a.image.data()[k] - a_noiseless.image.data()[k];
    const double noise_b = b.image.data()[k] - b_noiseless.image.data()[k];
    largest = std::max(largest, std::fabs(noise_a - noise_b));
  }
  EXPECT_LT(largest, 1e-9);
  EXPECT_NE(a.image.values(), b.image.values());

  // The shape twin's rotation 1 has its own noise, as the scene twin's (keyed by rotation).
  FieldOptions first = small_field();
  first.twin = TwinKind::kShape;
  EXPECT_NE(simulate_field(first, model, renderer).noise_image->values(), a.noise_image->values());
}

TEST(Twin, ConstantShearFlipKeepsThePositionsOfPlusTheValue) {
  // Constant shear with shear_sign -1 reverses the applied shear at the +value image positions
  // (sign_digit 0 instead shears the scene with -value, positions too). No lensing: a no-op.
  const auto renderer = lsst_renderer();
  ConstantShearOptions cs;
  cs.value = 0.05;
  cs.kappa = 0.1;
  const auto model = SourceLensingModel::constant_shear(cs);
  FieldOptions o = small_field();
  o.noise_sigma = 0;
  const FieldResult plus = simulate_field(o, model, renderer);
  o.shear_sign = -1;
  const FieldResult minus = simulate_field(o, model, renderer);
  cs.sign_digit = 0;
  const FieldResult scene_minus = simulate_field(small_field(), SourceLensingModel::constant_shear(cs), renderer);
  ASSERT_GT(plus.truth.size(), 200u);
  std::size_t moved = 0;
  for (std::size_t i = 0; i < plus.truth.size(); ++i) {
    const TruthSource &p = plus.truth[i], &m = minus.truth[i];
    ASSERT_EQ(m.x, p.x);
    ASSERT_EQ(m.y, p.y);
    ASSERT_EQ(m.lensing.mu, p.lensing.mu);
    ASSERT_EQ(m.lensing.g1, -p.lensing.g1);
    ASSERT_EQ(m.lensing.g2, 0.0);
    ASSERT_EQ(m.lensing.g1, scene_minus.truth[i].lensing.g1);
    moved += scene_minus.truth[i].x != p.x;
  }
  EXPECT_GT(moved, 200u);

  FieldOptions n = small_field();
  const std::string unlensed = field_digest(simulate_field(n, SourceLensingModel::none(), renderer));
  n.shear_sign = -1;
  EXPECT_EQ(field_digest(simulate_field(n, SourceLensingModel::none(), renderer)), unlensed);
}

TEST(Twin, BadPairingsAreRefusedAndTheCardsRecordThem) {
  const auto renderer = lsst_renderer();
  for (const int sign : {0, 2, -2}) {
    FieldOptions o = small_field();
    o.shear_sign = sign;
    try {
      simulate_field(o, nfw_model(), renderer);
      FAIL() << "shear sign " << sign << " was accepted";
    } catch (const core::Error& e) {
      EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find("shear sign"), std::string::npos) << e.what();
    }
  }
  FieldOptions o = small_field();
  o.twin = static_cast<TwinKind>(7);
  EXPECT_THROW(simulate_field(o, nfw_model(), renderer), core::Error);

  o = small_field();
  io::Header h;
  describe_field(o, h);
  EXPECT_EQ(*h.get_string("TWINKIND"), "scene");
  EXPECT_EQ(*h.get_int("SHEARSIG"), 1);
  o.twin = TwinKind::kShape;
  o.shear_sign = -1;
  o.rotation = 1;
  describe_field(o, h);
  EXPECT_EQ(*h.get_string("TWINKIND"), "shape");
  EXPECT_EQ(*h.get_int("SHEARSIG"), -1);
  EXPECT_EQ(*h.get_int("ROTATION"), 1);
}

}  // namespace
}  // namespace anacal::sim
