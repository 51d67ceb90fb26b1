#include "anacal/halo/concentration.h"

#include <cmath>
#include <sstream>
#include <string>

#include "anacal/core/error.h"

namespace anacal::halo {
namespace {

[[noreturn]] void invalid(const std::string& what, double value, const std::string& rule) {
  std::ostringstream msg;
  msg.precision(17);
  msg << what << " " << rule << " (got " << value << ")";
  core::fail(core::ErrorCode::kInvalidArgument, msg.str());
}

// μ(c) = ln(1 + c) − c/(1 + c), with its series where the difference cancels.
double mu(double c) {
  if (c < 1e-3) return c * c * (0.5 - c * (2.0 / 3.0 - 0.75 * c));
  return std::log1p(c) - c / (1.0 + c);
}

// d ln G / d ln c for G = c / μ^p: 1 − p c μ'/μ, μ' = c/(1 + c)².
double dlng_dlnc(double c, double p) { return 1.0 - p * c * c / ((1.0 + c) * (1.0 + c) * mu(c)); }

double ln_g(double c, double p) { return std::log(c) - p * std::log(mu(c)); }

// colossus tabulates G on log10 c ∈ [−1, 3] and keeps the rising part; we solve the same
// equation directly there: Newton in ln c from c = 5 (converges in a few steps on the rising
// branch), with a bisection fallback that first locates the branch's start (G's minimum).
double solve_c_tilde_bisection(double ln_rhs, double p) {
  double lo = std::log(0.1), hi = std::log(1000.0);
  if (dlng_dlnc(0.1, p) < 0) {
    double a = lo, b = hi;
    for (int i = 0; i < 200 && b - a > 1e-15; ++i) {
      const double m = 0.5 * (a + b);
      (dlng_dlnc(std::exp(m), p) < 0 ? a : b) = m;
    }
    lo = b;
  }
  const double g_lo = ln_g(std::exp(lo), p), g_hi = ln_g(std::exp(hi), p);
  if (!(ln_rhs >= g_lo && ln_rhs <= g_hi)) return std::nan("");
  for (int i = 0; i < 200 && hi - lo > 1e-14; ++i) {
    const double m = 0.5 * (lo + hi);
    (ln_g(std::exp(m), p) < ln_rhs ? lo : hi) = m;
  }
  return std::exp(0.5 * (lo + hi));
}

double solve_c_tilde(double ln_rhs, double n_eff) {
  const double p = (5.0 + n_eff) / 6.0;
  const double u_min = std::log(0.1), u_max = std::log(1000.0);
  double u = std::log(5.0);
  for (int i = 0; i < 30; ++i) {
    const double c = std::exp(u), slope = dlng_dlnc(c, p);
    if (!(slope > 0.02)) break;  // near or past the minimum: let the bisection decide
    const double step = (ln_g(c, p) - ln_rhs) / slope;
    u -= step;
    if (!(u > u_min && u < u_max)) break;
    if (std::abs(step) < 1e-13) return dlng_dlnc(std::exp(u), p) > 0 ? std::exp(u) : std::nan("");
  }
  return solve_c_tilde_bisection(ln_rhs, p);
}

}  // namespace

MassDefinition parse_mass_definition(std::string_view name) {
  if (name == "200c") return MassDefinition::k200c;
  if (name == "500c") return MassDefinition::k500c;
  if (name == "vir") return MassDefinition::kVir;
  core::fail(core::ErrorCode::kInvalidArgument,
             "mass definition '" + std::string(name) + "': ishiyama21 supports 200c, 500c or vir");
}

std::string_view to_string(MassDefinition mdef) {
  switch (mdef) {
    case MassDefinition::k200c: return "200c";
    case MassDefinition::k500c: return "500c";
    case MassDefinition::kVir: return "vir";
  }
  return "?";
}

MassUnit parse_mass_unit(std::string_view name) {
  if (name == "msun" || name == "Msun") return MassUnit::kMsun;
  if (name == "msun/h" || name == "Msun/h") return MassUnit::kMsunOverH;
  core::fail(core::ErrorCode::kInvalidArgument, "mass unit '" + std::string(name) + "': expected msun or msun/h");
}

Ishiyama21Params ishiyama21_params(MassDefinition mdef) {
  switch (mdef) {
    case MassDefinition::k200c: return {1.19, 2.54, 1.33, 4.04, 1.21, 0.22};
    case MassDefinition::k500c: return {1.83, 1.95, 1.17, 3.57, 0.91, 0.26};
    case MassDefinition::kVir: return {1.64, 2.67, 1.23, 3.92, 1.30, -0.19};
  }
  core::fail(core::ErrorCode::kInvalidArgument, "unknown mass definition");
}

Ishiyama21Result ishiyama21(const HaloCosmology& cosmology, double m, double z, MassDefinition mdef) {
  if (!std::isfinite(m) || m <= 0) invalid("halo mass (Msun/h)", m, "must be finite and > 0");
  if (!std::isfinite(z) || z < 0) invalid("redshift", z, "must be finite and >= 0");
  const Ishiyama21Params q = ishiyama21_params(mdef);
  Ishiyama21Result r;
  r.r_lagrangian_mpc_h = cosmology.lagrangian_radius_mpc_h(m);
  r.sigma = cosmology.sigma(r.r_lagrangian_mpc_h, z);
  r.nu = kDeltaCollapse / r.sigma;
  // colossus evaluates the slope at κ R_L(M(ν)), with M(ν) through its inverse σ spline.
  const double r_of_nu = cosmology.radius_of_sigma_mpc_h(r.sigma, z);
  r.n_eff = -2.0 * cosmology.dln_sigma_dln_r(q.kappa * r_of_nu) - 3.0;
  r.alpha_eff = cosmology.growth_alpha_eff(z);
  const double a_n = q.a0 * (1.0 + q.a1 * (r.n_eff + 3.0));
  const double b_n = q.b0 * (1.0 + q.b1 * (r.n_eff + 3.0));
  const double c_alpha = 1.0 - q.c_alpha * (1.0 - r.alpha_eff);
  const double rhs = a_n / r.nu * (1.0 + r.nu * r.nu / b_n);
  r.c_tilde = rhs > 0 ? solve_c_tilde(std::log(rhs), r.n_eff) : std::nan("");
  if (!std::isfinite(r.c_tilde)) {
    std::ostringstream msg;
    msg.precision(6);
    msg << "ishiyama21: no concentration for M = " << m << " Msun/h at z = " << z << " (" << to_string(mdef)
        << "; nu " << r.nu << ", n_eff " << r.n_eff << " outside the model's range)";
    core::fail(core::ErrorCode::kInvalidArgument, msg.str());
  }
  r.concentration = c_alpha * r.c_tilde;
  return r;
}

double ishiyama21_concentration(const HaloCosmology& cosmology, double m, double z, MassDefinition mdef) {
  return ishiyama21(cosmology, m, z, mdef).concentration;
}

}  // namespace anacal::halo
