// The analysis over stored realisations: stacked profiles, shear bias against g_true, the
// response trends and the NFW fits. Errors come from the realisations' scatter (delete-one
// jackknife over realisations) when there are at least 3, else from shape noise.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <bit>
#include <map>
#include <optional>
#include <tuple>
#include <memory>

#include "anacal/analysis/model.h"
#include "anacal/core/error.h"
#include "anacal/core/random.h"
#include "anacal/cov/gaussian_covariance.h"
#include "anacal/fit/bias_fit.h"
#include "anacal/fit/integration.h"
#include "anacal/fit/profile_fit.h"
#include "anacal/lensing/nfw.h"
#include "anacal/validation/cluster_validation.h"

namespace anacal::validation {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kMinJackknife = 3;

struct BinValues {
  std::vector<double> g_t, g_x, g_t_global, g_t_smooth, err_t, err_x, r_t;
  std::vector<double> g_t_even;  // odd estimator only (NaN otherwise)
};

// Bins of a table or a fit, each a run of stored bins: the configured bins, less the stored bins
// inside the inner cut (a bin the cut falls in keeps the galaxies at R >= R_min only).
struct BinGroups {
  std::vector<double> lo, hi;
  std::vector<std::pair<std::size_t, std::size_t>> stored;  // [first, last) stored bins
};

BinGroups bin_groups(const analysis::RadialBins& stored, const std::vector<double>& edges, double rmin_arcsec) {
  BinGroups g;
  for (std::size_t b = 0; b + 1 < edges.size(); ++b) {
    std::size_t first = stored.size(), last = 0;
    for (std::size_t f = 0; f < stored.size(); ++f)
      if (stored.lo(f) >= edges[b] * (1 - 1e-12) && stored.hi(f) <= edges[b + 1] * (1 + 1e-12) &&
          stored.lo(f) >= rmin_arcsec * (1 - 1e-12)) {
        first = std::min(first, f);
        last = f + 1;
      }
    if (first >= last) continue;
    g.lo.push_back(stored.lo(first));
    g.hi.push_back(edges[b + 1]);
    g.stored.push_back({first, last});
  }
  return g;
}

std::vector<analysis::BinSums> merged(const analysis::ProfileSums& s, const BinGroups& g) {
  std::vector<analysis::BinSums> out(g.stored.size());
  for (std::size_t b = 0; b < g.stored.size(); ++b)
    for (std::size_t f = g.stored[b].first; f < g.stored[b].second; ++f) out[b] += s.bin(f);
  return out;
}

// ⟨R_T⟩ over every source of every bin (the "global" response, whatever the cut).
double global_response(const analysis::ProfileSums& s) {
  double sum_r = 0;
  std::int64_t n = 0;
  for (std::size_t b = 0; b < s.size(); ++b) {
    sum_r += s.bin(b).r_t.value();
    n += s.bin(b).count;
  }
  return n > 0 ? sum_r / static_cast<double>(n) : kNaN;
}

BinValues values(const std::vector<analysis::BinSums>& bins, double global_r) {
  BinValues v;
  for (const analysis::BinSums& x : bins) {
    const double r = x.r_t.value();
    const bool ok = x.count > 0 && r > 0;
    v.g_t.push_back(ok ? x.e_t.value() / r : kNaN);
    v.g_x.push_back(ok ? x.e_x.value() / x.r_x.value() : kNaN);
    v.err_t.push_back(ok ? std::sqrt(x.e_t2.value()) / r : kNaN);
    v.err_x.push_back(ok ? std::sqrt(x.e_x2.value()) / x.r_x.value() : kNaN);
    v.g_t_global.push_back(ok ? x.e_t.value() / static_cast<double>(x.count) / global_r : kNaN);
    v.r_t.push_back(x.count > 0 ? r / static_cast<double>(x.count) : kNaN);
  }
  return v;
}

// The smooth response model of the stored bins of `a` (+ `b`, the other shear sign, if given).
SmoothResponse smooth_response(const analysis::ProfileSums& a, const analysis::ProfileSums* b) {
  std::vector<double> theta, mean_r, counts;
  for (std::size_t f = 0; f < a.size(); ++f) {
    analysis::BinSums x = a.bin(f);
    if (b) x += b->bin(f);
    if (x.count <= 0) continue;
    const double n = static_cast<double>(x.count);
    theta.push_back(x.theta.value() / n);
    mean_r.push_back(x.r_t.value() / n);
    counts.push_back(n);
  }
  return fit_smooth_response(theta, mean_r, counts);
}

// The model's mean response over each group's sources: Σ_f n_f R(θ_f) / Σ_f n_f.
std::vector<double> group_smooth_response(const SmoothResponse& model, const analysis::ProfileSums& a,
                                          const analysis::ProfileSums* b, const BinGroups& g) {
  std::vector<double> out;
  for (const auto& [first, last] : g.stored) {
    double sum = 0, n = 0;
    for (std::size_t f = first; f < last; ++f) {
      analysis::BinSums x = a.bin(f);
      if (b) x += b->bin(f);
      if (x.count <= 0) continue;
      sum += static_cast<double>(x.count) * model.at(x.theta.value() / static_cast<double>(x.count));
      n += static_cast<double>(x.count);
    }
    out.push_back(model.usable && n > 0 ? sum / n : kNaN);
  }
  return out;
}

BinValues values(const analysis::ProfileSums& s, const BinGroups& g) {
  const std::vector<analysis::BinSums> bins = merged(s, g);
  BinValues v = values(bins, global_response(s));
  const std::vector<double> r = group_smooth_response(smooth_response(s, nullptr), s, nullptr, g);
  for (std::size_t b = 0; b < bins.size(); ++b)
    v.g_t_smooth.push_back(bins[b].count > 0 && r[b] > 0 ? bins[b].e_t.value() / static_cast<double>(bins[b].count) / r[b] : kNaN);
  return v;
}

// The galaxies' model of each group (docs/design/lensing.md §8.1): the stored bins' node weights Σ R_T ℓ_k(θ)
// together, so a partial bin is averaged over its own galaxies; the area average where a group
// has no response (tiny fields).
analysis::ProfileModel group_model(const analysis::ProfileSums& s, const BinGroups& g) {
  const analysis::ModelGrid& grid = s.grid();
  std::vector<std::vector<analysis::ModelNode>> nodes(g.stored.size());
  for (std::size_t b = 0; b < g.stored.size(); ++b)
    for (std::size_t f = g.stored[b].first; f < g.stored[b].second; ++f)
      for (std::size_t k = grid.bin_begin(f); k < grid.bin_end(f); ++k)
        if (const double w = s.model_weights()[k].value(); w != 0) nodes[b].push_back({grid.theta()[k], w});
  try {
    return analysis::ProfileModel::from_nodes(g.lo, g.hi, nodes, "galaxies");
  } catch (const core::Error&) {
    return analysis::ProfileModel::area_average(g.lo, g.hi);
  }
}

// One profile sample: the sums of the +gamma images, and for the odd estimator those of the
// -gamma images (the same galaxies, noise and positions, the shear reversed).
struct Profile {
  analysis::ProfileSums plus;
  std::optional<analysis::ProfileSums> minus;
  Profile& operator+=(const Profile& o) {
    plus += o.plus;
    if (minus) *minus += *o.minus;
    return *this;
  }
  Profile& operator-=(const Profile& o) {
    plus -= o.plus;
    if (minus) *minus -= *o.minus;
    return *this;
  }
  friend Profile operator-(Profile a, const Profile& b) { return a -= b; }
};

// The paper's estimator (plus only), or the odd part of the sums over both signs,
//   g_odd = (Σe_T(+) − Σe_T(−)) / (ΣR_T(+) + ΣR_T(−)),  g_even = (Σe_T(+) + Σe_T(−)) / (ΣR_T(+) + ΣR_T(−)),
// (the global-response g_odd divides by n ⟨R_T⟩ of both signs instead), as the constant-shear test
// combines ±g: the difference of the shears cancels the intrinsic shapes and the shared noise, and
// the sum of the responses averages them (a difference of per-sign ratios would keep each sign's
// response noise). The shape-noise errors stay those of the +gamma images (the paper's weights).
BinValues values(const Profile& p, const BinGroups& g) {
  BinValues v = values(p.plus, g);
  v.g_t_even.assign(v.g_t.size(), kNaN);
  if (!p.minus) return v;
  const std::vector<analysis::BinSums> bp = merged(p.plus, g), bm = merged(*p.minus, g);
  const double rp = global_response(p.plus), rm = global_response(*p.minus);
  double n_p = 0, n_m = 0;
  for (std::size_t b = 0; b < p.plus.size(); ++b) n_p += p.plus.bin(b).count, n_m += p.minus->bin(b).count;
  const double global_r = (rp * n_p + rm * n_m) / (n_p + n_m);
  const std::vector<double> smooth_r = group_smooth_response(smooth_response(p.plus, &*p.minus), p.plus, &*p.minus, g);
  for (std::size_t b = 0; b < bp.size(); ++b) {
    const double r = bp[b].r_t.value() + bm[b].r_t.value(), rx = bp[b].r_x.value() + bm[b].r_x.value();
    const std::int64_t n = bp[b].count + bm[b].count;
    const bool ok = bp[b].count > 0 && bm[b].count > 0 && r > 0;
    const double et_odd = bp[b].e_t.value() - bm[b].e_t.value(), et_even = bp[b].e_t.value() + bm[b].e_t.value();
    v.g_t[b] = ok ? et_odd / r : kNaN;
    v.g_t_even[b] = ok ? et_even / r : kNaN;
    v.g_x[b] = ok ? (bp[b].e_x.value() - bm[b].e_x.value()) / rx : kNaN;
    v.g_t_global[b] = ok ? et_odd / static_cast<double>(n) / global_r : kNaN;
    v.g_t_smooth[b] = ok && smooth_r[b] > 0 ? et_odd / static_cast<double>(n) / smooth_r[b] : kNaN;
    v.r_t[b] = n > 0 ? r / static_cast<double>(n) : kNaN;
  }
  return v;
}

// The odd estimator's expectation is g_true over the galaxies of both signs.
analysis::ProfileModel group_model(const Profile& p, const BinGroups& g) {
  return p.minus ? group_model(p.plus + *p.minus, g) : group_model(p.plus, g);
}

// Delete-one jackknife standard errors of f(total − part_k) over the parts.
template <class Sum, class F>
std::vector<double> jackknife(const Sum& total, const std::vector<Sum>& parts, F f) {
  const std::size_t n = parts.size();
  std::vector<std::vector<double>> loo;
  for (const Sum& p : parts) {
    Sum rest = total;
    rest -= p;
    loo.push_back(f(rest));
  }
  const std::size_t nb = loo.front().size();
  std::vector<double> err(nb, kNaN);
  for (std::size_t b = 0; b < nb; ++b) {
    double mean = 0;
    for (const auto& l : loo) mean += l[b];
    mean /= static_cast<double>(n);
    double ss = 0;
    for (const auto& l : loo) ss += (l[b] - mean) * (l[b] - mean);
    err[b] = std::sqrt(static_cast<double>(n - 1) / static_cast<double>(n) * ss);
  }
  return err;
}

// ResponseHistogram with subtraction for the jackknife.
struct Hist {
  ResponseHistogram h;
  Hist& operator-=(const Hist& o) {
    for (std::size_t b = 0; b < h.count.size(); ++b) {
      h.count[b] -= o.h.count[b];
      h.sum_r[b] -= o.h.sum_r[b];
      h.sum_r2[b] -= o.h.sum_r2[b];
    }
    return *this;
  }
};

std::vector<double> means(const Hist& x) {
  std::vector<double> m;
  for (std::size_t b = 0; b < x.h.count.size(); ++b)
    m.push_back(x.h.count[b] > 0 ? x.h.sum_r[b].value() / static_cast<double>(x.h.count[b]) : kNaN);
  return m;
}

ResponseTrend trend(const Hist& total, const std::vector<Hist>& parts, bool reference_last) {
  ResponseTrend t;
  const std::vector<double> m = means(total);
  const std::size_t nb = m.size();
  int ref = -1;
  for (std::size_t i = 0; i < nb; ++i) {
    const std::size_t b = reference_last ? nb - 1 - i : i;
    if (total.h.count[b] > 0) {
      ref = static_cast<int>(b);
      break;
    }
  }
  auto ratios = [&](const Hist& x) {
    std::vector<double> mm = means(x), r(nb, kNaN);
    if (ref >= 0)
      for (std::size_t b = 0; b < nb; ++b) r[b] = mm[b] / mm[ref];
    return r;
  };
  std::vector<double> err(nb, kNaN), ratio_err(nb, kNaN);
  if (parts.size() >= kMinJackknife) {
    err = jackknife(total, parts, means);
    ratio_err = jackknife(total, parts, ratios);
  } else {
    for (std::size_t b = 0; b < nb; ++b) {
      const double n = static_cast<double>(total.h.count[b]);
      if (n > 1) err[b] = std::sqrt(std::max(0.0, total.h.sum_r2[b].value() / n - m[b] * m[b]) / (n - 1));
    }
    for (std::size_t b = 0; b < nb; ++b)
      if (ref >= 0) ratio_err[b] = std::hypot(err[b] / m[ref], m[b] * err[ref] / (m[ref] * m[ref]));
  }
  const std::vector<double> rat = ratios(total);
  // Weighted straight line mean_r = intercept + slope x over the populated bins (x = bin centre).
  double s = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  std::vector<std::array<double, 3>> pts;
  for (std::size_t b = 0; b < nb; ++b) {
    ResponseBin rb;
    rb.lo = total.h.edges[b];
    rb.hi = total.h.edges[b + 1];
    rb.n = total.h.count[b];
    rb.mean_r = m[b];
    rb.mean_r_err = err[b];
    rb.ratio_to_last = rat[b];
    rb.ratio_to_last_err = ratio_err[b];
    t.bins.push_back(rb);
    if (std::isfinite(m[b]) && std::isfinite(err[b]) && err[b] > 0) {
      const double x = 0.5 * (rb.lo + rb.hi), w = 1 / (err[b] * err[b]);
      s += w, sx += w * x, sy += w * m[b], sxx += w * x * x, sxy += w * x * m[b];
      pts.push_back({x, m[b], w});
    }
  }
  const double det = s * sxx - sx * sx;
  if (pts.size() >= 2 && det > 0) {
    t.slope = (s * sxy - sx * sy) / det;
    t.intercept = (sxx * sy - sx * sxy) / det;
    t.slope_err = std::sqrt(s / det);
    for (const auto& p : pts) t.chi2 += p[2] * std::pow(p[1] - t.intercept - t.slope * p[0], 2);
    t.dof = static_cast<int>(pts.size()) - 2;
  } else {
    t.slope = t.slope_err = t.intercept = kNaN;
  }
  return t;
}

struct FitInput {
  std::vector<double> lo, hi, g, covariance;
  std::vector<std::size_t> bins;  // indices into the groups
};

// The paper's analytic covariance of a fitted profile: the shape noise of the catalogues fitted,
// Σ (w e_T)²/(Σ R_T)² per bin (diagonal), plus the LSS along the lines of sight, core/cov's
// shot × C_κκ term for one cluster (`lss`, n × n) over the number of fields stacked. The
// halo-clustering terms (C_hh) describe a survey's cluster sample, not a simulated halo: left out.
FitInput fit_input(const BinGroups& groups, const std::vector<double>& g, const std::vector<double>& shape_sigma,
                   const std::vector<double>& lss, double fields) {
  FitInput in;
  const std::size_t n = groups.lo.size();
  for (std::size_t b = 0; b < n; ++b)
    if (std::isfinite(g[b]) && std::isfinite(shape_sigma[b]) && shape_sigma[b] > 0) {
      in.bins.push_back(b);
      in.lo.push_back(groups.lo[b]);
      in.hi.push_back(groups.hi[b]);
      in.g.push_back(g[b]);
    }
  for (std::size_t i : in.bins)
    for (std::size_t j : in.bins)
      in.covariance.push_back(lss[i * n + j] / fields + (i == j ? shape_sigma[i] * shape_sigma[i] : 0.0));
  return in;
}

// core/cov's shot × C_κκ term for one cluster over the groups' annuli (contiguous by construction).
std::vector<double> lss_covariance(const ClusterValidationConfig& config, const BinGroups& groups) {
  cov::CovarianceConfig cc;
  cc.edges_arcsec = groups.lo;
  cc.edges_arcsec.push_back(groups.hi.back());
  cc.z_source = config.z_source;
  cc.n_clusters = 1;
  cc.mean_bias = 1;  // only the halo terms, which are not used, depend on it
  return cov::gaussian_covariance(cc).terms[cov::kShotKappa];
}

fit::FitSummary run_fit(const FitInput& in, const analysis::ProfileModel& groups_model, const fit::NfwScaling& scaling,
                        double c_true, bool c_free, bool sampler, const ClusterValidationConfig& config) {
  fit::ProfileData d;
  d.theta_lo = in.lo;
  d.theta_hi = in.hi;
  d.g_t = in.g;
  d.covariance = in.covariance;
  d.source = "cluster stack";
  fit::ProfileFitOptions o;
  o.mode = c_free ? fit::ConcentrationMode::kFree : fit::ConcentrationMode::kFixed;
  o.fixed_concentration = c_true;
  o.run_sampler = sampler;
  if (sampler) {
    o.sampler.steps = config.mcmc_steps;
    o.sampler.burn = config.mcmc_steps / 2;
    o.sampler.seed = config.fit_seed;
    o.sampler.threads = 1;
  }
  const fit::AnalysisProfileModel model(scaling, groups_model.subset(in.bins));
  return fit::fit_profile(d, model, o);
}

// Delete-one jackknife error from the leave-one-out values (NaN for fewer than kMinJackknife).
double jackknife_error(const std::vector<double>& loo) {
  const std::size_t n = loo.size();
  if (n < static_cast<std::size_t>(kMinJackknife)) return kNaN;
  double mean = 0;
  for (double x : loo) mean += x;
  mean /= static_cast<double>(n);
  double ss = 0;
  for (double x : loo) ss += (x - mean) * (x - mean);
  return std::sqrt(static_cast<double>(n - 1) / static_cast<double>(n) * ss);
}

// The same for a difference whose two leave-one-out series leave out the same realisations (NaN
// unless both are complete and equally long).
double paired_jackknife_error(const std::vector<double>& a, const std::vector<double>& b) {
  if (b.size() != a.size()) return kNaN;
  std::vector<double> d(a.size());
  for (std::size_t k = 0; k < a.size(); ++k) d[k] = a[k] - b[k];
  return jackknife_error(d);
}

struct FitBins {
  BinGroups groups;
  std::vector<double> lss;
};

// m = a + b g² over (g_true, m, σ_m) points into a summary's bias_* fields (a halo's or the
// run's); not usable with fewer than two points or when the fit fails.
template <class Summary>
void fit_shear_bias_into(Summary& out, const std::vector<double>& g, const std::vector<double>& m,
                         const std::vector<double>& err, const char* what) {
  out.bias_points = static_cast<int>(g.size());
  if (g.size() < 2) return;
  try {
    const fit::BiasFitSummary bf = fit::fit_shear_bias(g, m, err, what);
    out.bias_a = bf.a, out.bias_b = bf.b, out.bias_a_err = bf.sigma_a(), out.bias_b_err = bf.sigma_b();
    out.bias_chi2 = bf.chi2;
    out.bias_usable = bf.usable;
  } catch (const core::Error&) {
    out.bias_usable = false;
  }
}

bool fit_ok(const fit::FitSummary& s) {
  return s.usable || s.message == "optimiser only (no sampler run)";
}

}  // namespace

double SmoothResponse::at(double theta) const { return usable && theta > 0 ? a + b * std::log(theta) : kNaN; }

SmoothResponse fit_smooth_response(const std::vector<double>& theta, const std::vector<double>& r,
                                   const std::vector<double>& n) {
  // Weighted least squares of r on x = ln θ, about the weighted mean of x (well conditioned).
  SmoothResponse s;
  double sw = 0, sx = 0, sr = 0;
  for (std::size_t i = 0; i < theta.size(); ++i) {
    if (!(n[i] > 0) || !(theta[i] > 0) || !std::isfinite(r[i])) continue;
    sw += n[i], sx += n[i] * std::log(theta[i]), sr += n[i] * r[i];
  }
  if (!(sw > 0)) return s;
  const double xm = sx / sw, rm = sr / sw;
  double sxx = 0, sxr = 0;
  for (std::size_t i = 0; i < theta.size(); ++i) {
    if (!(n[i] > 0) || !(theta[i] > 0) || !std::isfinite(r[i])) continue;
    const double dx = std::log(theta[i]) - xm;
    sxx += n[i] * dx * dx, sxr += n[i] * dx * (r[i] - rm);
  }
  if (!(sxx > 1e-12 * sw)) return s;  // fewer than two distinct radii
  s.b = sxr / sxx;
  s.a = rm - s.b * xm;
  s.usable = true;
  return s;
}

namespace {

struct Line {
  bool ok = false;
  double a = kNaN, s = kNaN, chi2 = 0;
  int points = 0;
};

// Weighted least squares of the bin means on the bin centres with the given weights.
Line weighted_line(const ResponseHistogram& h, const std::vector<double>& w) {
  double S = 0, Sx = 0, Sy = 0, Sxx = 0, Sxy = 0;
  Line l;
  for (std::size_t b = 0; b < h.count.size(); ++b) {
    if (!(w[b] > 0) || h.count[b] <= 0) continue;
    const double x = 0.5 * (h.edges[b] + h.edges[b + 1]), y = h.sum_r[b].value() / static_cast<double>(h.count[b]);
    S += w[b], Sx += w[b] * x, Sy += w[b] * y, Sxx += w[b] * x * x, Sxy += w[b] * x * y;
    ++l.points;
  }
  const double det = S * Sxx - Sx * Sx;
  if (l.points < 2 || !(det > 0)) return l;
  l.s = (S * Sxy - Sx * Sy) / det;
  l.a = (Sxx * Sy - Sx * Sxy) / det;
  l.ok = true;
  for (std::size_t b = 0; b < h.count.size(); ++b) {
    if (!(w[b] > 0) || h.count[b] <= 0) continue;
    const double x = 0.5 * (h.edges[b] + h.edges[b + 1]), y = h.sum_r[b].value() / static_cast<double>(h.count[b]);
    l.chi2 += w[b] * (y - l.a - l.s * x) * (y - l.a - l.s * x);
  }
  return l;
}

ResponseHistogram minus(ResponseHistogram a, const ResponseHistogram& b) {
  for (std::size_t k = 0; k < a.count.size(); ++k) {
    a.count[k] -= b.count[k];
    a.sum_r[k] -= b.sum_r[k];
    a.sum_r2[k] -= b.sum_r2[k];
  }
  return a;
}

// The area-weighted mean convergence of the annulus [lo, hi) arcsec.
double annulus_kappa(const lensing::NfwLens& lens, double lo, double hi) {
  const double kin = lo > 0 ? lens.radial(lo).mean_kappa * lo * lo : 0.0;
  return (lens.radial(hi).mean_kappa * hi * hi - kin) / (hi * hi - lo * lo);
}

}  // namespace

double PooledResponseModel::ratio(double kappa_inner, double kappa_outer) const {
  return usable ? at(kappa_inner) / at(kappa_outer) : kNaN;
}

double PooledResponseModel::ratio_err(double kappa_inner, double kappa_outer) const {
  if (!usable || loo_intercept.empty()) return kNaN;
  std::vector<double> loo;
  for (std::size_t k = 0; k < loo_intercept.size(); ++k)
    loo.push_back((loo_intercept[k] + loo_slope[k] * kappa_inner) / (loo_intercept[k] + loo_slope[k] * kappa_outer));
  return jackknife_error(loo);
}

PooledResponseModel fit_pooled_response(const std::vector<std::map<int, ResponseHistogram>>& per_halo) {
  PooledResponseModel m;
  std::optional<ResponseHistogram> total;
  std::map<int, ResponseHistogram> units;
  for (const auto& halo : per_halo) {
    if (halo.empty()) continue;
    ++m.haloes;
    for (const auto& [id, h] : halo) {
      if (total) *total += h; else total = h;
      if (auto it = units.find(id); it != units.end()) it->second += h; else units.emplace(id, h);
    }
  }
  m.units = static_cast<int>(units.size());
  m.intercept = m.intercept_err = m.slope = m.slope_err = kNaN;
  if (!total) return m;
  // Fixed weights from the total (the estimator stays linear in the sums, as the jackknife wants).
  std::vector<double> w(total->count.size(), 0.0);
  for (std::size_t b = 0; b < w.size(); ++b) {
    const double n = static_cast<double>(total->count[b]);
    if (n < 2) continue;
    const double mean = total->sum_r[b].value() / n;
    const double var = (total->sum_r2[b].value() / n - mean * mean) * n / (n - 1);
    if (var > 0) w[b] = n / var;
  }
  const Line l = weighted_line(*total, w);
  if (!l.ok) return m;
  m.usable = true;
  m.intercept = l.a;
  m.slope = l.s;
  m.chi2 = l.chi2;
  m.dof = l.points - 2;
  if (m.units >= kMinJackknife) {
    for (const auto& [id, u] : units) {
      const Line r = weighted_line(minus(*total, u), w);
      m.loo_intercept.push_back(r.a);
      m.loo_slope.push_back(r.s);
    }
    m.intercept_err = jackknife_error(m.loo_intercept);
    m.slope_err = jackknife_error(m.loo_slope);
  }
  return m;
}

std::vector<AcrossMasses> across_masses(const std::vector<ClusterHaloSummary>& haloes) {
  std::vector<AcrossMasses> result;
  std::vector<std::string> estimators;
  for (const ClusterHaloSummary& h : haloes)
    if (std::find(estimators.begin(), estimators.end(), h.estimator) == estimators.end()) estimators.push_back(h.estimator);
  for (const std::string& estimator : estimators) {
    // Each fit kind over the masses (exact mode; every halo has the same list of fit kinds).
    const ClusterHaloSummary* first = nullptr;
    for (const ClusterHaloSummary& h : haloes)
      if (h.mode == ClusterLensMode::kExact && h.estimator == estimator && !first) first = &h;
    if (first) {
      for (std::size_t k = 0; k < first->fits.size(); ++k) {
        AcrossMasses am;
        am.estimator = estimator;
        am.response = first->fits[k].response;
        am.concentration = first->fits[k].concentration;
        am.rmin_mpc = first->fits[k].rmin_mpc;
        std::vector<double> bias, real_mean;
        double sw = 0, swb = 0;
        bool all_weighted = true;
        for (const ClusterHaloSummary& h : haloes) {
          if (h.mode != ClusterLensMode::kExact || h.estimator != estimator || k >= h.fits.size()) continue;
          const MassFit& f = h.fits[k];
          if (f.stack_usable && std::isfinite(f.stack_mass_bias)) {
            bias.push_back(f.stack_mass_bias);
            const double e = f.stack_mass_bias_boot_err;
            if (std::isfinite(e) && e > 0) {
              sw += 1 / (e * e);
              swb += f.stack_mass_bias / (e * e);
            } else {
              all_weighted = false;
            }
          }
          if (f.realisations_fitted > 0 && std::isfinite(f.mean_mass_bias)) real_mean.push_back(f.mean_mass_bias);
        }
        am.weighted_mean_bias = all_weighted && sw > 0 ? swb / sw : kNaN;
        am.weighted_mean_bias_err = all_weighted && sw > 0 ? 1 / std::sqrt(sw) : kNaN;
        am.masses = static_cast<int>(bias.size());
        auto mean = [](const std::vector<double>& x) {
          double s = 0;
          for (double v : x) s += v;
          return x.empty() ? kNaN : s / static_cast<double>(x.size());
        };
        am.mean_bias = mean(bias);
        am.mean_of_realisations = mean(real_mean);
        am.bias_scatter = kNaN;
        am.mean_bias_err = kNaN;
        if (bias.size() >= 2) {
          double ss = 0;
          for (double v : bias) ss += (v - am.mean_bias) * (v - am.mean_bias);
          am.bias_scatter = std::sqrt(ss / static_cast<double>(bias.size() - 1));
          am.mean_bias_err = am.bias_scatter / std::sqrt(static_cast<double>(bias.size()));
        }
        result.push_back(am);
      }
    }
  }  // estimators
  return result;
}

ClusterValidationSummary summarise_cluster_validation(const ClusterValidationConfig& config,
                                                      const std::vector<ClusterRealisationResult>& results) {
  validate_config(config);
  const auto t_start = std::chrono::steady_clock::now();
  ClusterValidationSummary out;
  out.fingerprint = cluster_fingerprint(config);
  const fit::NfwScaling scaling(config.z_lens, config.z_source);
  std::vector<double> all_g, all_m, all_err;
  // The stored bins, the configured bins made of them, and per scale cut the fit's bins and their
  // LSS covariance (the same for every halo).
  const analysis::RadialBins stored(stored_profile_edges(config));
  const auto full_groups = std::make_shared<const BinGroups>(bin_groups(stored, config.bin_edges_arcsec, 0.0));
  std::map<double, FitBins> fit_bins;
  // Per (mass, estimator, mode): each realisation's response histogram over radius, for the
  // exact-minus-no-kappa comparison paired by realisation.
  std::map<std::tuple<double, std::string, ClusterLensMode>, std::map<int, Hist>> radius_hists;
  // The same over kappa, for the response line pooled over the haloes.
  std::map<std::tuple<double, std::string, ClusterLensMode>, std::map<int, ResponseHistogram>> kappa_hists;
  if (std::find(config.modes.begin(), config.modes.end(), ClusterLensMode::kExact) != config.modes.end())
    for (double rmin : config.rmin_mpc) {
      FitBins fb{bin_groups(stored, config.bin_edges_arcsec, rmin * scaling.arcsec_per_mpc()), {}};
      if (!fb.groups.lo.empty()) fb.lss = lss_covariance(config, fb.groups);
      fit_bins.emplace(rmin, std::move(fb));
    }

  for (const lensing::TableHalo& th : config.haloes) {
    for (ClusterLensMode mode : config.modes) {
      std::vector<const ClusterRealisationResult*> rs;
      for (const auto& r : results)
        if (r.mode == mode && std::fabs(r.mass / th.m200c_msun - 1) < 1e-9 && r.fingerprint == out.fingerprint) rs.push_back(&r);
      if (rs.empty()) continue;
      std::sort(rs.begin(), rs.end(), [](auto* a, auto* b) { return a->realisation < b->realisation; });
      std::vector<std::string> estimators = {"paper"};
      if (config.design == ClusterDesign::kNoiseCancelling) estimators.push_back("odd");
      for (const std::string& estimator : estimators) {
        const bool odd = estimator == "odd";
        ClusterHaloSummary hs;
        hs.mass = th.m200c_msun;
        hs.concentration = th.c200c;
        hs.mode = mode;
        hs.estimator = estimator;
        hs.headline = estimator == estimators.back();
        hs.realisations = static_cast<int>(rs.size());
        hs.images_all = hs.realisations * cluster_member_count(config);
        const bool jack = hs.realisations >= kMinJackknife;
        hs.covariance = std::string("fits: analytic (measured shape noise + LSS shot x C_kk / fields); errors: ") +
                        (jack ? "delete-one jackknife over " + std::to_string(hs.realisations) + " realisations"
                              : "shape noise of the stack (fewer than 3 realisations)");

        // paper: the +gamma images (members 0, 1); odd: also the -gamma images (2, 3).
        const std::size_t used_members = odd ? 4 : 2;
        std::vector<Profile> pairs, singles;
        std::vector<Hist> by_r, by_k;
        for (const auto* r : rs) {
          hs.realisation_ids.push_back(r->realisation);
          const auto& m = r->members;
          pairs.push_back({m[0].profile + m[1].profile,
                           odd ? std::optional<analysis::ProfileSums>(m[2].profile + m[3].profile) : std::nullopt});
          singles.push_back({m[0].profile, odd ? std::optional<analysis::ProfileSums>(m[2].profile) : std::nullopt});
          Hist hr{m[0].by_radius}, hk{m[0].by_kappa};
          for (std::size_t k = 1; k < used_members; ++k) {
            hr.h += m[k].by_radius;
            hk.h += m[k].by_kappa;
          }
          by_r.push_back(hr);
          by_k.push_back(hk);
          for (std::size_t k = 0; k < used_members; ++k) hs.detections += m[k].detections;
          hs.images += static_cast<int>(used_members);
          hs.simulate_seconds += r->simulate_seconds;
          hs.measure_seconds += r->measure_seconds;
        }
        Profile stack = pairs.front(), single = singles.front();
        Hist hr = by_r.front(), hk = by_k.front();
        for (std::size_t k = 1; k < pairs.size(); ++k) {
          stack += pairs[k];
          single += singles[k];
          hr.h += by_r[k].h;
          hk.h += by_k[k].h;
        }

        const BinGroups& full = *full_groups;
        const BinValues v = values(stack, full);
        std::vector<double> err_t = v.err_t, err_x = v.err_x, err_even(v.g_t.size(), kNaN);
        if (jack) {
          err_t = jackknife(stack, pairs, [&](const Profile& s) { return values(s, full).g_t; });
          err_x = jackknife(stack, pairs, [&](const Profile& s) { return values(s, full).g_x; });
          if (odd) err_even = jackknife(stack, pairs, [&](const Profile& s) { return values(s, full).g_t_even; });
        }
        hs.global_r_t = global_response(stack.plus);
        hs.smooth_response = smooth_response(stack.plus, stack.minus ? &*stack.minus : nullptr);

        // Truth over the detected positions: the NFW reduced shear (exact) or the shear (no-kappa).
        const lensing::NfwHalo halo(th.m200c_msun, th.c200c, config.z_lens, config.z_source);
        const lensing::NfwLens lens = halo.lens();
        const auto truth_of = [&](const Profile& p) {
          return group_model(p, full).predict([&](double theta) {
            const lensing::RadialLensing rl = lens.radial(theta);
            return mode == ClusterLensMode::kExact ? rl.g_t : rl.gamma_t;
          });
        };
        const std::vector<double> g_true = truth_of(stack);
        // m = g_t/g_true - 1 with each sample's own truth (its galaxies' positions): a paired error,
        // so the spread of g_true between realisations does not count as noise.
        std::vector<double> m_err(g_true.size(), kNaN);
        if (jack)
          m_err = jackknife(stack, pairs, [&](const Profile& p) {
            std::vector<double> m = values(p, full).g_t;
            const std::vector<double> t = truth_of(p);
            for (std::size_t b = 0; b < m.size(); ++b) m[b] = m[b] / t[b] - 1;
            return m;
          });

        const BinValues vs = values(single, full);
        const std::vector<analysis::BinSums> stack_bins = merged(stack.plus, full);
        double sum_gx = 0, sum_gt = 0, sum_gx1 = 0, sum_gt1 = 0;
        std::vector<double> bg, bm, be;
        for (std::size_t b = 0; b < full.lo.size(); ++b) {
          ClusterProfileBin pb;
          const analysis::BinSums& s = stack_bins[b];
          pb.theta_lo = full.lo[b];
          pb.theta_hi = full.hi[b];
          pb.theta_mean = s.r_t.value() > 0 ? s.r_t_theta.value() / s.r_t.value() : kNaN;
          pb.n_sources = s.count;
          pb.g_t = v.g_t[b];
          pb.g_t_err = err_t[b];
          pb.g_x = v.g_x[b];
          pb.g_x_err = err_x[b];
          pb.g_t_global = v.g_t_global[b];
          pb.g_t_smooth = v.g_t_smooth[b];
          pb.g_t_even = v.g_t_even[b];
          pb.g_t_even_err = err_even[b];
          pb.g_true = g_true[b];
          pb.m = pb.g_t / pb.g_true - 1;
          pb.m_err = jack ? m_err[b] : pb.g_t_err / pb.g_true;
          pb.m_global = pb.g_t_global / pb.g_true - 1;
          pb.m_smooth = pb.g_t_smooth / pb.g_true - 1;
          pb.r_t = v.r_t[b];
          hs.profile.push_back(pb);
          if (std::isfinite(pb.g_t) && std::isfinite(pb.g_x)) sum_gx += std::fabs(pb.g_x), sum_gt += std::fabs(pb.g_t);
          if (std::isfinite(vs.g_t[b]) && std::isfinite(vs.g_x[b])) sum_gx1 += std::fabs(vs.g_x[b]), sum_gt1 += std::fabs(vs.g_t[b]);
          if (std::isfinite(pb.m) && std::isfinite(pb.m_err) && pb.m_err > 0 && pb.g_true > 0) {
            bg.push_back(pb.g_true);
            bm.push_back(pb.m);
            be.push_back(pb.m_err);
          }
        }
        hs.g_x_over_g_t = sum_gt > 0 ? sum_gx / sum_gt : kNaN;
        hs.g_x_over_g_t_single = sum_gt1 > 0 ? sum_gx1 / sum_gt1 : kNaN;
        fit_shear_bias_into(hs, bg, bm, be, "cluster shear bias");
        if (mode == ClusterLensMode::kExact && hs.headline) {
          all_g.insert(all_g.end(), bg.begin(), bg.end());
          all_m.insert(all_m.end(), bm.begin(), bm.end());
          all_err.insert(all_err.end(), be.begin(), be.end());
        }

        hs.response_radius = trend(hr, by_r, /*reference_last=*/true);
        {
          auto& per_realisation = radius_hists[{th.m200c_msun, estimator, mode}];
          for (std::size_t k = 0; k < rs.size(); ++k) per_realisation.emplace(rs[k]->realisation, by_r[k]);
        }
        hs.response_kappa = trend(hk, by_k, /*reference_last=*/false);
        {
          auto& per_realisation = kappa_hists[{th.m200c_msun, estimator, mode}];
          for (std::size_t k = 0; k < rs.size(); ++k) per_realisation.emplace(rs[k]->realisation, by_k[k].h);
        }

        // NFW fits, exact mode only (the no-kappa fields are not NFW lensing). Every fit kind is
        // fitted on the same samples: the stack, each realisation, the stack less each realisation
        // (jackknife: the error) and bootstrap stacks of the realisations (the weight across masses).
        if (mode == ClusterLensMode::kExact) {
          const std::size_t n = pairs.size();
          std::vector<Profile> leave_one, resampled;
          if (jack) {
            for (const auto& p : pairs) leave_one.push_back(stack - p);
            const core::CounterRng rng(config.fit_seed, core::stream_key(0x626f6f74ULL, std::bit_cast<std::uint64_t>(th.m200c_msun)));
            std::uint64_t counter = 0;
            for (int r = 0; r < config.bootstrap_resamples; ++r) {
              Profile sum = pairs[static_cast<std::size_t>(rng.uniform(counter++) * static_cast<double>(n))];
              for (std::size_t i = 1; i < n; ++i) sum += pairs[static_cast<std::size_t>(rng.uniform(counter++) * static_cast<double>(n))];
              resampled.push_back(std::move(sum));
            }
          }
          auto bias_of = [&](const fit::FitSummary& s) { return std::pow(10.0, s.log10_mass.best_fit) / th.m200c_msun - 1; };
          for (const char* response : {"per-bin", "global", "smooth"}) {
            const bool global = std::string(response) == "global", smooth = std::string(response) == "smooth";
            for (const bool c_free : {false, true}) {
              for (double rmin : config.rmin_mpc) {
                const FitBins& fb = fit_bins.at(rmin);
                // One fit of `sums` (`fields` images stacked): the bias, or NaN when unusable.
                auto fit_sample = [&](const Profile& sums, double fields, bool sampler, fit::FitSummary* out_s) {
                  const BinValues vk = values(sums, fb.groups);
                  const FitInput in =
                      fit_input(fb.groups, global ? vk.g_t_global : smooth ? vk.g_t_smooth : vk.g_t, vk.err_t, fb.lss, fields);
                  const fit::FitSummary s = run_fit(in, group_model(sums, fb.groups), scaling, th.c200c, c_free, sampler, config);
                  if (out_s) *out_s = s;
                  return fit_ok(s) ? bias_of(s) : kNaN;
                };
                MassFit mf;
                mf.response = response;
                mf.concentration = c_free ? "free" : "fixed";
                mf.rmin_mpc = rmin;
                try {
                  fit::FitSummary s;
                  fit_sample(stack, static_cast<double>(n), config.mcmc_steps > 0, &s);
                  mf.bins_used = static_cast<int>(s.bins_used.size());
                  const std::vector<analysis::BinSums> used = merged(stack.plus, fb.groups);
                  const BinValues vk = values(used, global_response(stack.plus));
                  const FitInput in = fit_input(fb.groups, vk.g_t, vk.err_t, fb.lss, 1.0);
                  if (!in.bins.empty()) mf.first_bin_lo_arcsec = fb.groups.lo[in.bins.front()];
                  for (std::size_t b : in.bins) mf.sources_used += used[b].count;
                  mf.stack_usable = fit_ok(s);
                  mf.stack_message = s.message;
                  mf.stack_log10_mass = s.log10_mass.best_fit;
                  mf.stack_mass_bias = bias_of(s);
                  mf.stack_concentration = s.concentration.best_fit;
                  mf.stack_chi2 = s.chi2;
                  mf.stack_dof = s.dof;
                  mf.stack_mass_bias_lo = std::pow(10.0, s.log10_mass.p16) / th.m200c_msun - 1;
                  mf.stack_mass_bias_hi = std::pow(10.0, s.log10_mass.p84) / th.m200c_msun - 1;
                } catch (const core::Error& e) {
                  mf.stack_message = e.what();
                }
                auto biases = [&](const std::vector<Profile>& samples, double fields, std::vector<double>* cs) {
                  std::vector<double> out_b;
                  for (const auto& sample : samples) {
                    try {
                      fit::FitSummary s;
                      const double b = fit_sample(sample, fields, false, &s);
                      if (!std::isfinite(b)) continue;
                      out_b.push_back(b);
                      if (cs) cs->push_back(s.concentration.best_fit);
                    } catch (const core::Error&) {
                    }
                  }
                  return out_b;
                };
                std::vector<double> cs;
                mf.realisation_mass_bias = biases(pairs, 1.0, &cs);
                mf.realisations_fitted = static_cast<int>(mf.realisation_mass_bias.size());
                auto mean_sd = [](const std::vector<double>& x, double& mean, double& sd) {
                  mean = sd = kNaN;
                  if (x.empty()) return;
                  mean = 0;
                  for (double y : x) mean += y;
                  mean /= static_cast<double>(x.size());
                  if (x.size() < 2) return;
                  double ss = 0;
                  for (double y : x) ss += (y - mean) * (y - mean);
                  sd = std::sqrt(ss / static_cast<double>(x.size() - 1));
                };
                mean_sd(mf.realisation_mass_bias, mf.mean_mass_bias, mf.mass_bias_scatter);
                mean_sd(cs, mf.mean_concentration, mf.concentration_scatter);
                mf.mean_mass_bias_err = mf.mass_bias_scatter / std::sqrt(static_cast<double>(mf.realisations_fitted));
                mf.stack_mass_bias_err = mf.stack_mass_bias_boot_err = kNaN;
                if (jack) {
                  const std::vector<double> jk = biases(leave_one, static_cast<double>(n - 1), nullptr);
                  if (jk.size() == n) {  // a failed leave-one-out fit would bias the jackknife: no error then
                    mf.stack_mass_bias_err = jackknife_error(jk);
                    mf.leave_one_out_bias = jk;
                  }
                  const std::vector<double> bs = biases(resampled, static_cast<double>(n), nullptr);
                  if (bs.size() >= 2 && bs.size() * 10 >= resampled.size() * 9) {
                    double mean = 0;
                    mean_sd(bs, mean, mf.stack_mass_bias_boot_err);
                  }
                }
                hs.fits.push_back(std::move(mf));
              }
            }
          }
          // Global (smooth) minus per-bin response, paired: the same realisations left out of both fits.
          const std::size_t kinds = hs.fits.size() / 3;  // per-bin kinds first, then global, then smooth
          for (std::size_t k = 0; k < kinds; ++k) {
            const MassFit& a = hs.fits[k];
            for (const std::size_t other : {1, 2}) {
              const MassFit& g = hs.fits[other * kinds + k];
              ResponseChoiceDifference d;
              d.concentration = a.concentration;
              d.rmin_mpc = a.rmin_mpc;
              d.difference = g.stack_usable && a.stack_usable ? g.stack_mass_bias - a.stack_mass_bias : kNaN;
              d.difference_err = paired_jackknife_error(g.leave_one_out_bias, a.leave_one_out_bias);
              (other == 1 ? hs.global_minus_per_bin : hs.smooth_minus_per_bin).push_back(d);
            }
          }
        }
        if (hs.headline) {
          out.realisations_used += hs.realisations;
          out.images_used += hs.images_all;
          out.simulate_seconds += hs.simulate_seconds;
          out.measure_seconds += hs.measure_seconds;
        }
        out.haloes.push_back(std::move(hs));
      }  // estimators
    }
  }
  fit_shear_bias_into(out, all_g, all_m, all_err, "cluster shear bias (all masses)");
  out.across_masses = across_masses(out.haloes);
  // Exact minus no-kappa response ratio, jackknifed over the realisations both modes have.
  for (ClusterHaloSummary& h : out.haloes) {
    h.response_ratio_minus_no_kappa = h.response_ratio_minus_no_kappa_err = kNaN;
    if (h.mode != ClusterLensMode::kExact) continue;
    const auto ex = radius_hists.find({h.mass, h.estimator, ClusterLensMode::kExact});
    const auto nk = radius_hists.find({h.mass, h.estimator, ClusterLensMode::kNoKappa});
    if (ex == radius_hists.end() || nk == radius_hists.end()) continue;
    std::vector<Hist> a, b;
    for (const auto& [id, hist] : ex->second)
      if (const auto it = nk->second.find(id); it != nk->second.end()) a.push_back(hist), b.push_back(it->second);
    h.response_pairs = static_cast<int>(a.size());
    if (a.empty()) continue;
    Hist ta = a.front(), tb = b.front();
    for (std::size_t k = 1; k < a.size(); ++k) ta.h += a[k].h, tb.h += b[k].h;
    const std::vector<double> ma = means(ta);
    int ref = -1;
    for (int bin = static_cast<int>(ma.size()) - 1; bin >= 0 && ref < 0; --bin)
      if (ta.h.count[bin] > 0 && tb.h.count[bin] > 0) ref = bin;
    if (ref <= 0) continue;
    auto diff = [ref](const Hist& x, const Hist& y) {
      const std::vector<double> mx = means(x), my = means(y);
      return mx[0] / mx[ref] - my[0] / my[ref];
    };
    h.response_ratio_minus_no_kappa = diff(ta, tb);
    if (a.size() < static_cast<std::size_t>(kMinJackknife)) continue;
    std::vector<double> loo;
    for (std::size_t k = 0; k < a.size(); ++k) {
      Hist ra = ta, rb = tb;
      ra -= a[k];
      rb -= b[k];
      loo.push_back(diff(ra, rb));
    }
    h.response_ratio_minus_no_kappa_err = jackknife_error(loo);
  }
  // The response line pooled over the haloes of each (estimator, mode), and from it each halo's
  // innermost-to-outermost ratio.
  std::map<std::pair<std::string, ClusterLensMode>, PooledResponseModel> models;
  {
    std::map<std::pair<std::string, ClusterLensMode>, std::vector<std::map<int, ResponseHistogram>>> groups;
    for (auto& [key, per_realisation] : kappa_hists)
      groups[{std::get<1>(key), std::get<2>(key)}].push_back(std::move(per_realisation));
    for (const auto& [key, per_halo] : groups) models[key] = fit_pooled_response(per_halo);
  }
  for (ClusterHaloSummary& h : out.haloes) {
    h.response_ratio_model = h.response_ratio_model_err = h.kappa_inner = h.kappa_outer = kNaN;
    const auto it = models.find({h.estimator, h.mode});
    const auto& bins = h.response_radius.bins;
    if (it == models.end() || bins.empty()) continue;
    const auto last = std::find_if(bins.rbegin(), bins.rend(), [](const ResponseBin& b) { return b.n > 0; });
    if (last == bins.rend()) continue;
    const lensing::NfwLens lens = lensing::NfwHalo(h.mass, h.concentration, config.z_lens, config.z_source).lens();
    h.kappa_inner = annulus_kappa(lens, bins.front().lo, bins.front().hi);
    h.kappa_outer = annulus_kappa(lens, last->lo, last->hi);
    h.response_ratio_model = it->second.ratio(h.kappa_inner, h.kappa_outer);
    h.response_ratio_model_err = it->second.ratio_err(h.kappa_inner, h.kappa_outer);
    if (h.headline) out.response_model[h.mode == ClusterLensMode::kExact ? 0 : 1] = it->second;
  }
  for (int m = 0; m < 2; ++m) {
    const ClusterLensMode mode = m == 0 ? ClusterLensMode::kExact : ClusterLensMode::kNoKappa;
    double wr = 0, wr_x = 0, wk = 0, wk_x = 0;
    int n = 0;
    for (const ClusterHaloSummary& h : out.haloes) {
      if (h.mode != mode || !h.headline) continue;
      if (!h.response_radius.bins.empty()) {
        const ResponseBin& b = h.response_radius.bins.front();
        if (std::isfinite(b.ratio_to_last) && std::isfinite(b.ratio_to_last_err) && b.ratio_to_last_err > 0) {
          const double w = 1 / (b.ratio_to_last_err * b.ratio_to_last_err);
          wr += w, wr_x += w * b.ratio_to_last;
          ++n;
        }
      }
      const ResponseTrend& t = h.response_kappa;
      if (std::isfinite(t.slope) && std::isfinite(t.slope_err) && t.slope_err > 0) {
        const double w = 1 / (t.slope_err * t.slope_err);
        wk += w, wk_x += w * t.slope;
      }
    }
    out.response_haloes[m] = n;
    out.response_ratio_mean[m] = wr > 0 ? wr_x / wr : kNaN;
    out.response_ratio_err[m] = wr > 0 ? 1 / std::sqrt(wr) : kNaN;
    out.dr_dkappa_mean[m] = wk > 0 ? wk_x / wk : kNaN;
    out.dr_dkappa_err[m] = wk > 0 ? 1 / std::sqrt(wk) : kNaN;
  }
  out.seconds_per_image =
      out.images_used > 0 ? (out.simulate_seconds + out.measure_seconds) / static_cast<double>(out.images_used) : 0.0;
  out.analysis_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return out;
}

}  // namespace anacal::validation
