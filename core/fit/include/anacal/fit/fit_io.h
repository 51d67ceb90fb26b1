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
ProfileData read_profile_csv(const std::string& path);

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
