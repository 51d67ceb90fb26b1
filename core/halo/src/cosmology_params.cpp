#include "anacal/halo/cosmology_params.h"

#include <cmath>

#include "checks.h"

namespace anacal::halo {

using detail::check_positive;
using detail::invalid;

HaloCosmologyParams HaloCosmologyParams::colossus_planck18() { return {}; }

HaloCosmologyParams HaloCosmologyParams::covariance_lss() {
  HaloCosmologyParams p;
  p.name = "covariance_lss";
  p.omega_b0 = 0.045;
  p.n_s = 0.963;
  p.relativistic_species = false;
  return p;
}

void validate(const HaloCosmologyParams& p) {
  check_positive(p.h, "halo cosmology h");
  if (!std::isfinite(p.omega_m0) || p.omega_m0 <= 0 || p.omega_m0 > 1) invalid("halo cosmology omega_m0", p.omega_m0, "must be in (0, 1]");
  if (!std::isfinite(p.omega_b0) || p.omega_b0 <= 0 || p.omega_b0 >= p.omega_m0)
    invalid("halo cosmology omega_b0", p.omega_b0, "must be in (0, omega_m0) for the EH98 transfer function");
  check_positive(p.sigma8, "halo cosmology sigma8");
  if (!std::isfinite(p.n_s) || p.n_s < 0 || p.n_s > 2) invalid("halo cosmology n_s", p.n_s, "must be in [0, 2]");
  check_positive(p.t_cmb0, "halo cosmology t_cmb0");
  if (!std::isfinite(p.n_eff) || p.n_eff < 0) invalid("halo cosmology n_eff", p.n_eff, "must be >= 0");
}

}  // namespace anacal::halo
