#pragma once
// The multiplicative shear bias m = g_obs/g_true − 1 = a + b g_true² (docs/design/lensing.md §8.4), by weighted
// least squares with design rows [1, g²] and weights 1/σ_m². This is scipy's curve_fit estimate; its
// covariance is (AᵀWA)⁻¹ with absolute_sigma=True, and that times χ²/(N − 2) otherwise.
#include <span>
#include <string>

namespace anacal::fit {

struct BiasFitSummary {
  double a = 0, b = 0;
  double cov_aa = 0, cov_ab = 0, cov_bb = 0;  // (AᵀWA)⁻¹ (absolute σ), the default
  double scaled_cov_aa = 0, scaled_cov_ab = 0, scaled_cov_bb = 0;  // × χ²/(N − 2) (relative σ)
  double chi2 = 0;
  int points = 0, dof = 0;
  bool usable = false;  // N >= 3 and a well-conditioned design (distinct g²)
  std::string message;
  double sigma_a() const;
  double sigma_b() const;
  std::string brief_report() const;
};

// kInvalidArgument for unequal lengths, fewer than 2 points, non-finite values, σ <= 0, or a
// singular design (all g² equal), naming `source`.
BiasFitSummary fit_shear_bias(std::span<const double> g_true, std::span<const double> m, std::span<const double> sigma_m,
                              const std::string& source = "bias table");

}  // namespace anacal::fit
