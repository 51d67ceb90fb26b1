#pragma once
// The binned tangential-shear profile from stacked sums (docs/design/lensing.md §3):
//   ⟨g_T⟩_b = Σ_b e_T / Σ_b R_T with the response of each bin (never a global mean),
// the same for g_X, the global-response variant for comparison, and errors from shape noise, a
// delete-one-catalogue jackknife or a seeded bootstrap over catalogues (with the covariance).
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "anacal/analysis/profile_sums.h"

namespace anacal::analysis {

enum class ErrorMethod {
  kNone,
  kShapeNoise,  // σ² = Σ e_T² / (Σ R_T)², sources independent
  kJackknife,   // delete one catalogue, (K − 1)/K Σ (g_k − ḡ)(g_k − ḡ)ᵀ
  kBootstrap,   // catalogues resampled with replacement, sample covariance
};

struct ErrorOptions {
  ErrorMethod method = ErrorMethod::kShapeNoise;
  int bootstrap_samples = 1000;
  std::uint64_t seed = 1;
  // "none", "shape", "jackknife" or "bootstrap:N" (kInvalidArgument otherwise).
  static ErrorOptions parse(std::string_view text, std::uint64_t seed = 1);
};
std::string to_string(ErrorMethod method);

struct ProfileBin {
  double theta_lo = 0, theta_hi = 0;
  double theta_mean = 0;  // R_T-weighted Σ R_T θ / Σ R_T
  double g_t = 0, g_t_err = 0, g_x = 0, g_x_err = 0;
  double g_t_global = 0, g_x_global = 0;  // ⟨e⟩_b / ⟨R_T⟩ over all bins (biased; comparison only)
  double r_t = 0, r_x = 0;  // mean response per source
  double sum_r_t = 0, sum_w = 0;
  std::int64_t n_sources = 0;
};

struct Profile {
  std::vector<ProfileBin> bins;
  double global_r_t = 0;  // Σ R_T / N over all binned sources
  ErrorMethod error_method = ErrorMethod::kShapeNoise;
  int num_catalogues = 0;  // parts given (the resampling units)
  int bootstrap_samples = 0;
  std::uint64_t seed = 0;
  // Row-major N×N covariances of g_T and g_X (jackknife or bootstrap; diagonal otherwise);
  // the rows and columns of empty bins are NaN.
  std::vector<double> cov_t, cov_x;
  // Bins with no sources: their row is NaN with n_sources = 0 (not an error).
  std::vector<std::size_t> empty_bins;
};

// parts: one ProfileSums per catalogue (or per resampling unit); their sum is the stack.
// A bin with no sources in the stack is a NaN row with n_sources = 0 (listed in empty_bins);
// kFailedPrecondition if every bin is empty, or for a bin with sources but Σ R_T <= 0 (naming
// it), also in any jackknife or bootstrap resample; kInvalidArgument for jackknife/bootstrap
// with fewer than 2 parts.
Profile estimate_profile(const std::vector<ProfileSums>& parts, const ErrorOptions& errors = {});

ProfileSums total(const std::vector<ProfileSums>& parts);  // kInvalidArgument for none

}  // namespace anacal::analysis
