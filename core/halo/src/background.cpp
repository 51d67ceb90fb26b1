#include "anacal/halo/background.h"

#include <cmath>
#include <numbers>

#include "anacal/core/error.h"
#include "anacal/cosmology/integrate.h"
#include "checks.h"

namespace anacal::halo {
namespace {

using detail::check_positive;
using detail::check_redshift;
using detail::invalid;

constexpr double kPi = std::numbers::pi;
constexpr double kHubbleDistanceMpcH = 2997.92458;  // c / (100 km/s/Mpc) in Mpc/h
// colossus' photon density constant (4 σ_SB T⁴ / c³ / ρ_c0 h², its newest literal; an older
// one, 4.48131796342e-7, changes Ω_r by 3e-5 and nothing here by more than 1e-8) and 7/8 (4/11)^{4/3}.
constexpr double kOmegaGammaT4H2 = 4.4814665013636476e-07;
constexpr double kNuPerGamma = 0.22710731766;

}  // namespace

Background::Background(const HaloCosmologyParams& p) : h_(p.h), omega_m0_(p.omega_m0) {
  validate(p);
  if (p.relativistic_species) {
    const double og = kOmegaGammaT4H2 * std::pow(p.t_cmb0, 4) / (p.h * p.h);
    omega_r0_ = og * (1.0 + kNuPerGamma * p.n_eff);
  }
  omega_de0_ = 1.0 - p.omega_m0 - omega_r0_;
}

double Background::efunc(double z) const {
  check_redshift(z, "z");
  const double a1 = 1.0 + z;
  return std::sqrt(omega_m0_ * a1 * a1 * a1 + omega_r0_ * a1 * a1 * a1 * a1 + omega_de0_);
}

double Background::omega_m(double z) const {
  const double e = efunc(z), a1 = 1.0 + z;
  return omega_m0_ * a1 * a1 * a1 / (e * e);
}

double Background::rho_crit_h2(double z) const {
  const double e = efunc(z);
  return kRhoCrit0H2 * e * e;
}

double Background::comoving_distance_mpc_h(double z) const {
  check_redshift(z, "z");
  if (z == 0) return 0.0;
  return kHubbleDistanceMpcH * cosmology::integrate([this](double zz) { return 1.0 / efunc(zz); }, 0.0, z, 1e-13);
}

double Background::dvolume_dz_dsr_mpc3_h3(double z) const {
  const double chi = comoving_distance_mpc_h(z);
  return kHubbleDistanceMpcH * chi * chi / efunc(z);
}

double Background::shell_volume_mpc3_h3(double z1, double z2, double solid_angle_sr) const {
  check_redshift(z1, "z1");
  if (!std::isfinite(z2) || z2 < z1) invalid("z2", z2, "must be finite and >= z1");
  check_positive(solid_angle_sr, "solid angle");
  const double c1 = comoving_distance_mpc_h(z1), c2 = comoving_distance_mpc_h(z2);
  return solid_angle_sr / 3.0 * (c2 * c2 * c2 - c1 * c1 * c1);
}

double Background::lagrangian_radius_mpc_h(double m) const {
  check_positive(m, "halo mass (Msun/h)");
  return std::cbrt(3.0 * m / (4.0 * kPi * rho_m0_h2()));
}

double Background::density_threshold_h2(double z, const std::string& mdef) const {
  if (mdef == "200c") return 200.0 * rho_crit_h2(z);
  if (mdef == "500c") return 500.0 * rho_crit_h2(z);
  if (mdef == "200m") {
    const double a1 = 1.0 + z;
    check_redshift(z, "z");
    return 200.0 * rho_m0_h2() * a1 * a1 * a1;
  }
  if (mdef == "vir") {
    const double x = omega_m(z) - 1.0;
    return (18.0 * kPi * kPi + 82.0 * x - 39.0 * x * x) * rho_crit_h2(z);
  }
  core::fail(core::ErrorCode::kInvalidArgument, "mass definition '" + mdef + "': expected 200c, 500c, 200m or vir");
}

}  // namespace anacal::halo
