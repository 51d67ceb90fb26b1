// Sums, bias estimates and the jackknife of the constant-shear test, on synthetic catalogues.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "anacal/core/error.h"
#include "anacal/validation/bias_sums.h"

namespace anacal::validation {
namespace {

fpfs::FpfsRow row(double w, double e1, double e2, double r1, double r2) {
  fpfs::FpfsRow r{};
  r.w = w;
  r.e1 = e1;
  r.e2 = e2;
  r.de1_dg1 = r1;  // w de/dg = w r; dw/dg = 0
  r.de2_dg2 = r2;
  return r;
}

// A group whose +g/-g catalogues measure e = ±g (1 + m) R + c with R = 0.5 per galaxy.
PairSums synthetic_group(double g, double m, double c, int n, std::mt19937& rng) {
  std::normal_distribution<double> noise(0, 0.01);
  PairSums s;
  for (int sign = 0; sign < 2; ++sign) {
    std::vector<fpfs::FpfsRow> rows;
    for (int i = 0; i < n; ++i) {
      const double shear = (sign == 0 ? g : -g) * (1 + m);
      rows.push_back(row(1.0, 0.5 * shear + c * 0.5 + noise(rng), 0.001 + noise(rng), 0.5, 0.5));
    }
    s.add(sign, rows);
  }
  return s;
}

TEST(BiasSums, RecoversKnownBias) {
  std::mt19937 rng(3);
  std::vector<PairSums> groups;
  for (int k = 0; k < 20; ++k) groups.push_back(synthetic_group(0.02, 0.01, 2e-4, 50, rng));
  const BiasEstimate b = estimate_bias(groups, 0.02);
  EXPECT_NEAR(b.value.m, 0.01, 4 * b.m_err + 1e-12);
  EXPECT_NEAR(b.value.c, 2e-4, 4 * b.c_err + 1e-12);
  EXPECT_NEAR(b.value.c2, 0.002, 4 * b.c2_err + 1e-12);  // e2 = 0.001 per row, R = 0.5
  EXPECT_GT(b.m_err, 0);
  EXPECT_LT(b.m_err, 0.05);
  EXPECT_EQ(b.rows_plus, 1000);
  EXPECT_EQ(b.rows_minus, 1000);
  EXPECT_EQ(b.groups, 20);
}

TEST(BiasSums, NoiselessGroupsGiveExactBiasAndZeroError) {
  PairSums s;
  s.add(0, {row(2.0, 0.011, 0, 0.5, 0.5)});
  s.add(1, {row(2.0, -0.009, 0, 0.5, 0.5)});
  // m = (0.022 - (-0.018)) / (1 + 1) / 0.02 - 1 = 0; c = (0.022 - 0.018) / 2 = 0.002.
  const BiasValues v = bias_from_sums(s, 0.02);
  EXPECT_NEAR(v.m, 0.0, 1e-13);
  EXPECT_NEAR(v.c, 0.002, 1e-15);
  const std::vector<PairSums> same(4, s);
  const BiasEstimate b = estimate_bias(same, 0.02);
  EXPECT_NEAR(b.m_err, 0.0, 1e-15);
}

TEST(BiasSums, MergeOrderDoesNotChangeAnyBit) {
  std::mt19937 rng(11);
  std::vector<PairSums> groups;
  for (int k = 0; k < 12; ++k) groups.push_back(synthetic_group(0.08, -0.003, 1e-4, 37, rng));
  PairSums forward, backward;
  for (const auto& g : groups) forward += g;
  for (auto it = groups.rbegin(); it != groups.rend(); ++it) backward += *it;
  EXPECT_EQ(forward, backward);
  // Pairwise (tree) merges, as shards would do, give the same state too.
  PairSums left, right;
  for (int k = 0; k < 6; ++k) left += groups[k];
  for (int k = 6; k < 12; ++k) right += groups[k];
  left += right;
  EXPECT_EQ(left, forward);
  const BiasEstimate a = estimate_bias(groups, 0.08);
  std::shuffle(groups.begin(), groups.end(), rng);
  const BiasEstimate b = estimate_bias(groups, 0.08);
  EXPECT_EQ(a.value.m, b.value.m);
  EXPECT_EQ(a.value.c, b.value.c);
  // The jackknife mean is a floating-point sum in group order: equal to rounding.
  EXPECT_NEAR(a.m_err, b.m_err, 1e-14);
}

TEST(BiasSums, SubtractionUndoesAddition) {
  std::mt19937 rng(5);
  const PairSums a = synthetic_group(0.02, 0, 0, 10, rng), b = synthetic_group(0.02, 0, 0, 10, rng);
  PairSums t = a;
  t += b;
  t -= b;
  EXPECT_EQ(t, a);
}

TEST(BiasSums, JackknifeErrorMatchesFormula) {
  const std::vector<double> loo = {1.0, 2.0, 3.0};
  // (N-1)/N * sum (x - 2)^2 = 2/3 * 2
  EXPECT_NEAR(jackknife_error(loo), std::sqrt(4.0 / 3.0), 1e-15);
  EXPECT_THROW(jackknife_error(std::vector<double>{1.0}), core::Error);
}

TEST(BiasSums, RejectsEmptyOrSingleGroups) {
  PairSums empty;
  EXPECT_THROW(bias_from_sums(empty, 0.02), core::Error);
  try {
    bias_from_sums(empty, 0.02);
  } catch (const core::Error& e) {
    EXPECT_EQ(e.code(), core::ErrorCode::kFailedPrecondition);
  }
  std::mt19937 rng(1);
  const std::vector<PairSums> one = {synthetic_group(0.02, 0, 0, 5, rng)};
  EXPECT_THROW(estimate_bias(one, 0.02), core::Error);
  EXPECT_THROW(bias_from_sums(one[0], 0.0), core::Error);
}

TEST(BiasSums, ResponseIncludesTheWeightTerm) {
  fpfs::FpfsRow r = row(0.5, 0.2, -0.1, 0.4, 0.3);
  r.dw_dg1 = 2.0;
  r.dw_dg2 = -1.0;
  PairSums s;
  s.add(0, {r});
  EXPECT_DOUBLE_EQ(s.r11[0].value(), 2.0 * 0.2 + 0.5 * 0.4);
  EXPECT_DOUBLE_EQ(s.r22[0].value(), -1.0 * -0.1 + 0.5 * 0.3);
  EXPECT_DOUBLE_EQ(s.we1[0].value(), 0.1);
  EXPECT_EQ(s.w_positive[0], 1);
  EXPECT_EQ(s.rows[1], 0);
}

}  // namespace
}  // namespace anacal::validation
