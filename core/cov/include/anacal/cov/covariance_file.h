#pragma once
// Covariance files of core/cov: core/analysis' one covariance format (analysis::write/
// read_covariance_csv: N rows of N numbers, `# key: value` header lines, shortest round-trip
// numbers, atomic writes), with the inputs of the result as the header.
#include <string>

#include "anacal/analysis/profile_io.h"
#include "anacal/cov/gaussian_covariance.h"

namespace anacal::cov {

using Metadata = analysis::Metadata;

// The inputs of a result as header lines: richness bin, N_cl, b̄ (and where they came from), bin
// edges, f_sky, n_s, σ_γ, z ranges, variant, cosmology.
Metadata describe(const CovarianceResult& result);

// analysis::write_covariance_csv of the total covariance with describe(result) as the header.
void write_covariance_csv(const std::string& path, const CovarianceResult& result, bool overwrite = false);

}  // namespace anacal::cov
