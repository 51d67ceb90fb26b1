#pragma once
// Untruncated circular Moffat, I(r) = flux (beta-1)/(pi rd^2) (1 + (r/rd)^2)^-beta.
// FT: closed forms for beta = 1.5, 2.5, 3.5 (e.g. e^{-k rd}(1 + k rd) for 2.5); otherwise the
// Bessel form 2^{1-nu}/Gamma(nu) (k rd)^nu K_nu(k rd), nu = beta - 1. Like GalSim, a closed form
// is used when beta is within kvalue_accuracy of it, and xvalue is 0 beyond the radius where the
// missing flux is xvalue_accuracy.
#include "anacal/psf/profile.h"

namespace anacal::psf {

class Moffat final : public Profile {
 public:
  // beta > 1.1 (GalSim's limit for untruncated Moffats); scale_radius rd > 0. kInvalidArgument
  // otherwise.
  Moffat(double beta, double scale_radius, double flux = 1.0, const GSParams& gsparams = {});
  static Moffat from_fwhm(double beta, double fwhm, double flux = 1.0, const GSParams& gsparams = {});

  double beta() const { return beta_; }
  double scale_radius() const { return rd_; }
  double fwhm() const;
  double half_light_radius() const;

  std::complex<double> kvalue(double kx, double ky) const override;
  double xvalue(double x, double y) const override;
  bool analytic_x() const override { return true; }
  bool real_k() const override { return true; }
  double flux() const override { return flux_; }
  double maxk() const override { return maxk_; }
  double stepk() const override { return stepk_; }
  std::string describe() const override;

  // The radial FT for unit flux, k in rad/arcsec (exposed for tests of both forms).
  double kvalue_radial(double k) const;

  // Unit-flux FT at t = k rd by the general Bessel form (any beta > 1; 1 at t = 0).
  static double ft_bessel_form(double beta, double t);
  // The closed forms, for beta exactly 1.5, 2.5 or 3.5 (kInvalidArgument otherwise).
  static double ft_closed_form(double beta, double t);

 private:
  double unit_ft(double t) const;

  double beta_, rd_, flux_;
  double closed_beta_ = 0;  // 1.5, 2.5, 3.5 when a closed form applies, else 0
  double max_r_rd_ = 0;     // xvalue cut-off radius in units of rd
  double norm_ = 0;
  double maxk_ = 0, stepk_ = 0;
};

}  // namespace anacal::psf
