#include "anacal/cosmology/constants.h"

#include <numbers>

#include "anacal/core/error.h"

namespace anacal::cosmology {
namespace {

double rho_crit_h2_from(double G, double mpc, double m_sun) {
  const double h100 = 1e5 / mpc;  // 100 km/s/Mpc in 1/s
  const double kg_per_m3 = 3.0 * h100 * h100 / (8.0 * std::numbers::pi * G);
  return kg_per_m3 * mpc * mpc * mpc / m_sun;
}

PhysicalConstants make_codata() {
  PhysicalConstants k{};
  k.G = 6.6743e-11;
  k.c = 299792458.0;
  k.m_sun = 1.988409870698051e30;  // IAU 2015 GM_sun / G
  k.mpc = 3.085677581491367e22;    // 1e6 au · 648000/π
  k.arcsec = std::numbers::pi / 648000.0;
  k.rho_crit_h2 = rho_crit_h2_from(k.G, k.mpc, k.m_sun);
  return k;
}

PhysicalConstants make_lenstronomy() {
  // Evaluated as lenstronomy's Util/constants.py writes them (3.08567758 * 10**22), so the doubles match.
  PhysicalConstants k{};
  k.G = 6.67384 * 1e-11;
  k.c = 299792458.0;
  k.m_sun = 1.9891 * 1e30;
  k.mpc = 3.08567758 * 1e22;
  k.arcsec = 2.0 * std::numbers::pi / 360.0 / 3600.0;
  k.rho_crit_h2 = 2.77536627e11;  // NFWParam.rhoc, hard-coded there
  return k;
}

}  // namespace

const PhysicalConstants& constants(ConstantSet set) {
  static const PhysicalConstants codata = make_codata();
  static const PhysicalConstants lenstronomy = make_lenstronomy();
  return set == ConstantSet::kLenstronomy ? lenstronomy : codata;
}

double c2_over_4pi_g(ConstantSet set) {
  const PhysicalConstants& k = constants(set);
  return k.c * k.c / (4.0 * std::numbers::pi * k.G) * (k.mpc / k.m_sun);
}

ConstantSet parse_constant_set(std::string_view name, std::string_view what) {
  if (name == "codata" || name == "codata2018" || name == "astropy") return ConstantSet::kCodata2018;
  if (name == "lenstronomy") return ConstantSet::kLenstronomy;
  core::fail(core::ErrorCode::kInvalidArgument,
             std::string(what) + ": unknown constant set '" + std::string(name) + "' (codata or lenstronomy)");
}

std::string_view to_string(ConstantSet set) {
  return set == ConstantSet::kLenstronomy ? "lenstronomy" : "codata2018";
}

}  // namespace anacal::cosmology
