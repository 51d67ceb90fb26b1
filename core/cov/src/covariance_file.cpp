#include "anacal/cov/covariance_file.h"

#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include "anacal/core/number_text.h"

namespace anacal::cov {
namespace {

// Shortest representation that round-trips (0.3, not 0.29999999999999999).

std::string list(const std::vector<double>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) s += ',';
    s += core::format_shortest(v[i]);
  }
  return s;
}

}  // namespace

Metadata describe(const CovarianceResult& r) {
  const CovarianceConfig& c = r.config;
  Metadata m;
  m.emplace_back("quantity", "Gaussian covariance of gamma_T (Wu et al. 2019 / Jeong, Komatsu & Jain 2009)");
  m.emplace_back("variant", std::string(to_string(c.variant)));
  m.emplace_back("richness_bin", core::format_shortest(c.lambda_lo) + "," + core::format_shortest(c.lambda_hi));
  m.emplace_back("n_clusters", core::format_shortest(r.n_clusters));
  m.emplace_back("mean_bias", core::format_shortest(r.mean_bias));
  m.emplace_back("counts_source", r.counts_from_halo
                                      ? "core/halo: Tinker08 200c + Tinker10, lnA " + core::format_shortest(c.counts.relation.ln_a) +
                                            " B " + core::format_shortest(c.counts.relation.b) + " sigma_lnlambda " +
                                            core::format_shortest(c.counts.relation.sigma_ln_lambda) + ", z " + core::format_shortest(c.counts.z_min) +
                                            "-" + core::format_shortest(c.counts.z_max) + " in " + std::to_string(c.counts.z_shells) +
                                            " shell(s), " + c.counts_cosmology.name
                                      : "given");
  m.emplace_back("theta_edges_arcsec", list(r.edges_arcsec));
  m.emplace_back("area_deg2", core::format_shortest(c.area_deg2));
  m.emplace_back("f_sky", core::format_shortest(r.f_sky));
  m.emplace_back("n_h_per_sr", core::format_shortest(r.n_h_per_sr));
  m.emplace_back("n_s_arcmin2", core::format_shortest(c.n_source_arcmin2));
  m.emplace_back("sigma_gamma", core::format_shortest(c.sigma_gamma));
  m.emplace_back("z_source", core::format_shortest(c.z_source));
  m.emplace_back("z_halo_slab", core::format_shortest(c.z_halo_min) + "," + core::format_shortest(c.z_halo_max));
  m.emplace_back("z_kappa_min", core::format_shortest(r.z_kappa_min));
  m.emplace_back("cross_term", c.variant == Variant::kPaper ? "yes" : "no");
  m.emplace_back("lss_cosmology", c.lss_cosmology.name + " (h " + core::format_shortest(c.lss_cosmology.h) + ", Om " +
                                      core::format_shortest(c.lss_cosmology.omega_m0) + ", Ob " + core::format_shortest(c.lss_cosmology.omega_b0) +
                                      ", ns " + core::format_shortest(c.lss_cosmology.n_s) + ", sigma8 " + core::format_shortest(c.lss_cosmology.sigma8) +
                                      ", linear EH98 P(k), Limber)");
  m.emplace_back("ell_range", core::format_shortest(c.ell_min) + "," + core::format_shortest(c.ell_max_factor) + "/theta_min");
  return m;
}

void write_covariance_csv(const std::string& path, const CovarianceResult& r, bool overwrite) {
  analysis::write_covariance_csv(path, {r.n, r.total, {}}, describe(r), overwrite);
}

}  // namespace anacal::cov
