#pragma once
// The colossus 1.3.6 cosmology of the halo model in one object (docs/design/lensing.md §4.1, §5): the
// background (background.h), the linear growth factor (growth.h), the EH98 linear power spectrum
// normalised to σ8 (power_spectrum.h) and the σ(R) table (sigma_table.h), built together from one
// HaloCosmologyParams (cosmology_params.h), plus peak heights. The parts are reachable on their
// own; the methods below are the common questions asked of them. Copies share the parts.
#include <memory>
#include <string>

#include "anacal/halo/background.h"
#include "anacal/halo/cosmology_params.h"
#include "anacal/halo/growth.h"
#include "anacal/halo/power_spectrum.h"
#include "anacal/halo/sigma_table.h"

namespace anacal::halo {

class HaloCosmology {
 public:
  // kInvalidArgument for non-physical parameters (the message names the parameter). Builds the
  // σ(R) table (about 0.1 s).
  explicit HaloCosmology(const HaloCosmologyParams& params = HaloCosmologyParams::colossus_planck18());

  const HaloCosmologyParams& params() const { return params_; }
  const Background& background() const { return *background_; }
  const GrowthFactor& growth() const { return *growth_; }
  const LinearPowerSpectrum& power_spectrum() const { return *power_; }
  const SigmaTable& sigma_table() const { return *sigma_; }

  double h() const { return params_.h; }
  double omega_m0() const { return params_.omega_m0; }
  double omega_r0() const { return background_->omega_r0(); }
  double omega_de0() const { return background_->omega_de0(); }

  // --- background (colossus E(z), with radiation when relspecies): background.h ------------
  double efunc(double z) const { return background_->efunc(z); }
  double omega_m(double z) const { return background_->omega_m(z); }
  double rho_m0_h2() const { return background_->rho_m0_h2(); }
  double rho_crit_h2(double z) const { return background_->rho_crit_h2(z); }
  double comoving_distance_mpc_h(double z) const { return background_->comoving_distance_mpc_h(z); }
  double dvolume_dz_dsr_mpc3_h3(double z) const { return background_->dvolume_dz_dsr_mpc3_h3(z); }
  double shell_volume_mpc3_h3(double z1, double z2, double solid_angle_sr) const {
    return background_->shell_volume_mpc3_h3(z1, z2, solid_angle_sr);
  }
  double density_threshold_h2(double z, const std::string& mdef) const {
    return background_->density_threshold_h2(z, mdef);
  }
  double lagrangian_radius_mpc_h(double m_msun_h) const { return background_->lagrangian_radius_mpc_h(m_msun_h); }

  // --- growth: growth.h ----------------------------------------------------------------------
  double growth_factor(double z) const { return growth_->growth_factor(z); }
  double growth_factor_derivative(double z) const { return growth_->growth_factor_derivative(z); }
  double growth_factor_exact(double z) const { return growth_->growth_factor_exact(z); }
  double growth_factor_derivative_exact(double z) const { return growth_->growth_factor_derivative_exact(z); }
  double growth_alpha_eff(double z) const { return growth_->growth_alpha_eff(z); }

  // --- power spectrum: power_spectrum.h -----------------------------------------------------
  double transfer(double k_h_mpc) const { return power_->transfer(k_h_mpc); }
  double power_linear(double k_h_mpc, double z) const;  // P(k, z) = norm T² k^n_s D(z)², (Mpc/h)³
  double power_norm() const { return power_->norm(); }

  // --- variance: sigma_table.h ---------------------------------------------------------------
  double sigma(double r_mpc_h, double z = 0.0) const { return sigma_->sigma(r_mpc_h, z); }
  double sigma_exact(double r_mpc_h, double z = 0.0) const { return sigma_->sigma_exact(r_mpc_h, z); }
  double dln_sigma_dln_r(double r_mpc_h) const { return sigma_->dln_sigma_dln_r(r_mpc_h); }
  double radius_of_sigma_mpc_h(double sigma, double z = 0.0) const { return sigma_->radius_of_sigma_mpc_h(sigma, z); }
  double dln_sigma_dln_r_exact(double r_mpc_h) const { return sigma_->dln_sigma_dln_r_exact(r_mpc_h); }

  // --- halos ----------------------------------------------------------------------------------
  double sigma_of_mass(double m_msun_h, double z) const { return sigma(lagrangian_radius_mpc_h(m_msun_h), z); }
  double peak_height(double m_msun_h, double z) const;  // ν = δ_c / σ(R_L, z)

 private:
  HaloCosmologyParams params_;
  std::shared_ptr<const Background> background_;
  std::shared_ptr<const GrowthFactor> growth_;
  std::shared_ptr<const LinearPowerSpectrum> power_;
  std::shared_ptr<const SigmaTable> sigma_;
};

}  // namespace anacal::halo
