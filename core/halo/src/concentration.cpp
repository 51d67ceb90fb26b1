#include "anacal/halo/concentration.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "anacal/core/number_text.h"
#include "anacal/core/error.h"

namespace anacal::halo {
namespace {

[[noreturn]] void invalid(const std::string& what, double value, const std::string& rule) {
  std::ostringstream msg;
  msg << what << " " << rule << " (got " << core::format_shortest(value) << ")";
  core::fail(core::ErrorCode::kInvalidArgument, msg.str());
}

// μ(c) = ln(1 + c) − c/(1 + c), with its series where the difference cancels.
double mu(double c) {
  if (c < 1e-3) return c * c * (0.5 - c * (2.0 / 3.0 - 0.75 * c));
  return std::log1p(c) - c / (1.0 + c);
}

// d ln G / d ln c for G = c / μ^p: 1 − p c μ'/μ, μ' = c/(1 + c)².
double dlng_dlnc(double c, double p) { return 1.0 - p * c * c / ((1.0 + c) * (1.0 + c) * mu(c)); }

double ln_g(double c, double p) { return std::log(c) - p * std::log(mu(c)); }

// colossus tabulates G on log10 c ∈ [−1, 3] and keeps the rising part; we solve the same
// equation directly there: Newton in ln c from c = 5 (converges in a few steps on the rising
// branch), with a bisection fallback that first locates the branch's start (G's minimum).
double solve_c_tilde_bisection(double ln_rhs, double p) {
  double lo = std::log(0.1), hi = std::log(1000.0);
  if (dlng_dlnc(0.1, p) < 0) {
    double a = lo, b = hi;
    for (int i = 0; i < 200 && b - a > 1e-15; ++i) {
      const double m = 0.5 * (a + b);
      (dlng_dlnc(std::exp(m), p) < 0 ? a : b) = m;
    }
    lo = b;
  }
  const double g_lo = ln_g(std::exp(lo), p), g_hi = ln_g(std::exp(hi), p);
  if (!(ln_rhs >= g_lo && ln_rhs <= g_hi)) return std::nan("");
  for (int i = 0; i < 200 && hi - lo > 1e-14; ++i) {
    const double m = 0.5 * (lo + hi);
    (ln_g(std::exp(m), p) < ln_rhs ? lo : hi) = m;
  }
  return std::exp(0.5 * (lo + hi));
}

double solve_c_tilde(double ln_rhs, double n_eff) {
  const double p = (5.0 + n_eff) / 6.0;
  const double u_min = std::log(0.1), u_max = std::log(1000.0);
  double u = std::log(5.0);
  for (int i = 0; i < 30; ++i) {
    const double c = std::exp(u), slope = dlng_dlnc(c, p);
    if (!(slope > 0.02)) break;  // near or past the minimum: let the bisection decide
    const double step = (ln_g(c, p) - ln_rhs) / slope;
    u -= step;
    if (!(u > u_min && u < u_max)) break;
    if (std::abs(step) < 1e-13) return dlng_dlnc(std::exp(u), p) > 0 ? std::exp(u) : std::nan("");
  }
  return solve_c_tilde_bisection(ln_rhs, p);
}

// Not-a-knot cubic spline (scipy InterpolatedUnivariateSpline), n >= 4: second derivatives M by
// substituting the end conditions M0 = ((h0 + h1) M1 − h0 M2)/h1 (and its mirror) into the
// interior rows, then the Thomas algorithm on M1..M_{n−2}.
std::vector<double> not_a_knot(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = x.size();
  std::vector<double> h(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) h[i] = x[i + 1] - x[i];
  const std::size_t k = n - 2;  // unknowns M1..M_{n-2}, index i - 1
  std::vector<double> a(k, 0.0), b(k, 0.0), c(k, 0.0), d(k, 0.0);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    a[i - 1] = h[i - 1], b[i - 1] = 2.0 * (h[i - 1] + h[i]), c[i - 1] = h[i];
    d[i - 1] = 6.0 * ((y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1]);
  }
  b[0] += h[0] * (h[0] + h[1]) / h[1];
  c[0] -= h[0] * h[0] / h[1];
  const double hl = h[n - 2], hp = h[n - 3];
  b[k - 1] += hl * (hl + hp) / hp;
  a[k - 1] -= hl * hl / hp;
  for (std::size_t i = 1; i < k; ++i) {
    const double w = a[i] / b[i - 1];
    b[i] -= w * c[i - 1];
    d[i] -= w * d[i - 1];
  }
  std::vector<double> m(n);
  m[k] = d[k - 1] / b[k - 1];
  for (std::size_t i = k - 1; i-- > 0;) m[i + 1] = (d[i] - c[i] * m[i + 2]) / b[i];
  m[0] = ((h[0] + h[1]) * m[1] - h[0] * m[2]) / h[1];
  m[n - 1] = ((hl + hp) * m[n - 2] - hl * m[n - 3]) / hp;
  return m;
}

double spline_at(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& m, double v) {
  std::size_t lo = 0, hi = x.size() - 1;
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    (x[mid] > v ? hi : lo) = mid;
  }
  const double h = x[hi] - x[lo], a = (x[hi] - v) / h, b = (v - x[lo]) / h;
  return a * y[lo] + b * y[hi] + ((a * a * a - a) * m[lo] + (b * b * b - b) * m[hi]) * h * h / 6.0;
}

// colossus' c(G, n) lookup (concentration._diemer19_general): log10 G of the NFW G(c) on 80 log10 c
// in [−1, 3] × 40 n in [−4, 0]; per n the rising part inverted by a spline onto 80 G values
// spanning the whole table (clamped outside that n's range), then a bicubic interpolating spline
// (scipy RectBivariateSpline, s = 0: not-a-knot in both directions) at (log10 rhs, n_eff).
struct GcTable {
  std::vector<double> g, n;
  std::vector<std::vector<double>> c_of_g, c_of_g_m;  // per n column: values on g and y''
  std::vector<double> g_min, g_max;                   // the rising range per n
  std::vector<double> g_min_m, g_max_m;               // their splines over n

  GcTable() {
    constexpr int kG = 80, kN = 40, kC = 80;
    std::vector<double> lc(kC);
    for (int j = 0; j < kC; ++j) lc[j] = -1.0 + 4.0 * j / (kC - 1);
    for (int i = 0; i < kN; ++i) n.push_back(-4.0 + 4.0 * i / (kN - 1));
    std::vector<std::vector<double>> lhs(kN, std::vector<double>(kC));
    double lo = 1e300, hi = -1e300;
    for (int i = 0; i < kN; ++i)
      for (int j = 0; j < kC; ++j) {
        const double c = std::pow(10.0, lc[j]);
        lhs[i][j] = std::log10(c / std::pow(mu(c), (5.0 + n[i]) / 6.0));
        lo = std::min(lo, lhs[i][j]), hi = std::max(hi, lhs[i][j]);
      }
    for (int k = 0; k < kG; ++k) g.push_back(lo + (hi - lo) * k / (kG - 1));
    for (int i = 0; i < kN; ++i) {
      std::vector<double> xs, ys;
      for (int j = 0; j < kC; ++j)
        if (j == kC - 1 || lhs[i][j + 1] - lhs[i][j] > 0) xs.push_back(lhs[i][j]), ys.push_back(lc[j]);
      const std::vector<double> m = not_a_knot(xs, ys);
      const double mn = *std::min_element(xs.begin(), xs.end()), mx = *std::max_element(xs.begin(), xs.end());
      g_min.push_back(mn), g_max.push_back(mx);
      std::vector<double> col(kG);
      double res_min = 1e300, res_max = -1e300;
      for (int k = 0; k < kG; ++k)
        if (g[k] >= mn && g[k] <= mx) {
          col[k] = spline_at(xs, ys, m, g[k]);
          res_min = std::min(res_min, col[k]), res_max = std::max(res_max, col[k]);
        }
      for (int k = 0; k < kG; ++k) {
        if (g[k] < mn) col[k] = res_min;
        if (g[k] > mx) col[k] = res_max;
      }
      c_of_g_m.push_back(not_a_knot(g, col));
      c_of_g.push_back(std::move(col));
    }
    g_min_m = not_a_knot(n, g_min);
    g_max_m = not_a_knot(n, g_max);
  }

  // log10 c̃ at (log10 rhs, n_eff); NaN where colossus masks (rhs outside G_min(n)..G_max(n),
  // both splines over n as colossus' interp_Gmin / interp_Gmax).
  double operator()(double log_rhs, double n_eff) const {
    if (!(n_eff >= n.front() && n_eff <= n.back())) return std::nan("");
    const double gmin = spline_at(n, g_min, g_min_m, n_eff);
    const double gmax = spline_at(n, g_max, g_max_m, n_eff);
    if (!(log_rhs >= gmin && log_rhs <= gmax)) return std::nan("");
    // Every column shares the G grid: locate the interval once.
    std::size_t lo = 0, hi = g.size() - 1;
    while (hi - lo > 1) {
      const std::size_t mid = (lo + hi) / 2;
      (g[mid] > log_rhs ? hi : lo) = mid;
    }
    const double h = g[hi] - g[lo], a = (g[hi] - log_rhs) / h, b = (log_rhs - g[lo]) / h;
    const double ca = (a * a * a - a) * h * h / 6.0, cb = (b * b * b - b) * h * h / 6.0;
    std::vector<double> across(n.size());
    for (std::size_t i = 0; i < n.size(); ++i)
      across[i] = a * c_of_g[i][lo] + b * c_of_g[i][hi] + ca * c_of_g_m[i][lo] + cb * c_of_g_m[i][hi];
    return spline_at(n, across, not_a_knot(n, across), n_eff);
  }
};

const GcTable& gc_table() {
  static const GcTable table;
  return table;
}

}  // namespace

MassDefinition parse_mass_definition(std::string_view name) {
  if (name == "200c") return MassDefinition::k200c;
  if (name == "500c") return MassDefinition::k500c;
  if (name == "vir") return MassDefinition::kVir;
  core::fail(core::ErrorCode::kInvalidArgument,
             "mass definition '" + std::string(name) + "': ishiyama21 supports 200c, 500c or vir");
}

std::string_view to_string(MassDefinition mdef) {
  switch (mdef) {
    case MassDefinition::k200c: return "200c";
    case MassDefinition::k500c: return "500c";
    case MassDefinition::kVir: return "vir";
  }
  return "?";
}

MassUnit parse_mass_unit(std::string_view name) {
  if (name == "msun" || name == "Msun") return MassUnit::kMsun;
  if (name == "msun/h" || name == "Msun/h") return MassUnit::kMsunOverH;
  core::fail(core::ErrorCode::kInvalidArgument, "mass unit '" + std::string(name) + "': expected msun or msun/h");
}

Ishiyama21Params ishiyama21_params(MassDefinition mdef) {
  switch (mdef) {
    case MassDefinition::k200c: return {1.19, 2.54, 1.33, 4.04, 1.21, 0.22};
    case MassDefinition::k500c: return {1.83, 1.95, 1.17, 3.57, 0.91, 0.26};
    case MassDefinition::kVir: return {1.64, 2.67, 1.23, 3.92, 1.30, -0.19};
  }
  core::fail(core::ErrorCode::kInvalidArgument, "unknown mass definition");
}

Ishiyama21Result ishiyama21(const HaloCosmology& cosmology, double m, double z, MassDefinition mdef) {
  if (!std::isfinite(m) || m <= 0) invalid("halo mass (Msun/h)", m, "must be finite and > 0");
  if (!std::isfinite(z) || z < 0) invalid("redshift", z, "must be finite and >= 0");
  const Ishiyama21Params q = ishiyama21_params(mdef);
  Ishiyama21Result r;
  r.r_lagrangian_mpc_h = cosmology.lagrangian_radius_mpc_h(m);
  r.sigma = cosmology.sigma(r.r_lagrangian_mpc_h, z);
  r.nu = kDeltaCollapse / r.sigma;
  // colossus evaluates the slope at κ R_L(M(ν)), with M(ν) through its inverse σ spline.
  const double r_of_nu = cosmology.radius_of_sigma_mpc_h(r.sigma, z);
  r.n_eff = -2.0 * cosmology.dln_sigma_dln_r(q.kappa * r_of_nu) - 3.0;
  r.alpha_eff = cosmology.growth_alpha_eff(z);
  const double a_n = q.a0 * (1.0 + q.a1 * (r.n_eff + 3.0));
  const double b_n = q.b0 * (1.0 + q.b1 * (r.n_eff + 3.0));
  const double c_alpha = 1.0 - q.c_alpha * (1.0 - r.alpha_eff);
  const double rhs = a_n / r.nu * (1.0 + r.nu * r.nu / b_n);
  if (cosmology.params().sigma_interpolation == SigmaInterpolation::kColossusSpline)
    r.c_tilde = rhs > 0 ? std::pow(10.0, gc_table()(std::log10(rhs), r.n_eff)) : std::nan("");
  else
    r.c_tilde = rhs > 0 ? solve_c_tilde(std::log(rhs), r.n_eff) : std::nan("");
  if (!std::isfinite(r.c_tilde)) {
    std::ostringstream msg;
    msg.precision(6);
    msg << "ishiyama21: no concentration for M = " << m << " Msun/h at z = " << z << " (" << to_string(mdef)
        << "; nu " << r.nu << ", n_eff " << r.n_eff << " outside the model's range)";
    core::fail(core::ErrorCode::kInvalidArgument, msg.str());
  }
  r.concentration = c_alpha * r.c_tilde;
  return r;
}

double ishiyama21_concentration(const HaloCosmology& cosmology, double m, double z, MassDefinition mdef) {
  return ishiyama21(cosmology, m, z, mdef).concentration;
}

}  // namespace anacal::halo
