#include "anacal/lensing/nfw.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include "anacal/core/number_text.h"
#include "anacal/core/error.h"
#include "anacal/lensing/nfw_functions.h"

namespace anacal::lensing {
namespace {

constexpr double kMinRadiusArcsec = 1e-6;  // lenstronomy's floor of R in its NFW hessian
const double kOnePlusLnHalf = 1.0 - std::numbers::ln2;

[[noreturn]] void invalid(const char* what, double value, const char* rule) {
  std::ostringstream msg;
  msg << what << " " << rule << " (got " << core::format_shortest(value) << ")";
  core::fail(core::ErrorCode::kInvalidArgument, msg.str());
}

}  // namespace

NfwLens::NfwLens(double theta_s_arcsec, double kappa_s) : theta_s_(theta_s_arcsec), kappa_s_(kappa_s) {
  if (!std::isfinite(theta_s_arcsec) || theta_s_arcsec <= 0) invalid("NFW theta_s", theta_s_arcsec, "must be finite and > 0 arcsec");
  if (!std::isfinite(kappa_s) || kappa_s <= 0) invalid("NFW kappa_s", kappa_s, "must be finite and > 0");
}

NfwLens NfwLens::from_lenstronomy(double rs_arcsec, double alpha_rs_arcsec) {
  if (!std::isfinite(rs_arcsec) || rs_arcsec <= 0) invalid("NFW Rs", rs_arcsec, "must be finite and > 0 arcsec");
  return NfwLens(rs_arcsec, alpha_rs_arcsec / (4.0 * rs_arcsec * kOnePlusLnHalf));
}

double NfwLens::alpha_rs() const { return 4.0 * kappa_s_ * theta_s_ * kOnePlusLnHalf; }

double NfwLens::alpha_max() const { return 4.0 * kappa_s_ * theta_s_ * nfw_max_g_over_x(); }

double NfwLens::kappa(double theta) const {
  return 2.0 * kappa_s_ * nfw_f(std::max(theta, kMinRadiusArcsec) / theta_s_);
}

double NfwLens::mean_kappa(double theta) const {
  const double x = std::max(theta, kMinRadiusArcsec) / theta_s_;
  return 4.0 * kappa_s_ * nfw_g(x) / (x * x);
}

double NfwLens::gamma_t(double theta) const { return radial(theta).gamma_t; }

double NfwLens::alpha(double theta) const {
  if (theta <= 0) return 0.0;
  const double x = theta / theta_s_;
  return 4.0 * kappa_s_ * theta_s_ * nfw_g(x) / x;
}

RadialLensing NfwLens::radial(double theta) const {
  RadialLensing r;
  r.theta = theta;
  const double x = std::max(theta, kMinRadiusArcsec) / theta_s_;
  const double f = nfw_f(x), g = nfw_g(x);
  r.kappa = 2.0 * kappa_s_ * f;
  r.mean_kappa = 4.0 * kappa_s_ * g / (x * x);
  r.gamma_t = 2.0 * kappa_s_ * (2.0 * g / (x * x) - f);  // κ̄ − κ without the subtraction's rounding
  r.g_t = r.gamma_t / (1.0 - r.kappa);
  const double one_minus_kappa = 1.0 - r.kappa;
  r.mu = 1.0 / (one_minus_kappa * one_minus_kappa - r.gamma_t * r.gamma_t);
  r.alpha = alpha(theta);
  return r;
}

LensingValues NfwLens::at(double x, double y) const {
  LensingValues v;
  const double r2 = x * x + y * y;
  const double r = std::sqrt(r2);
  const RadialLensing rad = radial(r);
  v.kappa = rad.kappa;
  if (r2 > 0) {
    const double cos2phi = (x * x - y * y) / r2, sin2phi = 2.0 * x * y / r2;
    v.gamma1 = -rad.gamma_t * cos2phi;
    v.gamma2 = -rad.gamma_t * sin2phi;
    v.alpha_x = rad.alpha * x / r;
    v.alpha_y = rad.alpha * y / r;
  }
  const double one_minus_kappa = 1.0 - v.kappa;
  v.g1 = v.gamma1 / one_minus_kappa;
  v.g2 = v.gamma2 / one_minus_kappa;
  v.mu = 1.0 / (one_minus_kappa * one_minus_kappa - v.gamma1 * v.gamma1 - v.gamma2 * v.gamma2);
  return v;
}

void NfwLens::evaluate(std::span<const double> x, std::span<const double> y, std::span<LensingValues> out) const {
  if (x.size() != y.size() || x.size() != out.size()) {
    core::fail(core::ErrorCode::kInvalidArgument, "NFW evaluate: x, y and out must have equal lengths (" +
                                                      std::to_string(x.size()) + ", " + std::to_string(y.size()) +
                                                      ", " + std::to_string(out.size()) + ")");
  }
  for (std::size_t i = 0; i < x.size(); ++i) out[i] = at(x[i], y[i]);
}

std::vector<LensingValues> NfwLens::evaluate(std::span<const double> x, std::span<const double> y) const {
  std::vector<LensingValues> out(x.size());
  evaluate(x, y, out);
  return out;
}

namespace {

NfwHaloParams halo_params(double m200c, double c, double z_lens, double z_source,
                          const cosmology::Cosmology& cosmology, cosmology::ConstantSet constants) {
  if (!std::isfinite(m200c) || m200c <= 0) invalid("m200c", m200c, "must be finite and > 0 Msun");
  if (!std::isfinite(c) || c <= 0) invalid("concentration", c, "must be finite and > 0");
  NfwHaloParams p;
  p.m200c_msun = m200c;
  p.concentration = c;
  p.z_lens = z_lens;
  p.z_source = z_source;
  p.constants = constants;
  const cosmology::LensingDistances d = cosmology::lensing_distances(cosmology, z_lens, z_source, constants);
  p.d_l_mpc = d.d_l_mpc;
  p.d_s_mpc = d.d_s_mpc;
  p.d_ls_mpc = d.d_ls_mpc;
  p.sigma_crit_msun_mpc2 = d.sigma_crit_msun_mpc2;
  p.rho_crit_msun_mpc3 = cosmology.critical_density(z_lens, constants);
  p.r200_mpc = std::cbrt(3.0 * m200c / (4.0 * std::numbers::pi * 200.0 * p.rho_crit_msun_mpc3));
  p.rs_mpc = p.r200_mpc / c;
  const double m_c = std::log1p(c) - c / (1.0 + c);
  p.rho_s_msun_mpc3 = 200.0 / 3.0 * p.rho_crit_msun_mpc3 * c * c * c / m_c;
  const double arcsec = cosmology::constants(constants).arcsec;
  p.theta_s_arcsec = p.rs_mpc / p.d_l_mpc / arcsec;
  p.theta200_arcsec = p.r200_mpc / p.d_l_mpc / arcsec;
  p.kappa_s = p.rho_s_msun_mpc3 * p.rs_mpc / p.sigma_crit_msun_mpc2;
  p.alpha_rs_arcsec = 4.0 * p.kappa_s * p.theta_s_arcsec * kOnePlusLnHalf;
  return p;
}

}  // namespace

NfwHalo::NfwHalo(double m200c_msun, double concentration, double z_lens, double z_source,
                 const cosmology::Cosmology& cosmology, cosmology::ConstantSet constants)
    : params_(halo_params(m200c_msun, concentration, z_lens, z_source, cosmology, constants)),
      lens_(params_.theta_s_arcsec, params_.kappa_s) {}

}  // namespace anacal::lensing
