#include <gtest/gtest.h>

#include <cmath>

#include "anacal/core/error.h"
#include "anacal/lensing/nfw.h"
#include "anacal/sim/source_lensing.h"

namespace anacal::sim {
namespace {

const lensing::NfwHalo& cluster() {  // the paper's 1e15 Msun halo at z = 0.25, sources at z = 1
  static const lensing::NfwHalo halo(1e15, 3.95, 0.25, 1.0);
  return halo;
}

TEST(ConstantShear, AppliesGammaAsShearAndMapsPositions) {
  ConstantShearOptions o;
  o.component = 2;
  o.value = 0.08;
  o.kappa = 0.05;
  o.sign_digit = 0;  // -g
  const auto m = SourceLensingModel::constant_shear(o);
  const SourceLensing s = m.apply(10.0, -4.0);
  EXPECT_EQ(s.gamma1, 0.0);
  EXPECT_EQ(s.gamma2, -0.08);
  EXPECT_DOUBLE_EQ(s.g2, -0.08 / 0.95);
  EXPECT_DOUBLE_EQ(s.mu, 1 / (0.95 * 0.95 - 0.0064));
  const double g = std::fabs(s.g2), f = std::sqrt(s.mu / (1 - g * g));
  EXPECT_NEAR(s.theta_x, f * (10.0 + s.g2 * -4.0), 1e-12);
  EXPECT_NEAR(s.theta_y, f * (s.g2 * 10.0 - 4.0), 1e-12);
  o.sign_digit = 2;
  EXPECT_EQ(SourceLensingModel::constant_shear(o).apply(1, 1).g2, 0.0);
  o.component = 3;
  EXPECT_THROW(SourceLensingModel::constant_shear(o), core::Error);
}

TEST(NfwExact, SolvesTheLensEquationAndEvaluatesAtTheImage) {
  const auto& lens = cluster().lens();
  const auto m = SourceLensingModel::nfw(lens, LensMode::kNfwExact, {});
  // docs/design/simulation.md §3.1: beta = 10 / 30 / 60" -> theta = 22.44 / 47.29 / 80.11".
  const double betas[] = {10, 30, 60}, thetas[] = {22.44, 47.29, 80.11};
  for (int i = 0; i < 3; ++i) {
    const SourceLensing s = m.apply(0.0, betas[i]);  // on the +y axis
    EXPECT_NEAR(s.theta_y, thetas[i], 0.006);
    EXPECT_NEAR(s.theta_x, 0.0, 1e-12);
    EXPECT_TRUE(s.solved);
    const lensing::LensingValues v = lens.at(s.theta_x, s.theta_y);
    EXPECT_DOUBLE_EQ(s.kappa, v.kappa);
    // Lens equation residual.
    EXPECT_NEAR(s.theta_y - v.alpha_y, betas[i], 1e-10);
    // Tangential shear on the y axis (phi = 90 deg): gamma1 = +gamma_t, g_T > 0.
    EXPECT_GT(s.gamma1, 0.0);
    EXPECT_NEAR(s.mu, 1 / ((1 - s.kappa) * (1 - s.kappa) - s.gamma1 * s.gamma1 - s.gamma2 * s.gamma2), 1e-12);
  }
}

TEST(NfwExact, SourceOnTheAxisIsDroppedAndShearIsClipped) {
  const auto m = SourceLensingModel::nfw(cluster().lens(), LensMode::kNfwExact, {});
  EXPECT_EQ(m.apply(0.0, 0.0).drop, DropReason::kNoPrimaryImage);
  // Just outside the tangential critical curve |g| -> 1: clipped to 0.95 keeping kappa.
  const SourceLensing s = m.apply(1e-3, 0.0);
  EXPECT_EQ(s.drop, DropReason::kDrawn);
  EXPECT_NEAR(std::hypot(s.g1, s.g2), 0.95, 1e-12);
  EXPECT_GT(s.mu, 1.0);
}

TEST(NfwXlens, LeavesSourcesOutsideTheWindowUndeflected) {
  const auto& lens = cluster().lens();
  const auto m = SourceLensingModel::nfw(lens, LensMode::kNfwXlens, {});
  const SourceLensing inside = m.apply(10.0, 0.0);  // image at 22.44" < 25"
  EXPECT_TRUE(inside.solved);
  EXPECT_NEAR(inside.theta_x, 22.44, 0.006);
  const SourceLensing outside = m.apply(15.0, 0.0);  // true image at 29.15": outside the box
  EXPECT_FALSE(outside.solved);
  EXPECT_EQ(outside.theta_x, 15.0);
  EXPECT_DOUBLE_EQ(outside.kappa, lens.at(15.0, 0.0).kappa);
}

TEST(NfwNoKappa, ShearOnlyWithXlensMagnification) {
  NfwLensingOptions o;
  o.no_kappa = true;
  const auto m = SourceLensingModel::nfw(cluster().lens(), LensMode::kNfwExact, o);
  const SourceLensing s = m.apply(0.0, 60.0);
  EXPECT_EQ(s.kappa, 0.0);
  EXPECT_DOUBLE_EQ(s.g1, s.gamma1);
  EXPECT_DOUBLE_EQ(s.mu, 1 / (1 - s.gamma1 * s.gamma1 - s.gamma2 * s.gamma2));
}

TEST(NfwOffCentre, HaloCentreOffsetsEverything) {
  NfwLensingOptions o;
  o.centre_x = 100;
  o.centre_y = -50;
  const auto m = SourceLensingModel::nfw(cluster().lens(), LensMode::kNfwExact, o);
  const SourceLensing s = m.apply(100.0, -20.0);  // 30" above the halo
  EXPECT_NEAR(s.theta_x, 100.0, 1e-12);
  EXPECT_NEAR(s.theta_y + 50.0, 47.29, 0.006);
  EXPECT_EQ(m.rotation_centre_x(), 100.0);
}

TEST(Rotation, QuarterTurnsAreCounterClockwise) {
  double x = 3, y = 1;
  rotate_quarter_turns(x, y, 1, 1, 1);
  EXPECT_DOUBLE_EQ(x, 1.0);
  EXPECT_DOUBLE_EQ(y, 3.0);
  rotate_quarter_turns(x, y, 1, 1, 3);
  EXPECT_DOUBLE_EQ(x, 3.0);
  EXPECT_DOUBLE_EQ(y, 1.0);
}

}  // namespace
}  // namespace anacal::sim
