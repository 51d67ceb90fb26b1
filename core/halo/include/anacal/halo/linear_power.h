#pragma once
// The linear matter power spectrum, σ(R), the linear growth factor and peak heights, as colossus
// 1.3.6 computes them (lensing.md §4.1, §5): Eisenstein & Hu 1998 transfer function (with baryon
// wiggles, colossus' default `eisenstein98`), P(k) = norm · T² k^n_s normalised to σ8 with a
// top-hat window, D(z) from the ΛCDM growth integral.
//
// Units are colossus': k in h/Mpc, R in comoving Mpc/h, M in Msun/h, ρ in h² Msun/Mpc³, P in
// (Mpc/h)³; names carry `_h` where h is involved. This cosmology is *not* astropy's Planck18
// (core/cosmology): colossus' 'planck18' has Ω_m = 0.3111 including the massive neutrinos, Ω_b =
// 0.0490, σ8 = 0.8102, n_s = 0.9665, and treats all neutrinos as massless radiation.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace anacal::halo {

enum class TransferModel {
  kEisenstein98,            // EH98 with baryon acoustic oscillations (colossus 'eisenstein98')
  kEisenstein98ZeroBaryon,  // EH98 zero-baryon (no-wiggle) fit (colossus 'eisenstein98_zb')
};

// How σ(R) is evaluated between exact quadratures. colossus interpolates log10 σ on only 19 nodes
// in log10 R (a not-a-knot cubic spline over 1e-12..1e3 Mpc/h, "reverse log-log" spacing), which
// is off the exact integral by up to ~1e-3 at cluster scales; the reference values carry that, and
// the mass function amplifies it (d ln f / d ln σ ≈ 20 at 3e15 Msun/h). kColossusSpline
// reproduces colossus (default): the σ8 norm and the 19 σ nodes come from colossus' own quad
// (QUADPACK GK21 at epsrel 3e-3; the nodes over its P(k) spline table), and D(z) is colossus'
// 50-node spline in ln(1 + z); σ(M) then matches colossus to 1e-8. kAccurate normalises with the
// exact integral, interpolates σ to < 3e-7 of it and integrates D(z) directly.
enum class SigmaInterpolation { kColossusSpline, kAccurate };

struct HaloCosmologyParams {
  std::string name = "colossus_planck18";
  double h = 0.6766;
  double omega_m0 = 0.3111;   // all matter, massive neutrinos included (colossus Om0)
  double omega_b0 = 0.0490;
  double sigma8 = 0.8102;
  double n_s = 0.9665;
  double t_cmb0 = 2.7255;     // K; also sets the EH98 Θ_2.7
  double n_eff = 3.046;
  bool relativistic_species = true;  // colossus relspecies: photons + Neff massless neutrinos in E(z)
  TransferModel transfer = TransferModel::kEisenstein98;
  SigmaInterpolation sigma_interpolation = SigmaInterpolation::kColossusSpline;

  // colossus 1.3.6 cosmology 'planck18' (the reference files' parameter set).
  static HaloCosmologyParams colossus_planck18();
  // The LSS cosmology of the covariance reference (lensing.md §7.4): flat, Ω_m 0.3111, h 0.6766,
  // Ω_b 0.045, n_s 0.963, σ8 0.8102, no radiation, EH98.
  static HaloCosmologyParams covariance_lss();
};

// colossus' constants: ρ_crit,0 / h² (Msun h²/Mpc³) and the collapse threshold δ_c.
inline constexpr double kRhoCrit0H2 = 2.77536627e11;
inline constexpr double kDeltaCollapse = 1.68647;

class HaloCosmology {
 public:
  // kInvalidArgument for non-physical parameters (the message names the parameter). Builds the
  // σ(R) table (about 0.1 s).
  explicit HaloCosmology(const HaloCosmologyParams& params = HaloCosmologyParams::colossus_planck18());

  const HaloCosmologyParams& params() const { return params_; }
  double h() const { return params_.h; }
  double omega_m0() const { return params_.omega_m0; }
  double omega_r0() const { return omega_r0_; }      // photons + neutrinos (0 without relspecies)
  double omega_de0() const { return omega_de0_; }    // flat: 1 − Ω_m0 − Ω_r0

  // --- background (colossus E(z), with radiation when relspecies) ---------------------------
  double efunc(double z) const;
  double omega_m(double z) const;                         // Ω_m(z)
  double rho_m0_h2() const { return params_.omega_m0 * kRhoCrit0H2; }  // ρ̄_m0, h² Msun/Mpc³
  double rho_crit_h2(double z) const;                      // ρ_c(z), h² Msun/Mpc³
  double comoving_distance_mpc_h(double z) const;          // χ(z), Mpc/h
  // Comoving volume per unit z and steradian, dV/dz/dΩ = (c/H0) χ² / E(z), (Mpc/h)³.
  double dvolume_dz_dsr_mpc3_h3(double z) const;
  // Comoving volume between z1 < z2 over a solid angle (sr), (Mpc/h)³.
  double shell_volume_mpc3_h3(double z1, double z2, double solid_angle_sr) const;

  // --- growth (colossus: 5/2 Ω_m0 E_D ∫ (1+z)/E_D³ dz with E_D² = Ω_m0 a⁻³ + Ω_de0 + Ω_r0, i.e.
  //     radiation treated as a constant so that D → a; normalised to D(0) = 1) --------------------
  // With kColossusSpline D(z) is colossus' spline through 50 nodes in ln(1 + z) (off the integral
  // by ~1e-5); the _exact forms integrate (and differentiate analytically) every time.
  double growth_factor(double z) const;
  double growth_factor_derivative(double z) const;  // dD/dz
  double growth_factor_exact(double z) const;
  double growth_factor_derivative_exact(double z) const;
  // α_eff = −(1 + z) (dD/dz) / D = d ln D / d ln a (Diemer & Joyce 2019).
  double growth_alpha_eff(double z) const;

  // --- power spectrum -----------------------------------------------------------------------
  double transfer(double k_h_mpc) const;                // T(k), k in h/Mpc
  double power_linear(double k_h_mpc, double z) const;  // P(k, z) in (Mpc/h)³
  double power_norm() const { return norm_; }           // P = norm · T² k^n_s at z = 0

  // --- variance -------------------------------------------------------------------------------
  // σ(R, z) = D(z) σ(R, 0) with the top-hat window; R in comoving Mpc/h, within [1e-12, 1e3]
  // (kInvalidArgument outside, as colossus). Interpolated as params().sigma_interpolation says
  // (kAccurate: cubic Hermite in ln R on exact values and slopes for R in [1e-3, 1e3], exact
  // quadrature below); dln_sigma_dln_r is the derivative of the same interpolant.
  double sigma(double r_mpc_h, double z = 0.0) const;
  double sigma_exact(double r_mpc_h, double z = 0.0) const;  // direct quadrature in ln k
  double dln_sigma_dln_r(double r_mpc_h) const;              // z-independent
  // R(σ, z): the inverse, as colossus evaluates it (its inverse spline log10 R(log10 σ) through the
  // same nodes, which is not exactly the forward spline's inverse). kInvalidArgument outside.
  double radius_of_sigma_mpc_h(double sigma, double z = 0.0) const;
  double dln_sigma_dln_r_exact(double r_mpc_h) const;

  // --- halos ----------------------------------------------------------------------------------
  // R_L = [3M / (4π ρ̄_m0)]^{1/3}, comoving Mpc/h, M in Msun/h.
  double lagrangian_radius_mpc_h(double m_msun_h) const;
  double sigma_of_mass(double m_msun_h, double z) const { return sigma(lagrangian_radius_mpc_h(m_msun_h), z); }
  double peak_height(double m_msun_h, double z) const;  // ν = δ_c / σ(R_L, z)

  // Background density threshold ρ_Δ(z) for "200c", "500c", "200m", "vir" (Bryan & Norman 1998,
  // as colossus), in h² Msun/Mpc³ (physical). kInvalidArgument for other definitions.
  double density_threshold_h2(double z, const std::string& mdef) const;

 private:
  struct SigmaTable;
  struct Transfer;
  // Unnormalised at z = 0; with colossus_pk, T² k^n_s comes from colossus' P(k) spline table.
  double sigma2_integrals(double r, double* dsigma2_dlnr, bool colossus_pk = false) const;
  double growth_unnormalised(double z) const;

  HaloCosmologyParams params_;
  double omega_r0_ = 0, omega_de0_ = 0;
  double norm_ = 1;
  double growth0_ = 1;  // unnormalised D(0)
  std::uint64_t id_ = 0;  // identifies this parameter set for the per-thread D(z) memo
  std::shared_ptr<const Transfer> transfer_;
  std::shared_ptr<const SigmaTable> table_;
};

}  // namespace anacal::halo
