#include "anacal/cosmology/cosmology.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "anacal/core/error.h"
#include "reference_csv.h"

namespace anacal::cosmology {
namespace {

using anacal::testing::CsvTable;
using anacal::testing::lensing_reference;
using anacal::testing::rel_diff;
using anacal::testing::WorstError;

nlohmann::json cosmology_facts() {
  std::ifstream in(lensing_reference("cosmology_facts.json"));
  return nlohmann::json::parse(in);
}

TEST(Cosmology, Planck18DensitiesAreAstropys) {
  const Cosmology c = Cosmology::planck18();
  const nlohmann::json p18 = cosmology_facts()["planck18"];
  EXPECT_EQ(c.name(), "planck18");
  EXPECT_NEAR(c.omega_gamma0(), p18["Ogamma0"].get<double>(), 1e-15 * 5.4e-5);
  EXPECT_NEAR(c.omega_nu0(), p18["Onu0"].get<double>(), 1e-14 * 1.4e-3);
  EXPECT_NEAR(c.omega_lambda0(), p18["Ode0"].get<double>(), 1e-15);
  EXPECT_EQ(c.omega_m0(), p18["Om0"].get<double>());
  EXPECT_EQ(c.options().omega_b0, p18["Ob0"].get<double>());
  EXPECT_EQ(c.options().t_cmb0, p18["Tcmb0"].get<double>());
  EXPECT_EQ(c.options().n_eff, p18["Neff"].get<double>());
  EXPECT_EQ(c.options().m_nu_ev, p18["m_nu_eV"].get<std::vector<double>>());
  // Flat by construction, and E(0) = 1.
  EXPECT_NEAR(c.omega_m0() + c.omega_gamma0() + c.omega_nu0() + c.omega_lambda0(), 1.0, 1e-15);
  EXPECT_NEAR(c.efunc(0.0), 1.0, 1e-15);
}

TEST(Cosmology, MassiveNeutrinoBecomesMatterLikeAtLowRedshift) {
  // The 0.06 eV species is non-relativistic today: its share of r_ν exceeds a massless one's, and
  // at very high z it tends to the massless value 0.2271 · Neff/3.
  const Cosmology c = Cosmology::planck18();
  const double massless_share = 0.22710731766 * 3.046 / 3.0;
  EXPECT_GT(c.nu_relative_density(0.0), 3.0 * massless_share);
  EXPECT_NEAR(c.nu_relative_density(1e7), 3.0 * massless_share, 1e-6);
  EXPECT_GT(c.nu_relative_density(0.0), c.nu_relative_density(1.0));

  Cosmology::Options massless;
  massless.m_nu_ev = {0, 0, 0};
  const Cosmology m(massless);
  EXPECT_NEAR(m.omega_nu0(), 0.22710731766 * 3.046 * m.omega_gamma0(), 1e-20);
  EXPECT_DOUBLE_EQ(m.nu_relative_density(0.3), m.nu_relative_density(3.0));

  Cosmology::Options no_radiation;
  no_radiation.t_cmb0 = 0;
  const Cosmology n(no_radiation);
  EXPECT_EQ(n.omega_gamma0(), 0.0);
  EXPECT_EQ(n.omega_nu0(), 0.0);
  EXPECT_DOUBLE_EQ(n.omega_lambda0(), 1.0 - 0.30966);
  EXPECT_DOUBLE_EQ(n.efunc(1.0), std::sqrt(0.30966 * 8 + (1 - 0.30966)));
}

TEST(Cosmology, EveryReferenceDistanceRow) {
  const CsvTable table(lensing_reference("distances_sigma_crit.csv"));
  ASSERT_EQ(table.rows().size(), 27u);
  WorstError dist("distances vs astropy"), sigma("Sigma_crit (both constant sets)"), rho("rho_crit");
  for (const auto& r : table.rows()) {
    const Cosmology c = Cosmology::named(r.str("cosmology"));
    const double zl = r.num("z_l"), zs = r.num("z_s");
    const std::string where = r.str("cosmology") + " " + r.str("z_l") + "->" + r.str("z_s");
    const LensingDistances d = lensing_distances(c, zl, zs);
    const LensingDistances dl = lensing_distances(c, zl, zs, ConstantSet::kLenstronomy);
    const std::pair<double, double> checks[] = {
        {d.d_l_mpc, r.num("D_l_Mpc")},
        {d.d_s_mpc, r.num("D_s_Mpc")},
        {d.d_ls_mpc, r.num("D_ls_Mpc")},
        {c.comoving_distance(zl), r.num("chi_l_Mpc")},
        {c.comoving_distance(zs), r.num("chi_s_Mpc")},
        {c.efunc(zl), r.num("E_zl")},
        {c.mpc_per_arcsec(zl) * 1e3, r.num("kpc_per_arcsec_at_zl")},
    };
    for (const auto& [ours, ref] : checks) {
      EXPECT_LT(rel_diff(ours, ref), 1e-8) << where << ": " << ours << " vs " << ref;
      dist.add(rel_diff(ours, ref), where);
    }
    // D_ls by integration z_l -> z_s equals the flat-space difference (χ_s − χ_l)/(1 + z_s).
    EXPECT_NEAR(d.d_ls_mpc, (c.comoving_distance(zs) - c.comoving_distance(zl)) / (1 + zs), 1e-11 * d.d_ls_mpc);
    const std::pair<double, double> sig[] = {
        {d.sigma_crit_msun_mpc2, r.num("Sigma_crit_Msun_Mpc2_astropy_const")},
        {d.sigma_crit_msun_mpc2 / 1e12, r.num("Sigma_crit_Msun_pc2_astropy_const")},
        {dl.sigma_crit_msun_mpc2, r.num("Sigma_crit_Msun_Mpc2_lenstronomy")},
    };
    for (const auto& [ours, ref] : sig) {
      EXPECT_LT(rel_diff(ours, ref), 1e-8) << where << ": " << ours << " vs " << ref;
      sigma.add(rel_diff(ours, ref), where);
    }
    const double rho_a = c.critical_density(zl), rho_l = c.critical_density(zl, ConstantSet::kLenstronomy);
    EXPECT_LT(rel_diff(rho_a, r.num("rho_crit_zl_Msun_Mpc3_astropy")), 1e-8) << where;
    EXPECT_LT(rel_diff(rho_l, r.num("rho_crit_zl_Msun_Mpc3_lenstronomy")), 1e-8) << where;
    rho.add(rel_diff(rho_a, r.num("rho_crit_zl_Msun_Mpc3_astropy")), where + " astropy");
    rho.add(rel_diff(rho_l, r.num("rho_crit_zl_Msun_Mpc3_lenstronomy")), where + " lenstronomy");
  }
}

TEST(Cosmology, SpecReferenceValuesAtQuarterRedshift) {
  // docs/design/lensing.md §1.3, Planck18, z_l = 0.25, z_s = 1.
  const Cosmology c = Cosmology::planck18();
  const LensingDistances d = lensing_distances(c, 0.25, 1.0);
  EXPECT_NEAR(d.d_l_mpc, 832.70183, 1e-5);
  EXPECT_NEAR(d.d_s_mpc, 1697.81724, 1e-5);
  EXPECT_NEAR(d.d_ls_mpc, 1177.37859, 1e-5);
  EXPECT_NEAR(c.comoving_distance(0.25), 1040.87729, 1e-5);
  EXPECT_NEAR(c.efunc(0.25), 1.1386865, 1e-7);
  EXPECT_NEAR(d.sigma_crit_msun_mpc2 / 1e15, 2.8797563, 1e-7);
  EXPECT_NEAR(lensing_distances(c, 0.25, 1.0, ConstantSet::kLenstronomy).sigma_crit_msun_mpc2 / 1e15, 2.8789556, 1e-7);

  const nlohmann::json facts = cosmology_facts();
  EXPECT_LT(rel_diff(c.mpc_per_arcsec(0.25), facts["arcsec_to_Mpc_at_z025_planck18"].get<double>()), 1e-12);
  const auto in_mpc = facts["theta_15_495_arcsec_in_Mpc_z025"].get<std::vector<double>>();
  const double thetas[] = {15, 47, 495};
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(rel_diff(c.arcsec_to_mpc(thetas[i], 0.25), in_mpc[i]), 1e-12) << thetas[i];
    EXPECT_NEAR(c.mpc_to_arcsec(in_mpc[i], 0.25), thetas[i], 1e-10);
  }
}

TEST(Constants, BothSetsAsTheReferenceGivesThem) {
  const nlohmann::json facts = cosmology_facts();
  const PhysicalConstants& a = constants(ConstantSet::kCodata2018);
  const PhysicalConstants& l = constants(ConstantSet::kLenstronomy);
  const auto& fa = facts["astropy_constants"];
  const auto& fl = facts["lenstronomy_constants"];
  EXPECT_EQ(a.G, fa["G"].get<double>());
  EXPECT_EQ(a.c, fa["c"].get<double>());
  EXPECT_EQ(a.m_sun, fa["M_sun"].get<double>());
  EXPECT_EQ(a.mpc, fa["Mpc"].get<double>());
  EXPECT_EQ(l.G, fl["G"].get<double>());
  EXPECT_EQ(l.c, fl["c"].get<double>());
  EXPECT_EQ(l.m_sun, fl["M_sun"].get<double>());  // 1.9891 * 10**30 as Python evaluates it
  EXPECT_EQ(l.mpc, fl["Mpc"].get<double>());
  EXPECT_EQ(l.arcsec, fl["arcsec"].get<double>());
  EXPECT_LT(rel_diff(c2_over_4pi_g(ConstantSet::kCodata2018), facts["c2_over_4piG_Msun_per_Mpc_astropy"].get<double>()), 1e-15);
  EXPECT_LT(rel_diff(c2_over_4pi_g(ConstantSet::kLenstronomy), facts["c2_over_4piG_Msun_per_Mpc_lenstronomy"].get<double>()), 1e-15);
  EXPECT_EQ(l.rho_crit_h2, 2.77536627e11);
  EXPECT_LT(rel_diff(a.rho_crit_h2, 2.77536627e11), 1e-8);  // the hard-coded value is CODATA-like
}

TEST(Constants, NamesParseAndPrint) {
  EXPECT_EQ(parse_constant_set("codata"), ConstantSet::kCodata2018);
  EXPECT_EQ(parse_constant_set("codata2018"), ConstantSet::kCodata2018);
  EXPECT_EQ(parse_constant_set("astropy"), ConstantSet::kCodata2018);
  EXPECT_EQ(parse_constant_set("lenstronomy"), ConstantSet::kLenstronomy);
  EXPECT_EQ(to_string(ConstantSet::kLenstronomy), "lenstronomy");
  EXPECT_EQ(to_string(ConstantSet::kCodata2018), "codata2018");
  try {
    parse_constant_set("iau", "--constants");
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("--constants"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("iau"), std::string::npos) << e.what();
  }
}

TEST(Cosmology, DistancesAreConsistent) {
  const Cosmology c = Cosmology::planck18();
  EXPECT_EQ(c.comoving_distance(0.0), 0.0);
  // Additivity of the comoving integral and the low-z limit χ ≈ (c/H0) z.
  EXPECT_NEAR(c.comoving_distance(0.0, 0.7) + c.comoving_distance(0.7, 2.0), c.comoving_distance(2.0), 1e-10);
  EXPECT_NEAR(c.comoving_distance(1e-6) / (c.hubble_distance() * 1e-6), 1.0, 1e-6);
  EXPECT_DOUBLE_EQ(c.hubble_distance(), 299792.458 / 67.66);
  // High redshift: radiation matters, and the integral still converges.
  EXPECT_GT(c.comoving_distance(1100.0), 13000.0);
  EXPECT_LT(c.comoving_distance(1100.0), 15000.0);
  EXPECT_NEAR(c.angular_diameter_distance(0.25, 1.0) * 2.0, c.comoving_distance(0.25, 1.0), 1e-9);
}

TEST(Cosmology, BadParametersAreRejectedByName) {
  auto expect_invalid = [](const Cosmology::Options& o, const std::string& name) {
    try {
      Cosmology c(o);
      FAIL() << "accepted " << name;
    } catch (const core::Error& e) {
      EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  Cosmology::Options o;
  o.h0 = 0;
  expect_invalid(o, "h0");
  o = {};
  o.omega_m0 = 1.2;
  expect_invalid(o, "omega_m0");
  o = {};
  o.omega_m0 = std::nan("");
  expect_invalid(o, "omega_m0");
  o = {};
  o.omega_b0 = 0.5;
  expect_invalid(o, "omega_b0");
  o = {};
  o.t_cmb0 = -1;
  expect_invalid(o, "t_cmb0");
  o = {};
  o.m_nu_ev = {0.06};
  expect_invalid(o, "m_nu_ev");
  o = {};
  o.m_nu_ev = {0, 0, -0.1};
  expect_invalid(o, "m_nu_ev");
  o = {};
  o.n_eff = -1;
  expect_invalid(o, "n_eff");
  EXPECT_THROW(Cosmology::named("wmap9"), core::Error);

  const Cosmology c = Cosmology::planck18();
  EXPECT_THROW(c.comoving_distance(-0.1), core::Error);
  EXPECT_THROW(c.comoving_distance(std::nan("")), core::Error);
  EXPECT_THROW(c.comoving_distance(1.0, 0.5), core::Error);
  EXPECT_THROW(lensing_distances(c, 0.0, 1.0), core::Error);
  EXPECT_THROW(lensing_distances(c, 1.0, 1.0), core::Error);
  EXPECT_THROW(lensing_distances(c, 0.5, std::numeric_limits<double>::infinity()), core::Error);
  try {
    lensing_distances(c, 0.5, 0.3);
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("z_source"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace anacal::cosmology
