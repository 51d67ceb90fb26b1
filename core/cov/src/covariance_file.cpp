#include "anacal/cov/covariance_file.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/io/atomic_file.h"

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

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

[[noreturn]] void bad_line(const std::string& path, std::size_t line, const std::string& what) {
  core::fail(core::ErrorCode::kInvalidArgument, path + ":" + std::to_string(line) + ": " + what);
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

void write_covariance_csv(const std::string& path, std::size_t n, const std::vector<double>& values, const Metadata& meta,
                          bool overwrite) {
  if (n == 0 || values.size() != n * n)
    core::fail(core::ErrorCode::kInvalidArgument, path + ": a covariance needs N*N values (N >= 1)");
  for (double v : values)
    if (!std::isfinite(v)) core::fail(core::ErrorCode::kInvalidArgument, path + ": covariance has a non-finite value");
  io::AtomicOutput out(path, overwrite);
  {
    std::ofstream f(out.temp_path());
    if (!f) core::fail(core::ErrorCode::kPermissionDenied, path + ": cannot write the temporary file");
    f << "# covariance of g_t, " << n << " x " << n << ", row = bin\n";
    for (const auto& [key, value] : meta) f << "# " << key << ": " << value << '\n';
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < n; ++j) f << (j ? "," : "") << num(values[i * n + j]);
      f << '\n';
    }
    f.flush();
    if (!f) core::fail(core::ErrorCode::kDataLoss, path + ": write failed");
  }
  out.commit();
}

void write_covariance_csv(const std::string& path, const CovarianceResult& r, bool overwrite) {
  write_covariance_csv(path, r.n, r.total, describe(r), overwrite);
}

CovarianceMatrix read_covariance_csv(const std::string& path) {
  std::ifstream f(path);
  if (!f) core::fail(core::ErrorCode::kNotFound, path + ": cannot open the covariance file");
  CovarianceMatrix c;
  std::string line;
  std::size_t line_no = 0, rows = 0;
  while (std::getline(f, line)) {
    ++line_no;
    const std::string s = trim(line);
    if (s.empty()) continue;
    if (s[0] == '#') {
      const auto colon = s.find(':');
      if (colon != std::string::npos && rows == 0)
        c.meta.emplace_back(trim(s.substr(1, colon - 1)), trim(s.substr(colon + 1)));
      continue;
    }
    std::vector<double> row;
    std::stringstream ss(s);
    std::string field;
    while (std::getline(ss, field, ',')) {
      const std::string t = trim(field);
      char* end = nullptr;
      const double v = std::strtod(t.c_str(), &end);
      if (t.empty() || end != t.c_str() + t.size()) bad_line(path, line_no, "'" + t + "' is not a number");
      if (!std::isfinite(v)) bad_line(path, line_no, "'" + t + "' is not finite");
      row.push_back(v);
    }
    if (rows == 0) c.n = row.size();
    if (row.size() != c.n)
      bad_line(path, line_no, std::to_string(row.size()) + " values in a row of a " + std::to_string(c.n) + "-column covariance");
    c.values.insert(c.values.end(), row.begin(), row.end());
    ++rows;
  }
  if (rows == 0) core::fail(core::ErrorCode::kInvalidArgument, path + ": no covariance rows");
  if (rows != c.n)
    core::fail(core::ErrorCode::kInvalidArgument,
               path + ": covariance has " + std::to_string(rows) + " rows of " + std::to_string(c.n) + " values, not square");
  return c;
}

}  // namespace anacal::cov
