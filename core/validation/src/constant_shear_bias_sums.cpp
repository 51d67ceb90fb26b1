#include "anacal/validation/bias_sums.h"

#include <cmath>
#include <string>

#include "anacal/core/error.h"

namespace anacal::validation {

void PairSums::add(int s, const std::vector<fpfs::FpfsRow>& catalogue) {
  for (const fpfs::FpfsRow& r : catalogue) {
    we1[s].add(r.w * r.e1);
    we2[s].add(r.w * r.e2);
    r11[s].add(r.dw_dg1 * r.e1 + r.w * r.de1_dg1);
    r22[s].add(r.dw_dg2 * r.e2 + r.w * r.de2_dg2);
    w_positive[s] += r.w > 0;
  }
  rows[s] += static_cast<std::int64_t>(catalogue.size());
}

PairSums& PairSums::operator+=(const PairSums& o) {
  for (int s = 0; s < 2; ++s) {
    we1[s] += o.we1[s];
    r11[s] += o.r11[s];
    we2[s] += o.we2[s];
    r22[s] += o.r22[s];
    rows[s] += o.rows[s];
    w_positive[s] += o.w_positive[s];
  }
  return *this;
}

PairSums& PairSums::operator-=(const PairSums& o) {
  for (int s = 0; s < 2; ++s) {
    we1[s] -= o.we1[s];
    r11[s] -= o.r11[s];
    we2[s] -= o.we2[s];
    r22[s] -= o.r22[s];
    rows[s] -= o.rows[s];
    w_positive[s] -= o.w_positive[s];
  }
  return *this;
}

BiasValues bias_from_sums(const PairSums& s, double g_true) {
  if (!(g_true > 0)) core::fail(core::ErrorCode::kInvalidArgument, "bias: the true shear must be > 0");
  // Differences of exact sums first, then one rounding each.
  const double diff1 = (s.we1[0] - s.we1[1]).value(), sum1 = (s.we1[0] + s.we1[1]).value();
  const double r1 = (s.r11[0] + s.r11[1]).value();
  const double e2 = (s.we2[0] + s.we2[1]).value(), r2 = (s.r22[0] + s.r22[1]).value();
  if (!(r1 > 0) || !(r2 > 0))
    core::fail(core::ErrorCode::kFailedPrecondition,
               "bias: the summed response is not positive (R11 = " + std::to_string(r1) + ", R22 = " +
                   std::to_string(r2) + "); no weighted galaxy was measured");
  return {diff1 / r1 / g_true - 1, sum1 / r1, e2 / r2};
}

double jackknife_error(std::span<const double> loo) {
  const std::size_t n = loo.size();
  if (n < 2) core::fail(core::ErrorCode::kInvalidArgument, "jackknife: needs at least 2 groups");
  double mean = 0;
  for (double v : loo) mean += v;
  mean /= static_cast<double>(n);
  double ss = 0;
  for (double v : loo) ss += (v - mean) * (v - mean);
  return std::sqrt(ss * static_cast<double>(n - 1) / static_cast<double>(n));
}

BiasEstimate estimate_bias(std::span<const PairSums> groups, double g_true) {
  const std::size_t n = groups.size();
  if (n < 2) core::fail(core::ErrorCode::kInvalidArgument, "bias: the jackknife needs at least 2 groups");
  PairSums total;
  for (const PairSums& g : groups) total += g;
  BiasEstimate out;
  out.value = bias_from_sums(total, g_true);
  std::vector<double> m(n), c(n), c2(n);
  for (std::size_t k = 0; k < n; ++k) {
    PairSums loo = total;
    loo -= groups[k];
    const BiasValues v = bias_from_sums(loo, g_true);
    m[k] = v.m;
    c[k] = v.c;
    c2[k] = v.c2;
  }
  out.m_err = jackknife_error(m);
  out.c_err = jackknife_error(c);
  out.c2_err = jackknife_error(c2);
  out.rows_plus = total.rows[0];
  out.rows_minus = total.rows[1];
  out.w_positive_plus = total.w_positive[0];
  out.w_positive_minus = total.w_positive[1];
  out.groups = static_cast<int>(n);
  return out;
}

}  // namespace anacal::validation
