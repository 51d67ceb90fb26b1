#include "anacal/psf/moffat.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include "anacal/core/error.h"

namespace anacal::psf {
namespace {

using core::ErrorCode;

// GalSim picks the closed forms when beta is within kvalue_accuracy of a half-integer.
bool near(double beta, double value, const GSParams& gsparams) {
  return std::abs(beta - value) < gsparams.kvalue_accuracy;
}

void check_finite_positive(double value, const char* what) {
  if (!std::isfinite(value) || value <= 0) {
    std::ostringstream msg;
    msg << "Moffat: " << what << " must be finite and > 0, got " << value;
    core::fail(ErrorCode::kInvalidArgument, msg.str());
  }
}

}  // namespace

double Moffat::ft_bessel_form(double beta, double t) {
  const double nu = beta - 1.0;
  if (t <= 0) return 1.0;
  // Near t = 0, F = 1 - O(t^min(2, 2 nu) |ln t|); once that is below 1e-17, F is 1 in double
  // precision, while K_nu(t) alone would head for overflow.
  const double log_t = std::log(t);
  if (std::min(2.0, 2.0 * nu) * log_t + std::log(2.0 * (1.0 + std::abs(log_t))) < std::log(1e-17)) return 1.0;
  const double k_nu = std::cyl_bessel_k(nu, t);
  if (k_nu == 0.0) return 0.0;  // underflow far in the tail
  // K_nu overflows only for large nu (> 30) at tiny t, where the two-term series is exact enough.
  if (!std::isfinite(k_nu)) return 1.0 - 0.25 * t * t / (nu - 1.0);
  // 2^{1-nu}/Gamma(nu) t^nu K_nu(t). Directly while every factor is finite (the most accurate);
  // in logs for large nu, where t^nu, K_nu or Gamma(nu) alone could overflow.
  if (nu < 100.0 && nu * std::abs(log_t) < 600.0) {
    return std::pow(2.0, 1.0 - nu) / std::tgamma(nu) * std::pow(t, nu) * k_nu;
  }
  // (lgamma writes the global signgam, a benign race; this branch needs nu >= 100 or extreme t.)
  const double log_pref = (1.0 - nu) * std::numbers::ln2 - std::lgamma(nu) + nu * log_t;
  return std::exp(log_pref + std::log(k_nu));
}

double Moffat::ft_closed_form(double beta, double t) {
  if (beta == 1.5) return std::exp(-t);
  if (beta == 2.5) return std::exp(-t) * (1.0 + t);
  if (beta == 3.5) return std::exp(-t) * (3.0 + (3.0 + t) * t) / 3.0;
  core::fail(ErrorCode::kInvalidArgument, "Moffat: no closed-form FT for beta = " + std::to_string(beta));
}

Moffat::Moffat(double beta, double scale_radius, double flux, const GSParams& gsparams)
    : Profile(gsparams), beta_(beta), rd_(scale_radius), flux_(flux) {
  // GalSim refuses untruncated Moffats with beta <= 1.1: their flux converges too slowly.
  if (!std::isfinite(beta) || beta <= 1.1) {
    std::ostringstream msg;
    msg << "Moffat: beta must be > 1.1 for an untruncated profile, got " << beta;
    core::fail(ErrorCode::kInvalidArgument, msg.str());
  }
  check_finite_positive(scale_radius, "scale radius");
  if (!std::isfinite(flux)) core::fail(ErrorCode::kInvalidArgument, "Moffat: flux must be finite");

  if (near(beta, 1.5, gsparams)) closed_beta_ = 1.5;
  else if (near(beta, 2.5, gsparams)) closed_beta_ = 2.5;
  else if (near(beta, 3.5, gsparams)) closed_beta_ = 3.5;

  // Radius (in rd) beyond which the missing flux is below xvalue_accuracy; xvalue is 0 outside.
  max_r_rd_ = std::sqrt(std::pow(gsparams.xvalue_accuracy, 1.0 / (1.0 - beta)) - 1.0);
  norm_ = flux * (beta - 1.0) / (std::numbers::pi * rd_ * rd_);

  // maxk: F(k rd) = maxk_threshold. F decreases monotonically from 1, so bracket and bisect to
  // full precision (GalSim's own root agrees to ~1e-11 relative).
  const double threshold = gsparams.maxk_threshold;
  double lo = 0.0, hi = 1.0;
  while (unit_ft(hi) > threshold) {
    lo = hi;
    hi *= 2.0;
  }
  for (int i = 0; i < 200 && hi - lo > 1e-15 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (unit_ft(mid) > threshold ? lo : hi) = mid;
  }
  maxk_ = 0.5 * (lo + hi) / rd_;

  // stepk: enclose 1 - folding_threshold of the flux, ignoring the 1 in (1 + R^2):
  // R^{2 - 2 beta} = folding_threshold; at least stepk_minimum_hlr half-light radii.
  double r = std::pow(gsparams.folding_threshold, 0.5 / (1.0 - beta));
  if (r > max_r_rd_) r = max_r_rd_;
  r = std::max(r * rd_, gsparams.stepk_minimum_hlr * half_light_radius());
  stepk_ = std::numbers::pi / r;
}

Moffat Moffat::from_fwhm(double beta, double fwhm, double flux, const GSParams& gsparams) {
  check_finite_positive(fwhm, "FWHM");
  if (!std::isfinite(beta) || beta <= 1.1) {
    std::ostringstream msg;
    msg << "Moffat: beta must be > 1.1 for an untruncated profile, got " << beta;
    core::fail(ErrorCode::kInvalidArgument, msg.str());
  }
  return Moffat(beta, fwhm / (2.0 * std::sqrt(std::pow(2.0, 1.0 / beta) - 1.0)), flux, gsparams);
}

double Moffat::fwhm() const { return rd_ * 2.0 * std::sqrt(std::pow(2.0, 1.0 / beta_) - 1.0); }

double Moffat::half_light_radius() const {
  return rd_ * std::sqrt(std::pow(0.5, 1.0 / (1.0 - beta_)) - 1.0);
}

double Moffat::unit_ft(double t) const {
  return closed_beta_ > 0 ? ft_closed_form(closed_beta_, t) : ft_bessel_form(beta_, t);
}

double Moffat::kvalue_radial(double k) const { return unit_ft(std::abs(k) * rd_); }

std::complex<double> Moffat::kvalue(double kx, double ky) const {
  return flux_ * unit_ft(std::sqrt(kx * kx + ky * ky) * rd_);
}

double Moffat::xvalue(double x, double y) const {
  const double rsq = (x * x + y * y) / (rd_ * rd_);
  if (rsq > max_r_rd_ * max_r_rd_) return 0.0;
  return norm_ * std::pow(1.0 + rsq, -beta_);
}

std::string Moffat::describe() const {
  std::ostringstream out;
  out.precision(10);
  out << "moffat beta=" << beta_ << " fwhm=" << fwhm() << " rd=" << rd_ << " flux=" << flux_;
  return out.str();
}

}  // namespace anacal::psf
