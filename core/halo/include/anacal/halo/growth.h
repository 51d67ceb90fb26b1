#pragma once
// The linear growth factor as colossus 1.3.6 computes it: 5/2 Ω_m0 E_D ∫ (1+z)/E_D³ dz with
// E_D² = Ω_m0 a⁻³ + Ω_de0 + Ω_r0, i.e. radiation treated as a constant so that D → a; normalised
// to D(0) = 1. With SigmaInterpolation::kColossusSpline D(z) is colossus' spline through 50 nodes
// in ln(1 + z) (off the integral by ~1e-5); the _exact forms integrate (and differentiate
// analytically) every time.
#include <cstdint>
#include <vector>

#include "anacal/halo/background.h"
#include "anacal/halo/cosmology_params.h"

namespace anacal::halo {

class GrowthFactor {
 public:
  GrowthFactor(const HaloCosmologyParams& params, const Background& background);

  double growth_factor(double z) const;
  double growth_factor_derivative(double z) const;  // dD/dz
  double growth_factor_exact(double z) const;
  double growth_factor_derivative_exact(double z) const;
  // α_eff = −(1 + z) (dD/dz) / D = d ln D / d ln a (Diemer & Joyce 2019).
  double growth_alpha_eff(double z) const;

 private:
  double unnormalised(double z) const;

  double omega_m0_ = 0, omega_l_ = 0;  // Ω_m0 and Ω_de0 + Ω_r0
  double growth0_ = 1;                 // unnormalised D(0)
  std::uint64_t id_ = 0;               // identifies this parameter set for the per-thread D(z) memo
  std::vector<double> spline_x_, spline_y_, spline_m_;  // kColossusSpline: ln(1 + z), D, y''
};

}  // namespace anacal::halo
