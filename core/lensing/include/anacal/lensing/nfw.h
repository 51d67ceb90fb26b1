#pragma once
// NFW lensing as lenstronomy 1.14.2 computes it (docs/design/lensing.md §2): a halo given by M200c (physical
// Msun, w.r.t. ρ_crit(z_lens)) and c200c becomes an angular lens (θ_s, κ_s), which gives κ, γ,
// deflection, reduced shear and magnification at any image-plane position.
//
// Positions are arcsec from the halo centre in the pixel frame (x = column direction), φ
// counter-clockwise from +x. Tangential shear γ_t > 0 and γ1 = −γ_t cos 2φ, γ2 = −γ_t sin 2φ,
// so that e_T = −(e1 cos 2φ + e2 sin 2φ) recovers +γ_t. The deflection α points to +θ̂ and the
// lens equation is β = θ − α.
#include <span>
#include <vector>

#include "anacal/cosmology/constants.h"
#include "anacal/cosmology/cosmology.h"

namespace anacal::lensing {

// Lensing at one image-plane position.
struct LensingValues {
  double kappa = 0;
  double gamma1 = 0, gamma2 = 0;
  double g1 = 0, g2 = 0;  // reduced shear γ/(1 − κ)
  double mu = 1;          // 1 / ((1 − κ)^2 − |γ|^2); negative inside the tangential critical curve
  double alpha_x = 0, alpha_y = 0;  // arcsec
};

// Azimuthally symmetric quantities at radius θ (arcsec).
struct RadialLensing {
  double theta = 0;
  double kappa = 0;
  double mean_kappa = 0;  // κ̄(<θ)
  double gamma_t = 0;     // κ̄ − κ
  double g_t = 0;         // γ_t / (1 − κ)
  double mu = 1;
  double alpha = 0;  // |α| = κ̄ θ, arcsec
};

// The angular NFW lens: scale radius θ_s (arcsec) and κ_s = ρ_s r_s / Σ_crit; κ = 2 κ_s F(x),
// κ̄ = 4 κ_s g(x)/x^2, x = θ/θ_s.
class NfwLens {
 public:
  // kInvalidArgument unless both are finite and > 0.
  NfwLens(double theta_s_arcsec, double kappa_s);
  // From lenstronomy's parameters (Rs, alpha_Rs) = (θ_s, 4 κ_s θ_s (1 + ln ½)).
  static NfwLens from_lenstronomy(double rs_arcsec, double alpha_rs_arcsec);

  double theta_s() const { return theta_s_; }
  double kappa_s() const { return kappa_s_; }
  double alpha_rs() const;   // the deflection at θ_s
  double alpha_max() const;  // the largest deflection at any radius (bounds the lens equation)

  // Like lenstronomy, κ and γ use θ floored at 1e-6″ (κ diverges at the centre); α(0) = 0.
  double kappa(double theta) const;
  double mean_kappa(double theta) const;
  double gamma_t(double theta) const;
  double alpha(double theta) const;
  RadialLensing radial(double theta) const;

  // At (x, y) arcsec from the centre. At the centre itself γ = α = 0 (symmetry).
  LensingValues at(double x, double y) const;
  // Vectorised: x, y and out of equal length (kInvalidArgument otherwise).
  void evaluate(std::span<const double> x, std::span<const double> y, std::span<LensingValues> out) const;
  std::vector<LensingValues> evaluate(std::span<const double> x, std::span<const double> y) const;

 private:
  double theta_s_, kappa_s_;
};

struct NfwHaloParams {
  double m200c_msun = 0, concentration = 0, z_lens = 0, z_source = 0;
  cosmology::ConstantSet constants = cosmology::ConstantSet::kLenstronomy;
  double rho_crit_msun_mpc3 = 0;  // ρ_crit(z_lens)
  double r200_mpc = 0, rs_mpc = 0;  // physical
  double rho_s_msun_mpc3 = 0;
  double d_l_mpc = 0, d_s_mpc = 0, d_ls_mpc = 0;
  double sigma_crit_msun_mpc2 = 0;
  double theta_s_arcsec = 0, theta200_arcsec = 0;
  double kappa_s = 0;
  double alpha_rs_arcsec = 0;  // lenstronomy's alpha_Rs
};

// (M200c, c, z_l, z_s) -> physical and angular parameters (docs/design/lensing.md §2.2–2.3).
class NfwHalo {
 public:
  // kInvalidArgument for M200c or c not finite and > 0, or not 0 < z_lens < z_source; messages
  // name m200c, concentration, z_lens, z_source.
  NfwHalo(double m200c_msun, double concentration, double z_lens, double z_source,
          const cosmology::Cosmology& cosmology = cosmology::Cosmology::planck18(),
          cosmology::ConstantSet constants = cosmology::ConstantSet::kLenstronomy);

  const NfwHaloParams& params() const { return params_; }
  const NfwLens& lens() const { return lens_; }

 private:
  NfwHaloParams params_;
  NfwLens lens_;
};

}  // namespace anacal::lensing
