// Limber spectra against the reference C_ℓ samples, the table interpolation, and the
// bin-averaged J2 kernel (closed form, series branch, the δ_ij/A_i identity).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/cosmology/integrate.h"
#include "anacal/cov/gaussian_covariance.h"
#include "anacal/cov/limber.h"

namespace anacal::cov {
namespace {

const halo::HaloCosmology& lss() {
  static const halo::HaloCosmology c(halo::HaloCosmologyParams::covariance_lss());
  return c;
}

TEST(Limber, ReferenceSamples) {
  std::ifstream f(std::string(ANACAL_REFERENCE_DIR) + "/lensing/cov_gT_independent_lam120_200.json");
  const nlohmann::json j = nlohmann::json::parse(f);
  const double b = j["mean_bias"].get<double>();
  const LimberSpectra spectra(lss(), LimberSetup{});
  int checked = 0;
  for (const auto& [ell, v] : j["C_ell_samples"].items()) {
    const AngularSpectra s = spectra.at(std::stod(ell), b);
    // Stated tolerance for LSS terms: a few per cent; achieved ~3e-5.
    EXPECT_NEAR(s.kk / v["Ckk"].get<double>(), 1.0, 2e-4) << ell;
    EXPECT_NEAR(s.hh / v["Chh"].get<double>(), 1.0, 2e-4) << ell;
    EXPECT_NEAR(s.hk / v["Chk"].get<double>(), 1.0, 2e-4) << ell;
    ++checked;
  }
  EXPECT_EQ(checked, 5);
}

TEST(Limber, BiasScalingAndKernelStart) {
  const LimberSpectra from0(lss(), LimberSetup{});
  LimberSetup s;
  s.z_kappa_min = 0.1;
  const LimberSpectra from01(lss(), s);
  const AngularSpectra u = from0.unit_bias(1000), b2 = from0.at(1000, 2.0);
  EXPECT_DOUBLE_EQ(b2.hh, 4 * u.hh);
  EXPECT_DOUBLE_EQ(b2.hk, 2 * u.hk);
  EXPECT_DOUBLE_EQ(b2.kk, u.kk);
  const AngularSpectra v = from01.unit_bias(1000);
  EXPECT_LT(v.kk, u.kk);
  EXPECT_GT(v.kk, 0.9 * u.kk);
  EXPECT_DOUBLE_EQ(v.hh, u.hh);  // the halo slab is unchanged
}

TEST(Limber, TableInterpolation) {
  const LimberSpectra spectra(lss(), LimberSetup{});
  const SpectraTable table(spectra, 1.0, 1e6, 100, 30, 2);  // the covariance's densities
  for (double ell : {1.3, 17.0, 433.0, 5021.0, 77777.0, 9.9e5}) {
    const AngularSpectra e = spectra.unit_bias(ell), t = table.unit_bias(ell);
    EXPECT_NEAR(t.kk / e.kk, 1.0, 1e-5) << ell;
    EXPECT_NEAR(t.hh / e.hh, 1.0, 1e-5) << ell;
    EXPECT_NEAR(t.hk / e.hk, 1.0, 1e-5) << ell;
  }
  // Outside the table: the exact integral.
  EXPECT_EQ(table.unit_bias(0.5).kk, spectra.unit_bias(0.5).kk);
}

TEST(Limber, BadSetups) {
  auto bad = [](LimberSetup s) { EXPECT_THROW(LimberSpectra(lss(), s), core::Error); };
  LimberSetup s;
  s.z_source = 0;
  bad(s);
  s = {};
  s.z_kappa_min = 1.0;
  bad(s);
  s = {};
  s.z_halo_max = 0.1;
  bad(s);
  s = {};
  s.z_halo_max = 1.5;
  bad(s);
  s = {};
  s.kappa_panels = 0;
  bad(s);
  const LimberSpectra ok(lss(), LimberSetup{});
  EXPECT_THROW(ok.unit_bias(0.0), core::Error);
  EXPECT_THROW(ok.unit_bias(NAN), core::Error);
}

// F(x) = ∫₀^x t J2(t) dt by quadrature of std::cyl_bessel_j(2, t).
double f_numeric(double x) {
  return cosmology::integrate([](double t) { return t * std::cyl_bessel_j(2.0, t); }, 0.0, x, 1e-14);
}

TEST(J2, AntiderivativeBothBranches) {
  for (double x : {1e-6, 1e-3, 0.1, 0.5, 0.999, 1.0, 1.001, 2.0, 7.3, 31.0, 250.0}) {
    const double f = integral_t_j2(x), ref = f_numeric(x);
    EXPECT_NEAR(f, ref, 1e-12 * std::max(std::abs(ref), 1.0)) << x;
    if (x < 0.01) {
      EXPECT_NEAR(f / (std::pow(x, 4) / 32), 1.0, 1e-4) << x;
    }
  }
}

TEST(J2, BinAverageMatchesDirectAverage) {
  const double lo = 1e-4, hi = 2e-4;
  for (double ell : {10.0, 3000.0, 20000.0, 1e5}) {
    const double direct = cosmology::integrate([&](double t) { return t * std::cyl_bessel_j(2.0, ell * t); }, lo, hi, 1e-14) *
                          2 * M_PI / (M_PI * (hi * hi - lo * lo));
    EXPECT_NEAR(bin_averaged_j2(ell, lo, hi), direct, 1e-12) << ell;
  }
}

// ∫ ℓdℓ/2π Ĵ2,i Ĵ2,j = δ_ij/A_i: the identity behind the analytic shape-noise term. Scale-free,
// so bins [1, 2) and [2, 3) in radians; the tail beyond L falls as 1/L.
TEST(J2, OrthogonalityIdentity) {
  const auto& rule = cosmology::gauss_legendre(12);
  const double width = M_PI / 3.0, lmax = 4000.0;
  double s11 = 0, s22 = 0, s12 = 0;
  for (double a = 0; a < lmax; a += width) {
    for (int q = 0; q < 12; ++q) {
      const double ell = a + 0.5 * width * (1 + rule.nodes[q]), w = 0.5 * width * rule.weights[q] * ell / (2 * M_PI);
      const double j1 = bin_averaged_j2(ell, 1, 2), j2 = bin_averaged_j2(ell, 2, 3);
      s11 += w * j1 * j1, s22 += w * j2 * j2, s12 += w * j1 * j2;
    }
  }
  EXPECT_NEAR(s11 * M_PI * 3, 1.0, 2e-3);
  EXPECT_NEAR(s22 * M_PI * 5, 1.0, 2e-3);
  EXPECT_NEAR(s12 * M_PI * 3, 0.0, 2e-3);
}

}  // namespace
}  // namespace anacal::cov
