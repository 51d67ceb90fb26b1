#include "anacal/cov/gaussian_covariance.h"

#include <algorithm>
#include <math.h>

#include <cmath>
#include <numbers>
#include <sstream>
#include <thread>

#include "anacal/core/number_text.h"
#include "anacal/core/error.h"
#include "anacal/core/threads.h"
#include "anacal/cosmology/integrate.h"
#include "anacal/cov/limber.h"

namespace anacal::cov {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kArcsec = kPi / 648000.0;
constexpr double kArcmin = kPi / 10800.0;
constexpr double kDeg = kPi / 180.0;
constexpr int kEllNodes = 12;

[[noreturn]] void invalid(const std::string& what, double value, const std::string& rule) {
  std::ostringstream msg;
  msg << "covariance: " << what << " " << rule << " (got " << core::format_shortest(value) << ")";
  core::fail(core::ErrorCode::kInvalidArgument, msg.str());
}

bool finite_positive(double x) { return std::isfinite(x) && x > 0; }

}  // namespace

Variant parse_variant(std::string_view name) {
  if (name == "paper") return Variant::kPaper;
  if (name == "codelike") return Variant::kCodelike;
  core::fail(core::ErrorCode::kInvalidArgument, "covariance: unknown variant '" + std::string(name) +
                                                    "' (expected paper or codelike)");
}

std::string_view to_string(Variant v) { return v == Variant::kPaper ? "paper" : "codelike"; }

std::string_view term_name(Term t) {
  switch (t) {
    case kShotShape: return "shot_x_shape";
    case kHaloShape: return "Chh_x_shape";
    case kShotKappa: return "shot_x_Ckk";
    case kHaloKappa: return "Chh_x_Ckk";
    case kCrossSquared: return "Chk_sq";
    default: return "?";
  }
}

// ∫₀^x t J2(t) dt. Below x = 1 the closed form loses ~x⁴ of its digits; the power series
// Σ (−1)^k x^{2k+4} / ((2k+4) 4^{k+1} k! (k+2)!) converges fast there.
double integral_t_j2(double x) {
  if (x < 1.0) {
    const double x2 = x * x;
    double term = x2 * x2 / 4.0 / 2.0;  // k = 0: x⁴/(4·1·2), divided by (2k+4) below
    double sum = 0.0;
    for (int k = 0; k < 12; ++k) {
      sum += term / (2 * k + 4);
      term *= -x2 / (4.0 * (k + 1) * (k + 3));
    }
    return sum;
  }
  // POSIX j0/j1 (glibc): an order of magnitude faster than std::cyl_bessel_j here.
  return 2.0 - 2.0 * ::j0(x) - x * ::j1(x);
}

double bin_averaged_j2(double ell, double lo, double hi) {
  const double area = kPi * (hi * hi - lo * lo);
  return 2.0 * kPi / (ell * ell * area) * (integral_t_j2(ell * hi) - integral_t_j2(ell * lo));
}

std::vector<double> paper_edges_arcsec() {
  std::vector<double> e(16);
  for (int i = 0; i <= 15; ++i) e[i] = 15.0 + 32.0 * i;
  return e;
}

void CovarianceConfig::validate() const {
  if (!finite_positive(lambda_lo)) invalid("richness bin lower edge", lambda_lo, "must be finite and > 0");
  if (!std::isfinite(lambda_hi) || lambda_hi <= lambda_lo)
    invalid("richness bin upper edge", lambda_hi, "must be finite and > the lower edge");
  if (!edges_arcsec.empty()) {
    if (edges_arcsec.size() < 2) invalid("angular bins: number of edges", static_cast<double>(edges_arcsec.size()), "must be >= 2");
    for (std::size_t i = 0; i < edges_arcsec.size(); ++i) {
      if (!finite_positive(edges_arcsec[i])) invalid("angular bin edge", edges_arcsec[i], "must be finite and > 0 arcsec");
      if (i > 0 && edges_arcsec[i] <= edges_arcsec[i - 1])
        invalid("angular bin edges", edges_arcsec[i], "must increase strictly");
    }
  }
  if (!finite_positive(z_source)) invalid("z_source", z_source, "must be finite and > 0");
  if (!std::isfinite(z_halo_min) || z_halo_min < 0) invalid("halo slab z_min", z_halo_min, "must be finite and >= 0");
  if (!std::isfinite(z_halo_max) || z_halo_max <= z_halo_min || z_halo_max > z_source)
    invalid("halo slab z_max", z_halo_max, "must be > z_min and <= z_source");
  if (variant == Variant::kCodelike && z_source <= 0.1) invalid("z_source", z_source, "must be > 0.1 for the codelike variant");
  if (!finite_positive(area_deg2) || area_deg2 > 41252.96125) invalid("area_deg2", area_deg2, "must be in (0, 41253]");
  if (!finite_positive(n_source_arcmin2)) invalid("source density", n_source_arcmin2, "must be finite and > 0 per arcmin^2");
  if (!finite_positive(sigma_gamma)) invalid("sigma_gamma", sigma_gamma, "must be finite and > 0");
  if (n_clusters.has_value() != mean_bias.has_value())
    core::fail(core::ErrorCode::kInvalidArgument, "covariance: give both n_clusters and mean_bias, or neither");
  if (n_clusters && !finite_positive(*n_clusters)) invalid("n_clusters", *n_clusters, "must be finite and > 0");
  if (mean_bias && !finite_positive(*mean_bias)) invalid("mean_bias", *mean_bias, "must be finite and > 0");
  if (!finite_positive(ell_min)) invalid("ell_min", ell_min, "must be finite and > 0");
  if (!finite_positive(ell_max_factor)) invalid("ell_max_factor", ell_max_factor, "must be finite and > 0");
  if (log_panels_per_decade < 1) invalid("log_panels_per_decade", log_panels_per_decade, "must be >= 1");
}

halo::RichnessBinCounts richness_bin_counts(const halo::HaloCosmology& cosmology, halo::ClusterCountsSetup setup,
                                            double lambda_lo, double lambda_hi) {
  setup.lambda_edges = {lambda_lo, lambda_hi};
  return halo::cluster_counts(cosmology, setup).front();
}

std::vector<double> CovarianceResult::sigma() const {
  std::vector<double> s(n);
  for (std::size_t i = 0; i < n; ++i) s[i] = std::sqrt(total[i * n + i]);
  return s;
}

CovarianceResult gaussian_covariance(const CovarianceConfig& config) {
  config.validate();
  CovarianceResult r;
  r.config = config;
  r.edges_arcsec = config.edges_arcsec.empty() ? paper_edges_arcsec() : config.edges_arcsec;
  r.config.edges_arcsec = r.edges_arcsec;
  r.n = r.edges_arcsec.size() - 1;
  const std::size_t n = r.n;

  if (config.n_clusters) {
    r.n_clusters = *config.n_clusters, r.mean_bias = *config.mean_bias;
    r.counts_from_halo = false;
  } else {
    halo::ClusterCountsSetup setup = config.counts;
    setup.area_deg2 = config.area_deg2;
    const halo::HaloCosmology counts_cosmology(config.counts_cosmology);
    const halo::RichnessBinCounts c = richness_bin_counts(counts_cosmology, setup, config.lambda_lo, config.lambda_hi);
    if (!(c.n_clusters > 0))
      invalid("expected cluster count of the richness bin", c.n_clusters, "must be > 0 (no clusters predicted)");
    r.n_clusters = c.n_clusters, r.mean_bias = c.mean_bias;
  }
  r.config.n_clusters = r.n_clusters, r.config.mean_bias = r.mean_bias;

  const double solid_angle = config.area_deg2 * kDeg * kDeg;
  r.f_sky = solid_angle / (4.0 * kPi);
  r.n_h_per_sr = r.n_clusters / solid_angle;
  r.n_s_per_sr = config.n_source_arcmin2 / (kArcmin * kArcmin);
  r.z_kappa_min = config.variant == Variant::kCodelike ? 0.1 : 0.0;

  std::vector<double> lo(n), hi(n), area(n), edge_rad(n + 1);
  for (std::size_t e = 0; e <= n; ++e) edge_rad[e] = r.edges_arcsec[e] * kArcsec;
  for (std::size_t i = 0; i < n; ++i) {
    lo[i] = r.edges_arcsec[i] * kArcsec, hi[i] = r.edges_arcsec[i + 1] * kArcsec;
    area[i] = kPi * (hi[i] * hi[i] - lo[i] * lo[i]);
  }
  for (auto& t : r.terms) t.assign(n * n, 0.0);
  const double shape = config.sigma_gamma * config.sigma_gamma / r.n_s_per_sr;
  // Exact: ∫ ℓdℓ/2π Ĵ2,i Ĵ2,j = δ_ij / A_i.
  for (std::size_t i = 0; i < n; ++i) r.terms[kShotShape][i * n + i] = shape / (r.n_h_per_sr * 4.0 * kPi * r.f_sky * area[i]);

  // ℓ quadrature: log panels up to π/θ_max, then linear panels half an oscillation of the
  // widest edge wide (the products Ĵ2,i Ĵ2,j oscillate at up to 2θ_max).
  const double theta_min = lo.front(), theta_max = hi.back();
  const double ell_lin = kPi / theta_max, ell_max = std::max(config.ell_max_factor / theta_min, 2 * ell_lin);
  struct Panel {
    double a, b;
  };
  std::vector<Panel> panels;
  if (config.ell_min < ell_lin) {
    const int np = std::max(1, static_cast<int>(std::ceil(std::log10(ell_lin / config.ell_min) * config.log_panels_per_decade)));
    for (int p = 0; p < np; ++p)
      panels.push_back({config.ell_min * std::pow(ell_lin / config.ell_min, double(p) / np),
                        config.ell_min * std::pow(ell_lin / config.ell_min, double(p + 1) / np)});
  }
  const double lin_start = std::max(config.ell_min, ell_lin);
  const int nlin = static_cast<int>(std::ceil((ell_max - lin_start) / ell_lin));
  for (int p = 0; p < nlin; ++p) panels.push_back({lin_start + p * ell_lin, lin_start + (p + 1) * ell_lin});

  LimberSetup ls;
  ls.z_source = config.z_source, ls.z_kappa_min = r.z_kappa_min;
  ls.z_halo_min = config.z_halo_min, ls.z_halo_max = config.z_halo_max;
  const halo::HaloCosmology lss(config.lss_cosmology);
  const LimberSpectra spectra(lss, ls);
  const SpectraTable table(spectra, panels.front().a, panels.back().b, 100, 30, config.threads);

  const bool with_cross = config.variant == Variant::kPaper;
  const double b = r.mean_bias, inv_nh = 1.0 / r.n_h_per_sr, pre = 1.0 / (4.0 * kPi * r.f_sky * 2.0 * kPi);
  const auto& rule = cosmology::gauss_legendre(kEllNodes);
  const int workers = std::max(1, std::min<int>(core::resolve_threads(config.threads), static_cast<int>(panels.size())));
  std::vector<std::array<std::vector<double>, kNumTerms>> partial(workers);
  auto work = [&](int w) {
    auto& acc = partial[w];
    for (auto& t : acc) t.assign(n * n, 0.0);
    std::vector<double> j2(n), f_edge(n + 1);
    for (std::size_t p = w; p < panels.size(); p += workers) {
      const double half = 0.5 * (panels[p].b - panels[p].a), mid = 0.5 * (panels[p].a + panels[p].b);
      for (int q = 0; q < kEllNodes; ++q) {
        const double ell = mid + half * rule.nodes[q];
        // Adjacent bins share edges: F once per edge.
        for (std::size_t e = 0; e <= n; ++e) f_edge[e] = integral_t_j2(ell * edge_rad[e]);
        for (std::size_t i = 0; i < n; ++i) j2[i] = 2.0 * kPi / (ell * ell * area[i]) * (f_edge[i + 1] - f_edge[i]);
        const AngularSpectra c = table.unit_bias(ell);
        const double hh = b * b * c.hh, hk = b * c.hk, wgt = half * rule.weights[q] * ell * pre;
        const double f[kNumTerms] = {0.0, hh * shape, c.kk * inv_nh, hh * c.kk, with_cross ? hk * hk : 0.0};
        for (std::size_t i = 0; i < n; ++i) {
          for (std::size_t j = i; j < n; ++j) {
            const double jj = wgt * j2[i] * j2[j];
            for (std::size_t t = 1; t < kNumTerms; ++t) acc[t][i * n + j] += jj * f[t];
          }
        }
      }
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(work, w);
  work(0);
  for (auto& t : pool) t.join();
  for (std::size_t t = 1; t < kNumTerms; ++t)
    for (const auto& acc : partial)
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = i; j < n; ++j) r.terms[t][i * n + j] += acc[t][i * n + j];
  for (auto& term : r.terms)
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < i; ++j) term[i * n + j] = term[j * n + i];

  r.total.assign(n * n, 0.0);
  for (std::size_t t = 0; t < kNumTerms; ++t)
    for (std::size_t k = 0; k < n * n; ++k) r.total[k] += r.terms[t][k];
  return r;
}

}  // namespace anacal::cov
