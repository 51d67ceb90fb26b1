#include "anacal/fit/bias_fit.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "anacal/core/error.h"
#include "anacal/core/number_text.h"

namespace anacal::fit {
namespace {

[[noreturn]] void invalid(const std::string& message) { core::fail(core::ErrorCode::kInvalidArgument, message); }

}  // namespace

double BiasFitSummary::sigma_a() const { return std::sqrt(cov_aa); }
double BiasFitSummary::sigma_b() const { return std::sqrt(cov_bb); }

BiasFitSummary fit_shear_bias(std::span<const double> g, std::span<const double> m, std::span<const double> sigma,
                              const std::string& source) {
  if (g.size() != m.size() || g.size() != sigma.size())
    invalid(source + ": g_true, m and sigma_m differ in length (" + std::to_string(g.size()) + ", " +
            std::to_string(m.size()) + ", " + std::to_string(sigma.size()) + ")");
  if (g.size() < 2) invalid(source + ": the bias fit needs at least 2 points (got " + std::to_string(g.size()) + ")");
  // Normal equations of the 2-parameter linear model, accumulated with the weights w = 1/σ².
  double s00 = 0, s01 = 0, s11 = 0, t0 = 0, t1 = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (!std::isfinite(g[i]) || !std::isfinite(m[i])) invalid(source + ": row " + std::to_string(i) + " is not finite");
    if (!(std::isfinite(sigma[i]) && sigma[i] > 0))
      invalid(source + ": sigma_m of row " + std::to_string(i) + " must be finite and > 0 (got " + core::format_significant(sigma[i], 8) + ")");
    const double w = 1.0 / (sigma[i] * sigma[i]), x = g[i] * g[i];
    s00 += w;
    s01 += w * x;
    s11 += w * x * x;
    t0 += w * m[i];
    t1 += w * x * m[i];
  }
  const double det = s00 * s11 - s01 * s01;
  if (!(det > 1e-14 * s00 * s11)) invalid(source + ": the design is singular (all g_true^2 equal)");
  BiasFitSummary r;
  r.points = static_cast<int>(g.size());
  r.dof = r.points - 2;
  r.cov_aa = s11 / det;
  r.cov_ab = -s01 / det;
  r.cov_bb = s00 / det;
  r.a = r.cov_aa * t0 + r.cov_ab * t1;
  r.b = r.cov_ab * t0 + r.cov_bb * t1;
  for (std::size_t i = 0; i < g.size(); ++i) {
    const double res = (m[i] - r.a - r.b * g[i] * g[i]) / sigma[i];
    r.chi2 += res * res;
  }
  // scipy's relative-sigma scaling; undefined (inf, as curve_fit warns) with no degree of freedom.
  const double scale = r.dof > 0 ? r.chi2 / r.dof : INFINITY;
  r.scaled_cov_aa = r.cov_aa * scale;
  r.scaled_cov_ab = r.cov_ab * scale;
  r.scaled_cov_bb = r.cov_bb * scale;
  r.usable = r.dof > 0;
  // (std::string on both branches: GCC 12 reports a false -Wrestrict for a literal ternary.)
  r.message = r.usable ? std::string("ok")
                       : std::string("no degree of freedom left (2 points): chi2 and the scaled covariance are undefined");
  return r;
}

std::string BiasFitSummary::brief_report() const {
  std::ostringstream out;
  out << "shear bias m = a + b g^2 (" << points << " points, weighted least squares, absolute sigma): "
      << (usable ? "usable" : "NOT usable") << " (" << message << ")\n"
      << "  a = " << core::format_significant(a, 8) << " +- " << core::format_significant(sigma_a(), 8) << "\n"
      << "  b = " << core::format_significant(b, 8) << " +- " << core::format_significant(sigma_b(), 8) << "\n"
      << "  cov(a, b) = " << core::format_significant(cov_ab, 8) << ", corr " << core::format_significant(cov_ab / std::sqrt(cov_aa * cov_bb), 8) << "\n"
      << "  chi2 " << core::format_significant(chi2, 8) << " for " << dof << " dof\n";
  return out.str();
}

}  // namespace anacal::fit
