#include "anacal/cov/covariance_request.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "anacal/analysis/bins.h"
#include "anacal/analysis/profile_io.h"
#include "anacal/core/error.h"
#include "anacal/cov/covariance_file.h"

namespace anacal::cov {

CovarianceConfig covariance_config(const CovarianceRequest& q) {
  CovarianceConfig c;
  c.lambda_lo = q.richness_lo, c.lambda_hi = q.richness_hi;
  c.edges_arcsec = analysis::BinSpec::parse(q.bins).edges;  // kInvalidArgument naming the spec
  c.z_halo_min = q.z_lens_min, c.z_halo_max = q.z_lens_max;
  c.z_source = q.z_source;
  c.variant = parse_variant(q.variant);
  if (q.n_clusters.has_value() != q.mean_bias.has_value())
    core::fail(core::ErrorCode::kInvalidArgument,
               "--n-clusters and --mean-bias go together (or neither: counts from the mass function)");
  if (q.n_clusters) c.n_clusters = *q.n_clusters, c.mean_bias = *q.mean_bias;
  c.counts.z_min = q.counts_z_min, c.counts.z_max = q.counts_z_max;
  c.counts.z_shells = q.counts_z_shells;
  c.area_deg2 = q.area_deg2;
  c.n_source_arcmin2 = q.n_source;
  c.sigma_gamma = q.sigma_gamma;
  c.threads = q.threads;
  return c;
}

CovarianceResult run_covariance(const CovarianceRequest& q) { return gaussian_covariance(covariance_config(q)); }

std::string covariance_csv(const CovarianceResult& r) {
  return analysis::covariance_csv_text({r.n, r.total, {}}, describe(r));
}

std::string covariance_json(const CovarianceResult& r) {
  nlohmann::ordered_json j;
  for (const auto& [key, value] : describe(r)) j["inputs"][key] = value;
  j["n_clusters"] = r.n_clusters;
  j["mean_bias"] = r.mean_bias;
  j["f_sky"] = r.f_sky;
  j["theta_edges_arcsec"] = r.edges_arcsec;
  j["sigma"] = r.sigma();
  for (std::size_t t = 0; t < kNumTerms; ++t) {
    std::vector<double> d(r.n);
    for (std::size_t i = 0; i < r.n; ++i) d[i] = std::sqrt(r.terms[t][i * r.n + i]);
    j["sigma_diag"][std::string(term_name(static_cast<Term>(t)))] = d;
  }
  std::vector<std::vector<double>> rows(r.n, std::vector<double>(r.n));
  for (std::size_t i = 0; i < r.n; ++i)
    for (std::size_t k = 0; k < r.n; ++k) rows[i][k] = r(i, k);
  j["covariance"] = rows;
  return j.dump(1) + '\n';
}

}  // namespace anacal::cov
