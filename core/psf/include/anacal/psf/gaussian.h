#pragma once
// Circular Gaussian, I(r) = flux/(2 pi sigma^2) exp(-r^2 / 2 sigma^2); F(k) = flux exp(-k^2 sigma^2/2)
// exactly, as GalSim fills k images when drawing (its single-point kValue also clips F below
// kvalue_accuracy and uses a quartic series near k = 0; drawn images never see that).
#include "anacal/psf/profile.h"

namespace anacal::psf {

class Gaussian final : public Profile {
 public:
  explicit Gaussian(double sigma, double flux = 1.0, const GSParams& gsparams = {});
  static Gaussian from_fwhm(double fwhm, double flux = 1.0, const GSParams& gsparams = {});

  double sigma() const { return sigma_; }
  double fwhm() const;

  std::complex<double> kvalue(double kx, double ky) const override;
  double xvalue(double x, double y) const override;
  bool analytic_x() const override { return true; }
  bool real_k() const override { return true; }
  double flux() const override { return flux_; }
  double maxk() const override { return maxk_; }
  double stepk() const override { return stepk_; }
  std::string describe() const override;

 private:
  double sigma_, flux_;
  double maxk_ = 0, stepk_ = 0;
};

}  // namespace anacal::psf
