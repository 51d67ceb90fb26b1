#include "anacal/halo/concentration.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "anacal/core/error.h"
#include "anacal/halo/concentration_relation.h"
#include "anacal/lensing/paper_table.h"
#include "csv_reader.h"

namespace anacal::halo {
namespace {

using testing::lensing_reference;
using testing::read_csv;

const HaloCosmology& planck18() {
  static const HaloCosmology c;
  return c;
}

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

TEST(Ishiyama21, ColossusGridZ025) {
  const auto t = read_csv(lensing_reference("colossus_ishiyama21_c200c_grid_z0.25.csv"), false);
  ASSERT_EQ(t.rows.size(), 81u);
  double worst = 0;
  for (const auto& row : t.rows) {
    const double c = ishiyama21_concentration(planck18(), row[0], 0.25);
    worst = std::max(worst, rel(c, row[1]));
    EXPECT_NEAR(c, row[1], 2e-3 * row[1]) << row[0];
  }
  std::printf("ishiyama21 grid worst rel %.2e\n", worst);
  EXPECT_LT(worst, 1e-6);  // what we measure: 2.4e-8 (colossus' numerics reproduced); contract 2e-3
}

TEST(Ishiyama21, ColossusTableMassesAndIntermediates) {
  const auto t = read_csv(lensing_reference("colossus_ishiyama21_concentration.csv"));
  const double h = planck18().h();
  double worst = 0, worst_neff = 0, worst_vir = 0, worst_phys = 0;
  for (const auto& row : t.rows) {
    const double m = row[t.index("M_table")];
    const Ishiyama21Result r = ishiyama21(planck18(), m, 0.25);
    worst = std::max(worst, rel(r.concentration, row[t.index("c200c_asMsunh")]));
    worst_neff = std::max(worst_neff, std::abs(r.n_eff - row[t.index("n_eff_asMsunh")]));
    EXPECT_NEAR(r.nu, row[t.index("nu_asMsunh")], 1e-4 * r.nu);
    EXPECT_NEAR(r.n_eff, row[t.index("n_eff_asMsunh")], 1e-6);
    EXPECT_NEAR(r.alpha_eff, row[t.index("alpha_eff")], 1e-6);
    EXPECT_NEAR(r.r_lagrangian_mpc_h, row[t.index("R_L_Mpc_h_asMsunh")], 1e-6 * r.r_lagrangian_mpc_h);
    EXPECT_NEAR(r.sigma, row[t.index("sigma_RL_z_asMsunh")], 1e-4 * r.sigma);
    EXPECT_NEAR(r.concentration, row[t.index("c200c_asMsunh")], 2e-3 * r.concentration);
    // Msun -> Msun/h reading, and the virial definition.
    const double c_phys = ishiyama21_concentration(planck18(), m * h, 0.25);
    worst_phys = std::max(worst_phys, rel(c_phys, row[t.index("c200c_MsunToMsunh")]));
    EXPECT_NEAR(c_phys, row[t.index("c200c_MsunToMsunh")], 2e-3 * c_phys);
    const double c_vir = ishiyama21_concentration(planck18(), m, 0.25, MassDefinition::kVir);
    worst_vir = std::max(worst_vir, rel(c_vir, row[t.index("cvir_asMsunh")]));
    EXPECT_NEAR(c_vir, row[t.index("cvir_asMsunh")], 2e-3 * c_vir);
  }
  std::printf("ishiyama21 Table masses: c200c worst rel %.2e, M*h %.2e, cvir %.2e, n_eff worst abs %.2e\n", worst,
              worst_phys, worst_vir, worst_neff);
  EXPECT_LT(std::max({worst, worst_phys, worst_vir}), 1e-6);
}

const HaloCosmology& planck18_accurate() {
  static const HaloCosmology c([] {
    HaloCosmologyParams p = HaloCosmologyParams::colossus_planck18();
    p.sigma_interpolation = SigmaInterpolation::kAccurate;
    return p;
  }());
  return c;
}

// The accurate mode solves the equation directly; colossus' c(G, n) table agrees with that to ~1e-5.
TEST(Ishiyama21, SolvesItsOwnEquation) {
  const Ishiyama21Result r = ishiyama21(planck18_accurate(), 3e14, 0.5);
  const Ishiyama21Params q = ishiyama21_params(MassDefinition::k200c);
  const double a_n = q.a0 * (1 + q.a1 * (r.n_eff + 3)), b_n = q.b0 * (1 + q.b1 * (r.n_eff + 3));
  const double mu = std::log1p(r.c_tilde) - r.c_tilde / (1 + r.c_tilde);
  EXPECT_NEAR(r.c_tilde / std::pow(mu, (5 + r.n_eff) / 6), a_n / r.nu * (1 + r.nu * r.nu / b_n), 1e-10);
  EXPECT_NEAR(r.concentration, (1 - q.c_alpha * (1 - r.alpha_eff)) * r.c_tilde, 1e-12);
  double worst = 0;
  for (double m : {1e12, 1e13, 1e14, 1e15, 3e15}) {
    const Ishiyama21Result a = ishiyama21(planck18_accurate(), m, 0.25), c = ishiyama21(planck18(), m, 0.25);
    const double mu_c = std::log1p(c.c_tilde) - c.c_tilde / (1 + c.c_tilde);
    const double a_n = q.a0 * (1 + q.a1 * (c.n_eff + 3)), b_n = q.b0 * (1 + q.b1 * (c.n_eff + 3));
    worst = std::max(worst, rel(c.c_tilde / std::pow(mu_c, (5 + c.n_eff) / 6), a_n / c.nu * (1 + c.nu * c.nu / b_n)));
    EXPECT_NEAR(a.concentration, c.concentration, 2e-3 * c.concentration) << m;  // different σ numerics too
  }
  EXPECT_LT(worst, 1e-4);  // the table's own inversion error
  // Lower concentrations at higher z for cluster masses (ν grows).
  EXPECT_LT(ishiyama21_concentration(planck18(), 1e14, 1.0), ishiyama21_concentration(planck18(), 1e14, 0.0));
}

TEST(Ishiyama21, MassDefinitionsAndUnits) {
  EXPECT_EQ(parse_mass_definition("200c"), MassDefinition::k200c);
  EXPECT_EQ(parse_mass_definition("500c"), MassDefinition::k500c);
  EXPECT_EQ(parse_mass_definition("vir"), MassDefinition::kVir);
  EXPECT_THROW(parse_mass_definition("200m"), core::Error);
  EXPECT_THROW(parse_mass_definition(""), core::Error);
  EXPECT_EQ(parse_mass_unit("msun"), MassUnit::kMsun);
  EXPECT_EQ(parse_mass_unit("msun/h"), MassUnit::kMsunOverH);
  EXPECT_THROW(parse_mass_unit("kg"), core::Error);
  // c500c < c200c < cvir for the same numerical mass is not a theorem, but the inner overdensity
  // gives the smaller radius and so the smaller concentration.
  EXPECT_LT(ishiyama21_concentration(planck18(), 1e14, 0.25, MassDefinition::k500c),
            ishiyama21_concentration(planck18(), 1e14, 0.25, MassDefinition::k200c));
}

TEST(Ishiyama21, BadInputs) {
  EXPECT_THROW(ishiyama21(planck18(), 0.0, 0.25), core::Error);
  EXPECT_THROW(ishiyama21(planck18(), -1e14, 0.25), core::Error);
  EXPECT_THROW(ishiyama21(planck18(), 1e14, -0.1), core::Error);
  EXPECT_THROW(ishiyama21(planck18(), std::nan(""), 0.25), core::Error);
  EXPECT_THROW(ishiyama21(planck18(), 1e14, std::nan("")), core::Error);
  try {
    ishiyama21(planck18(), -1.0, 0.25);
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("mass"), std::string::npos);
  }
}

TEST(ConcentrationRelation, TableIsInterpolatedInLnM) {
  for (const auto& h : lensing::kPaperTable)
    EXPECT_DOUBLE_EQ(concentration_relation(h.m200c_msun, 0.25, ConcentrationRelation::kTable), h.c200c);
  const double mid = std::sqrt(1e14 * 2e14);
  EXPECT_NEAR(concentration_relation(mid, 0.25, ConcentrationRelation::kTable), 0.5 * (4.25 + 4.02), 1e-12);
  EXPECT_DOUBLE_EQ(concentration_relation(1e13, 0.25, ConcentrationRelation::kTable), 4.25);
  EXPECT_DOUBLE_EQ(concentration_relation(1e16, 0.25, ConcentrationRelation::kTable), 3.95);
  EXPECT_THROW(concentration_relation(1e14, 0.3, ConcentrationRelation::kTable), core::Error);
}

TEST(ConcentrationRelation, Ishiyama21Readings) {
  // As given: the Table's high-mass rows to 0.01 (docs/design/lensing.md §4.2).
  for (double m : {8e14, 8.5e14, 9e14, 9.5e14, 1e15})
    EXPECT_NEAR(concentration_relation(m, 0.25, ConcentrationRelation::kIshiyama21AsGiven),
                *lensing::paper_table_concentration(m), 0.012);
  EXPECT_NEAR(concentration_relation(1e14, 0.25, ConcentrationRelation::kIshiyama21AsGiven), 4.1732711, 2e-3 * 4.17);
  EXPECT_NEAR(concentration_relation(1e14, 0.25, ConcentrationRelation::kIshiyama21), 4.3252514, 2e-3 * 4.33);
  EXPECT_EQ(parse_concentration_relation("table"), ConcentrationRelation::kTable);
  EXPECT_EQ(parse_concentration_relation("ishiyama21"), ConcentrationRelation::kIshiyama21AsGiven);
  EXPECT_EQ(parse_concentration_relation("ishiyama21-physical"), ConcentrationRelation::kIshiyama21);
  EXPECT_EQ(to_string(ConcentrationRelation::kTable), "table");
  EXPECT_THROW(parse_concentration_relation("duffy08"), core::Error);
  EXPECT_THROW(concentration_relation(0.0, 0.25, ConcentrationRelation::kIshiyama21), core::Error);
  EXPECT_THROW(concentration_relation(1e14, -1.0, ConcentrationRelation::kIshiyama21), core::Error);
}

}  // namespace
}  // namespace anacal::halo
