#include "anacal/lensing/lens_equation.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/lensing/nfw_functions.h"

namespace anacal::lensing {
namespace {

constexpr int kMaxIterations = 200;

}  // namespace

std::optional<double> primary_image_radius(const NfwLens& lens, double beta) {
  if (!std::isfinite(beta) || beta < 0) {
    std::ostringstream msg;
    msg << "lens equation: source radius beta must be finite and >= 0 arcsec (got " << beta << ")";
    core::fail(core::ErrorCode::kInvalidArgument, msg.str());
  }
  if (beta == 0) return std::nullopt;
  auto residual = [&](double theta) { return theta - lens.alpha(theta) - beta; };
  double lo = beta, hi = beta + lens.alpha_max();
  double f_lo = residual(lo), f_hi = residual(hi);
  // f(β) = −α(β) < 0 and f(β + α_max) >= 0 analytically; widen only if rounding says otherwise.
  for (int i = 0; f_hi < 0 && i < 60; ++i) {
    lo = hi, f_lo = f_hi;
    hi += lens.alpha_max() + hi;
    f_hi = residual(hi);
  }
  if (f_lo >= 0) return lo;
  if (f_hi < 0) core::fail(core::ErrorCode::kInternal, "lens equation: no bracket for the primary image");

  double theta = 0.5 * (lo + hi);
  for (int i = 0; i < kMaxIterations; ++i) {
    const RadialLensing r = lens.radial(theta);
    const double f = theta - r.alpha - beta;
    if (f == 0) return theta;
    if (f < 0) lo = theta; else hi = theta;
    // dα/dθ = 2κ − κ̄, so f' = 1 − 2κ + κ̄ (> 0 outside θ_E).
    const double slope = 1.0 - 2.0 * r.kappa + r.mean_kappa;
    double next = theta - f / slope;
    if (!(slope > 0) || !(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (next == theta || hi - lo <= 4.0 * std::numeric_limits<double>::epsilon() * hi) {
      // Converged to the resolution of doubles: keep the end with the smaller residual.
      const double a = std::abs(residual(lo)), b = std::abs(residual(hi)), c = std::abs(f);
      if (c <= a && c <= b) return theta;
      return a <= b ? lo : hi;
    }
    theta = next;
  }
  return theta;
}

std::optional<ImagePosition> primary_image(const NfwLens& lens, double beta_x, double beta_y) {
  if (!std::isfinite(beta_x) || !std::isfinite(beta_y)) {
    core::fail(core::ErrorCode::kInvalidArgument, "lens equation: source position must be finite");
  }
  const double beta = std::hypot(beta_x, beta_y);
  const std::optional<double> theta = primary_image_radius(lens, beta);
  if (!theta) return std::nullopt;
  const double scale = *theta / beta;
  return ImagePosition{beta_x * scale, beta_y * scale};
}

double einstein_radius(const NfwLens& lens) {
  // κ̄ = 4 κ_s g(x)/x² decreases monotonically from +∞ (evaluated here without the 1e-6″ floor
  // of NfwLens); bisect in ln θ between a tiny radius and α_max, beyond which α(θ) < θ.
  auto mean_kappa = [&](double theta) {
    const double x = theta / lens.theta_s();
    return 4.0 * lens.kappa_s() * nfw_g(x) / (x * x);
  };
  double lo = 1e-12 * lens.theta_s(), hi = lens.alpha_max();
  if (mean_kappa(hi) >= 1) return hi;
  while (mean_kappa(lo) < 1 && lo > 1e-280) lo *= 1e-6;
  for (int i = 0; i < 400 && hi - lo > 4.0 * std::numeric_limits<double>::epsilon() * hi; ++i) {
    const double mid = std::sqrt(lo * hi);
    const double m = (mid > lo && mid < hi) ? mid : 0.5 * (lo + hi);
    if (mean_kappa(m) >= 1) lo = m; else hi = m;
  }
  return 0.5 * (lo + hi);
}

}  // namespace anacal::lensing
