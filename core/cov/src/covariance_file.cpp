#include "anacal/cov/covariance_file.h"

#include <charconv>
#include <cmath>
#include <string>
#include <vector>

namespace anacal::cov {
namespace {

// Shortest representation that round-trips (0.3, not 0.29999999999999999).
std::string num(double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

std::string list(const std::vector<double>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) s += ',';
    s += num(v[i]);
  }
  return s;
}

}  // namespace

Metadata describe(const CovarianceResult& r) {
  const CovarianceConfig& c = r.config;
  Metadata m;
  m.emplace_back("quantity", "Gaussian covariance of gamma_T (Wu et al. 2019 / Jeong, Komatsu & Jain 2009)");
  m.emplace_back("variant", std::string(to_string(c.variant)));
  m.emplace_back("richness_bin", num(c.lambda_lo) + "," + num(c.lambda_hi));
  m.emplace_back("n_clusters", num(r.n_clusters));
  m.emplace_back("mean_bias", num(r.mean_bias));
  m.emplace_back("counts_source", r.counts_from_halo
                                      ? "core/halo: Tinker08 200c + Tinker10, lnA " + num(c.counts.relation.ln_a) +
                                            " B " + num(c.counts.relation.b) + " sigma_lnlambda " +
                                            num(c.counts.relation.sigma_ln_lambda) + ", z " + num(c.counts.z_min) +
                                            "-" + num(c.counts.z_max) + " in " + std::to_string(c.counts.z_shells) +
                                            " shell(s), " + c.counts_cosmology.name
                                      : "given");
  m.emplace_back("theta_edges_arcsec", list(r.edges_arcsec));
  m.emplace_back("area_deg2", num(c.area_deg2));
  m.emplace_back("f_sky", num(r.f_sky));
  m.emplace_back("n_h_per_sr", num(r.n_h_per_sr));
  m.emplace_back("n_s_arcmin2", num(c.n_source_arcmin2));
  m.emplace_back("sigma_gamma", num(c.sigma_gamma));
  m.emplace_back("z_source", num(c.z_source));
  m.emplace_back("z_halo_slab", num(c.z_halo_min) + "," + num(c.z_halo_max));
  m.emplace_back("z_kappa_min", num(r.z_kappa_min));
  m.emplace_back("cross_term", c.variant == Variant::kPaper ? "yes" : "no");
  m.emplace_back("lss_cosmology", c.lss_cosmology.name + " (h " + num(c.lss_cosmology.h) + ", Om " +
                                      num(c.lss_cosmology.omega_m0) + ", Ob " + num(c.lss_cosmology.omega_b0) +
                                      ", ns " + num(c.lss_cosmology.n_s) + ", sigma8 " + num(c.lss_cosmology.sigma8) +
                                      ", linear EH98 P(k), Limber)");
  m.emplace_back("ell_range", num(c.ell_min) + "," + num(c.ell_max_factor) + "/theta_min");
  return m;
}

void write_covariance_csv(const std::string& path, const CovarianceResult& r, bool overwrite) {
  analysis::write_covariance_csv(path, {r.n, r.total, {}}, describe(r), overwrite);
}

}  // namespace anacal::cov
