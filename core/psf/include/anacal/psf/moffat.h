#pragma once
// Untruncated circular Moffat, I(r) = flux (beta-1)/(pi rd^2) (1 + (r/rd)^2)^-beta.
// FT: closed form e^{-k rd}(1 + k rd) for beta = 2.5; otherwise the Bessel form
// 2^{1-nu}/Gamma(nu) (k rd)^nu K_nu(k rd), nu = beta - 1.
#include "anacal/psf/profile.h"

namespace anacal::psf {

class Moffat final : public Profile {
 public:
  // beta > 1 (finite flux); scale_radius rd > 0. kInvalidArgument otherwise.
  Moffat(double beta, double scale_radius, double flux = 1.0, const GSParams& gsparams = {});
  static Moffat from_fwhm(double beta, double fwhm, double flux = 1.0, const GSParams& gsparams = {});

  double beta() const { return beta_; }
  double scale_radius() const { return rd_; }
  double fwhm() const;
  double half_light_radius() const;

  std::complex<double> kvalue(double kx, double ky) const override;
  double xvalue(double x, double y) const override;
  bool analytic_x() const override { return true; }
  double flux() const override { return flux_; }
  double maxk() const override { return maxk_; }
  double stepk() const override { return stepk_; }
  std::string describe() const override;

  // The radial FT for unit flux, k in rad/arcsec (exposed for tests of both forms).
  double kvalue_radial(double k) const;

 private:
  double beta_, rd_, flux_;
  double maxk_ = 0, stepk_ = 0;
};

}  // namespace anacal::psf
