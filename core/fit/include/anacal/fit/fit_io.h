#pragma once
// The text inputs of the fits: a profile table (CSV with a header), an N × N covariance (CSV of
// numbers) and a shear-bias table. Lines starting with '#' and blank lines are skipped everywhere.
// Errors are kInvalidArgument (kNotFound for a missing file) and name the file, line and column.
#include <string>
#include <vector>

#include "anacal/fit/profile_fit.h"

namespace anacal::fit {

// Columns theta_lo, theta_hi, g_t and, optionally, the error as g_t_err or sigma (either name);
// other columns are ignored. Without an error column a covariance must be added before fitting.
// Also an ECSV profile (`anacal-cli profile -o P.ecsv`), whose radii may be CLMM's radius_min /
// radius_max / gt / gt_err in arcsec; radii in Mpc (r_lo/r_hi, or a unit other than arcsec) are
// refused, naming --radius-unit arcsec.
ProfileData read_profile_csv(const std::string& path);

// Leaves out of `data` the bins whose g_t is NaN (the empty bins of `anacal-cli profile`, n = 0):
// their radii, g_t, sigma and, when it is N x N, the covariance's rows and columns. Returns the
// indices (in the table read) of the bins left out.
std::vector<std::size_t> drop_empty_bins(ProfileData& data);
// The covariance of a profile of `n` bins with `dropped` bins left out: an n x n matrix loses their
// rows and columns, a matrix of the bins kept is returned as it is; kInvalidArgument naming
// `source` for any other size.
std::vector<double> covariance_for_kept_bins(std::vector<double> covariance, std::size_t n,
                                             const std::vector<std::size_t>& dropped, const std::string& source);

// core/analysis' covariance file (analysis::read_covariance_csv: size against `expected_bins`
// when > 0, square, finite) plus the fit's checks: symmetric and positive-definite
// (validate_covariance), naming the file.
std::vector<double> read_covariance_csv(const std::string& path, std::size_t expected_bins = 0);

struct BiasTable {
  std::vector<double> g_true, m, sigma_m;
};
// Columns g_true, m, sigma_m.
BiasTable read_bias_csv(const std::string& path);

}  // namespace anacal::fit
