#include "anacal/lensing/nfw.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <numbers>

#include "../cosmology/reference_csv.h"
#include "anacal/core/error.h"
#include "anacal/cosmology/integrate.h"
#include "anacal/lensing/nfw_functions.h"

namespace anacal::lensing {
namespace {

using anacal::testing::CsvTable;
using anacal::testing::lensing_reference;
using anacal::testing::rel_diff;
using anacal::testing::WorstError;
using cosmology::ConstantSet;
using cosmology::Cosmology;

constexpr double kZl = 0.25, kZs = 1.0;

// Relative difference, with components that vanish by symmetry compared absolutely against the
// row's shear scale (lenstronomy leaves ~1e-17 there).
double diff(double ours, double ref, double scale) {
  if (std::abs(ref) < 1e-14 * scale) return std::abs(ours - ref) / scale;
  return rel_diff(ours, ref);
}

TEST(NfwHalo, EveryReferenceHaloParameterRow) {
  const CsvTable table(lensing_reference("nfw_halo_params.csv"));
  ASSERT_EQ(table.rows().size(), 9u);
  WorstError worst("halo params vs lenstronomy"), worst_codata("halo params, astropy constants");
  for (const auto& r : table.rows()) {
    const NfwHalo halo(r.num("M200c_Msun"), r.num("c200c"), kZl, kZs);
    const NfwHaloParams& p = halo.params();
    const std::string where = "M " + r.str("M200c_Msun");
    const std::pair<double, const char*> checks[] = {
        {p.theta_s_arcsec, "Rs_arcsec"},      {p.alpha_rs_arcsec, "alpha_Rs_arcsec"},
        {p.rs_mpc, "rs_Mpc"},                 {p.r200_mpc, "r200c_Mpc"},
        {p.rho_s_msun_mpc3, "rho_s_Msun_Mpc3"}, {p.theta200_arcsec, "theta200_arcsec"},
        {p.kappa_s, "kappa_s"},               {p.sigma_crit_msun_mpc2, "Sigma_crit_Msun_Mpc2"},
        {halo.lens().alpha_rs(), "alpha_Rs_arcsec"}, {halo.lens().theta_s(), "mine_Rs_arcsec"},
    };
    for (const auto& [ours, column] : checks) {
      EXPECT_LT(rel_diff(ours, r.num(column)), 1e-10) << where << " " << column << ": " << ours;
      worst.add(rel_diff(ours, r.num(column)), where + " " + column);
    }
    const NfwHalo codata(r.num("M200c_Msun"), r.num("c200c"), kZl, kZs, Cosmology::planck18(), ConstantSet::kCodata2018);
    for (const auto& [ours, column] : {std::pair{codata.params().alpha_rs_arcsec, "mineAstropyConst_alpha_Rs_arcsec"},
                                       std::pair{codata.params().theta_s_arcsec, "mineAstropyConst_Rs_arcsec"}}) {
      EXPECT_LT(rel_diff(ours, r.num(column)), 1e-10) << where << " " << column;
      worst_codata.add(rel_diff(ours, r.num(column)), where + " " + column);
    }
    // The 3-D mass inside r200 is the input mass, and the mean density there is 200 ρ_crit.
    const double c = p.concentration;
    const double m3d = 4 * std::numbers::pi * p.rho_s_msun_mpc3 * std::pow(p.rs_mpc, 3) * (std::log1p(c) - c / (1 + c));
    EXPECT_LT(rel_diff(m3d, p.m200c_msun), 1e-14) << where;
    EXPECT_LT(rel_diff(p.m200c_msun / (4.0 / 3.0 * std::numbers::pi * std::pow(p.r200_mpc, 3)), 200 * p.rho_crit_msun_mpc3), 1e-14);
  }
}

TEST(NfwHalo, SpecExampleHalo) {
  // docs/design/lensing.md §2.3, 1e15 Msun, c = 3.95, z 0.25 -> 1, lenstronomy constants.
  const NfwHaloParams p = NfwHalo(1e15, 3.95, kZl, kZs).params();
  EXPECT_NEAR(p.theta_s_arcsec, 121.348597, 1e-6);
  EXPECT_NEAR(p.alpha_rs_arcsec, 21.405639, 1e-6);
  EXPECT_NEAR(p.rs_mpc, 0.489891, 1e-6);
  EXPECT_NEAR(p.r200_mpc, 1.935068, 1e-6);
  EXPECT_NEAR(p.theta200_arcsec, 479.33, 0.005);
  EXPECT_NEAR(p.rho_s_msun_mpc3 / 1e14, 8.445768, 1e-6);
  EXPECT_NEAR(p.kappa_s, 0.143715, 1e-6);
  EXPECT_EQ(p.constants, ConstantSet::kLenstronomy);
}

TEST(NfwLens, EveryReferenceProfileRow) {
  const CsvTable table(lensing_reference("nfw_profiles_lenstronomy.csv"));
  ASSERT_EQ(table.rows().size(), 48u);
  WorstError worst("NFW profiles vs lenstronomy (all columns)"), worst_mine("NFW vs the independent implementation"),
      worst_codata("g_T with astropy constants");
  for (const auto& r : table.rows()) {
    const double mass = r.num("M200c_Msun"), c = r.num("c200c");
    const NfwHalo halo(mass, c, kZl, kZs);
    const NfwHalo codata(mass, c, kZl, kZs, Cosmology::planck18(), ConstantSet::kCodata2018);
    const double theta = r.num("theta_arcsec"), phi = r.num("phi_deg") * std::numbers::pi / 180.0;
    const double x = theta * std::cos(phi), y = theta * std::sin(phi);
    const LensingValues v = halo.lens().at(x, y);
    const RadialLensing rad = halo.lens().radial(theta);
    const double cos2 = std::cos(2 * phi), sin2 = std::sin(2 * phi);
    const double gamma_t = -(v.gamma1 * cos2 + v.gamma2 * sin2), gamma_x = v.gamma1 * sin2 - v.gamma2 * cos2;
    const double g_t = -(v.g1 * cos2 + v.g2 * sin2);
    const double scale = std::abs(r.num("gamma_T"));
    const std::string where = "M " + r.str("M200c_Msun") + " theta " + r.str("theta_arcsec") + " phi " + r.str("phi_deg");
    const std::pair<double, const char*> checks[] = {
        {v.kappa, "kappa"},     {v.gamma1, "gamma1"},       {v.gamma2, "gamma2"},         {gamma_t, "gamma_T"},
        {gamma_x, "gamma_X"},   {g_t, "g_T"},               {v.g1, "g1_reduced"},         {v.g2, "g2_reduced"},
        {v.alpha_x, "alpha_x_arcsec"}, {v.alpha_y, "alpha_y_arcsec"}, {v.mu, "mu"},
        {rad.kappa, "kappa"},   {rad.gamma_t, "gamma_T"},   {rad.g_t, "g_T"},             {rad.mu, "mu"},
    };
    for (const auto& [ours, column] : checks) {
      const double e = diff(ours, r.num(column), scale);
      EXPECT_LT(e, 1e-10) << where << " " << column << ": " << ours << " vs " << r.num(column);
      worst.add(e, where + " " + column);
    }
    const std::pair<double, const char*> mine[] = {
        {rad.kappa, "mine_kappa"}, {rad.gamma_t, "mine_gamma_T"}, {rad.g_t, "mine_g_T"},
        {rad.alpha, "mine_alpha_arcsec"}, {rad.mu, "mine_mu"},
    };
    for (const auto& [ours, column] : mine) {
      EXPECT_LT(rel_diff(ours, r.num(column)), 1e-10) << where << " " << column;
      worst_mine.add(rel_diff(ours, r.num(column)), where + " " + column);
    }
    const double e = rel_diff(codata.lens().radial(theta).g_t, r.num("mineAstropyConst_g_T"));
    EXPECT_LT(e, 1e-10) << where << " mineAstropyConst_g_T";
    worst_codata.add(e, where);
  }
}

TEST(NfwLens, SpecSpotValues) {
  // docs/design/lensing.md §2.4 table, 1e15 / 3.95, φ = 0.
  const NfwLens lens = NfwHalo(1e15, 3.95, kZl, kZs).lens();
  struct Row { double theta, kappa, gamma_t, g_t, alpha_x, mu; };
  const Row rows[] = {{5, 0.830720, 0.142688, 0.842913, 4.86704, 120.544},
                      {15, 0.525814, 0.137950, 0.290920, 9.95646, 4.85857},
                      {60, 0.201609, 0.109883, 0.137630, 18.6895, 1.59910},
                      {120, 0.097101, 0.081104, 0.089826, 21.3846, 1.23663},
                      {495, 0.012230, 0.023953, 0.024250, 17.9104, 1.02552}};
  for (const Row& row : rows) {
    const LensingValues v = lens.at(row.theta, 0.0);
    EXPECT_NEAR(v.kappa, row.kappa, 1e-6) << row.theta;
    EXPECT_NEAR(-v.gamma1, row.gamma_t, 1e-6) << row.theta;  // φ = 0: γ_t = −γ1
    EXPECT_NEAR(-v.g1, row.g_t, 1e-6) << row.theta;
    EXPECT_NEAR(v.alpha_x, row.alpha_x, 5e-5) << row.theta;  // 6 significant digits
    EXPECT_NEAR(v.mu, row.mu, 1e-3 * row.mu / 100) << row.theta;
    EXPECT_EQ(v.gamma2, 0.0);
    EXPECT_EQ(v.alpha_y, 0.0);
  }
  // docs/design/simulation.md §3.1: κ = 0.349 and g_t = 0.198 at 30″; 1e14 / 4.25 at 120″: κ 0.0157, g_t 0.0224.
  EXPECT_NEAR(lens.kappa(30), 0.349, 5e-4);
  EXPECT_NEAR(lens.radial(30).g_t, 0.198, 5e-4);
  const NfwLens small = NfwHalo(1e14, 4.25, kZl, kZs).lens();
  EXPECT_NEAR(small.kappa(120), 0.0157, 5e-5);
  EXPECT_NEAR(small.radial(120).g_t, 0.0224, 5e-5);
}

TEST(NfwLens, TangentialShearIsMeanKappaMinusKappa) {
  // κ̄(<θ) by quadrature of κ over the disk (in ln θ, which removes the centre's log cusp),
  // against the closed form 4 κ_s g(x)/x² and γ_t = κ̄ − κ.
  const NfwLens lens = NfwHalo(1e15, 3.95, kZl, kZs).lens();
  for (double theta : {0.5, 5.0, 60.0, 121.348597, 121.5, 300.0, 2000.0}) {
    const double lo = std::log(1e-12 * theta), hi = std::log(theta);
    const double integral = cosmology::integrate(
        [&](double u) {
          const double t = std::exp(u);
          return lens.kappa(t) * t * t;
        },
        lo, hi, 1e-14);
    const double mean_kappa = 2.0 * integral / (theta * theta);
    EXPECT_LT(rel_diff(lens.mean_kappa(theta), mean_kappa), 1e-11) << theta;
    EXPECT_LT(rel_diff(lens.gamma_t(theta), mean_kappa - lens.kappa(theta)), 1e-10) << theta;
    EXPECT_LT(rel_diff(lens.alpha(theta), mean_kappa * theta), 1e-11) << theta;
  }
}

TEST(NfwLens, DeflectionIsTheEnclosedProjectedMass) {
  // α = M_2D(<R) / (π Σ_crit D_l² θ) with M_2D from integrating Σ = 2 ρ_s r_s F(R/r_s) in
  // physical units over the disk.
  const NfwHalo halo(5e14, 3.88, kZl, kZs);
  const NfwHaloParams& p = halo.params();
  const double arcsec = cosmology::constants(p.constants).arcsec;
  for (double theta : {3.0, 30.0, 98.0, 400.0}) {
    const double radius = p.d_l_mpc * theta * arcsec;
    const double m2d = 2 * std::numbers::pi * cosmology::integrate(
                                                  [&](double u) {
                                                    const double r = std::exp(u);
                                                    return 2 * p.rho_s_msun_mpc3 * p.rs_mpc * nfw_f(r / p.rs_mpc) * r * r;
                                                  },
                                                  std::log(1e-12 * radius), std::log(radius), 1e-14);
    const double alpha = m2d / (std::numbers::pi * p.sigma_crit_msun_mpc2 * p.d_l_mpc * p.d_l_mpc * theta * arcsec) / arcsec;
    EXPECT_LT(rel_diff(halo.lens().alpha(theta), alpha), 1e-11) << theta;
    // Closed form M_2D = 4π ρ_s r_s³ g(x).
    EXPECT_LT(rel_diff(m2d, 4 * std::numbers::pi * p.rho_s_msun_mpc3 * std::pow(p.rs_mpc, 3) * nfw_g(radius / p.rs_mpc)), 1e-11);
  }
}

TEST(NfwLens, ShearAndConvergenceAreTheDeflectionJacobian) {
  // A = I − ∂α/∂θ = [[1 − κ − γ1, −γ2], [−γ2, 1 − κ + γ1]] (ψ_xx = κ + γ1, ψ_xy = γ2), and
  // μ = 1/det A. Central differences with h = 1e-4″ are good to ~1e-9.
  const NfwLens lens = NfwHalo(1e15, 3.95, kZl, kZs).lens();
  const double h = 1e-4;
  for (const auto& [x, y] : {std::pair{12.0, 5.0}, std::pair{-40.0, 17.0}, std::pair{3.0, -2.5}, std::pair{-150.0, -260.0},
                             std::pair{121.0, 0.5}}) {
    const LensingValues v = lens.at(x, y);
    const LensingValues xp = lens.at(x + h, y), xm = lens.at(x - h, y), yp = lens.at(x, y + h), ym = lens.at(x, y - h);
    const double axx = (xp.alpha_x - xm.alpha_x) / (2 * h), ayy = (yp.alpha_y - ym.alpha_y) / (2 * h);
    const double axy = (yp.alpha_x - ym.alpha_x) / (2 * h), ayx = (xp.alpha_y - xm.alpha_y) / (2 * h);
    EXPECT_NEAR(axy, ayx, 1e-8);
    EXPECT_NEAR(v.kappa, 0.5 * (axx + ayy), 1e-8) << x << "," << y;
    EXPECT_NEAR(v.gamma1, 0.5 * (axx - ayy), 1e-8) << x << "," << y;
    EXPECT_NEAR(v.gamma2, axy, 1e-8) << x << "," << y;
    const double det = (1 - axx) * (1 - ayy) - axy * ayx;
    EXPECT_NEAR(1.0 / v.mu, det, 1e-8) << x << "," << y;
    // Reduced shear and magnification from κ, γ.
    EXPECT_DOUBLE_EQ(v.g1, v.gamma1 / (1 - v.kappa));
    EXPECT_DOUBLE_EQ(v.g2, v.gamma2 / (1 - v.kappa));
    EXPECT_NEAR(v.mu, 1 / ((1 - v.kappa) * (1 - v.kappa) - v.gamma1 * v.gamma1 - v.gamma2 * v.gamma2), 1e-13 * std::abs(v.mu));
  }
}

TEST(NfwLens, TangentialConventionInThePixelFrame) {
  // Positive γ_t everywhere: e_T = −(γ1 cos 2φ + γ2 sin 2φ) > 0 and the cross part vanishes; on
  // the x axis the shear is tangential, i.e. stretches along y (γ1 < 0); at 45° γ2 < 0.
  const NfwLens lens = NfwHalo(8e14, 3.9, kZl, kZs).lens();
  for (int k = 0; k < 24; ++k) {
    const double phi = 2 * std::numbers::pi * k / 24, theta = 37.0;
    const LensingValues v = lens.at(theta * std::cos(phi), theta * std::sin(phi));
    const double et = -(v.gamma1 * std::cos(2 * phi) + v.gamma2 * std::sin(2 * phi));
    const double ex = v.gamma1 * std::sin(2 * phi) - v.gamma2 * std::cos(2 * phi);
    EXPECT_NEAR(et, lens.gamma_t(theta), 1e-15);
    EXPECT_NEAR(ex, 0.0, 1e-15);
    EXPECT_NEAR(std::hypot(v.alpha_x, v.alpha_y), lens.alpha(theta), 1e-13);
    EXPECT_GT(v.alpha_x * std::cos(phi) + v.alpha_y * std::sin(phi), 0.0);  // along +θ̂
  }
  EXPECT_LT(lens.at(20, 0).gamma1, 0);
  EXPECT_LT(lens.at(20, 20).gamma2, 0);
}

TEST(NfwLens, CentreAndVectorisedEvaluation) {
  const NfwLens lens = NfwHalo(1e15, 3.95, kZl, kZs).lens();
  const LensingValues c = lens.at(0, 0);
  EXPECT_TRUE(std::isfinite(c.kappa));
  EXPECT_EQ(c.kappa, lens.kappa(1e-6));  // lenstronomy's radius floor
  EXPECT_EQ(c.gamma1, 0.0);
  EXPECT_EQ(c.gamma2, 0.0);
  EXPECT_EQ(c.alpha_x, 0.0);
  EXPECT_EQ(lens.alpha(0.0), 0.0);
  EXPECT_TRUE(std::isfinite(lens.radial(0.0).mu));

  const std::vector<double> xs = {1, -5, 30, 0, 400}, ys = {2, 0.5, -30, 0, 1};
  const std::vector<LensingValues> batch = lens.evaluate(xs, ys);
  ASSERT_EQ(batch.size(), xs.size());
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const LensingValues one = lens.at(xs[i], ys[i]);
    EXPECT_EQ(batch[i].kappa, one.kappa);
    EXPECT_EQ(batch[i].gamma2, one.gamma2);
    EXPECT_EQ(batch[i].alpha_y, one.alpha_y);
    EXPECT_EQ(batch[i].mu, one.mu);
  }
  std::vector<LensingValues> out(2);
  EXPECT_THROW(lens.evaluate(xs, ys, out), core::Error);

  // lenstronomy's parametrisation gives the same lens.
  const NfwLens l2 = NfwLens::from_lenstronomy(lens.theta_s(), lens.alpha_rs());
  EXPECT_NEAR(l2.kappa_s(), lens.kappa_s(), 1e-16);
}

TEST(NfwHalo, BadInputsNameTheParameter) {
  auto expect_invalid = [](auto make, const std::string& name) {
    try {
      make();
      FAIL() << "accepted bad " << name;
    } catch (const core::Error& e) {
      EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  expect_invalid([] { NfwHalo(-1e14, 4, kZl, kZs); }, "m200c");
  expect_invalid([] { NfwHalo(0, 4, kZl, kZs); }, "m200c");
  expect_invalid([] { NfwHalo(std::nan(""), 4, kZl, kZs); }, "m200c");
  expect_invalid([] { NfwHalo(1e14, 0, kZl, kZs); }, "concentration");
  expect_invalid([] { NfwHalo(1e14, std::numeric_limits<double>::infinity(), kZl, kZs); }, "concentration");
  expect_invalid([] { NfwHalo(1e14, 4, 1.0, 1.0); }, "z_source");
  expect_invalid([] { NfwHalo(1e14, 4, 1.2, 1.0); }, "z_source");
  expect_invalid([] { NfwHalo(1e14, 4, -0.1, 1.0); }, "z_lens");
  expect_invalid([] { NfwLens(0, 0.1); }, "theta_s");
  expect_invalid([] { NfwLens(10, -0.1); }, "kappa_s");
}

}  // namespace
}  // namespace anacal::lensing
