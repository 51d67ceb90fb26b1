#include "anacal/lensing/nfw_functions.h"

#include <gtest/gtest.h>
#include <quadmath.h>

#include <cmath>
#include <iostream>
#include <numbers>

namespace anacal::lensing {
namespace {

// The closed forms of docs/design/lensing.md §2.4 in binary128: their cancellation near x = 1 (~1e-34/|x − 1|)
// and for small x stays far below double precision over the range tested.
__float128 f_quad(__float128 x) {
  const __float128 one = 1;
  if (x < one) return (one - 2 * atanhq(sqrtq((one - x) / (one + x))) / sqrtq(one - x * x)) / (x * x - one);
  if (x > one) return (one - 2 * atanq(sqrtq((x - one) / (one + x))) / sqrtq(x * x - one)) / (x * x - one);
  return one / 3;
}

__float128 g_quad(__float128 x) {
  const __float128 one = 1;
  if (x < one) return logq(x / 2) + acoshq(one / x) / sqrtq(one - x * x);
  if (x > one) return logq(x / 2) + acosq(one / x) / sqrtq(x * x - one);
  return one + logq(one / 2);
}

double rel(double ours, __float128 exact) { return static_cast<double>(fabsq((ours - exact) / exact)); }

TEST(NfwFunctions, ExactValuesAtOne) {
  EXPECT_NEAR(nfw_f(1.0), 1.0 / 3.0, 1e-16);
  EXPECT_NEAR(nfw_g(1.0), 1.0 - std::numbers::ln2, 1e-16);
  EXPECT_EQ(nfw_g(0.0), 0.0);
}

TEST(NfwFunctions, NeighbourhoodOfOneAgreesWithBinary128ClosedForms) {
  double worst_f = 0, worst_g = 0;
  for (int k = 3; k <= 12; ++k) {
    for (double sign : {-1.0, 1.0}) {
      const double x = 1.0 + sign * std::pow(10.0, -k);
      worst_f = std::max(worst_f, rel(nfw_f(x), f_quad(x)));
      worst_g = std::max(worst_g, rel(nfw_g(x), g_quad(x)));
    }
  }
  std::cout << "[ accuracy ] x = 1 +- 1e-3..1e-12: F worst rel " << worst_f << ", g worst rel " << worst_g << "\n";
  EXPECT_LT(worst_f, 1e-15);
  EXPECT_LT(worst_g, 1e-15);
}

TEST(NfwFunctions, MatchTheSpecSeriesNearOne) {
  // docs/design/lensing.md §2.4: F(1 + ε) ≈ 1/3 − (2/5)ε + (13/35)ε², g(1 + ε) ≈ (1 − ln 2) + ε/3 − ε²/30;
  // the next terms are O(ε³).
  for (double eps : {1e-3, -1e-3, 1e-4, -1e-4, 1e-6, -1e-6, 1e-8, -1e-8}) {
    const double f_series = 1.0 / 3.0 - 0.4 * eps + 13.0 / 35.0 * eps * eps;
    const double g_series = (1.0 - std::numbers::ln2) + eps / 3.0 - eps * eps / 30.0;
    const double tol = std::max(2.0 * std::abs(eps * eps * eps), 1e-15);
    EXPECT_NEAR(nfw_f(1.0 + eps), f_series, tol) << eps;
    EXPECT_NEAR(nfw_g(1.0 + eps), g_series, tol) << eps;
  }
}

TEST(NfwFunctions, WholeRangeAgreesWithBinary128ClosedForms) {
  // Log-spaced from 1e-8 to 1e5, plus both sides of the series boundary |t| = 0.15.
  double worst_f = 0, worst_g = 0, at_f = 0, at_g = 0;
  auto check = [&](double x) {
    const double ef = rel(nfw_f(x), f_quad(x)), eg = rel(nfw_g(x), g_quad(x));
    if (ef > worst_f) worst_f = ef, at_f = x;
    if (eg > worst_g) worst_g = eg, at_g = x;
  };
  for (int i = 0; i <= 1300; ++i) check(std::pow(10.0, -8.0 + i * 0.01));
  const double x_lo = (1 - 0.15) / (1 + 0.15), x_hi = (1 + 0.15) / (1 - 0.15);
  for (double x : {x_lo, x_hi})
    for (double d : {-1e-12, 0.0, 1e-12}) check(x * (1 + d));
  std::cout << "[ accuracy ] 1e-8 <= x <= 1e5: F worst rel " << worst_f << " at x = " << at_f << ", g worst rel "
            << worst_g << " at x = " << at_g << "\n";
  EXPECT_LT(worst_f, 4e-15);
  EXPECT_LT(worst_g, 4e-15);
}

TEST(NfwFunctions, ContinuousAcrossTheSeriesBoundary) {
  for (double x : {(1 - 0.15) / (1 + 0.15), (1 + 0.15) / (1 - 0.15)}) {
    const double below = std::nextafter(x, 0.0), above = std::nextafter(x, 2.0);
    // Each side is within ~1.3e-15 of the exact value there (WholeRange...), so the jump is too.
    EXPECT_NEAR(nfw_f(below), nfw_f(above), 3e-15 * nfw_f(x)) << x;
    EXPECT_NEAR(nfw_g(below), nfw_g(above), 3e-15 * nfw_g(x)) << x;
  }
}

TEST(NfwFunctions, PeakDeflectionFactor) {
  const double peak = nfw_max_g_over_x();
  for (int i = 0; i <= 2000; ++i) {
    const double x = std::pow(10.0, -3.0 + i * 0.003);
    EXPECT_LE(nfw_g(x) / x, peak * (1 + 1e-15)) << x;
  }
  EXPECT_GT(peak, nfw_g(1.0));  // the maximum lies beyond x = 1 (α_max > α_Rs)
}

}  // namespace
}  // namespace anacal::lensing
