#pragma once
// Covariance files: N rows of N comma-separated numbers (row = bin), `# key: value` comment lines
// first, no column header — the format `anacal-cli fit profile --covariance` reads (the same as
// core/analysis' read_covariance_csv). Numbers are written in the shortest form that
// round-trips. Writing is
// atomic (io::AtomicOutput) and refuses an existing file unless overwrite.
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "anacal/cov/gaussian_covariance.h"

namespace anacal::cov {

using Metadata = std::vector<std::pair<std::string, std::string>>;

struct CovarianceMatrix {
  std::size_t n = 0;
  std::vector<double> values;  // row-major
  Metadata meta;               // the `# key: value` lines, in order
  double operator()(std::size_t i, std::size_t j) const { return values[i * n + j]; }
};

// The inputs of a result as header lines: richness bin, N_cl, b̄ (and where they came from), bin
// edges, f_sky, n_s, σ_γ, z ranges, variant, cosmology.
Metadata describe(const CovarianceResult& result);

void write_covariance_csv(const std::string& path, std::size_t n, const std::vector<double>& values,
                          const Metadata& meta, bool overwrite = false);
void write_covariance_csv(const std::string& path, const CovarianceResult& result, bool overwrite = false);
// kNotFound for a missing file; kInvalidArgument naming the file and line for ragged rows,
// non-numbers, non-finite values, a non-square matrix or no rows.
CovarianceMatrix read_covariance_csv(const std::string& path);

}  // namespace anacal::cov
