#include "anacal/halo/mass_function.h"

#include <array>
#include <cmath>
#include <sstream>

#include "anacal/core/number_text.h"
#include "anacal/core/error.h"

namespace anacal::halo {
namespace {

// Tinker et al. 2008, Table 2.
constexpr std::array<double, 9> kDelta = {200, 300, 400, 600, 800, 1200, 1600, 2400, 3200};
constexpr std::array<double, 9> kA0 = {0.186, 0.200, 0.212, 0.218, 0.248, 0.255, 0.260, 0.260, 0.260};
constexpr std::array<double, 9> ka0 = {1.47, 1.52, 1.56, 1.61, 1.87, 2.13, 2.30, 2.53, 2.66};
constexpr std::array<double, 9> kb0 = {2.57, 2.25, 2.05, 1.87, 1.59, 1.51, 1.46, 1.44, 1.41};
constexpr std::array<double, 9> kc0 = {1.19, 1.27, 1.34, 1.45, 1.58, 1.80, 1.97, 2.24, 2.44};

double interp(double x, const std::array<double, 9>& y) {
  std::size_t i = 0;
  while (i + 2 < kDelta.size() && x > kDelta[i + 1]) ++i;
  const double f = (x - kDelta[i]) / (kDelta[i + 1] - kDelta[i]);
  return y[i] + f * (y[i + 1] - y[i]);
}

void check_mass_and_z(double m, double z) {
  std::ostringstream msg;
  if (!std::isfinite(m) || m <= 0) {
    msg << "halo mass (Msun/h) must be finite and > 0 (got " << core::format_shortest(m) << ")";
    core::fail(core::ErrorCode::kInvalidArgument, msg.str());
  }
  if (!std::isfinite(z) || z < 0) {
    msg << "redshift must be finite and >= 0 (got " << z << ")";
    core::fail(core::ErrorCode::kInvalidArgument, msg.str());
  }
}

}  // namespace

double delta_mean(const HaloCosmology& cosmology, double z, const std::string& mdef) {
  const double a1 = 1.0 + z;
  return cosmology.density_threshold_h2(z, mdef) / (cosmology.rho_m0_h2() * a1 * a1 * a1);
}

double tinker08_f_sigma(double sigma, double z, double delta_m) {
  // colossus rounds Δ_m to an integer (Python round: half to even, as std::nearbyint).
  const double d = std::nearbyint(delta_m);
  if (!(d >= kDelta.front() && d <= kDelta.back())) {
    std::ostringstream msg;
    msg << "tinker08: Delta_m = " << delta_m << " is outside the calibrated range [200, 3200]";
    core::fail(core::ErrorCode::kInvalidArgument, msg.str());
  }
  if (!std::isfinite(sigma) || sigma <= 0) core::fail(core::ErrorCode::kInvalidArgument, "tinker08: sigma must be > 0");
  const double alpha = std::pow(10.0, -std::pow(0.75 / std::log10(d / 75.0), 1.2));
  const double a1 = 1.0 + z;
  const double big_a = interp(d, kA0) * std::pow(a1, -0.14);
  const double a = interp(d, ka0) * std::pow(a1, -0.06);
  const double b = interp(d, kb0) * std::pow(a1, -alpha);
  const double c = interp(d, kc0);
  return big_a * (std::pow(sigma / b, -a) + 1.0) * std::exp(-c / (sigma * sigma));
}

double tinker08_dndlnm(const HaloCosmology& cosmology, double m, double z, const std::string& mdef) {
  check_mass_and_z(m, z);
  const double r = cosmology.lagrangian_radius_mpc_h(m);
  const double sigma = cosmology.sigma(r, z);
  const double f = tinker08_f_sigma(sigma, z, delta_mean(cosmology, z, mdef));
  return -cosmology.dln_sigma_dln_r(r) / 3.0 * f * cosmology.rho_m0_h2() / m;
}

double tinker10_bias_nu(double nu, double delta_m) {
  if (!std::isfinite(nu) || nu <= 0) core::fail(core::ErrorCode::kInvalidArgument, "tinker10: nu must be > 0");
  if (!std::isfinite(delta_m) || delta_m <= 0) core::fail(core::ErrorCode::kInvalidArgument, "tinker10: Delta_m must be > 0");
  const double y = std::log10(delta_m);
  const double e = std::exp(-std::pow(4.0 / y, 4));
  const double big_a = 1.0 + 0.24 * y * e, a = 0.44 * y - 0.88;
  const double big_b = 0.183, b = 1.5;
  const double big_c = 0.019 + 0.107 * y + 0.19 * e, c = 2.4;
  const double nu_a = std::pow(nu, a);
  return 1.0 - big_a * nu_a / (nu_a + std::pow(kDeltaCollapse, a)) + big_b * std::pow(nu, b) + big_c * std::pow(nu, c);
}

double tinker10_bias(const HaloCosmology& cosmology, double m, double z, const std::string& mdef) {
  check_mass_and_z(m, z);
  return tinker10_bias_nu(cosmology.peak_height(m, z), delta_mean(cosmology, z, mdef));
}

}  // namespace anacal::halo
