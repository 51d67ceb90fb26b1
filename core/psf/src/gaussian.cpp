#include "anacal/psf/gaussian.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include "anacal/core/error.h"

namespace anacal::psf {
namespace {

// FWHM = 2 sqrt(2 ln 2) sigma; half-light radius = sqrt(2 ln 2) sigma.
const double kFwhmOverSigma = 2.0 * std::sqrt(2.0 * std::numbers::ln2);
const double kHlrOverSigma = std::sqrt(2.0 * std::numbers::ln2);

void check_finite_positive(double value, const char* what) {
  if (!std::isfinite(value) || value <= 0) {
    std::ostringstream msg;
    msg << "Gaussian: " << what << " must be finite and > 0, got " << value;
    core::fail(core::ErrorCode::kInvalidArgument, msg.str());
  }
}

}  // namespace

Gaussian::Gaussian(double sigma, double flux, const GSParams& gsparams)
    : Profile(gsparams), sigma_(sigma), flux_(flux) {
  check_finite_positive(sigma, "sigma");
  if (!std::isfinite(flux)) core::fail(core::ErrorCode::kInvalidArgument, "Gaussian: flux must be finite");
  maxk_ = std::sqrt(-2.0 * std::log(gsparams.maxk_threshold)) / sigma;
  // exp(-R^2/2) = folding_threshold encloses 1 - folding_threshold of the flux.
  const double r = std::max(std::sqrt(-2.0 * std::log(gsparams.folding_threshold)),
                            gsparams.stepk_minimum_hlr * kHlrOverSigma);
  stepk_ = std::numbers::pi / (r * sigma);
}

Gaussian Gaussian::from_fwhm(double fwhm, double flux, const GSParams& gsparams) {
  check_finite_positive(fwhm, "FWHM");
  return Gaussian(fwhm / kFwhmOverSigma, flux, gsparams);
}

double Gaussian::fwhm() const { return sigma_ * kFwhmOverSigma; }

std::complex<double> Gaussian::kvalue(double kx, double ky) const {
  return flux_ * std::exp(-0.5 * (kx * kx + ky * ky) * sigma_ * sigma_);
}

double Gaussian::xvalue(double x, double y) const {
  const double rsq = (x * x + y * y) / (sigma_ * sigma_);
  return flux_ / (2.0 * std::numbers::pi * sigma_ * sigma_) * std::exp(-0.5 * rsq);
}

std::string Gaussian::describe() const {
  std::ostringstream out;
  out.precision(10);
  out << "gaussian sigma=" << sigma_ << " fwhm=" << fwhm() << " flux=" << flux_;
  return out.str();
}

}  // namespace anacal::psf
