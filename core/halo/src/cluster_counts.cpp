#include "anacal/halo/cluster_counts.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include "anacal/core/number_text.h"
#include "anacal/core/error.h"
#include "anacal/halo/mass_function.h"

namespace anacal::halo {
namespace {

[[noreturn]] void invalid(const std::string& message) { core::fail(core::ErrorCode::kInvalidArgument, message); }

double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::numbers::sqrt2); }

}  // namespace

double MassRichnessRelation::mean_ln_lambda(double m) const {
  if (!std::isfinite(m) || m <= 0) {
    std::ostringstream msg;
    msg << "mass-richness relation: M200c must be finite and > 0 Msun/h (got " << core::format_shortest(m) << ")";
    invalid(msg.str());
  }
  return ln_a + b * std::log(m / pivot_msun_h);
}

double MassRichnessRelation::mean_lambda(double m) const { return std::exp(mean_ln_lambda(m)); }

double MassRichnessRelation::bin_probability(double m, double lo, double hi) const {
  const double mu = mean_ln_lambda(m);
  return normal_cdf((std::log(hi) - mu) / sigma_ln_lambda) - normal_cdf((std::log(lo) - mu) / sigma_ln_lambda);
}

ClusterCountsSetup ClusterCountsSetup::paper() { return {}; }

ClusterCountsSetup ClusterCountsSetup::public_notebook() {
  ClusterCountsSetup s;
  s.lambda_edges = {10, 20, 30, 45, 70, 120, 220, 300};
  return s;
}

int richness_bin_index(const std::vector<double>& edges, double lambda) {
  for (std::size_t i = 0; i + 1 < edges.size(); ++i)
    if (lambda >= edges[i] && lambda < edges[i + 1]) return static_cast<int>(i);
  return -1;
}

std::vector<RichnessBinCounts> cluster_counts(const HaloCosmology& cosmology, const ClusterCountsSetup& s) {
  if (s.lambda_edges.size() < 2) invalid("cluster counts: lambda_edges needs at least two edges");
  for (std::size_t i = 0; i < s.lambda_edges.size(); ++i) {
    if (!(s.lambda_edges[i] > 0) || !std::isfinite(s.lambda_edges[i])) invalid("cluster counts: lambda_edges must be finite and > 0");
    if (i > 0 && !(s.lambda_edges[i] > s.lambda_edges[i - 1])) invalid("cluster counts: lambda_edges must increase");
  }
  if (!std::isfinite(s.z_min) || s.z_min < 0 || !std::isfinite(s.z_max) || s.z_max <= s.z_min)
    invalid("cluster counts: need 0 <= z_min < z_max");
  if (s.z_shells < 1) invalid("cluster counts: z_shells must be >= 1");
  if (s.mass_points < 2 || !(s.log10_m_max > s.log10_m_min)) invalid("cluster counts: need >= 2 mass points and log10_m_max > log10_m_min");
  if (!(s.area_deg2 > 0) || s.area_deg2 > 41253.0) invalid("cluster counts: area_deg2 must be in (0, 41253]");
  if (!(s.relation.sigma_ln_lambda > 0)) invalid("cluster counts: sigma_ln_lambda must be > 0");

  const double deg = std::numbers::pi / 180.0;
  const double solid_angle = s.area_deg2 * deg * deg;
  const std::size_t n_bins = s.lambda_edges.size() - 1;
  std::vector<RichnessBinCounts> out(n_bins);
  for (std::size_t b = 0; b < n_bins; ++b) out[b].lambda_lo = s.lambda_edges[b], out[b].lambda_hi = s.lambda_edges[b + 1];
  std::vector<double> sum_n(n_bins, 0.0), sum_m(n_bins, 0.0), sum_b(n_bins, 0.0);

  const double dlog10 = (s.log10_m_max - s.log10_m_min) / (s.mass_points - 1);
  const double dlnm = dlog10 * std::numbers::ln10;
  std::vector<double> prob(n_bins * s.mass_points), mass(s.mass_points);
  for (int j = 0; j < s.mass_points; ++j) {
    mass[j] = std::pow(10.0, s.log10_m_min + j * dlog10);
    for (std::size_t b = 0; b < n_bins; ++b)
      prob[b * s.mass_points + j] = s.relation.bin_probability(mass[j], out[b].lambda_lo, out[b].lambda_hi);
  }
  for (int shell = 0; shell < s.z_shells; ++shell) {
    const double z1 = s.z_min + (s.z_max - s.z_min) * shell / s.z_shells;
    const double z2 = s.z_min + (s.z_max - s.z_min) * (shell + 1) / s.z_shells;
    const double zc = 0.5 * (z1 + z2);
    const double volume = cosmology.shell_volume_mpc3_h3(z1, z2, solid_angle);
    for (int j = 0; j < s.mass_points; ++j) {
      const double w = (j == 0 || j == s.mass_points - 1 ? 0.5 : 1.0) * dlnm * volume;
      const double dn = tinker08_dndlnm(cosmology, mass[j], zc, "200c") * w;
      const double bias = tinker10_bias(cosmology, mass[j], zc, "200c");
      for (std::size_t b = 0; b < n_bins; ++b) {
        const double n = dn * prob[b * s.mass_points + j];
        sum_n[b] += n;
        sum_m[b] += n * mass[j];
        sum_b[b] += n * bias;
      }
    }
  }
  for (std::size_t b = 0; b < n_bins; ++b) {
    out[b].n_clusters = sum_n[b];
    out[b].mean_m200c_msun_h = sum_n[b] > 0 ? sum_m[b] / sum_n[b] : 0.0;
    out[b].mean_bias = sum_n[b] > 0 ? sum_b[b] / sum_n[b] : 0.0;
  }
  return out;
}

}  // namespace anacal::halo
