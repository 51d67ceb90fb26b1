// `anacal-cli fit catalog CAT.fits ... --center X,Y --z-lens ZL --z-source ZS`: profile, covariance
// and NFW fit in one command, through the same core calls as `profile`, `covariance` and `fit
// profile` (analysis::run_profile, cov::run_covariance, fit::run_profile_fit), so that the result
// equals the three-step run bit for bit. The covariance is a file (--covariance), the Gaussian
// one of a richness bin (--richness-bin), or else the profile's own jackknife/bootstrap
// covariance (shape-noise sigma per bin when the profile has a single resampling unit).
#include <charconv>
#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "anacal/analysis/profile_run.h"
#include "anacal/analysis/sky_center.h"
#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/cov/covariance_request.h"
#include "anacal/fit/chain_file.h"
#include "anacal/fit/fit_io.h"
#include "anacal/fit/fit_report.h"
#include "anacal/fit/fit_request.h"
#include "anacal/io/atomic_file.h"
#include "cmd_fit_catalog.h"
#include "settings_options.h"
#include "fit_options.h"
#include "fit_remote.h"
#include "remote/remote.h"
#include "anacal/proto_repeated.h"

namespace anacal::cli {
namespace {

using core::ErrorCode;

struct CatalogFitCliOptions {
  // Profile.
  std::vector<std::string> catalogues;
  std::string center;
  std::string center_radec;  // alternative to center: converted with the catalogues' WCS
  std::string bins = "linear:15:495:15";
  std::string bins_unit = "arcsec";
  double pixel_scale = 0;
  std::string errors = "auto";
  int group_size = 1, sectors = 1;
  std::string twins = "none";
  std::uint64_t errors_seed = 1;
  int subbin_nodes = 8;
  bool allow_outside_center = false;
  // Covariance.
  std::string covariance;
  std::vector<double> richness_bin;
  std::string variant = "paper";
  // Fit.
  FitModelOptions fit{"galaxies"};
  std::string format = "text";
  bool local = false;
  // Outputs.
  std::string output;
  std::string chain_out;
  std::string profile_format = "auto";
  bool overwrite = false;
};

void run_fit_catalog(const CatalogFitCliOptions& o, const GlobalOptions& global) {
  fit::ProfileFitRequest r;
  o.fit.apply(r);
  fit::check_fit_settings(r);
  if (!o.richness_bin.empty() && o.richness_bin.size() != 2)
    core::fail(ErrorCode::kInvalidArgument, "--richness-bin needs two comma-separated values (LO,HI)");
  std::vector<std::string> inputs = o.catalogues;
  if (!o.covariance.empty()) inputs.push_back(o.covariance);
  o.fit.check_chain_out(o.chain_out, o.local || !remote::server_named(global.remote), o.overwrite, inputs);
  if (!o.chain_out.empty() && !o.output.empty()) io::check_outputs_distinct({o.chain_out, o.output, o.output + ".model"});

  analysis::ProfileRequest q;
  q.catalogues = o.catalogues;
  q.center = o.center_radec.empty()
                 ? analysis::parse_lens_center(o.center)
                 : analysis::lens_center_from_radec(o.catalogues, wcs::parse_radec(o.center_radec, "--center-radec"));
  q.bins = o.bins;
  q.bins_unit = o.bins_unit;
  q.z_lens = o.fit.z_lens;
  q.cosmology = o.fit.cosmology, q.constants = o.fit.constants;
  q.pixel_scale = o.pixel_scale;
  q.errors = o.errors;
  q.group_size = o.group_size, q.sectors = o.sectors;
  q.twins = o.twins;
  q.seed = o.errors_seed;
  q.subbin_nodes = o.subbin_nodes;
  q.allow_outside_center = o.allow_outside_center;
  analysis::ProfileRun run = analysis::prepare_profile(q);
  analysis::ProfileOutputs out;
  if (!o.output.empty()) {
    out.profile = o.output;
    out.model = o.output + ".model";
    out.table = analysis::profile_table_options(q, o.output, o.profile_format, "anacal", "arcsec");
    out.overwrite = o.overwrite;
    // Neither output may replace a catalogue it is computed from.
    for (const auto& path : {out.profile, out.model}) io::check_output_not_input(path, o.catalogues);
    analysis::check_profile_outputs(run, out);
  }
  analysis::compute_profile(run);

  // The profile as `fit profile` reads it back from the file (the numbers round-trip exactly).
  std::string cats;
  for (const auto& c : o.catalogues) cats += (cats.empty() ? "" : ", ") + c;
  r.profile_label = o.output.empty() ? "profile of " + cats : o.output;
  r.data.source = r.profile_label;
  for (const analysis::ProfileBin& b : run.profile.bins) {
    r.data.theta_lo.push_back(b.theta_lo);
    r.data.theta_hi.push_back(b.theta_hi);
    r.data.g_t.push_back(b.g_t);
    r.data.sigma.push_back(b.g_t_err);
  }
  const std::size_t bins_all = r.data.g_t.size();
  const std::vector<std::size_t> dropped = fit::drop_empty_bins(r.data);
  if (!dropped.empty()) {
    note(global, "fit catalog: " + analysis::empty_bins_warning(run));
  }
  const std::size_t nbins = r.data.g_t.size();
  const bool resampled = run.errors.method == analysis::ErrorMethod::kJackknife ||
                         run.errors.method == analysis::ErrorMethod::kBootstrap;
  std::string covariance_source;
  double hartlap = 1;
  if (!o.covariance.empty()) {
    r.data.covariance = fit::covariance_for_kept_bins(fit::read_covariance_csv(o.covariance, dropped.empty() ? bins_all : 0),
                                                      bins_all, dropped, o.covariance);
    fit::validate_covariance(r.data.covariance, o.covariance);
    r.covariance_label = o.covariance;
    covariance_source = "file " + o.covariance;
  } else if (!o.richness_bin.empty()) {
    cov::CovarianceRequest c;
    c.richness_lo = o.richness_bin[0], c.richness_hi = o.richness_bin[1];
    std::string edges;
    for (double e : run.bins.edges()) edges += (edges.empty() ? "" : ",") + core::format_shortest(e);
    c.bins = "edges:" + edges;  // the profile's bins in arcsec, exactly
    c.z_source = o.fit.z_source;
    c.variant = o.variant;
    c.threads = o.fit.threads;
    double n_clusters = 0;
    if (o.local || !remote::server_named(global.remote)) {
      const cov::CovarianceResult cr = cov::run_covariance(c);
      r.data.covariance = cr.total;
      n_clusters = cr.n_clusters;
    } else {
      const v1::CovarianceResponse cr = covariance_remote(c, global);
      r.data.covariance = repeated::to_vector(cr.matrix());
      n_clusters = cr.n_clusters();
    }
    r.data.covariance = fit::covariance_for_kept_bins(std::move(r.data.covariance), bins_all, dropped, "the richness-bin covariance");
    fit::validate_covariance(r.data.covariance, "the richness-bin covariance");
    r.covariance_label = "richness bin " + core::format_shortest(c.richness_lo) + "," + core::format_shortest(c.richness_hi);
    covariance_source = "Gaussian covariance of richness bin [" + core::format_shortest(c.richness_lo) + ", " +
                        core::format_shortest(c.richness_hi) + ") (" + o.variant + ", z_source " + core::format_shortest(o.fit.z_source) +
                        ", N_cl " + core::format_shortest(n_clusters) + ")";
  } else if (resampled) {
    // K units estimate the covariance with K - 1 degrees of freedom: its inverse is corrected by
    // the Hartlap factor, which also refuses K <= bins + 2 (K <= bins is singular).
    const std::size_t units = run.parts.size();
    const std::string what = "the profile's " + analysis::to_string(run.errors.method) + " covariance";
    r.data.covariance = fit::covariance_for_kept_bins(run.profile.cov_t, bins_all, dropped, what);
    try {
      hartlap = fit::apply_hartlap_correction(r, units, what);
    } catch (const core::Error& e) {
      core::fail(e.code(), std::string(e.what()) + ": use more catalogues or --sectors, or give --covariance or --richness-bin");
    }
    r.data.source = r.profile_label + " (its " + analysis::to_string(run.errors.method) + " covariance over " +
                    std::to_string(units) + " units)";
    r.covariance_label = "profile " + analysis::to_string(run.errors.method);
    covariance_source = "the profile's own " + analysis::to_string(run.errors.method) + " covariance (" +
                        std::to_string(units) + " units, divided by the Hartlap factor " + core::format_shortest(hartlap) + ")";
  } else {
    covariance_source = "none: the profile's " + analysis::to_string(run.errors.method) +
                        " sigma per bin (one resampling unit; use --sectors or more catalogues for a jackknife)";
  }
  if (o.fit.model == "galaxies") {
    r.galaxy_model = analysis::galaxy_model(run);
    r.galaxy_model_label = o.output.empty() ? "the catalogues' model" : out.model;
  }
  if (!o.output.empty()) analysis::write_profile_outputs(run, out);

  note(global, "fit catalog: " + std::to_string(nbins) + " bins, " + std::to_string(run.binned) + " of " +
                   std::to_string(run.rows) + " sources in bins, " + std::to_string(run.parts.size()) +
                   " unit(s); covariance: " + covariance_source);
  fit::ReportNotes notes = {{"covariance_source", covariance_source},
                            {"catalogues", cats},
                            {"center", o.center_radec.empty() ? o.center : "radec " + o.center_radec},
                            {"profile_errors", analysis::to_string(run.errors.method)}};
  if (hartlap != 1) notes.emplace_back("hartlap_factor", core::format_shortest(hartlap));
  if (!dropped.empty()) {
    std::string list;
    for (std::size_t b : dropped) list += (list.empty() ? "" : ",") + std::to_string(b);
    notes.emplace_back("empty_bins_left_out", list);
  }
  if (!o.local && remote::server_named(global.remote)) {  // the profile is built here from the local catalogues; anacald fits it
    const v1::FitProfileResponse resp = fit_profile_remote(r, global, notes);
    std::cout << (o.format == "json" ? resp.json() : resp.text());
    if (!resp.usable()) note(global, "fit catalog: the fit is not usable: " + resp.message());
    return;
  }
  const fit::FitSummary s = fit::run_profile_fit(r);
  if (!o.chain_out.empty()) {
    fit::write_chain_fits(o.chain_out, s, o.overwrite);
    note(global, "fit catalog: chain (" + std::to_string(s.chain.kept_steps) + " steps x " + std::to_string(s.chain.walkers) +
                     " walkers) -> " + o.chain_out);
  }
  std::cout << (o.format == "json" ? fit::fit_summary_json(s, r, notes) : fit::fit_summary_text(s, notes));
  if (!s.usable) note(global, "fit catalog: the fit is not usable: " + s.message);
}

}  // namespace

void add_fit_catalog(CLI::App& fit, const GlobalOptions& global) {
  auto o = std::make_shared<CatalogFitCliOptions>();
  CLI::App* cmd = fit.add_subcommand("catalog", "Profile + covariance + NFW fit of FPFS catalogues in one step");
  cmd->add_option("catalogues", o->catalogues, "FPFS catalogues (FITS or ECSV) from anacal-cli measure, stacked")
      ->required()
      ->check(CLI::ExistingFile);
  // Exactly one of the two centres (a usage error otherwise, as the required --center was).
  CLI::Option_group* centre = cmd->add_option_group("lens centre", "--center X,Y or --center-radec RA,DEC");
  centre->add_option("--center", o->center, "Lens centre X,Y in pixels (0-based, x = column)");
  centre->add_option("--center-radec", o->center_radec,
                     "Lens centre RA,DEC in degrees (ICRS), converted to pixels with the image WCS in the catalogue headers");
  centre->require_option(1);
  o->fit.add_redshifts(*cmd);
  cmd->add_option("--bins", o->bins, "linear:LO:HI:N, log:LO:HI:N or edges:A,B,C,...")->capture_default_str();
  cmd->add_option("--bins-unit", o->bins_unit, "Unit of the bin edges: arcsec or mpc (physical at z-lens)")
      ->check(CLI::IsMember({"arcsec", "mpc"}))
      ->capture_default_str();
  cmd->add_option("--pixel-scale", o->pixel_scale, "Arcsec per pixel (default: the catalogue's PIXSCALE)")
      ->check(number_rule("--pixel-scale", config::NumberRule::kPositive));  // a given 0 is refused, not "the header"
  cmd->add_option("--errors", o->errors,
                  "Profile errors: auto (jackknife for >= 2 units, else shape), shape, jackknife or bootstrap:N")
      ->capture_default_str();
  cmd->add_option("--errors-seed", o->errors_seed, "Bootstrap seed of the profile errors")->capture_default_str();
  cmd->add_option("--group-size", o->group_size, "Consecutive catalogues per jackknife unit (2 keeps 90-degree pairs)")
      ->check(number_rule("--group-size", 1, 1000000))
      ->capture_default_str();
  cmd->add_option("--sectors", o->sectors, "Azimuthal sectors per unit (jackknife within one catalogue)")
      ->check(number_rule("--sectors", 1, 100000))
      ->capture_default_str();
  cmd->add_option("--twins", o->twins, "Catalogues are twin pairs (rotation 0, 1), each pair in one unit: scene = positions and shapes turned by 90 deg (sectors turned with them), shape = shapes turned in place")
      ->check(CLI::IsMember({"none", "scene", "shape"}))
      ->capture_default_str();
  cmd->add_option("--subbin-nodes", o->subbin_nodes, "Forward-model nodes per sub-bin")
      ->check(number_rule("--subbin-nodes", 1, 32))
      ->capture_default_str();
  cmd->add_flag("--allow-outside-center", o->allow_outside_center, "Accept a centre outside the image");
  auto* cov_file = cmd->add_option("--covariance", o->covariance, "N x N covariance CSV of g_t")->check(CLI::ExistingFile);
  auto* richness = cmd->add_option("--richness-bin", o->richness_bin,
                                   "Use the Gaussian covariance of this richness bin (as `anacal-cli covariance`)")
                       ->delimiter(',')
                       ->type_name("LO,HI");
  cov_file->excludes(richness);
  cmd->add_option("--variant", o->variant, "Covariance variant for --richness-bin: paper or codelike")
      ->check(CLI::IsMember({"paper", "codelike"}))
      ->capture_default_str();
  o->fit.add_concentration(*cmd);
  o->fit.add_model(*cmd, "Forward model: galaxies (response-weighted, from the catalogues) or area-average");
  o->fit.add_scale_cut(*cmd);
  o->fit.add_sampler(*cmd);
  o->fit.add_run(*cmd);
  cmd->add_option("--format", o->format, "Output format")->check(CLI::IsMember({"text", "json"}))->capture_default_str();
  cmd->add_option("-o,--output", o->output, "Also write the profile (.ecsv = ECSV, else CSV; and PROFILE.model)");
  cmd->add_option("--profile-format", o->profile_format,
                  "Format of the -o profile: auto (.ecsv = ECSV, else CSV), csv, commented-csv or ecsv (as profile --format)")
      ->check(CLI::IsMember({"auto", "csv", "commented-csv", "ecsv"}))
      ->capture_default_str();
  cmd->add_option("--chain-out", o->chain_out,
                  "Write the MCMC chain as a FITS table (step, walker, log10_mass, concentration, log_prob; "
                  "needs the fit in this process and the MCMC)");
  cmd->add_flag("--overwrite", o->overwrite, "Replace existing outputs");
  cmd->add_flag("--local", o->local, "Fit in this process (the default unless --server or ANACAL_SERVER names an anacald)");
  cmd->callback([o, &global] { run_fit_catalog(*o, global); });
}

}  // namespace anacal::cli
