// The de Vaucouleurs Fourier transform: the start-up table against an independent direct Hankel
// transform along the real axis, the constants (b, missing-flux radius), GalSim's low-k and maxk
// rules, and the profile's numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "anacal/render/devaucouleurs_ft.h"
#include "anacal/render/profiles.h"

namespace anacal::render {
namespace {

namespace dev = devaucouleurs;

// F(kappa) = b^8/Gamma(8) ∫ u^7 e^{-b u} J0(kappa u^4) du on the real axis, Gauss-Legendre on
// pieces of one half-oscillation of J0 (kappa u^4 advancing by pi/2) up to u = 6, where
// u^7 e^{-b u} is below 1e-13 of its peak. Independent of the table's contour integral.
double direct_hankel(double kappa) {
  static const std::vector<double> x = {-0.9894009349916499, -0.9445750230732326, -0.8656312023878318,
                                        -0.7554044083550030, -0.6178762444026438, -0.4580167776572274,
                                        -0.2816035507792589, -0.0950125098376374};
  static const std::vector<double> w = {0.0271524594117541, 0.0622535239386479, 0.0951585116824928,
                                        0.1246289712555339, 0.1495959888165767, 0.1691565193950025,
                                        0.1826034150449236, 0.1894506104550685};
  const double b = dev::b(), u_max = 6.0;
  const auto f = [&](double u) {
    const double u2 = u * u, u4 = u2 * u2;
    return u4 * u2 * u * std::exp(-b * u) * std::cyl_bessel_j(0.0, kappa * u4);
  };
  std::vector<double> breaks;
  for (double u = 0; u < u_max;) {
    breaks.push_back(u);
    const double next_phase = std::pow((kappa * std::pow(u, 4) + std::numbers::pi / 2) / kappa, 0.25);
    u = std::min({u + 0.05, next_phase, u_max});
  }
  breaks.push_back(u_max);
  double sum = 0;
  for (std::size_t p = 0; p + 1 < breaks.size(); ++p) {
    const double a = breaks[p], c = breaks[p + 1], h = 0.5 * (c - a), m = 0.5 * (a + c);
    for (std::size_t i = 0; i < x.size(); ++i) sum += h * w[i] * (f(m + h * x[i]) + f(m - h * x[i]));
  }
  return std::pow(b, 8) / 5040.0 * sum;
}

TEST(DeVaucouleursFt, DirectRuleIsGaussLegendre16) {
  // The typed 16-point nodes integrate polynomials to degree 31: check through degree 6.
  double w0 = 0, w2 = 0, w6 = 0;
  const double x[] = {0.0950125098376374, 0.2816035507792589, 0.4580167776572274, 0.6178762444026438,
                      0.7554044083550030, 0.8656312023878318, 0.9445750230732326, 0.9894009349916499};
  const double w[] = {0.1894506104550685, 0.1826034150449236, 0.1691565193950025, 0.1495959888165767,
                      0.1246289712555339, 0.0951585116824928, 0.0622535239386479, 0.0271524594117541};
  for (int i = 0; i < 8; ++i) {
    w0 += 2 * w[i];
    w2 += 2 * w[i] * x[i] * x[i];
    w6 += 2 * w[i] * std::pow(x[i], 6);
  }
  EXPECT_NEAR(w0, 2.0, 1e-14);
  EXPECT_NEAR(w2, 2.0 / 3.0, 1e-14);
  EXPECT_NEAR(w6, 2.0 / 7.0, 1e-14);
}

TEST(DeVaucouleursFt, HalfLightConstantAndMissingFluxRadius) {
  EXPECT_NEAR(dev::b(), 7.669249442500804, 1e-12);
  EXPECT_NEAR(dev::upper_gamma8(dev::b()), 0.5, 1e-15);
  // R = 24.91 hlr encloses 99.5% (docs/design/simulation.md §4.1: "R ~ 25 hlr").
  const double r = dev::missing_flux_radius(0.005);
  EXPECT_NEAR(r, 24.9105, 1e-3);
  EXPECT_NEAR(dev::upper_gamma8(dev::b() * std::pow(r, 0.25)), 0.005, 1e-15);
}

TEST(DeVaucouleursFt, TableMatchesDirectHankelTransformAtRandomK) {
  std::mt19937_64 rng(20261213);
  std::uniform_real_distribution<double> log_kappa(std::log(0.02), std::log(40.0));
  double worst = 0;
  for (int i = 0; i < 14; ++i) {
    const double kappa = std::exp(log_kappa(rng));
    const double direct = direct_hankel(kappa);
    const double table = dev::ft(kappa);
    const double contour = dev::ft_direct(kappa);
    ASSERT_GT(std::abs(direct), 1e-4);
    const double rel = std::abs(table - direct) / std::abs(direct);
    worst = std::max(worst, rel);
    EXPECT_LE(rel, 1e-6) << "kappa = " << kappa;
    EXPECT_LE(std::abs(contour - direct), 1e-10) << "kappa = " << kappa;
  }
  std::printf("de Vaucouleurs table vs direct Hankel transform: worst relative error %.2e\n", worst);
  EXPECT_LE(worst, 1e-7);  // the table's own budget is ~1e-8
}

TEST(DeVaucouleursFt, TableIsSmoothAcrossItsEndsAndNormalised) {
  EXPECT_EQ(dev::ft(0.0), 1.0);
  const auto info = dev::table_info();
  for (double edge : {info.kappa_min, info.kappa_max}) {
    const double below = dev::ft(edge * (1 - 1e-9)), above = dev::ft(edge * (1 + 1e-9));
    EXPECT_NEAR(below, above, 1e-7 * std::abs(below)) << "edge " << edge;
    EXPECT_NEAR(dev::ft(edge), dev::ft_direct(edge), 1e-7 * std::abs(dev::ft(edge)));
  }
  // Dense check between nodes, where a spline is least accurate.
  double worst = 0;
  for (double lk = std::log(0.03); lk < std::log(3000.0); lk += 0.37 * info.dln_kappa * 7.13) {
    const double k = std::exp(lk);
    worst = std::max(worst, std::abs(dev::ft(k) - dev::ft_direct(k)) / std::abs(dev::ft_direct(k)));
  }
  EXPECT_LE(worst, 1e-7);
  // Positive and decreasing (the maxk search relies on it).
  double last = 1.0;
  for (double lk = std::log(1e-3); lk < std::log(2e4); lk += 0.05) {
    const double v = dev::ft(std::exp(lk));
    EXPECT_GT(v, 0.0);
    EXPECT_LT(v, last);
    last = v;
  }
}

// The fast table drawing uses (Hermite pieces in kappa^2, indexed by bits) against the spline.
TEST(DeVaucouleursFt, FastTableAgreesWithTheSpline) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> log_kappa(std::log(1e-4), std::log(5e4));
  std::vector<double> q(2000), bulk(2000, 0.5);
  double worst = 0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    const double kappa = std::exp(log_kappa(rng));
    q[i] = kappa * kappa;
    const double fast = dev::ft_ksq(q[i]), ref = dev::ft(kappa);
    const double rel = std::abs(fast - ref) / ref;
    EXPECT_LE(rel, 1e-9) << "kappa = " << kappa;
    if (ref > 1e-4) worst = std::max(worst, rel);
  }
  dev::add_ft_ksq(q.data(), static_cast<int>(q.size()), 2.0, bulk.data());
  for (std::size_t i = 0; i < q.size(); ++i) EXPECT_EQ(bulk[i], 0.5 + 2.0 * dev::ft_ksq(q[i]));
  std::printf("de Vaucouleurs fast table vs spline where F > 1e-4: worst relative difference %.2e\n", worst);
  EXPECT_EQ(dev::ft_ksq(0.0), 1.0);
}

TEST(DeVaucouleursProfile, GalSimRulesForMaxkStepkAndLowK) {
  const double hlr = 0.4;
  const DeVaucouleurs d(hlr, 10.0);
  EXPECT_NEAR(d.scale_radius(), hlr / std::pow(dev::b(), 4), 1e-16);
  EXPECT_NEAR(d.stepk() * hlr, std::numbers::pi / dev::missing_flux_radius(0.005), 1e-12);
  // maxk: GalSim's grid point just past F = 1e-3 (docs/design/simulation.md: ~197/hlr).
  EXPECT_GT(d.maxk() * hlr, 190.0);
  EXPECT_LT(d.maxk() * hlr, 205.0);
  EXPECT_LE(dev::ft(d.maxk() * hlr), 1e-3);
  EXPECT_GT(dev::ft(d.maxk() * hlr / std::exp(std::pow(1e-6, 0.25)) * 0.999), 1e-3);
  // Quartic series below GalSim's k_min, the table above; they join within kvalue_accuracy.
  const double kmin = std::pow(1e-5 * 2304.0 * std::tgamma(8.0) / std::tgamma(32.0), 1.0 / 6.0);
  const double ksq = kmin * kmin;
  const double jump = d.unit_kvalue_r0sq(ksq * (1 - 1e-9)) - d.unit_kvalue_r0sq(ksq * (1 + 1e-9));
  std::printf("GalSim's quartic series vs the table at its switch point: %.2e\n", jump);
  EXPECT_LE(std::abs(jump), 2e-5);
  EXPECT_NEAR(d.kvalue(0, 0).real(), 10.0, 1e-14);
  EXPECT_EQ(d.kvalue(0, 0).imag(), 0.0);
  // Flux-normalised real-space profile: 2 pi ∫ I r dr = flux.
  double sum = 0;
  const double r0 = d.scale_radius();
  for (double u = 0.0005; u < 60; u += 0.001) {  // r = r0 u^4; I ∝ e^{-u}
    const double r = r0 * std::pow(u, 4);
    sum += 2 * std::numbers::pi * d.xvalue(r, 0) * r * (4 * r0 * std::pow(u, 3)) * 0.001;
  }
  EXPECT_NEAR(sum, 10.0, 1e-5);
}

}  // namespace
}  // namespace anacal::render
