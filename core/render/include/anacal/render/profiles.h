#pragma once
// Galaxy profiles in Fourier space, GalSim 2.8.4 style (docs/design/simulation.md §4.1, §4.2): each is an
// immutable psf::Profile (kvalue, maxk, stepk, GSParams, bulk evaluation along lines of k, the
// way GalSim fills k images: one virtual call per row, not per pixel). Lengths in arcsec,
// wavenumbers in rad/arcsec, profiles centred on the origin unless shifted by a Transform.
//
// kvalue() returns what drawing uses, i.e. GalSim's fillKImage values (for the exponential the
// exact (1 + k^2 r0^2)^-3/2 with the large-k cut, not the single-point series).
#include <complex>
#include <memory>
#include <string>
#include <vector>

#include "anacal/psf/profile.h"
#include "anacal/render/shear.h"

namespace anacal::render {

using psf::GSParams;
using psf::KLine;

// Galaxy profiles are psf::Profile too (one hierarchy: kvalue, real_k, line evaluation, xvalue on
// the base); the galaxy code names the base and its pointer so.
using KProfile = psf::Profile;
using KProfilePtr = psf::ProfilePtr;

// Kept for callers written when PSFs and galaxies had separate bases: every psf::Profile already
// is one. kInvalidArgument for a null profile.
KProfilePtr as_kprofile(std::shared_ptr<const psf::Profile> profile);

// Exponential disk, I ∝ exp(-r/r0), r0 = hlr/1.6783469900166605: F = flux (1 + k^2 r0^2)^-3/2,
// 0 where k^2 r0^2 > kvalue_accuracy^(-2/3) - 1. maxk = maxk_threshold^(-1/3)/r0; stepk = pi/R,
// R = max(R_fold, stepk_minimum_hlr hlr) with (1 + R_fold/r0) e^{-R_fold/r0} = folding_threshold
// solved by GalSim's three fixed-point steps.
class Exponential final : public psf::Profile {
 public:
  static constexpr double kHlrOverR0 = 1.6783469900166605;
  Exponential(double half_light_radius, double flux = 1.0, const GSParams& gsparams = {});

  double half_light_radius() const { return hlr_; }
  double scale_radius() const { return r0_; }

  std::complex<double> kvalue(double kx, double ky) const override;
  double xvalue(double x, double y) const override;
  bool analytic_x() const override { return true; }
  double flux() const override { return flux_; }
  double maxk() const override { return maxk_; }
  double stepk() const override { return stepk_; }
  std::string describe() const override;
  bool real_k() const override { return true; }
  void add_k_real(const KLine& line, double scale, double* out) const override;
  void add_k(const KLine& line, double scale, std::complex<double>* out) const override;

 private:
  double hlr_, flux_, r0_;
  double ksq_max_ = 0, maxk_ = 0, stepk_ = 0;
};

// De Vaucouleurs bulge (Sersic n = 4, untruncated), r0 = hlr/b^4. F from the accurate table of
// devaucouleurs_ft.h with GalSim's rules around it: the quartic series
// 1 - Gamma(16)/(4 Gamma(8)) (k r0)^2 + Gamma(24)/(64 Gamma(8)) (k r0)^4 below
// k r0 = (kvalue_accuracy 2304 Gamma(8)/Gamma(32))^(1/6); maxk = the last point of GalSim's table
// grid (step (kvalue_accuracy/10)^(1/4) in ln k r0) with F > maxk_threshold, times one step
// (~197/hlr); stepk = pi/R with Q(8, (R/r0)^(1/4)) = folding_threshold (R = 24.91 hlr), at
// least stepk_minimum_hlr hlr.
class DeVaucouleurs final : public psf::Profile {
 public:
  DeVaucouleurs(double half_light_radius, double flux = 1.0, const GSParams& gsparams = {});

  double half_light_radius() const { return hlr_; }
  double scale_radius() const { return r0_; }

  std::complex<double> kvalue(double kx, double ky) const override;
  double xvalue(double x, double y) const override;
  bool analytic_x() const override { return true; }
  double flux() const override { return flux_; }
  double maxk() const override { return maxk_; }
  double stepk() const override { return stepk_; }
  std::string describe() const override;
  bool real_k() const override { return true; }
  void add_k_real(const KLine& line, double scale, double* out) const override;
  void add_k(const KLine& line, double scale, std::complex<double>* out) const override;

  // The unit-flux FT at k^2 r0^2 with the rules above (exposed for tests).
  double unit_kvalue_r0sq(double ksq_r0) const;

 private:
  double hlr_, flux_, r0_;
  double ksq_min_ = 0, kderiv2_ = 0, kderiv4_ = 0, b8_ = 0;  // b8_ = (hlr/r0)^2
  double maxk_ = 0, stepk_ = 0;
};

// Sum of components: flux adds, maxk = max, stepk = min.
class Sum final : public psf::Profile {
 public:
  explicit Sum(std::vector<KProfilePtr> components, const GSParams& gsparams = {});

  const std::vector<KProfilePtr>& components() const { return components_; }
  std::complex<double> kvalue(double kx, double ky) const override;
  double xvalue(double x, double y) const override;
  bool analytic_x() const override { return analytic_x_; }
  double flux() const override { return flux_; }
  double maxk() const override { return maxk_; }
  double stepk() const override { return stepk_; }
  std::string describe() const override;
  bool real_k() const override { return real_k_; }
  void add_k_real(const KLine& line, double scale, double* out) const override;
  void add_k(const KLine& line, double scale, std::complex<double>* out) const override;

 private:
  std::vector<KProfilePtr> components_;
  double flux_ = 0, maxk_ = 0, stepk_ = 0;
  bool analytic_x_ = true, real_k_ = true;
};

// I'(x) = flux_ratio I(J^-1 (x - offset)): F'(k) = flux_ratio |det J| F(J^T k) e^{-i k.offset}.
// maxk = maxk/minor(J), stepk = stepk/major(J), and with an offset d, stepk -> pi/(pi/stepk + |d|)
// (GalSim's Transformation). Use transform() to build one: like GalSim, a transform of a
// transform collapses into one (J = J2 J1, offset = J2 offset1 + offset2), which matters for
// stepk because singular values do not multiply.
class Transform final : public psf::Profile {
 public:
  Transform(KProfilePtr original, const Jacobian& jacobian, double offset_x = 0, double offset_y = 0,
            double flux_ratio = 1.0);

  const KProfilePtr& original() const { return original_; }
  const Jacobian& jacobian() const { return jac_; }
  double offset_x() const { return dx_; }
  double offset_y() const { return dy_; }
  double flux_ratio() const { return flux_ratio_; }

  std::complex<double> kvalue(double kx, double ky) const override;
  double xvalue(double x, double y) const override;
  bool analytic_x() const override { return original_->analytic_x(); }
  double flux() const override { return flux_; }
  double maxk() const override { return maxk_; }
  double stepk() const override { return stepk_; }
  std::string describe() const override;
  bool real_k() const override { return real_k_; }
  void add_k_real(const KLine& line, double scale, double* out) const override;
  void add_k(const KLine& line, double scale, std::complex<double>* out) const override;

 private:
  KLine mapped(const KLine& line) const;
  KProfilePtr original_;
  Jacobian jac_, inv_;
  double dx_, dy_, flux_ratio_, flux_scale_;
  double flux_ = 0, maxk_ = 0, stepk_ = 0;
  bool real_k_ = true;
};

KProfilePtr transform(KProfilePtr profile, const Jacobian& jacobian, double offset_x = 0, double offset_y = 0,
                      double flux_ratio = 1.0);
// GalSim's shear(g1, g2) and lens(g1, g2, mu).
KProfilePtr shear(KProfilePtr profile, double g1, double g2);
KProfilePtr lens(KProfilePtr profile, double g1, double g2, double mu);

// Product of transforms: maxk = min, stepk = (sum stepk_i^-2)^-1/2, flux = product of fluxes.
class Convolution final : public psf::Profile {
 public:
  explicit Convolution(std::vector<KProfilePtr> factors, const GSParams& gsparams = {});

  std::complex<double> kvalue(double kx, double ky) const override;
  double flux() const override { return flux_; }
  double maxk() const override { return maxk_; }
  double stepk() const override { return stepk_; }
  std::string describe() const override;
  bool real_k() const override { return real_k_; }
  void add_k_real(const KLine& line, double scale, double* out) const override;
  void add_k(const KLine& line, double scale, std::complex<double>* out) const override;

 private:
  std::vector<KProfilePtr> factors_;
  double flux_ = 1, maxk_ = 0, stepk_ = 0;
  bool real_k_ = true;
};

}  // namespace anacal::render
