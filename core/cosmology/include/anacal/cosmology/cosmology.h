#pragma once
// Flat ΛCDM with photons and massive neutrinos exactly as astropy 5.2's FlatLambdaCDM computes it
// (docs/design/lensing.md §1.2): Ω_m0 is CDM + baryons only, the neutrinos follow the Komatsu+2011 fit, and
// Ω_Λ = 1 − Ω_m0 − Ω_γ0 − Ω_ν0. Distances in Mpc, physical unless named comoving.
#include <string>
#include <string_view>
#include <vector>

#include "anacal/cosmology/constants.h"

namespace anacal::cosmology {

struct CosmologyOptions {
  std::string name = "planck18";
  double h0 = 67.66;          // km/s/Mpc
  double omega_m0 = 0.30966;  // CDM + baryons at z = 0 (astropy Om0)
  double omega_b0 = 0.04897;  // recorded only; E(z) does not use it. 0 = not given
  double t_cmb0 = 2.7255;     // K; 0 = no photons and no neutrinos (as astropy)
  double n_eff = 3.046;       // shared equally by floor(n_eff) species
  std::vector<double> m_nu_ev = {0.0, 0.0, 0.06};  // floor(n_eff) masses, or empty = all massless
};

class Cosmology {
 public:
  using Options = CosmologyOptions;

  // kInvalidArgument for non-physical values (the message names the parameter).
  explicit Cosmology(const Options& options = {});

  static Cosmology planck18();
  // "planck18" (astropy Planck18, the default), "flat_om0315_h674_norad" (the paper text's
  // Ω_m 0.315, H0 67.4 without radiation) or "flat_om0315_h674_p18rad" (the same with
  // Planck18's photons and neutrinos). kInvalidArgument otherwise.
  static Cosmology named(std::string_view name);

  const Options& options() const { return options_; }
  const std::string& name() const { return options_.name; }
  double h() const { return options_.h0 / 100.0; }
  double omega_m0() const { return options_.omega_m0; }
  double omega_gamma0() const { return omega_gamma0_; }
  double omega_nu0() const { return omega_nu0_; }
  double omega_lambda0() const { return omega_lambda0_; }

  // Neutrino / photon energy density ratio at z (astropy nu_relative_density).
  double nu_relative_density(double z) const;
  double efunc(double z) const;  // H(z) / H0
  double inv_efunc(double z) const { return 1.0 / efunc(z); }

  double hubble_distance() const;  // c / H0 in Mpc
  // Comoving line-of-sight distance, 0 -> z and z1 -> z2 (z1 <= z2), Mpc.
  double comoving_distance(double z) const;
  double comoving_distance(double z1, double z2) const;
  // Angular-diameter distance (physical Mpc); flat: χ(z1, z2) / (1 + z2).
  double angular_diameter_distance(double z) const;
  double angular_diameter_distance(double z1, double z2) const;

  // ρ_crit(z) = 3 H(z)^2 / (8 pi G) in Msun/Mpc^3 with the given constants (lenstronomy's is
  // its hard-coded 2.77536627e11 h^2 E^2).
  double critical_density(double z, ConstantSet constants = ConstantSet::kCodata2018) const;

  // Physical Mpc per arcsec at z (D_A · 1″), and the conversions.
  double mpc_per_arcsec(double z, ConstantSet constants = ConstantSet::kCodata2018) const;
  double arcsec_to_mpc(double theta_arcsec, double z, ConstantSet constants = ConstantSet::kCodata2018) const;
  double mpc_to_arcsec(double r_mpc, double z, ConstantSet constants = ConstantSet::kCodata2018) const;

 private:
  Options options_;
  double omega_gamma0_ = 0, omega_nu0_ = 0, omega_lambda0_ = 0;
  bool massive_nu_ = false;
  double neff_per_nu_ = 0;
  int n_massless_nu_ = 0;
  std::vector<double> nu_y_;  // m_i / (k_B T_ν0) of the massive species
};

// The distances of a lens-source pair and Σ_crit = c^2/(4 pi G) D_s / (D_l D_ls) (physical
// Msun/Mpc^2).
struct LensingDistances {
  double z_lens = 0, z_source = 0;
  double d_l_mpc = 0, d_s_mpc = 0, d_ls_mpc = 0;
  double sigma_crit_msun_mpc2 = 0;
};

// Requires 0 < z_lens < z_source (finite); kInvalidArgument naming z_lens / z_source otherwise.
LensingDistances lensing_distances(const Cosmology& cosmology, double z_lens, double z_source,
                                   ConstantSet constants = ConstantSet::kCodata2018);

}  // namespace anacal::cosmology
