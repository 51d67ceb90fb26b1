#pragma once
// Mergeable sums of a +g/-g constant-shear test and the bias estimates made from them (docs/design/fpfs.md §9):
//   m = (Σε⁺ − Σε⁻)/(ΣR⁺ + ΣR⁻)/g_true − 1,   c = (Σε⁺ + Σε⁻)/(ΣR⁺ + ΣR⁻)
// on the sheared component (1), and c2 the same on the unsheared component 2 (ε = w e, R the
// full response dw/dg e + w de/dg). Every sum is an analysis::ExactSum, so group results merge and
// jackknife-subtract bit for bit in any order.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "anacal/analysis/exact_sum.h"
#include "anacal/fpfs/catalogue.h"

namespace anacal::validation {

// Index 0 = the +g image, 1 = the -g image.
struct PairSums {
  std::array<analysis::ExactSum, 2> we1, r11, we2, r22;
  std::array<std::int64_t, 2> rows{0, 0}, w_positive{0, 0};

  void add(int sign_index, const std::vector<fpfs::FpfsRow>& catalogue);
  PairSums& operator+=(const PairSums& o);
  PairSums& operator-=(const PairSums& o);
  friend bool operator==(const PairSums&, const PairSums&) = default;
};

struct BiasValues {
  double m = 0, c = 0, c2 = 0;
};
// kFailedPrecondition when Σ R⁺ + Σ R⁻ is not positive (nothing with weight was measured).
BiasValues bias_from_sums(const PairSums& sums, double g_true);

struct BiasEstimate {
  BiasValues value;  // from the total over all groups
  double m_err = 0, c_err = 0, c2_err = 0;  // delete-one-group jackknife standard errors
  std::int64_t rows_plus = 0, rows_minus = 0, w_positive_plus = 0, w_positive_minus = 0;
  int groups = 0;
};

// Jackknife over `groups` (>= 2; kInvalidArgument otherwise): σ² = (N−1)/N Σ (θ₋ₖ − θ̄)².
BiasEstimate estimate_bias(std::span<const PairSums> groups, double g_true);

// Jackknife standard error from the N leave-one-out values of a statistic (N >= 2):
// sqrt((N−1)/N Σ (θ₋ₖ − θ̄)²). Shared by the bias estimates and the m(g) fit.
double jackknife_error(std::span<const double> leave_one_out);

}  // namespace anacal::validation
