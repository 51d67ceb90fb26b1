#include "anacal/halo/growth.h"

#include <atomic>
#include <cmath>

#include "anacal/cosmology/integrate.h"
#include "checks.h"
#include "spline.h"

namespace anacal::halo {

using detail::check_redshift;

GrowthFactor::GrowthFactor(const HaloCosmologyParams& params, const Background& background)
    : omega_m0_(background.omega_m0()), omega_l_(background.omega_de0() + background.omega_r0()) {
  validate(params);
  // The memo is off (id 0) until D(0) is known.
  growth0_ = unnormalised(0.0);
  static std::atomic<std::uint64_t> next_id{1};
  id_ = next_id++;
  if (params.sigma_interpolation != SigmaInterpolation::kColossusSpline) return;
  // colossus' growth table: 50 nodes uniform in ln(1 + z) from z = −0.998 to 500, spline in
  // ln(1 + z); its high-z nodes (radiation-era formula) are > 7 nodes from z < 2 and matter
  // there at < 1e-7, so the integral stands in for them.
  const double x0 = std::log(0.002), x1 = std::log(501.0);
  for (int j = 0; j < 50; ++j) {
    const double x = x0 + (x1 - x0) * j / 49.0;
    spline_x_.push_back(x);
    spline_y_.push_back(unnormalised(std::expm1(x)) / growth0_);
  }
  spline_m_ = detail::not_a_knot_second_derivatives(spline_x_, spline_y_);
}

// D ∝ E_D(a) ∫_0^a da'/(a' E_D(a'))³ with (a E_D)² = Ω_m0/a + L a², L = Ω_de0 + Ω_r0: with
// a = u² the integrand 2u⁴/(Ω_m0 + L u⁶)^{3/2} is smooth at 0. Valid for any z > −1.
double GrowthFactor::unnormalised(double z) const {
  const double om = omega_m0_, l = omega_l_;
  const double a = 1.0 / (1.0 + z);
  const double integral = cosmology::integrate(
      [om, l](double u) {
        const double u2 = u * u, u6 = u2 * u2 * u2;
        return 2.0 * u2 * u2 / std::pow(om + l * u6, 1.5);
      },
      0.0, std::sqrt(a), 1e-14);
  return 2.5 * om * std::sqrt(om / (a * a * a) + l) * integral;
}

double GrowthFactor::growth_factor_exact(double z) const {
  check_redshift(z, "z");
  // Fits evaluate many halos at one redshift: remember the last D(z) per thread.
  thread_local std::uint64_t memo_id = 0;
  thread_local double memo_z = -1, memo_d = 0;
  if (memo_id == id_ && memo_z == z && id_ != 0) return memo_d;
  const double d = unnormalised(z) / growth0_;
  if (id_ != 0) memo_id = id_, memo_z = z, memo_d = d;
  return d;
}

double GrowthFactor::growth_factor_derivative_exact(double z) const {
  check_redshift(z, "z");
  const double om = omega_m0_, l = omega_l_;
  const double a1 = 1.0 + z;
  const double e_d = std::sqrt(om * a1 * a1 * a1 + l);
  const double d = growth_factor_exact(z) * growth0_;  // unnormalised
  const double integral = d / (2.5 * om * e_d);        // ∫_z^∞ (1 + z')/E_D³ dz'
  const double de_dz = 1.5 * om * a1 * a1 / e_d;
  return 2.5 * om * (de_dz * integral - e_d * a1 / (e_d * e_d * e_d)) / growth0_;
}

double GrowthFactor::growth_factor(double z) const {
  if (spline_x_.empty()) return growth_factor_exact(z);
  check_redshift(z, "z");
  if (z == 0) return 1.0;  // colossus special-cases z = 0 too
  double v, s;
  detail::spline_eval(spline_x_, spline_y_, spline_m_, std::log1p(z), v, s);
  return v;
}

double GrowthFactor::growth_factor_derivative(double z) const {
  if (spline_x_.empty()) return growth_factor_derivative_exact(z);
  check_redshift(z, "z");
  double v, s;
  detail::spline_eval(spline_x_, spline_y_, spline_m_, std::log1p(z), v, s);
  return s / (1.0 + z);
}

double GrowthFactor::growth_alpha_eff(double z) const {
  return -(1.0 + z) * growth_factor_derivative(z) / growth_factor(z);
}

}  // namespace anacal::halo
