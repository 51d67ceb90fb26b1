#include "anacal/psf/moffat.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/cosmology/integrate.h"

namespace anacal::psf {
namespace {

// Unit-flux Hankel transform of the real-space Moffat at t = k rd:
// F(t) = 2 (beta - 1) int_0^inf (1 + r^2)^-beta J0(t r) r dr, panels of 0.25 rd out to 400 rd.
double hankel_moffat(double beta, double t) {
  const cosmology::GaussLegendreRule& gl = cosmology::gauss_legendre(12);
  double total = 0;
  for (double a = 0; a < 400; a += 0.25) {
    for (std::size_t i = 0; i < gl.nodes.size(); ++i) {
      const double r = a + 0.125 * (gl.nodes[i] + 1);
      total += 0.125 * gl.weights[i] * std::pow(1 + r * r, -beta) * std::cyl_bessel_j(0.0, t * r) * r;
    }
  }
  return 2 * (beta - 1) * total;
}

TEST(Moffat, ClosedFormMatchesBesselForm) {
  for (double beta : {1.5, 2.5, 3.5}) {
    double worst = 0;
    for (double t = 0; t <= 40; t += 0.0137) {
      const double closed = Moffat::ft_closed_form(beta, t);
      const double bessel = Moffat::ft_bessel_form(beta, t);
      worst = std::max(worst, std::abs(bessel / closed - 1));
    }
    EXPECT_LE(worst, 1e-12) << "beta " << beta;
  }
  EXPECT_THROW(Moffat::ft_closed_form(2.7, 1.0), core::Error);
}

TEST(Moffat, BesselFormMatchesNumericalHankelTransform) {
  for (double beta : {3.5, 4.765}) {
    double worst = 0;
    for (double t : {0.0, 0.01, 0.1, 0.5, 1.0, 2.0, 3.7, 5.0, 8.0, 12.0}) {
      const double numeric = hankel_moffat(beta, t);
      const double bessel = Moffat::ft_bessel_form(beta, t);
      worst = std::max(worst, std::abs(bessel - numeric));
      EXPECT_NEAR(bessel, numeric, 1e-8 * std::max(numeric, 1e-3)) << "beta " << beta << " t " << t;
    }
    std::printf("beta %.3f: max |Bessel form - Hankel integral| = %.2e\n", beta, worst);
  }
}

TEST(Moffat, SmallKLimitKeepsRelativeAccuracy) {
  for (double beta : {1.2, 1.7, 2.5, 3.0, 4.765, 12.0, 40.0, 150.0}) {
    const double nu = beta - 1;
    EXPECT_EQ(Moffat::ft_bessel_form(beta, 0.0), 1.0);
    for (double t : {1e-300, 1e-30, 1e-9, 1e-4}) {
      // 1 - F = Gamma(1-nu)/Gamma(1+nu) (t/2)^{2 nu} + t^2/(4 (nu-1)) + ... (nu not an integer)
      const double u = 0.5 * t;
      double expected_deficit = u * u / (nu - 1);
      if (nu < 1) expected_deficit = std::tgamma(1 - nu) / std::tgamma(1 + nu) * std::pow(u, 2 * nu) + u * u / (nu - 1);
      const double f = Moffat::ft_bessel_form(beta, t);
      EXPECT_NEAR(f, 1 - expected_deficit, 2e-15 + 1e-3 * expected_deficit) << "beta " << beta << " t " << t;
    }
    // Far tail: 0, never NaN.
    EXPECT_EQ(Moffat::ft_bessel_form(beta, 1e6), 0.0);
  }
}

TEST(Moffat, KValueUsesFluxAndScaleRadius) {
  const Moffat m(2.5, 0.5, 3.0);
  EXPECT_DOUBLE_EQ(m.kvalue(0, 0).real(), 3.0);
  const double k = 2.0;
  EXPECT_NEAR(m.kvalue(k * 0.6, k * 0.8).real(), 3.0 * std::exp(-1.0) * 2.0, 1e-15);
  EXPECT_EQ(m.kvalue(1, 1).imag(), 0.0);
  // A general beta goes through the Bessel form.
  const Moffat g(4.765, 0.5);
  EXPECT_NEAR(g.kvalue_radial(3.0), Moffat::ft_bessel_form(4.765, 1.5), 1e-16);
}

TEST(Moffat, SizesMatchGalSimDefinitions) {
  const Moffat m = Moffat::from_fwhm(2.5, 0.8);
  EXPECT_NEAR(m.scale_radius(), 0.7076510959648599, 1e-15);
  EXPECT_NEAR(m.fwhm(), 0.8, 1e-15);
  EXPECT_NEAR(m.half_light_radius(), 0.5423586157135679, 1e-15);
  // xvalue at the FWHM radius is half the peak.
  EXPECT_NEAR(m.xvalue(0.4, 0) / m.xvalue(0, 0), 0.5, 1e-14);
  EXPECT_NEAR(m.xvalue(0, 0), 1.5 / (std::numbers::pi * m.scale_radius() * m.scale_radius()), 1e-14);
  // maxk: where F = maxk_threshold; GalSim 2.8.4 reports 13.047974530138507 (its root solver).
  EXPECT_NEAR(m.kvalue_radial(m.maxk()), 1e-3, 1e-15);
  EXPECT_NEAR(m.maxk(), 13.047974530138507, 1e-9);
  // stepk = pi / max(folding_threshold^(0.5/(1-beta)) rd, 5 hlr).
  EXPECT_NEAR(m.stepk(), 0.7591379286384269, 1e-14);
}

TEST(Moffat, GeneralBetaMaxkAndStepk) {
  GSParams gs;
  gs.maxk_threshold = 1e-4;
  const Moffat m(4.765, 0.9, 1.0, gs);
  EXPECT_NEAR(m.kvalue_radial(m.maxk()), 1e-4, 1e-17);
  const double r = std::max(std::pow(5e-3, 0.5 / (1 - 4.765)) * 0.9, 5 * m.half_light_radius());
  EXPECT_NEAR(m.stepk(), std::numbers::pi / r, 1e-14);
}

TEST(Moffat, XValueIsZeroBeyondTheXValueAccuracyRadius) {
  const Moffat m(2.5, 1.0);
  const double r_max = std::sqrt(std::pow(1e-5, 1.0 / (1.0 - 2.5)) - 1.0);
  EXPECT_GT(m.xvalue(0.999 * r_max, 0), 0.0);
  EXPECT_EQ(m.xvalue(1.001 * r_max, 0), 0.0);
}

TEST(Moffat, RejectsBadParameters) {
  for (double beta : {1.0, 1.1, 0.5, std::nan("")}) {
    EXPECT_THROW(Moffat(beta, 1.0), core::Error);
  }
  EXPECT_THROW(Moffat(2.5, 0.0), core::Error);
  EXPECT_THROW(Moffat(2.5, -1.0), core::Error);
  EXPECT_THROW(Moffat::from_fwhm(2.5, 0.0), core::Error);
  EXPECT_THROW(Moffat::from_fwhm(2.5, INFINITY), core::Error);
  try {
    Moffat(1.05, 1.0);
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("beta"), std::string::npos);
  }
}

}  // namespace
}  // namespace anacal::psf
