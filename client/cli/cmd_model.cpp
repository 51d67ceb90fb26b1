// `anacal-cli model ...`: the lensing theory on its own. `model nfw` prints an NFW halo's radial
// profile, `model distances` the lens-source distances and Σ_crit (astropy Planck18),
// `model concentration` c(M, z) (colossus ishiyama21 or the paper's Table).
//
// Each subcommand is an add_* function below with its own options struct; register_model() lists
// them. Values are validated here with messages naming the option (kInvalidArgument -> exit 3).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/cosmology/constants.h"
#include "anacal/cosmology/cosmology.h"
#include "anacal/halo/concentration.h"
#include "anacal/halo/concentration_relation.h"
#include "anacal/lensing/nfw.h"
#include "commands.h"

namespace anacal::cli {
namespace {

// ---- shared option helpers -------------------------------------------------------------------

[[noreturn]] void bad_option(const std::string& option, double value, const std::string& rule) {
  std::ostringstream msg;
  msg << option << " " << rule << " (got " << core::format_shortest(value) << ")";
  core::fail(core::ErrorCode::kInvalidArgument, msg.str());
}

void require_positive(const std::string& option, double value) {
  if (!std::isfinite(value) || value <= 0) bad_option(option, value, "must be finite and > 0");
}

// 0 < z_lens < z_source, both finite (D_l = 0 at z = 0 leaves Σ_crit undefined).
void require_redshifts(double z_lens, double z_source) {
  if (!std::isfinite(z_lens) || z_lens <= 0) bad_option("--z-lens", z_lens, "must be finite and > 0");
  if (!std::isfinite(z_source) || z_source <= z_lens) bad_option("--z-source", z_source, "must be finite and > --z-lens");
}

void add_redshift_options(CLI::App& cmd, double& z_lens, double& z_source) {
  cmd.add_option("--z-lens", z_lens, "Lens redshift")->required();
  cmd.add_option("--z-source", z_source, "Source redshift (> z-lens)")->required();
}

void add_constants_option(CLI::App& cmd, std::string& constants, const std::string& help) {
  cmd.add_option("--constants", constants, help)
      ->check(CLI::IsMember({"codata", "codata2018", "astropy", "lenstronomy"}))
      ->capture_default_str();
}

// Full precision: %.17g round-trips every double.

// ---- model nfw -------------------------------------------------------------------------------

struct NfwOptions {
  double mass = 0;
  double concentration = 0;
  double z_lens = 0, z_source = 0;
  std::vector<double> theta;
  double phi_deg = 0;
  std::string constants = "lenstronomy";
  std::string format = "csv";
};

void run_nfw(const NfwOptions& o, const GlobalOptions& global) {
  require_positive("--mass", o.mass);
  require_positive("--concentration", o.concentration);
  require_redshifts(o.z_lens, o.z_source);
  if (o.theta.empty()) core::fail(core::ErrorCode::kInvalidArgument, "--theta needs at least one radius");
  for (double t : o.theta)
    if (!std::isfinite(t) || t < 0) bad_option("--theta", t, "radii must be finite and >= 0 arcsec");
  if (!std::isfinite(o.phi_deg)) bad_option("--phi", o.phi_deg, "must be finite");
  const auto constants = cosmology::parse_constant_set(o.constants, "--constants");

  const lensing::NfwHalo halo(o.mass, o.concentration, o.z_lens, o.z_source, cosmology::Cosmology::planck18(), constants);
  const lensing::NfwHaloParams& p = halo.params();
  if (global.verbose) {
    note(global, "NFW M200c " + core::format_significant(p.m200c_msun, 17) + " Msun, c " + core::format_significant(p.concentration, 17) + ", z " + core::format_significant(p.z_lens, 17) +
                     " -> " + core::format_significant(p.z_source, 17) + " (planck18, " + std::string(cosmology::to_string(constants)) +
                     " constants): theta_s " + core::format_significant(p.theta_s_arcsec, 17) + "\", kappa_s " + core::format_significant(p.kappa_s, 17) +
                     ", alpha_Rs " + core::format_significant(p.alpha_rs_arcsec, 17) + "\"");
  }

  // Evaluate at (θ cos φ, θ sin φ) through the Cartesian components and rotate back, so the
  // output exercises the same sign convention the simulator uses.
  const double phi = o.phi_deg * std::numbers::pi / 180.0;
  const double c2 = std::cos(2 * phi), s2 = std::sin(2 * phi);
  struct Row {
    double theta, kappa, gamma_t, g_t, mu, alpha;
  };
  std::vector<Row> rows;
  for (double t : o.theta) {
    const lensing::LensingValues v = halo.lens().at(t * std::cos(phi), t * std::sin(phi));
    // At θ = 0 the shear vanishes by symmetry (and κ is lenstronomy's value at its 1e-6″ floor).
    const double gamma_t = t > 0 ? -(v.gamma1 * c2 + v.gamma2 * s2) : 0.0;
    const double g_t = t > 0 ? gamma_t / (1.0 - v.kappa) : 0.0;
    rows.push_back({t, v.kappa, gamma_t, g_t, v.mu, std::hypot(v.alpha_x, v.alpha_y)});
  }

  if (o.format == "json") {
    nlohmann::ordered_json j;
    j["m200c_msun"] = p.m200c_msun;
    j["concentration"] = p.concentration;
    j["z_lens"] = p.z_lens;
    j["z_source"] = p.z_source;
    j["phi_deg"] = o.phi_deg;
    j["cosmology"] = "planck18";
    j["constants"] = cosmology::to_string(constants);
    j["r200_mpc"] = p.r200_mpc;
    j["rs_mpc"] = p.rs_mpc;
    j["rho_s_msun_mpc3"] = p.rho_s_msun_mpc3;
    j["sigma_crit_msun_mpc2"] = p.sigma_crit_msun_mpc2;
    j["theta_s_arcsec"] = p.theta_s_arcsec;
    j["theta200_arcsec"] = p.theta200_arcsec;
    j["kappa_s"] = p.kappa_s;
    j["alpha_rs_arcsec"] = p.alpha_rs_arcsec;
    nlohmann::ordered_json profile = nlohmann::ordered_json::array();
    for (const Row& r : rows) {
      profile.push_back({{"theta", r.theta}, {"kappa", r.kappa}, {"gamma_t", r.gamma_t},
                         {"g_t", r.g_t}, {"mu", r.mu}, {"alpha", r.alpha}});
    }
    j["profile"] = profile;
    std::cout << j.dump(2) << '\n';
    return;
  }
  std::cout << "theta,kappa,gamma_t,g_t,mu,alpha\n";
  for (const Row& r : rows) {
    std::cout << core::format_significant(r.theta, 17) << ',' << core::format_significant(r.kappa, 17) << ',' << core::format_significant(r.gamma_t, 17) << ',' << core::format_significant(r.g_t, 17) << ','
              << core::format_significant(r.mu, 17) << ',' << core::format_significant(r.alpha, 17) << '\n';
  }
}

void add_nfw(CLI::App& model, const GlobalOptions& global) {
  auto o = std::make_shared<NfwOptions>();
  CLI::App* cmd = model.add_subcommand(
      "nfw", "NFW halo profile (lenstronomy's NFW): theta, kappa, gamma_t, g_t, mu, alpha (|deflection|, arcsec)");
  cmd->add_option("--mass", o->mass, "M200c in physical Msun (w.r.t. rho_crit(z_lens))")->required();
  cmd->add_option("--concentration", o->concentration, "c200c = r200/r_s")->required();
  add_redshift_options(*cmd, o->z_lens, o->z_source);
  cmd->add_option("--theta", o->theta, "Radii in arcsec, comma-separated")->required()->delimiter(',')->type_name("T1,T2,...");
  cmd->add_option("--phi", o->phi_deg, "Position angle in degrees, counter-clockwise from +x (pixel frame)")
      ->capture_default_str();
  add_constants_option(*cmd, o->constants,
                       "Physical constants for Sigma_crit and rho_crit: lenstronomy (the simulation truth) or "
                       "codata (astropy: CODATA 2018, IAU 2015)");
  cmd->add_option("--format", o->format, "Output format")->check(CLI::IsMember({"csv", "json"}))->capture_default_str();
  cmd->callback([o, &global] { run_nfw(*o, global); });
}

// ---- model distances -------------------------------------------------------------------------

struct DistancesOptions {
  double z_lens = 0, z_source = 0;
  std::string constants = "codata";
  std::string format = "text";
};

void run_distances(const DistancesOptions& o) {
  require_redshifts(o.z_lens, o.z_source);
  const auto constants = cosmology::parse_constant_set(o.constants, "--constants");
  const cosmology::LensingDistances d =
      cosmology::lensing_distances(cosmology::Cosmology::planck18(), o.z_lens, o.z_source, constants);
  const std::pair<const char*, double> rows[] = {
      {"d_l_mpc", d.d_l_mpc},
      {"d_s_mpc", d.d_s_mpc},
      {"d_ls_mpc", d.d_ls_mpc},
      {"sigma_crit_msun_mpc2", d.sigma_crit_msun_mpc2},
  };
  if (o.format == "json") {
    nlohmann::ordered_json j;
    for (const auto& [key, value] : rows) j[key] = value;
    std::cout << j.dump(2) << '\n';
    return;
  }
  for (const auto& [key, value] : rows) std::cout << key << std::string(22 - std::string(key).size(), ' ') << core::format_significant(value, 17) << '\n';
}

void add_distances(CLI::App& model, const GlobalOptions&) {
  auto o = std::make_shared<DistancesOptions>();
  CLI::App* cmd = model.add_subcommand(
      "distances", "Angular-diameter distances D_l, D_s, D_ls (physical Mpc) and Sigma_crit (Msun/Mpc^2), Planck18");
  add_redshift_options(*cmd, o->z_lens, o->z_source);
  add_constants_option(*cmd, o->constants,
                       "Physical constants for Sigma_crit: codata (astropy) or lenstronomy; distances are astropy's "
                       "either way");
  cmd->add_option("--format", o->format, "Output format")->check(CLI::IsMember({"text", "json"}))->capture_default_str();
  cmd->callback([o] { run_distances(*o); });
}

// ---- model concentration ---------------------------------------------------------------------

struct ConcentrationOptions {
  double mass = 0;
  double z = 0;
  std::string mass_unit = "msun";
  std::string relation = "ishiyama21";
  std::string mdef = "200c";
  std::string format = "text";
};

// ishiyama21 works in Msun/h: a physical Msun mass is multiplied by h (colossus planck18). The
// paper's Table values are ishiyama21 with its Msun numbers read as Msun/h (docs/design/lensing.md §4.2), i.e.
// `--mass-unit msun/h`; `--relation table` returns the Table itself (z = 0.25, M200c in Msun).
void run_concentration(const ConcentrationOptions& o, const GlobalOptions& global) {
  require_positive("--mass", o.mass);
  if (!std::isfinite(o.z) || o.z < 0) bad_option("--z", o.z, "must be finite and >= 0");
  const halo::MassUnit unit = halo::parse_mass_unit(o.mass_unit);
  const halo::MassDefinition mdef = halo::parse_mass_definition(o.mdef);
  static const halo::HaloCosmology cosmology(halo::HaloCosmologyParams::colossus_planck18());
  const double h = cosmology.h();
  double c = 0;
  std::string detail;
  if (o.relation == "table") {
    if (mdef != halo::MassDefinition::k200c) core::fail(core::ErrorCode::kInvalidArgument, "--relation table is c200c only (--mdef 200c)");
    const double m_msun = unit == halo::MassUnit::kMsun ? o.mass : o.mass / h;
    c = halo::concentration_relation(m_msun, o.z, halo::ConcentrationRelation::kTable);
    detail = "paper Table, ln M interpolation, M200c " + core::format_significant(m_msun, 17) + " Msun";
  } else {
    const double m_h = unit == halo::MassUnit::kMsun ? o.mass * h : o.mass;
    const halo::Ishiyama21Result r = halo::ishiyama21(cosmology, m_h, o.z, mdef);
    c = r.concentration;
    detail = "ishiyama21 (colossus 1.3.6, planck18, all, fit) M" + o.mdef + " " + core::format_significant(m_h, 17) + " Msun/h: nu " +
             core::format_significant(r.nu, 17) + ", n_eff " + core::format_significant(r.n_eff, 17) + ", alpha_eff " + core::format_significant(r.alpha_eff, 17) + ", sigma " + core::format_significant(r.sigma, 17);
  }
  if (global.verbose) note(global, detail);
  const std::string key = "c" + o.mdef;
  if (o.format == "json") {
    nlohmann::ordered_json j;
    j["mass"] = o.mass;
    j["mass_unit"] = o.mass_unit;
    j["z"] = o.z;
    j["relation"] = o.relation;
    j["mdef"] = o.mdef;
    j["cosmology"] = "colossus_planck18";
    j[key] = c;
    std::cout << j.dump(2) << '\n';
    return;
  }
  std::cout << key << ' ' << core::format_significant(c, 17) << '\n';  // the last token is the number
}

void add_concentration(CLI::App& model, const GlobalOptions& global) {
  auto o = std::make_shared<ConcentrationOptions>();
  CLI::App* cmd = model.add_subcommand(
      "concentration", "Halo concentration c(M, z): Ishiyama+21 as colossus 1.3.6 computes it, or the paper's Table");
  cmd->add_option("--mass", o->mass, "Halo mass (in --mdef, unit --mass-unit)")->required();
  cmd->add_option("--z", o->z, "Redshift")->required();
  cmd->add_option("--mass-unit", o->mass_unit,
                  "msun (physical; times h for ishiyama21) or msun/h (colossus' unit; the Table's reading)")
      ->check(CLI::IsMember({"msun", "msun/h"}))
      ->capture_default_str();
  cmd->add_option("--relation", o->relation, "ishiyama21 or table (the paper's pairs, z = 0.25, interpolated in ln M)")
      ->check(CLI::IsMember({"ishiyama21", "table"}))
      ->capture_default_str();
  cmd->add_option("--mdef", o->mdef, "Mass definition of M and c (ishiyama21: 200c, 500c, vir)")
      ->check(CLI::IsMember({"200c", "500c", "vir"}))
      ->capture_default_str();
  cmd->add_option("--format", o->format, "Output format")->check(CLI::IsMember({"text", "json"}))->capture_default_str();
  cmd->callback([o, &global] { run_concentration(*o, global); });
}

}  // namespace

void register_model(CLI::App& app, const GlobalOptions& global) {
  CLI::App* model = app.add_subcommand("model", "Lensing theory: NFW profiles, distances, concentrations");
  model->require_subcommand(1);
  add_nfw(*model, global);
  add_distances(*model, global);
  add_concentration(*model, global);
}

}  // namespace anacal::cli
