// `anacal-cli fit ...`: the mass and shear-bias fits of core/fit. `fit profile` fits an NFW halo to
// a tangential-shear profile (the ensemble sampler plus a maximum-posterior optimiser; a summary
// with usable/converged flags), `fit bias` fits m = a + b g_true^2 by weighted least squares.
//
// Each subcommand is an add_* function with its own options struct; register_fit() lists them.
// Values are validated here with messages naming the option (kInvalidArgument -> exit 3).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "anacal/analysis/profile_io.h"
#include "anacal/core/error.h"
#include "anacal/core/version.h"
#include "anacal/cosmology/constants.h"
#include "anacal/cosmology/cosmology.h"
#include "anacal/fit/bias_fit.h"
#include "anacal/fit/fit_io.h"
#include "anacal/fit/integration.h"
#include "anacal/fit/profile_fit.h"
#include "anacal/halo/concentration_relation.h"
#include "commands.h"

namespace anacal::cli {
namespace {

using core::ErrorCode;

[[noreturn]] void bad(const std::string& message) { core::fail(ErrorCode::kInvalidArgument, message); }

std::string full(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// ---- fit profile -----------------------------------------------------------------------------

struct ProfileFitCliOptions {
  std::string profile, covariance;
  double z_lens = 0, z_source = 0;
  std::string concentration = "free";
  std::string relation = "table";
  int walkers = 32, steps = 10000, burn = 5000, thin = 1;
  std::uint64_t seed = 1;
  std::string model = "area-average";
  std::string model_file;
  double rmin_mpc = 0, rmin_arcsec = 0;
  std::string constants = "lenstronomy";
  std::string cosmology = "planck18";
  int threads = 0;
  bool optimize_only = false;
  std::string format = "text";
};

// "free", "fixed:C" or "relation".
void parse_concentration(const std::string& text, fit::ProfileFitOptions& o) {
  if (text == "free") {
    o.mode = fit::ConcentrationMode::kFree;
  } else if (text == "relation") {
    o.mode = fit::ConcentrationMode::kRelation;
  } else if (text.rfind("fixed:", 0) == 0) {
    o.mode = fit::ConcentrationMode::kFixed;
    const std::string value = text.substr(6);
    std::size_t used = 0;
    double c = 0;
    try {
      c = std::stod(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != value.size() || value.empty() || !std::isfinite(c) || c <= 0)
      bad("--concentration fixed:C needs a finite C > 0 (got '" + text + "')");
    o.fixed_concentration = c;
  } else {
    bad("--concentration must be free, fixed:C or relation (got '" + text + "')");
  }
}

// The forward-model node file written by `anacal-cli profile` (PROFILE.csv.model), checked
// against the profile's bins.
std::unique_ptr<fit::BinnedModel> galaxy_model(const ProfileFitCliOptions& o, const fit::ProfileData& data,
                                               const fit::NfwScaling& scaling) {
  const std::string path = o.model_file.empty() ? o.profile + ".model" : o.model_file;
  analysis::ProfileModel model = analysis::read_model_csv(path);
  if (model.num_bins() != data.g_t.size())
    bad(path + ": the model file has " + std::to_string(model.num_bins()) + " bins, " + o.profile + " has " +
        std::to_string(data.g_t.size()));
  for (std::size_t b = 0; b < model.num_bins(); ++b) {
    const double tol = 1e-9 * data.theta_hi[b];
    if (std::abs(model.theta_lo(b) - data.theta_lo[b]) > tol || std::abs(model.theta_hi(b) - data.theta_hi[b]) > tol)
      bad(path + ": bin " + std::to_string(b) + " edges differ from " + o.profile);
  }
  return std::make_unique<fit::AnalysisProfileModel>(scaling, std::move(model));
}

nlohmann::ordered_json parameter_json(const fit::ParameterSummary& p) {
  nlohmann::ordered_json j;
  j["median"] = p.median;
  j["p16"] = p.p16;
  j["p84"] = p.p84;
  j["best_fit"] = p.best_fit;
  j["mean"] = p.mean;
  j["std"] = p.stddev;
  j["free"] = p.free;
  return j;
}

void run_fit_profile(const ProfileFitCliOptions& o, const GlobalOptions& global) {
  if (!std::isfinite(o.z_lens) || o.z_lens <= 0) bad("--z-lens must be finite and > 0 (got " + full(o.z_lens) + ")");
  if (!std::isfinite(o.z_source) || o.z_source <= o.z_lens)
    bad("--z-source must be finite and > --z-lens (got " + full(o.z_source) + ")");
  const auto constants = cosmology::parse_constant_set(o.constants, "--constants");
  const cosmology::Cosmology cosmo = cosmology::Cosmology::named(o.cosmology);

  fit::ProfileData data = fit::read_profile_csv(o.profile);
  if (!o.covariance.empty()) {
    data.covariance = fit::read_covariance_csv(o.covariance, data.g_t.size());
    data.source = o.profile + " with " + o.covariance;
  } else if (data.sigma.empty()) {
    bad(o.profile + ": no g_t_err (or sigma) column; give --covariance");
  }

  fit::ProfileFitOptions fo;
  parse_concentration(o.concentration, fo);
  const fit::NfwScaling scaling(o.z_lens, o.z_source, cosmo, constants);
  if (fo.mode == fit::ConcentrationMode::kRelation)
    fo.relation = fit::halo_concentration_relation(halo::parse_concentration_relation(o.relation), o.z_lens,
                                                   fo.log10_mass_min, fo.log10_mass_max);
  fo.rmin_arcsec = o.rmin_arcsec;
  fo.rmin_mpc = o.rmin_mpc;
  fo.arcsec_per_mpc = scaling.arcsec_per_mpc();
  fo.sampler.walkers = o.walkers;
  fo.sampler.steps = o.steps;
  fo.sampler.burn = o.burn;
  fo.sampler.thin = o.thin;
  fo.sampler.seed = o.seed;
  fo.sampler.threads = o.threads;
  fo.run_sampler = !o.optimize_only;

  std::unique_ptr<fit::BinnedModel> model;
  if (o.model == "galaxies") model = galaxy_model(o, data, scaling);
  else model = std::make_unique<fit::AreaAverageNfwModel>(scaling, data.theta_lo, data.theta_hi);

  if (global.verbose)
    note(global, "fit profile: " + o.profile + (o.covariance.empty() ? " (sigma per bin)" : " with " + o.covariance) +
                     ", z " + full(o.z_lens) + " -> " + full(o.z_source) + ", " + o.cosmology + ", " +
                     std::string(cosmology::to_string(constants)) + " constants, model " + o.model +
                     ", concentration " + o.concentration);
  const fit::FitSummary s = fit::fit_profile(data, *model, fo);

  if (o.format == "json") {
    nlohmann::ordered_json j;
    j["log10_mass"] = parameter_json(s.log10_mass);
    j["concentration"] = parameter_json(s.concentration);
    j["best_fit"] = {{"log10_mass", s.log10_mass.best_fit},
                     {"m200c_msun", std::pow(10.0, s.log10_mass.best_fit)},
                     {"concentration", s.concentration.best_fit}};
    j["correlation"] = s.correlation;
    j["chi2"] = s.chi2;
    j["dof"] = s.dof;
    j["chi2_per_dof"] = s.chi2_per_dof;
    j["acceptance"] = s.mean_acceptance;
    j["acceptance_per_walker"] = s.acceptance;
    j["autocorr_time"] = s.autocorr_time;
    j["effective_samples"] = s.effective_samples;
    j["converged"] = s.converged;
    j["usable"] = s.usable;
    j["message"] = s.message;
    j["samples"] = s.samples;
    j["walkers"] = s.walkers;
    j["steps"] = s.steps;
    j["burn"] = s.burn;
    j["thin"] = s.thin;
    j["seed"] = s.seed;
    j["threads"] = s.threads;
    j["concentration_model"] = s.concentration_model;
    j["model"] = o.model;
    j["bins_used"] = s.bins_used;
    j["scale_cut_arcsec"] = s.scale_cut_arcsec;
    j["priors"] = {{"log10_mass", {fo.log10_mass_min, fo.log10_mass_max}},
                   {"concentration", {fo.concentration_min, fo.concentration_max}}};
    j["z_lens"] = o.z_lens;
    j["z_source"] = o.z_source;
    j["cosmology"] = o.cosmology;
    j["constants"] = cosmology::to_string(constants);
    j["profile"] = o.profile;
    j["covariance"] = o.covariance.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(o.covariance);
    j["seconds"] = {{"optimizer", s.optimizer_seconds}, {"sampler", s.sampler_seconds}, {"total", s.total_seconds}};
    j["version"] = core::product_version();
    std::cout << j.dump(2) << '\n';
  } else {
    std::cout << s.brief_report();
  }
  if (!s.usable) note(global, "fit profile: the fit is not usable: " + s.message);
}

void add_fit_profile(CLI::App& fit, const GlobalOptions& global) {
  auto o = std::make_shared<ProfileFitCliOptions>();
  CLI::App* cmd = fit.add_subcommand("profile", "NFW mass fit of a tangential-shear profile (ensemble MCMC + optimiser)");
  cmd->add_option("--profile", o->profile, "Profile CSV: theta_lo, theta_hi, g_t and g_t_err (or sigma)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--covariance", o->covariance, "N x N covariance CSV of g_t (replaces g_t_err)")->check(CLI::ExistingFile);
  cmd->add_option("--z-lens", o->z_lens, "Lens redshift")->required();
  cmd->add_option("--z-source", o->z_source, "Source redshift (> z-lens)")->required();
  cmd->add_option("--concentration", o->concentration, "free, fixed:C or relation")->capture_default_str();
  cmd->add_option("--relation", o->relation, "c(M) for --concentration relation: table (z = 0.25), ishiyama21, ishiyama21-physical")
      ->check(CLI::IsMember({"table", "ishiyama21", "ishiyama21-physical"}))
      ->capture_default_str();
  cmd->add_option("--walkers", o->walkers, "Ensemble walkers (even)")->capture_default_str();
  cmd->add_option("--steps", o->steps, "Steps per walker, burn-in included")->capture_default_str();
  cmd->add_option("--burn", o->burn, "Burn-in steps dropped")->capture_default_str();
  cmd->add_option("--thin", o->thin, "Keep every N-th step after burn-in")->capture_default_str();
  cmd->add_option("--seed", o->seed, "Sampler seed")->capture_default_str();
  cmd->add_option("--model", o->model, "Forward model: area-average, or galaxies (the profile's .model node file)")
      ->check(CLI::IsMember({"area-average", "galaxies"}))
      ->capture_default_str();
  cmd->add_option("--model-file", o->model_file, "Node file for --model galaxies (default PROFILE.model)")
      ->check(CLI::ExistingFile);
  auto* mpc = cmd->add_option("--rmin-mpc", o->rmin_mpc, "Scale cut: use bins with theta_lo >= R (physical Mpc at z-lens)");
  auto* arcsec = cmd->add_option("--rmin-arcsec", o->rmin_arcsec, "Scale cut: use bins with theta_lo >= R arcsec");
  mpc->excludes(arcsec);
  cmd->add_option("--constants", o->constants, "Constants: lenstronomy or codata")
      ->check(CLI::IsMember({"codata", "codata2018", "astropy", "lenstronomy"}))
      ->capture_default_str();
  cmd->add_option("--cosmology", o->cosmology, "Cosmology for distances")->capture_default_str();
  cmd->add_option("--threads", o->threads, "Threads (0 = all available CPUs)")->capture_default_str();
  cmd->add_flag("--optimize-only", o->optimize_only, "Only the maximum-posterior optimiser (no MCMC)");
  cmd->add_option("--format", o->format, "Output format")->check(CLI::IsMember({"text", "json"}))->capture_default_str();
  cmd->callback([o, &global] { run_fit_profile(*o, global); });
}

// ---- fit bias --------------------------------------------------------------------------------

struct BiasCliOptions {
  std::string table;
  bool relative_sigma = false;
  std::string format = "text";
};

void run_fit_bias(const BiasCliOptions& o) {
  const fit::BiasTable t = fit::read_bias_csv(o.table);
  const fit::BiasFitSummary r = fit::fit_shear_bias(t.g_true, t.m, t.sigma_m, o.table);
  const double caa = o.relative_sigma ? r.scaled_cov_aa : r.cov_aa, cab = o.relative_sigma ? r.scaled_cov_ab : r.cov_ab,
               cbb = o.relative_sigma ? r.scaled_cov_bb : r.cov_bb;
  if (o.format == "json") {
    nlohmann::ordered_json j;
    j["a"] = r.a;
    j["b"] = r.b;
    j["sigma_a"] = std::sqrt(caa);
    j["sigma_b"] = std::sqrt(cbb);
    j["covariance"] = {{caa, cab}, {cab, cbb}};
    j["absolute_sigma"] = !o.relative_sigma;
    j["chi2"] = r.chi2;
    j["dof"] = r.dof;
    j["points"] = r.points;
    j["usable"] = r.usable;
    j["message"] = r.message;
    j["table"] = o.table;
    std::cout << j.dump(2) << '\n';
    return;
  }
  std::cout << "a " << full(r.a) << " +- " << full(std::sqrt(caa)) << "\n"
            << "b " << full(r.b) << " +- " << full(std::sqrt(cbb)) << "\n"
            << "cov(a,a) " << full(caa) << "\ncov(a,b) " << full(cab) << "\ncov(b,b) " << full(cbb) << "\n"
            << "chi2 " << full(r.chi2) << " dof " << r.dof << "\n"
            << "covariance " << (o.relative_sigma ? "scaled by chi2/dof (relative sigma)" : "absolute sigma") << "\n";
}

void add_fit_bias(CLI::App& fit) {
  auto o = std::make_shared<BiasCliOptions>();
  CLI::App* cmd = fit.add_subcommand("bias", "Shear-bias fit m = a + b g_true^2 (weighted least squares)");
  cmd->add_option("--table", o->table, "CSV with columns g_true, m, sigma_m")->required()->check(CLI::ExistingFile);
  cmd->add_flag("--relative-sigma", o->relative_sigma,
                "Scale the covariance by chi2/dof (curve_fit's absolute_sigma=False; default absolute)");
  cmd->add_option("--format", o->format, "Output format")->check(CLI::IsMember({"text", "json"}))->capture_default_str();
  cmd->callback([o] { run_fit_bias(*o); });
}

}  // namespace

void register_fit(CLI::App& app, const GlobalOptions& global) {
  CLI::App* fit = app.add_subcommand("fit", "Fits: NFW mass of a shear profile, shear bias");
  fit->require_subcommand(1);
  add_fit_profile(*fit, global);
  add_fit_bias(*fit);
}

}  // namespace anacal::cli
