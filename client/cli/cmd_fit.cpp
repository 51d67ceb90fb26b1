// `anacal-cli fit ...`: the mass and shear-bias fits of core/fit. `fit profile` fits an NFW halo to
// a tangential-shear profile (the ensemble sampler plus a maximum-posterior optimiser; a summary
// with usable/converged flags), `fit bias` fits m = a + b g_true^2 by weighted least squares.
//
// Each subcommand is an add_* function with its own options struct; register_fit() lists them.
// Values are validated here with messages naming the option (kInvalidArgument -> exit 3).
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "anacal/analysis/profile_io.h"
#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/cosmology/constants.h"
#include "anacal/fit/bias_fit.h"
#include "anacal/fit/chain_file.h"
#include "anacal/fit/fit_io.h"
#include "anacal/fit/fit_report.h"
#include "anacal/fit/fit_request.h"
#include "cmd_fit_catalog.h"
#include "commands.h"
#include "fit_options.h"
#include "fit_remote.h"
#include "remote/remote.h"

namespace anacal::cli {
namespace {

using core::ErrorCode;

[[noreturn]] void bad(const std::string& message) { core::fail(ErrorCode::kInvalidArgument, message); }

std::string index_list(const std::vector<std::size_t>& v) {
  std::string s;
  for (std::size_t i : v) s += (s.empty() ? "" : ",") + std::to_string(i);
  return s;
}

// ---- fit profile -----------------------------------------------------------------------------

struct ProfileFitCliOptions {
  std::string profile, covariance;
  std::size_t covariance_units = 0;  // > 0: the covariance is a resampling estimate over this many units
  FitModelOptions fit{"area-average"};
  std::string model_file;
  std::string format = "text";
  std::string chain_out;
  bool overwrite = false;
  bool local = false;
};

void run_fit_profile(const ProfileFitCliOptions& o, const GlobalOptions& global) {
  fit::ProfileFitRequest r;
  fit::ReportNotes notes;
  r.profile_label = o.profile;
  r.covariance_label = o.covariance;
  o.fit.apply(r);
  fit::check_fit_settings(r);  // before reading any file
  std::vector<std::string> inputs = {o.profile};
  if (!o.covariance.empty()) inputs.push_back(o.covariance);
  o.fit.check_chain_out(o.chain_out, o.local || !remote::server_named(global.remote), o.overwrite, inputs);

  r.data = fit::read_profile_csv(o.profile);
  const std::size_t bins_read = r.data.g_t.size();
  const std::vector<std::size_t> dropped = fit::drop_empty_bins(r.data);
  if (!dropped.empty()) {
    const std::string list = index_list(dropped);
    note(global, "fit profile: " + o.profile + ": bin(s) " + list + " have no sources (g_t = NaN): left out of the fit");
    notes.emplace_back("empty_bins_left_out", list);
  }
  if (!o.covariance.empty()) {
    // All bins (its empty bins' rows and columns are dropped) or the bins with sources.
    r.data.covariance = fit::covariance_for_kept_bins(
        fit::read_covariance_csv(o.covariance, dropped.empty() ? bins_read : 0), bins_read, dropped, o.covariance);
    fit::validate_covariance(r.data.covariance, o.covariance);
    r.data.source = o.profile + " with " + o.covariance;
    if (o.covariance_units > 0) {
      const double hartlap = fit::apply_hartlap_correction(r, o.covariance_units, o.covariance);
      notes.emplace_back("hartlap_factor", core::format_significant(hartlap, 17));
    }
  } else if (r.data.sigma.empty()) {
    bad(o.profile + ": no g_t_err (or sigma) column; give --covariance");
  }
  if (o.fit.model == "galaxies") {
    // The forward-model node file written by `anacal-cli profile` (PROFILE.csv.model).
    r.galaxy_model_label = o.model_file.empty() ? o.profile + ".model" : o.model_file;
    r.galaxy_model = analysis::read_model_csv(r.galaxy_model_label);
  }

  if (global.verbose)
    note(global, "fit profile: " + o.profile + (o.covariance.empty() ? " (sigma per bin)" : " with " + o.covariance) +
                     ", z " + core::format_significant(o.fit.z_lens, 17) + " -> " + core::format_significant(o.fit.z_source, 17) + ", " + o.fit.cosmology + ", " +
                     std::string(cosmology::to_string(cosmology::parse_constant_set(o.fit.constants, "--constants"))) +
                     " constants, model " + o.fit.model + ", concentration " + o.fit.concentration);
  if (!o.local && remote::server_named(global.remote)) {  // anacald's FitService runs the same core function and returns the same report
    const v1::FitProfileResponse resp = fit_profile_remote(r, global, notes);
    std::cout << (o.format == "json" ? resp.json() : resp.text());
    if (!resp.usable()) note(global, "fit profile: the fit is not usable: " + resp.message());
    return;
  }
  const fit::FitSummary s = fit::run_profile_fit(r);
  if (!o.chain_out.empty()) {
    fit::write_chain_fits(o.chain_out, s, o.overwrite);
    note(global, "fit profile: chain (" + std::to_string(s.chain.kept_steps) + " steps x " + std::to_string(s.chain.walkers) +
                     " walkers) -> " + o.chain_out);
  }
  std::cout << (o.format == "json" ? fit::fit_summary_json(s, r, notes) : fit::fit_summary_text(s, notes));
  if (!s.usable) note(global, "fit profile: the fit is not usable: " + s.message);
}

void add_fit_profile(CLI::App& fit, const GlobalOptions& global) {
  auto o = std::make_shared<ProfileFitCliOptions>();
  CLI::App* cmd = fit.add_subcommand("profile", "NFW mass fit of a tangential-shear profile (ensemble MCMC + optimiser)");
  cmd->add_option("--profile", o->profile, "Profile CSV: theta_lo, theta_hi, g_t and g_t_err (or sigma)")
      ->required()
      ->check(CLI::ExistingFile);
  CLI::Option* covariance =
      cmd->add_option("--covariance", o->covariance, "N x N covariance CSV of g_t (replaces g_t_err)")->check(CLI::ExistingFile);
  cmd->add_option("--covariance-units", o->covariance_units,
                  "The covariance is a jackknife/bootstrap estimate over K units: divide it by the Hartlap factor "
                  "(K - p - 2)/(K - 1), p = bins fitted (`fit catalog` does this for the profile's own covariance)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1} << 40))
      ->needs(covariance);
  o->fit.add_redshifts(*cmd);
  o->fit.add_concentration(*cmd);
  o->fit.add_sampler(*cmd);
  o->fit.add_model(*cmd, "Forward model: area-average, or galaxies (the profile's .model node file)");
  cmd->add_option("--model-file", o->model_file, "Node file for --model galaxies (default PROFILE.model)")
      ->check(CLI::ExistingFile);
  o->fit.add_scale_cut(*cmd);
  o->fit.add_run(*cmd);
  cmd->add_option("--format", o->format, "Output format")->check(CLI::IsMember({"text", "json"}))->capture_default_str();
  cmd->add_option("--chain-out", o->chain_out,
                  "Write the MCMC chain as a FITS table (step, walker, log10_mass, concentration, log_prob; "
                  "needs the fit in this process and the MCMC)");
  cmd->add_flag("--overwrite", o->overwrite, "Replace an existing --chain-out file");
  cmd->add_flag("--local", o->local, "Run the fit in this process (the default unless --server or ANACAL_SERVER names an anacald)");
  cmd->callback([o, &global] { run_fit_profile(*o, global); });
}

// ---- fit bias --------------------------------------------------------------------------------

struct BiasCliOptions {
  std::string table;
  bool relative_sigma = false;
  std::string format = "text";
  bool local = false;
};

void run_fit_bias(const BiasCliOptions& o, const GlobalOptions& global) {
  const fit::BiasTable t = fit::read_bias_csv(o.table);
  if (!o.local && remote::server_named(global.remote)) {
    const v1::FitBiasResponse resp = fit_bias_remote(t.g_true, t.m, t.sigma_m, o.relative_sigma, o.table, global);
    std::cout << (o.format == "json" ? resp.json() : resp.text());
    return;
  }
  const fit::BiasFitSummary r = fit::fit_shear_bias(t.g_true, t.m, t.sigma_m, o.table);
  std::cout << (o.format == "json" ? fit::bias_fit_json(r, o.relative_sigma, o.table)
                                   : fit::bias_fit_text(r, o.relative_sigma));
}

void add_fit_bias(CLI::App& fit, const GlobalOptions& global) {
  auto o = std::make_shared<BiasCliOptions>();
  CLI::App* cmd = fit.add_subcommand("bias", "Shear-bias fit m = a + b g_true^2 (weighted least squares)");
  cmd->add_option("--table", o->table, "CSV with columns g_true, m, sigma_m")->required()->check(CLI::ExistingFile);
  cmd->add_flag("--relative-sigma", o->relative_sigma,
                "Scale the covariance by chi2/dof (curve_fit's absolute_sigma=False; default absolute)");
  cmd->add_option("--format", o->format, "Output format")->check(CLI::IsMember({"text", "json"}))->capture_default_str();
  cmd->add_flag("--local", o->local, "Run the fit in this process (the default unless --server or ANACAL_SERVER names an anacald)");
  cmd->callback([o, &global] { run_fit_bias(*o, global); });
}

}  // namespace

void register_fit(CLI::App& app, const GlobalOptions& global) {
  CLI::App* fit = app.add_subcommand("fit", "Fits: NFW mass of a shear profile or of catalogues, shear bias");
  fit->require_subcommand(1);
  add_fit_profile(*fit, global);
  add_fit_catalog(*fit, global);
  add_fit_bias(*fit, global);
}

}  // namespace anacal::cli
