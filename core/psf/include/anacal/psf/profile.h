#pragma once
// Surface-brightness profiles in Fourier space, GalSim style: an immutable profile carries its
// GSParams and answers kvalue/maxk/stepk; drawing (draw.h) follows GalSim's recipe exactly.
// Lengths in arcsec, wavenumbers in rad/arcsec, profile centred on the origin.
#include <complex>
#include <string>

namespace anacal::psf {

// GalSim's GSParams defaults (simulation.md §4.2); one immutable struct carried by every profile.
struct GSParams {
  double folding_threshold = 5e-3;
  double maxk_threshold = 1e-3;
  double kvalue_accuracy = 1e-5;
  double xvalue_accuracy = 1e-5;
  double stepk_minimum_hlr = 5.0;
  int minimum_fft_size = 128;
  int maximum_fft_size = 8192;  // larger FFTs fail with kResourceExhausted
};

class Profile {
 public:
  virtual ~Profile() = default;
  // Fourier transform, normalised so kvalue(0, 0) = flux().
  virtual std::complex<double> kvalue(double kx, double ky) const = 0;
  // Surface brightness (flux/arcsec^2) at (x, y); only for analytic_x() profiles.
  virtual double xvalue(double x, double y) const;
  virtual bool analytic_x() const { return false; }
  virtual double flux() const = 0;
  virtual double maxk() const = 0;   // k beyond which |F| < maxk_threshold * flux
  virtual double stepk() const = 0;  // pi / (radius enclosing 1 - folding_threshold of the flux)
  virtual std::string describe() const = 0;
  const GSParams& gsparams() const { return gsparams_; }

 protected:
  explicit Profile(const GSParams& gsparams) : gsparams_(gsparams) {}

 private:
  GSParams gsparams_;
};

}  // namespace anacal::psf
