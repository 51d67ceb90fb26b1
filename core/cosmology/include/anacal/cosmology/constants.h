#pragma once
// Physical constants in two named sets. astropy 5.2 (CODATA 2018 + IAU 2015) defines the
// cosmology itself; lenstronomy 1.14.2 uses its own older values for Σ_crit and ρ_crit, and
// reproducing the simulation truth needs them (docs/design/lensing.md §1.3: 2.8e-4 in Σ_crit).
#include <string>
#include <string_view>

namespace anacal::cosmology {

enum class ConstantSet {
  kCodata2018,   // astropy 5.2: CODATA 2018, IAU 2015 nominal M_sun
  kLenstronomy,  // lenstronomy 1.14.2 Util/constants.py, and its hard-coded ρ_crit
};

struct PhysicalConstants {
  double G;       // m^3 kg^-1 s^-2
  double c;       // m / s
  double m_sun;   // kg
  double mpc;     // m
  double arcsec;  // rad
  // 3 (100 km/s/Mpc)^2 / (8 pi G) in Msun/Mpc^3, i.e. ρ_crit,0 / h^2.
  double rho_crit_h2;
};

const PhysicalConstants& constants(ConstantSet set);

// c^2 / (4 pi G) in Msun/Mpc (Σ_crit = this · D_s / (D_l D_ls)).
double c2_over_4pi_g(ConstantSet set);

// "codata" (aliases "codata2018", "astropy") or "lenstronomy"; kInvalidArgument otherwise,
// naming `what` (an option or key) in the message.
ConstantSet parse_constant_set(std::string_view name, std::string_view what = "constants");
std::string_view to_string(ConstantSet set);  // "codata2018" or "lenstronomy"

// Exact CODATA 2018 values the cosmology uses whichever set is selected (astropy's).
inline constexpr double kSpeedOfLightKmS = 299792.458;
inline constexpr double kBoltzmannEvPerK = 8.617333262145179e-05;       // k_B / e
inline constexpr double kStefanBoltzmannSi = 5.6703744191844314e-08;    // W m^-2 K^-4

}  // namespace anacal::cosmology
