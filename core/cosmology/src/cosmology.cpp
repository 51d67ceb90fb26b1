#include "anacal/cosmology/cosmology.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include "anacal/core/number_text.h"
#include "anacal/core/error.h"
#include "anacal/cosmology/integrate.h"

namespace anacal::cosmology {
namespace {

// astropy's literals (flrw/base.py, scalar_inv_efuncs.pyx), kept verbatim so E(z) matches.
constexpr double kNuPrefactor = 0.22710731766;  // 7/8 (4/11)^(4/3)
constexpr double kNuFitP = 1.83;
constexpr double kNuFitInvP = 0.54644808743;    // 1/p, truncated as astropy writes it
constexpr double kNuFitK = 0.3173;
constexpr double kTnuOverTcmb = 0.7137658555036082;  // (4/11)^(1/3)
constexpr double kIntegrationTolerance = 1e-14;

[[noreturn]] void invalid(const std::string& what, double value, const std::string& rule) {
  std::ostringstream msg;
  msg << what << " " << rule << " (got " << core::format_shortest(value) << ")";
  core::fail(core::ErrorCode::kInvalidArgument, msg.str());
}

void check_redshift(double z, const char* what) {
  if (!std::isfinite(z) || z < 0) invalid(what, z, "must be a finite redshift >= 0");
}

}  // namespace

Cosmology::Cosmology(const Options& options) : options_(options) {
  const Options& o = options_;
  if (!std::isfinite(o.h0) || o.h0 <= 0) invalid("cosmology h0", o.h0, "must be > 0 km/s/Mpc");
  if (!std::isfinite(o.omega_m0) || o.omega_m0 < 0 || o.omega_m0 > 1) invalid("cosmology omega_m0", o.omega_m0, "must be in [0, 1]");
  if (!std::isfinite(o.omega_b0) || o.omega_b0 < 0 || o.omega_b0 > o.omega_m0)
    invalid("cosmology omega_b0", o.omega_b0, "must be in [0, omega_m0]");
  if (!std::isfinite(o.t_cmb0) || o.t_cmb0 < 0) invalid("cosmology t_cmb0", o.t_cmb0, "must be >= 0 K");
  if (!std::isfinite(o.n_eff) || o.n_eff < 0 || o.n_eff > 100) invalid("cosmology n_eff", o.n_eff, "must be in [0, 100]");
  for (double m : o.m_nu_ev)
    if (!std::isfinite(m) || m < 0) invalid("cosmology m_nu_ev", m, "must be >= 0 eV");

  // Photons: Ω_γ0 = 4 σ_SB T^4 / (c^3 ρ_c0), with astropy's CODATA constants whatever set is
  // later used for Σ_crit (lenstronomy takes its distances from astropy too).
  const PhysicalConstants& k = constants(ConstantSet::kCodata2018);
  const double h0_si = o.h0 * 1e3 / k.mpc;
  const double rho_c0_si = 3.0 * h0_si * h0_si / (8.0 * std::numbers::pi * k.G);
  omega_gamma0_ = 4.0 * kStefanBoltzmannSi / (k.c * k.c * k.c) * std::pow(o.t_cmb0, 4) / rho_c0_si;

  const int n_nu = static_cast<int>(std::floor(o.n_eff));
  if (o.t_cmb0 > 0 && n_nu > 0) {
    // astropy: floor(Neff) species share Neff equally; massless ones are the easy part.
    if (!o.m_nu_ev.empty() && static_cast<int>(o.m_nu_ev.size()) != n_nu) {
      std::ostringstream msg;
      msg << "cosmology m_nu_ev: expected floor(n_eff) = " << n_nu << " masses, got " << o.m_nu_ev.size();
      core::fail(core::ErrorCode::kInvalidArgument, msg.str());
    }
    neff_per_nu_ = o.n_eff / n_nu;
    const double t_nu0 = kTnuOverTcmb * o.t_cmb0;
    for (double m : o.m_nu_ev)
      if (m > 0) nu_y_.push_back(m / (kBoltzmannEvPerK * t_nu0));
    massive_nu_ = !nu_y_.empty();
    n_massless_nu_ = n_nu - static_cast<int>(nu_y_.size());
    omega_nu0_ = omega_gamma0_ * nu_relative_density(0.0);
  } else if (o.t_cmb0 > 0) {
    omega_nu0_ = kNuPrefactor * o.n_eff * omega_gamma0_;  // n_eff < 1: no species, as astropy
  }
  omega_lambda0_ = 1.0 - o.omega_m0 - omega_gamma0_ - omega_nu0_;
}

Cosmology Cosmology::planck18() { return Cosmology(Options{}); }

Cosmology Cosmology::named(std::string_view name) {
  if (name == "planck18") return planck18();
  Options o;
  o.h0 = 67.4;
  o.omega_m0 = 0.315;
  o.omega_b0 = 0.0;
  if (name == "flat_om0315_h674_norad") {
    o.name = "flat_om0315_h674_norad";
    o.t_cmb0 = 0.0;
    o.m_nu_ev.clear();
    return Cosmology(o);
  }
  if (name == "flat_om0315_h674_p18rad") {
    o.name = "flat_om0315_h674_p18rad";
    return Cosmology(o);
  }
  core::fail(core::ErrorCode::kInvalidArgument,
             "cosmology: unknown name '" + std::string(name) +
                 "' (planck18, flat_om0315_h674_norad, flat_om0315_h674_p18rad)");
}

double Cosmology::nu_relative_density(double z) const {
  if (options_.t_cmb0 <= 0) return 0.0;
  if (!massive_nu_) return kNuPrefactor * options_.n_eff;
  double rel_mass = n_massless_nu_;
  for (double y : nu_y_) rel_mass += std::pow(1.0 + std::pow(kNuFitK * y / (1.0 + z), kNuFitP), kNuFitInvP);
  return kNuPrefactor * neff_per_nu_ * rel_mass;
}

double Cosmology::efunc(double z) const {
  // astropy FlatLambdaCDM.efunc: sqrt(zp1^3 (Or zp1 + Om0) + Ode0).
  const double zp1 = 1.0 + z;
  const double omega_r = massive_nu_ ? omega_gamma0_ * (1.0 + nu_relative_density(z)) : omega_gamma0_ + omega_nu0_;
  return std::sqrt(zp1 * zp1 * zp1 * (omega_r * zp1 + options_.omega_m0) + omega_lambda0_);
}

double Cosmology::hubble_distance() const { return kSpeedOfLightKmS / options_.h0; }

double Cosmology::comoving_distance(double z) const { return comoving_distance(0.0, z); }

double Cosmology::comoving_distance(double z1, double z2) const {
  check_redshift(z1, "redshift z1");
  check_redshift(z2, "redshift z2");
  if (z2 < z1) invalid("redshift z2", z2, "must be >= z1");
  const double integral = integrate([this](double z) { return 1.0 / efunc(z); }, z1, z2, kIntegrationTolerance);
  return hubble_distance() * integral;
}

double Cosmology::angular_diameter_distance(double z) const { return comoving_distance(z) / (1.0 + z); }

double Cosmology::angular_diameter_distance(double z1, double z2) const {
  return comoving_distance(z1, z2) / (1.0 + z2);
}

double Cosmology::critical_density(double z, ConstantSet constants_set) const {
  check_redshift(z, "redshift");
  const double e = efunc(z);
  return constants(constants_set).rho_crit_h2 * h() * h() * e * e;
}

double Cosmology::mpc_per_arcsec(double z, ConstantSet constants_set) const {
  return angular_diameter_distance(z) * constants(constants_set).arcsec;
}

double Cosmology::arcsec_to_mpc(double theta_arcsec, double z, ConstantSet constants_set) const {
  return theta_arcsec * mpc_per_arcsec(z, constants_set);
}

double Cosmology::mpc_to_arcsec(double r_mpc, double z, ConstantSet constants_set) const {
  return r_mpc / mpc_per_arcsec(z, constants_set);
}

LensingDistances lensing_distances(const Cosmology& cosmology, double z_lens, double z_source, ConstantSet constants) {
  if (!std::isfinite(z_lens) || z_lens <= 0) invalid("z_lens", z_lens, "must be finite and > 0 (D_l = 0 at z = 0)");
  if (!std::isfinite(z_source) || z_source <= z_lens) invalid("z_source", z_source, "must be finite and > z_lens");
  LensingDistances d;
  d.z_lens = z_lens;
  d.z_source = z_source;
  const double chi_l = cosmology.comoving_distance(z_lens);
  const double chi_s = cosmology.comoving_distance(z_source);
  d.d_l_mpc = chi_l / (1.0 + z_lens);
  d.d_s_mpc = chi_s / (1.0 + z_source);
  // Integrate z_l -> z_s directly (as astropy's _z1z2 does) rather than subtracting.
  d.d_ls_mpc = cosmology.angular_diameter_distance(z_lens, z_source);
  d.sigma_crit_msun_mpc2 = c2_over_4pi_g(constants) * d.d_s_mpc / (d.d_l_mpc * d.d_ls_mpc);
  return d;
}

}  // namespace anacal::cosmology
