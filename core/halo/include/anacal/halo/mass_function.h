#pragma once
// Tinker et al. 2008 halo mass function and Tinker et al. 2010 halo bias, as colossus 1.3.6
// computes them (docs/design/lensing.md §5). Masses in Msun/h, number densities in (Mpc/h)⁻³ comoving.
//
// Both depend on the overdensity relative to the mean matter density, Δ_m = ρ_Δ(z)/ρ̄_m(z)
// (200c: 200/Ω_m(z)). Tinker08 interpolates its parameters (A0, a0, b0, c0) linearly in Δ_m
// between the paper's nine values 200..3200, with colossus rounding Δ_m to an integer first
// (this reproduces colossus' f(σ) to 1e-7); A ∝ (1+z)^−0.14, a ∝ (1+z)^−0.06,
// b ∝ (1+z)^−α with log10 α = −[0.75/log10(Δ_m/75)]^1.2, c fixed. Tinker10 uses the unrounded
// Δ_m and δ_c = 1.68647 in ν^a/(ν^a + δ_c^a).
#include <string>

#include "anacal/halo/linear_power.h"

namespace anacal::halo {

// Δ_m for "200c", "500c", "200m" or "vir" (kInvalidArgument otherwise).
double delta_mean(const HaloCosmology& cosmology, double z, const std::string& mdef);

// f(σ) of Tinker08 for a Δ_m in [200, 3200] (kInvalidArgument outside, as colossus).
double tinker08_f_sigma(double sigma, double z, double delta_m);

// dn/dlnM = f(σ) ρ̄_m0/M |dlnσ/dlnM| in (Mpc/h)⁻³, M in Msun/h in the definition mdef.
double tinker08_dndlnm(const HaloCosmology& cosmology, double m_msun_h, double z, const std::string& mdef = "200c");

// Tinker10 b(ν) at overdensity Δ_m; and for a halo mass (ν = δ_c/σ(M, z)).
double tinker10_bias_nu(double nu, double delta_m);
double tinker10_bias(const HaloCosmology& cosmology, double m_msun_h, double z, const std::string& mdef = "200c");

}  // namespace anacal::halo
