#pragma once
// The parameters of the colossus 1.3.6 cosmology the halo model uses (docs/design/lensing.md §4.1, §5), shared
// by its parts: background.h (E(z), densities, distances), growth.h (D(z)), power_spectrum.h
// (EH98 P(k) normalised to σ8), sigma_table.h (σ(R)); linear_power.h's HaloCosmology holds one of
// each.
//
// Units are colossus': k in h/Mpc, R in comoving Mpc/h, M in Msun/h, ρ in h² Msun/Mpc³, P in
// (Mpc/h)³; names carry `_h` where h is involved. This cosmology is *not* astropy's Planck18
// (core/cosmology): colossus' 'planck18' has Ω_m = 0.3111 including the massive neutrinos, Ω_b =
// 0.0490, σ8 = 0.8102, n_s = 0.9665, and treats all neutrinos as massless radiation.
#include <string>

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
  // The LSS cosmology of the covariance reference (docs/design/lensing.md §7.4): flat, Ω_m 0.3111, h 0.6766,
  // Ω_b 0.045, n_s 0.963, σ8 0.8102, no radiation, EH98.
  static HaloCosmologyParams covariance_lss();
};

// kInvalidArgument for non-physical parameters; the message names the parameter. Every part
// checks its parameters with this on construction.
void validate(const HaloCosmologyParams& params);

// colossus' constants: ρ_crit,0 / h² (Msun h²/Mpc³) and the collapse threshold δ_c.
inline constexpr double kRhoCrit0H2 = 2.77536627e11;
inline constexpr double kDeltaCollapse = 1.68647;

}  // namespace anacal::halo
