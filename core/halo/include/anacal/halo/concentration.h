#pragma once
// Halo concentration c(M, z): Ishiyama et al. 2021 exactly as colossus 1.3.6 `ishiyama21`
// (docs/design/lensing.md §4.1; a recalibration of Diemer & Joyce 2019 on Uchuu: NFW-fit concentrations,
// the 'all' sample, median), and the paper's Table as a relation.
//
// ishiyama21 takes M in Msun/h in its own mass definition (200c, 500c or vir) and returns c in
// that definition; there is no mass-definition conversion (colossus does none for these three).
// Steps: ν = δ_c/σ(R_L, z); n_eff = −2 dlnσ/dlnR(κ R_L) − 3; α_eff = −(1+z) D'/D;
// A_n = a0 [1 + a1 (n_eff + 3)], B_n = b0 [1 + b1 (n_eff + 3)], C_α = 1 − c_α (1 − α_eff);
// c̃ solves c̃ / μ(c̃)^{(5 + n_eff)/6} = (A_n/ν)(1 + ν²/B_n) on the rising branch; c = C_α c̃.
// With the cosmology's SigmaInterpolation::kColossusSpline (default) every step follows colossus'
// numerics: n_eff at κ R(M(ν)) through its inverse σ spline, and c̃ from its c(G, n) lookup table
// (80 × 40, bicubic); this reproduces colossus to 2e-8. kAccurate uses R_L and solves exactly.
#include <string>
#include <string_view>

#include "anacal/halo/linear_power.h"

namespace anacal::halo {

enum class MassDefinition { k200c, k500c, kVir };
MassDefinition parse_mass_definition(std::string_view name);  // "200c", "500c", "vir"
std::string_view to_string(MassDefinition mdef);

// The 'all' sample, c_type 'fit' parameters of Ishiyama+21 (Table 2).
struct Ishiyama21Params {
  double kappa, a0, a1, b0, b1, c_alpha;
};
Ishiyama21Params ishiyama21_params(MassDefinition mdef);

// The model's ingredients for one halo, for diagnostics and tests.
struct Ishiyama21Result {
  double concentration = 0;
  double nu = 0, n_eff = 0, alpha_eff = 0;
  double r_lagrangian_mpc_h = 0, sigma = 0;
  double c_tilde = 0;
};

// M in Msun/h (the mass definition's own mass). kInvalidArgument for M <= 0, z < 0, non-finite
// input, or when the equation has no solution on the rising branch with 0.1 <= c̃ <= 1000
// (colossus returns its INVALID_CONCENTRATION there).
Ishiyama21Result ishiyama21(const HaloCosmology& cosmology, double m_msun_h, double z,
                            MassDefinition mdef = MassDefinition::k200c);
double ishiyama21_concentration(const HaloCosmology& cosmology, double m_msun_h, double z,
                                MassDefinition mdef = MassDefinition::k200c);

// Unit of a mass given on the command line or in a config: Msun (physical, converted with the
// cosmology's h) or Msun/h (colossus' unit).
enum class MassUnit { kMsun, kMsunOverH };
MassUnit parse_mass_unit(std::string_view name);  // "msun", "msun/h"

}  // namespace anacal::halo
