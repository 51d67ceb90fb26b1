#pragma once
// The covariance as its callers state it (`anacal-cli covariance`, `fit catalog --richness-bin`,
// the server's ComputeCovariance): plain values and option texts, turned into a CovarianceConfig
// here, and the reports of a result (the CSV file text and the `--format json` document).
#include <optional>
#include <string>

#include "anacal/cov/gaussian_covariance.h"

namespace anacal::cov {

struct CovarianceRequest {
  double richness_lo = 120, richness_hi = 200;
  std::string bins = "linear:15:495:15";  // analysis::BinSpec in arcsec
  double z_lens_min = 0.2, z_lens_max = 0.4;  // the halo slab of C_hh and C_hk
  double z_source = 1.0;
  std::string variant = "paper";  // paper | codelike
  std::optional<double> n_clusters, mean_bias;  // both or neither (then from core/halo)
  double counts_z_min = 0.2, counts_z_max = 0.85;
  int counts_z_shells = 1;
  double area_deg2 = 18000, n_source = 27, sigma_gamma = 0.3;
  int threads = 0;
};

// kInvalidArgument naming the option (--bins spec, --variant, --n-clusters/--mean-bias pairing);
// the rest is CovarianceConfig::validate's.
CovarianceConfig covariance_config(const CovarianceRequest& request);
CovarianceResult run_covariance(const CovarianceRequest& request);  // gaussian_covariance(covariance_config(.))

// The file `anacal-cli covariance` writes (title, describe() header, N rows).
std::string covariance_csv(const CovarianceResult& result);
// `covariance --format json`: inputs, n_clusters, mean_bias, f_sky, edges, sigma, each term's
// σ on the diagonal and the matrix, indented by 1, newline-terminated.
std::string covariance_json(const CovarianceResult& result);

}  // namespace anacal::cov
