// HaloCosmology split by concern: the background, the growth factor, the power spectrum and the
// σ(R) table are types of their own, usable without the whole. Protects: a part built alone gives
// the numbers HaloCosmology gives (to the bit, as the composition is just the parts), each part
// checks its parameters, and what exists only in colossus mode says so.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "anacal/core/error.h"
#include "anacal/halo/background.h"
#include "anacal/halo/growth.h"
#include "anacal/halo/linear_power.h"
#include "anacal/halo/power_spectrum.h"
#include "anacal/halo/sigma_table.h"

namespace anacal::halo {
namespace {

TEST(CosmologyParts, EachPartAloneAgreesWithTheWhole) {
  for (const auto interpolation : {SigmaInterpolation::kColossusSpline, SigmaInterpolation::kAccurate}) {
    HaloCosmologyParams p = HaloCosmologyParams::colossus_planck18();
    p.sigma_interpolation = interpolation;
    const HaloCosmology whole(p);
    const Background background(p);
    const auto growth = std::make_shared<const GrowthFactor>(p, background);
    const auto power = std::make_shared<const LinearPowerSpectrum>(p);
    const SigmaTable sigma(p, power, growth);
    EXPECT_EQ(background.omega_r0(), whole.omega_r0());
    EXPECT_EQ(power->norm(), whole.power_norm());
    for (double z : {0.0, 0.35, 1.2}) {
      EXPECT_EQ(background.efunc(z), whole.efunc(z));
      EXPECT_EQ(background.comoving_distance_mpc_h(z), whole.comoving_distance_mpc_h(z));
      EXPECT_EQ(background.density_threshold_h2(z, "vir"), whole.density_threshold_h2(z, "vir"));
      EXPECT_EQ(growth->growth_factor(z), whole.growth_factor(z));
      EXPECT_EQ(growth->growth_alpha_eff(z), whole.growth_alpha_eff(z));
      for (double r : {0.05, 2.0, 11.0}) EXPECT_EQ(sigma.sigma(r, z), whole.sigma(r, z));
      const double d = growth->growth_factor(z);
      EXPECT_EQ(power->norm() * power->transfer(0.2) * power->transfer(0.2) * std::pow(0.2, p.n_s) * d * d,
                whole.power_linear(0.2, z));
    }
    EXPECT_EQ(sigma.radius_of_sigma_mpc_h(1.3, 0.4), whole.radius_of_sigma_mpc_h(1.3, 0.4));
    EXPECT_EQ(background.lagrangian_radius_mpc_h(1e14), whole.lagrangian_radius_mpc_h(1e14));
    // The accessors reach the whole's own parts.
    EXPECT_EQ(whole.sigma_table().sigma(3.0), whole.sigma(3.0));
  }
}

TEST(CosmologyParts, EachPartChecksItsParameters) {
  HaloCosmologyParams bad = HaloCosmologyParams::colossus_planck18();
  bad.h = -1;
  const auto expect_invalid_h = [](auto&& build) {
    try {
      build();
      ADD_FAILURE() << "accepted h = -1";
    } catch (const core::Error& e) {
      EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find("halo cosmology h"), std::string::npos) << e.what();
    }
  };
  expect_invalid_h([&] { Background b(bad); });
  expect_invalid_h([&] { LinearPowerSpectrum ps(bad); });
  expect_invalid_h([&] { HaloCosmology c(bad); });
  const Background good(HaloCosmologyParams::colossus_planck18());
  expect_invalid_h([&] { GrowthFactor g(bad, good); });

  HaloCosmologyParams accurate = HaloCosmologyParams::colossus_planck18();
  accurate.sigma_interpolation = SigmaInterpolation::kAccurate;
  const LinearPowerSpectrum power(accurate);
  try {
    (void)power.colossus_table_shape(0.1);
    ADD_FAILURE() << "colossus' P(k) table outside colossus mode";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInternal);
  }
  EXPECT_THROW(SigmaTable(accurate, nullptr, nullptr), core::Error);
}

}  // namespace
}  // namespace anacal::halo
