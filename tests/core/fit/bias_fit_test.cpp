// The shear-bias fit against a weighted least-squares solution written out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/fit/bias_fit.h"

namespace anacal::fit {
namespace {

TEST(ShearBiasFit, MatchesHandComputedWeightedLeastSquares) {
  const std::vector<double> g{0.01, 0.02, 0.04, 0.08}, m{0.0011, 0.0004, 0.0027, 0.0062},
      s{0.001, 0.002, 0.0015, 0.001};
  // Normal matrix N = Σ w [1 x; x x²], right side t = Σ w m [1; x], x = g², w = 1/σ².
  double n00 = 0, n01 = 0, n11 = 0, t0 = 0, t1 = 0;
  for (int i = 0; i < 4; ++i) {
    const double w = 1 / (s[i] * s[i]), x = g[i] * g[i];
    n00 += w, n01 += w * x, n11 += w * x * x, t0 += w * m[i], t1 += w * x * m[i];
  }
  const double det = n00 * n11 - n01 * n01;
  const double a = (n11 * t0 - n01 * t1) / det, b = (n00 * t1 - n01 * t0) / det;
  double chi2 = 0;
  for (int i = 0; i < 4; ++i) chi2 += std::pow((m[i] - a - b * g[i] * g[i]) / s[i], 2);

  const BiasFitSummary r = fit_shear_bias(g, m, s);
  EXPECT_NEAR(r.a, a, 1e-12 * std::abs(a) + 1e-15);
  EXPECT_NEAR(r.b, b, 1e-10 * std::abs(b));
  EXPECT_NEAR(r.cov_aa, n11 / det, 1e-12 * n11 / det);
  EXPECT_NEAR(r.cov_bb, n00 / det, 1e-12 * n00 / det);
  EXPECT_NEAR(r.cov_ab, -n01 / det, 1e-12 * n01 / det);
  EXPECT_NEAR(r.chi2, chi2, 1e-10 * chi2);
  EXPECT_NEAR(r.scaled_cov_bb, r.cov_bb * chi2 / 2, 1e-10 * r.cov_bb * chi2);
  EXPECT_EQ(r.dof, 2);
  EXPECT_TRUE(r.usable);
  EXPECT_NEAR(r.sigma_b(), std::sqrt(n00 / det), 1e-12 * std::sqrt(n00 / det));
  EXPECT_NE(r.brief_report().find("b = "), std::string::npos);
}

TEST(ShearBiasFit, ExactDataGiveExactParameters) {
  std::vector<double> g, m, s;
  for (double x : {0.0, 0.02, 0.05, 0.1, 0.2}) {
    g.push_back(x);
    m.push_back(-0.001 + 0.845 * x * x);
    s.push_back(0.001);
  }
  const BiasFitSummary r = fit_shear_bias(g, m, s);
  EXPECT_NEAR(r.a, -0.001, 1e-14);
  EXPECT_NEAR(r.b, 0.845, 1e-11);
  EXPECT_NEAR(r.chi2, 0.0, 1e-16);
}

TEST(ShearBiasFit, BadTablesAreClearErrors) {
  const std::vector<double> g{0.01, 0.02, 0.03}, m{0, 0, 0}, s{1e-3, 1e-3, 1e-3};
  EXPECT_THROW(fit_shear_bias(g, m, std::vector<double>{1e-3, 1e-3}), core::Error);
  EXPECT_THROW(fit_shear_bias(std::vector<double>{0.1}, std::vector<double>{0}, std::vector<double>{1}), core::Error);
  EXPECT_THROW(fit_shear_bias(g, m, std::vector<double>{1e-3, 0, 1e-3}), core::Error);
  EXPECT_THROW(fit_shear_bias(g, std::vector<double>{0, NAN, 0}, s), core::Error);
  try {
    fit_shear_bias(std::vector<double>{0.02, -0.02, 0.02}, m, s, "bias.csv");
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("bias.csv: the design is singular"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace anacal::fit
