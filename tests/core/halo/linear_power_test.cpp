#include "anacal/halo/linear_power.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "anacal/core/error.h"
#include "csv_reader.h"

namespace anacal::halo {
namespace {

using testing::lensing_reference;
using testing::read_csv;

const HaloCosmology& planck18() {
  static const HaloCosmology c;
  return c;
}

const HaloCosmology& planck18_accurate() {
  static const HaloCosmology c([] {
    HaloCosmologyParams p = HaloCosmologyParams::colossus_planck18();
    p.sigma_interpolation = SigmaInterpolation::kAccurate;
    return p;
  }());
  return c;
}

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

TEST(LinearPower, Sigma8Normalisation) {
  EXPECT_NEAR(planck18_accurate().sigma_exact(8.0, 0.0), 0.8102, 0.8102 * 1e-12);
  EXPECT_NEAR(planck18_accurate().sigma(8.0, 0.0), 0.8102, 0.8102 * 1e-6);
  // colossus normalises with its quad (5.7e-6 off the integral) and then interpolates a 19-node
  // spline, which is not tied to σ8 at R = 8.
  EXPECT_NEAR(planck18().sigma_exact(8.0, 0.0), 0.8102, 0.8102 * 1e-5);
  EXPECT_NEAR(planck18().sigma(8.0, 0.0), 0.8102, 0.8102 * 3e-3);
}

TEST(LinearPower, TableMatchesQuadrature) {
  const HaloCosmology& c = planck18_accurate();
  double worst = 0, worst_slope = 0;
  for (double lr = -6.5; lr < 6.5; lr += 0.173) {
    const double r = std::exp(lr);
    worst = std::max(worst, rel(c.sigma(r), c.sigma_exact(r)));
    worst_slope = std::max(worst_slope, std::abs(c.dln_sigma_dln_r(r) - c.dln_sigma_dln_r_exact(r)));
  }
  EXPECT_LT(worst, 3e-7);
  EXPECT_LT(worst_slope, 3e-5);
}

TEST(LinearPower, SlopeMatchesFiniteDifference) {
  const HaloCosmology& c = planck18();
  for (double r : {0.5, 3.0, 14.0, 100.0}) {
    const double e = 1e-4;
    const double fd = (std::log(c.sigma_exact(r * std::exp(e))) - std::log(c.sigma_exact(r * std::exp(-e)))) / (2 * e);
    EXPECT_NEAR(c.dln_sigma_dln_r_exact(r), fd, 1e-7) << r;
  }
}

TEST(LinearPower, ColossusIntermediates) {
  const auto t = read_csv(lensing_reference("colossus_ishiyama21_concentration.csv"));
  const HaloCosmology& c = planck18();
  const double z = 0.25;
  double worst_r = 0, worst_s = 0, worst_nu = 0;
  for (const auto& row : t.rows) {
    const double m = row[t.index("M_table")];
    const double r = c.lagrangian_radius_mpc_h(m);
    worst_r = std::max(worst_r, rel(r, row[t.index("R_L_Mpc_h_asMsunh")]));
    worst_s = std::max(worst_s, rel(c.sigma(r, z), row[t.index("sigma_RL_z_asMsunh")]));
    worst_nu = std::max(worst_nu, rel(c.peak_height(m, z), row[t.index("nu_asMsunh")]));
    // colossus differentiates its spline through D(ln(1 + z)), and so do we by default.
    EXPECT_NEAR(c.growth_alpha_eff(z), row[t.index("alpha_eff")], 3e-5 * 0.66);
  }
  std::printf("R_L worst rel %.2e, sigma worst rel %.2e, nu worst rel %.2e, alpha_eff %.8f\n", worst_r, worst_s,
              worst_nu, c.growth_alpha_eff(z));
  EXPECT_LT(worst_r, 1e-6);
  EXPECT_LT(worst_s, 1e-6);
  EXPECT_LT(worst_nu, 1e-6);
}

TEST(LinearPower, SigmaOfMassMatchesColossusMassFunctionFile) {
  const auto t = read_csv(lensing_reference("colossus_tinker08_hmf_tinker10_bias.csv"));
  const HaloCosmology& c = planck18();
  double worst = 0;
  for (const auto& row : t.rows) {
    const double z = row[t.index("z")], m = row[t.index("M_Msun_h")];
    worst = std::max(worst, rel(c.sigma_of_mass(m, z), row[t.index("sigma_M")]));
    EXPECT_NEAR(c.peak_height(m, z), row[t.index("nu")], 1e-6 * row[t.index("nu")]);
  }
  std::printf("sigma(M) worst rel %.2e\n", worst);
  EXPECT_LT(worst, 1e-6);
}

// D(z) against a direct integration of D'' + (2 + dlnH/dlna) D'/a ... in ln a: the growth ODE
// d²D/dlna² + (2 + dlnE/dlna) dD/dlna = 3/2 Ω_m(a) D, with E_D (radiation as a constant).
TEST(LinearPower, GrowthFactorMatchesOde) {
  const HaloCosmology& c = planck18();
  const double om = c.omega_m0(), l = 1.0 - om;
  auto e2 = [&](double a) { return om / (a * a * a) + l; };
  auto rhs = [&](double lna, double d, double dp, double& dd, double& ddp) {
    const double a = std::exp(lna), e = e2(a);
    const double dlne = -1.5 * om / (a * a * a) / e;
    dd = dp;
    ddp = -(2.0 + dlne) * dp + 1.5 * om / (a * a * a) / e * d;
  };
  // Start deep in matter domination where D = a (plus the Λ correction, negligible at a = 1e-4).
  double lna = std::log(1e-4), d = 1e-4, dp = 1e-4;
  const double dz = 1e-4;
  std::vector<std::pair<double, double>> out;  // (z, D unnormalised)
  const int steps = 200000;
  const double h = -lna / steps;
  for (int i = 0; i < steps; ++i) {  // RK4
    double k1d, k1p, k2d, k2p, k3d, k3p, k4d, k4p;
    rhs(lna, d, dp, k1d, k1p);
    rhs(lna + h / 2, d + h / 2 * k1d, dp + h / 2 * k1p, k2d, k2p);
    rhs(lna + h / 2, d + h / 2 * k2d, dp + h / 2 * k2p, k3d, k3p);
    rhs(lna + h, d + h * k3d, dp + h * k3p, k4d, k4p);
    d += h / 6 * (k1d + 2 * k2d + 2 * k3d + k4d);
    dp += h / 6 * (k1p + 2 * k2p + 2 * k3p + k4p);
    lna += h;
    const double z = std::exp(-lna) - 1.0;
    for (double zt : {2.0, 1.0, 0.525, 0.25})
      if (std::abs(z - zt) < 0.5 * h * (1 + z)) out.push_back({zt, d});
  }
  (void)dz;
  EXPECT_NEAR(c.growth_factor_exact(0.0), 1.0, 1e-15);
  EXPECT_EQ(c.growth_factor(0.0), 1.0);
  for (const auto& [z, dun] : out) {
    EXPECT_NEAR(c.growth_factor_exact(z), dun / d, 2e-5) << z;
    EXPECT_NEAR(c.growth_factor(z), dun / d, 5e-5) << z;  // colossus' 50-node spline
  }
  // α_eff = dlnD/dlna from the same ODE at z = 0.
  EXPECT_NEAR(-c.growth_factor_derivative_exact(0.0), dp / d, 1e-6);
  EXPECT_NEAR(c.growth_alpha_eff(0.0), dp / d, 1e-3);
}

TEST(LinearPower, PeakHeightIsDeltaCOverSigma) {
  const HaloCosmology& c = planck18();
  for (double m : {1e12, 1e14, 1e15})
    for (double z : {0.0, 0.25, 1.0}) {
      EXPECT_DOUBLE_EQ(c.peak_height(m, z), kDeltaCollapse / c.sigma(c.lagrangian_radius_mpc_h(m), z));
      EXPECT_NEAR(c.sigma_of_mass(m, z), c.sigma_of_mass(m, 0.0) * c.growth_factor(z), 1e-15);
    }
  // ν grows with mass and with redshift.
  EXPECT_LT(c.peak_height(1e14, 0.25), c.peak_height(1e15, 0.25));
  EXPECT_LT(c.peak_height(1e14, 0.25), c.peak_height(1e14, 0.5));
}

TEST(LinearPower, DensityThresholdsAndBackground) {
  const HaloCosmology& c = planck18();
  EXPECT_NEAR(c.efunc(0.0), 1.0, 1e-15);
  EXPECT_NEAR(c.omega_m(0.0), 0.3111, 1e-15);
  EXPECT_NEAR(c.density_threshold_h2(0.5, "200c"), 200.0 * c.rho_crit_h2(0.5), 1e-3);
  EXPECT_NEAR(c.density_threshold_h2(0.5, "200m"), 200.0 * c.rho_m0_h2() * 1.5 * 1.5 * 1.5, 1e-3);
  // Bryan & Norman: Δ_vir ≈ 18π² in EdS, ~100 ρ_c today for Ω_m ≈ 0.31.
  EXPECT_NEAR(c.density_threshold_h2(0.0, "vir") / c.rho_crit_h2(0.0), 102.0, 1.0);
  EXPECT_GT(c.comoving_distance_mpc_h(1.0), c.comoving_distance_mpc_h(0.5));
  EXPECT_NEAR(c.shell_volume_mpc3_h3(0.0, 0.5, 4.0 * M_PI),
              4.0 * M_PI / 3.0 * std::pow(c.comoving_distance_mpc_h(0.5), 3), 1e-12 * 1e10);
  // Without relativistic species Ω_de = 1 − Ω_m.
  const HaloCosmology lss(HaloCosmologyParams::covariance_lss());
  EXPECT_NEAR(lss.omega_de0(), 1.0 - 0.3111, 1e-15);
  EXPECT_NEAR(lss.sigma_exact(8.0), 0.8102, 1e-5);  // colossus' quad norm
}

TEST(LinearPower, RadiusOfSigmaInvertsSigma) {
  for (const HaloCosmology* c : {&planck18(), &planck18_accurate()}) {
    for (double r : {0.5, 6.5, 21.0}) {
      const double back = c->radius_of_sigma_mpc_h(c->sigma(r, 0.3), 0.3);
      // colossus' inverse spline is its own interpolant: within 1e-3 of the forward one.
      EXPECT_NEAR(back, r, (c == &planck18() ? 1e-3 : 1e-9) * r);
    }
  }
  EXPECT_THROW(planck18().radius_of_sigma_mpc_h(0.0), core::Error);
  EXPECT_THROW(planck18().radius_of_sigma_mpc_h(1e9), core::Error);
}

TEST(LinearPower, BadInputs) {
  const HaloCosmology& c = planck18();
  EXPECT_THROW(c.lagrangian_radius_mpc_h(0.0), core::Error);
  EXPECT_THROW(c.lagrangian_radius_mpc_h(-1e14), core::Error);
  EXPECT_THROW(c.peak_height(1e14, -0.1), core::Error);
  EXPECT_THROW(c.growth_factor(-0.5), core::Error);
  EXPECT_THROW(c.sigma(1e4), core::Error);
  EXPECT_THROW(c.sigma(std::nan("")), core::Error);
  EXPECT_THROW(c.power_linear(0.0, 0.0), core::Error);
  EXPECT_THROW(c.density_threshold_h2(0.2, "300x"), core::Error);
  HaloCosmologyParams p;
  p.omega_b0 = 0.0;
  EXPECT_THROW(HaloCosmology{p}, core::Error);
  p = {};
  p.sigma8 = -1;
  EXPECT_THROW(HaloCosmology{p}, core::Error);
}

TEST(LinearPower, PowerSpectrumConsistentWithSigma) {
  // σ² from P(k, z) integrated by simple dense trapezoid in ln k equals σ_exact² (z = 0.5).
  const HaloCosmology& c = planck18();
  const double r = 5.0, z = 0.5;
  double s2 = 0;
  const double dl = 1e-3;
  for (double lk = std::log(1e-6); lk < std::log(200.0); lk += dl) {
    const double k = std::exp(lk), x = k * r;
    const double w = 3.0 * (std::sin(x) - x * std::cos(x)) / (x * x * x);
    s2 += c.power_linear(k, z) * k * k * k * w * w * dl;
  }
  s2 /= 2.0 * M_PI * M_PI;
  EXPECT_NEAR(std::sqrt(s2), c.sigma_exact(r, z), 2e-6 * c.sigma_exact(r, z));
}

}  // namespace
}  // namespace anacal::halo
