#pragma once
// The halo model's background cosmology as colossus 1.3.6 computes it: E(z) with radiation when
// relspecies (Ω_r = Ω_γ (1 + 0.2271 N_eff)), Ω_de by flatness, densities, comoving distances and
// volumes, the spherical-overdensity thresholds, and the Lagrangian radius of a mass.
#include <string>

#include "anacal/halo/cosmology_params.h"

namespace anacal::halo {

class Background {
 public:
  // kInvalidArgument for non-physical parameters (validate()).
  explicit Background(const HaloCosmologyParams& params);

  double h() const { return h_; }
  double omega_m0() const { return omega_m0_; }
  double omega_r0() const { return omega_r0_; }    // photons + neutrinos (0 without relspecies)
  double omega_de0() const { return omega_de0_; }  // flat: 1 − Ω_m0 − Ω_r0

  double efunc(double z) const;
  double omega_m(double z) const;                                     // Ω_m(z)
  double rho_m0_h2() const { return omega_m0_ * kRhoCrit0H2; }         // ρ̄_m0, h² Msun/Mpc³
  double rho_crit_h2(double z) const;                                  // ρ_c(z), h² Msun/Mpc³
  double comoving_distance_mpc_h(double z) const;                      // χ(z), Mpc/h
  // Comoving volume per unit z and steradian, dV/dz/dΩ = (c/H0) χ² / E(z), (Mpc/h)³.
  double dvolume_dz_dsr_mpc3_h3(double z) const;
  // Comoving volume between z1 < z2 over a solid angle (sr), (Mpc/h)³.
  double shell_volume_mpc3_h3(double z1, double z2, double solid_angle_sr) const;

  // R_L = [3M / (4π ρ̄_m0)]^{1/3}, comoving Mpc/h, M in Msun/h.
  double lagrangian_radius_mpc_h(double m_msun_h) const;
  // Background density threshold ρ_Δ(z) for "200c", "500c", "200m", "vir" (Bryan & Norman 1998,
  // as colossus), in h² Msun/Mpc³ (physical). kInvalidArgument for other definitions.
  double density_threshold_h2(double z, const std::string& mdef) const;

 private:
  double h_ = 0, omega_m0_ = 0, omega_r0_ = 0, omega_de0_ = 0;
};

}  // namespace anacal::halo
