#pragma once
// Surface-brightness profiles, GalSim style: one base for the PSFs (psf/moffat.h, psf/gaussian.h)
// and the galaxies (render/profiles.h). An immutable profile carries its GSParams and answers
// kvalue, maxk, stepk, whether F(k) is real, and bulk evaluation along a line of k (how GalSim
// fills k images: one virtual call per row, not per pixel); analytic-x profiles also give the
// real-space value. Drawing follows GalSim's recipe (draw_recipe.h). Lengths in arcsec,
// wavenumbers in rad/arcsec, profile centred on the origin.
#include <complex>
#include <memory>
#include <string>

namespace anacal::psf {

// GalSim's GSParams defaults (docs/design/simulation.md §4.2); one immutable struct carried by every profile.
struct GSParams {
  double folding_threshold = 5e-3;
  double maxk_threshold = 1e-3;
  double kvalue_accuracy = 1e-5;
  double xvalue_accuracy = 1e-5;
  double stepk_minimum_hlr = 5.0;
  int minimum_fft_size = 128;
  int maximum_fft_size = 8192;  // larger FFTs fail with kResourceExhausted
};

// k_i = (kx0 + i dkx, ky0 + i dky), i = 0 .. n-1.
struct KLine {
  double kx0 = 0, ky0 = 0, dkx = 0, dky = 0;
  int n = 0;
};

class Profile {
 public:
  virtual ~Profile() = default;
  // Fourier transform, normalised so kvalue(0, 0) = flux().
  virtual std::complex<double> kvalue(double kx, double ky) const = 0;
  // True when F(k) is real, i.e. the profile is point-symmetric about the origin.
  virtual bool real_k() const = 0;
  // out[i] += scale * F(k_i). The defaults call kvalue() per point; profiles override them
  // where a whole line is cheaper.
  virtual void add_k(const KLine& line, double scale, std::complex<double>* out) const;
  // out[i] += scale * Re F(k_i); only for real_k() profiles (kInternal otherwise).
  virtual void add_k_real(const KLine& line, double scale, double* out) const;
  // Surface brightness (flux/arcsec^2) at (x, y); only for analytic_x() profiles (kUnimplemented
  // otherwise).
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

using ProfilePtr = std::shared_ptr<const Profile>;

}  // namespace anacal::psf
