#include "anacal/cosmology/integrate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "anacal/core/error.h"

namespace anacal::cosmology {
namespace {

TEST(GaussLegendre, RulesAreSymmetricAndExactForPolynomials) {
  for (int n : {1, 2, 5, 20, 64}) {
    const GaussLegendreRule& rule = gauss_legendre(n);
    ASSERT_EQ(rule.nodes.size(), static_cast<std::size_t>(n));
    double wsum = 0;
    for (int i = 0; i < n; ++i) {
      wsum += rule.weights[i];
      EXPECT_NEAR(rule.nodes[i], -rule.nodes[n - 1 - i], 1e-15);
      if (i > 0) {
        EXPECT_LT(rule.nodes[i - 1], rule.nodes[i]);
      }
    }
    EXPECT_NEAR(wsum, 2.0, 1e-14) << n;
    // Exact up to degree 2n − 1: ∫_{-1}^{1} x^k dx = 2/(k + 1) for even k.
    for (int k = 0; k <= 2 * n - 1; k += 2) {
      const double integral = integrate_gauss_legendre([k](double x) { return std::pow(x, k); }, -1.0, 1.0, rule);
      EXPECT_NEAR(integral, 2.0 / (k + 1), 1e-14) << "n " << n << " k " << k;
    }
  }
  EXPECT_EQ(&gauss_legendre(20), &gauss_legendre(20));  // cached
  EXPECT_THROW(gauss_legendre(0), core::Error);
  EXPECT_THROW(gauss_legendre(201), core::Error);
}

TEST(Integrate, SmoothAndPeakedIntegrandsToTolerance) {
  EXPECT_NEAR(integrate([](double x) { return std::exp(x); }, 0.0, 3.0), std::exp(3.0) - 1.0, 1e-13);
  EXPECT_NEAR(integrate([](double x) { return 1.0 / (1.0 + x * x); }, -50.0, 50.0), 2.0 * std::atan(50.0), 1e-13);
  // A narrow peak forces bisection.
  const double s = 1e-3;
  EXPECT_NEAR(integrate([s](double x) { return std::exp(-0.5 * x * x / (s * s)); }, -1.0, 1.0),
              s * std::sqrt(2.0 * std::numbers::pi), 1e-14);
  EXPECT_EQ(integrate([](double) { return 1.0; }, 2.0, 2.0), 0.0);
  EXPECT_NEAR(integrate([](double x) { return x; }, 1.0, 0.0), -0.5, 1e-15);
}

}  // namespace
}  // namespace anacal::cosmology
