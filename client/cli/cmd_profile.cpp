// `anacal-cli profile CAT.fits [CAT2.fits ...] --center X,Y -o profile.csv`: the binned tangential
// shear profile of FPFS catalogues about a lens centre (core/analysis), with the response of each
// bin, errors from shape noise, a delete-one-catalogue jackknife or a bootstrap over catalogues,
// the forward-model nodes beside it (PROFILE.model) and optionally the covariance of g_t.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "anacal/analysis/profile_run.h"
#include "anacal/analysis/sky_center.h"
#include "anacal/core/error.h"
#include "anacal/io/atomic_file.h"
#include "anacal/pipeline/measure.h"
#include "commands.h"
#include "settings_options.h"

namespace anacal::cli {
namespace {


struct ProfileOptions {
  std::vector<std::string> catalogues;
  std::string center;
  std::string center_radec;  // alternative to center: converted with the catalogues' WCS
  std::string bins = "linear:15:495:15";
  std::string bins_unit = "arcsec";
  double z_lens = 0;
  std::string cosmology = "planck18";
  std::string constants = "lenstronomy";
  double pixel_scale = 0;
  std::string errors = "auto";
  int group_size = 1;
  int sectors = 1;
  std::string twins = "none";
  std::uint64_t seed = 1;
  std::string covariance_out;
  std::vector<std::string> sums_in;
  std::string sums_out;
  bool bins_given = false;
  std::string model_out;
  bool no_model = false;
  int subbin_nodes = 8;
  bool allow_outside_center = false;
  std::string output;
  std::string format = "auto";
  std::string style = "anacal";
  std::string radius_unit = "arcsec";
  bool overwrite = false;
};

void run_profile(const GlobalOptions& global, const ProfileOptions& o) {
  for (const auto& path : o.catalogues) pipeline::check_fits_input(path, "catalogue");  // no FIFO, not truncated
  analysis::ProfileRequest q;
  q.catalogues = o.catalogues;
  if (!o.center.empty()) q.center = analysis::parse_lens_center(o.center);
  if (!o.center_radec.empty())
    q.center = analysis::lens_center_from_radec(o.catalogues, wcs::parse_radec(o.center_radec, "--center-radec"));
  q.bins = o.bins;
  q.bins_given = o.bins_given;
  q.bins_unit = o.bins_unit;
  q.z_lens = o.z_lens;
  q.cosmology = o.cosmology;
  q.constants = o.constants;
  q.pixel_scale = o.pixel_scale;
  q.errors = o.errors;
  q.group_size = o.group_size;
  q.sectors = o.sectors;
  q.twins = o.twins;
  q.seed = o.seed;
  q.sums_files = o.sums_in;
  q.subbin_nodes = o.subbin_nodes;
  q.allow_outside_center = o.allow_outside_center;
  analysis::ProfileRun run = analysis::prepare_profile(q);
  analysis::ProfileOutputs out;
  out.profile = o.output;
  out.table = analysis::profile_table_options(run.request, o.output, o.format, o.style, o.radius_unit);
  out.model = o.no_model ? "" : (o.model_out.empty() ? o.output + ".model" : o.model_out);
  out.covariance = o.covariance_out;
  out.sums = o.sums_out;
  out.overwrite = o.overwrite;
  // Before any catalogue is read: no output may replace an input or another output.
  std::vector<std::string> inputs = o.catalogues;
  inputs.insert(inputs.end(), o.sums_in.begin(), o.sums_in.end());
  const std::vector<std::string> outputs = {out.profile, out.model, out.covariance, out.sums};
  for (const auto& path : outputs) io::check_output_not_input(path, inputs);
  io::check_outputs_distinct(outputs);
  analysis::check_profile_outputs(run, out);
  analysis::compute_profile(run);
  if (const std::string w = analysis::empty_bins_warning(run); !w.empty()) note(global, "warning: " + w);
  analysis::write_profile_outputs(run, out);
  note(global, "profile: " + std::to_string(run.bins.size()) + " bins, " + std::to_string(run.binned) + " of " +
                   std::to_string(run.rows) + " sources in bins, " + std::to_string(o.catalogues.size()) +
                   " catalogue(s) in " + std::to_string(run.parts.size()) + " unit(s), " +
                   analysis::to_string(run.errors.method) + " errors -> " + o.output);
}

}  // namespace

void register_profile(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<ProfileOptions>();
  CLI::App* cmd = app.add_subcommand("profile", "Tangential shear profile of FPFS catalogues about a lens centre");
  cmd->add_option("catalogues", o->catalogues, "FPFS catalogues (FITS or ECSV) from anacal-cli measure, stacked")
      ->check(CLI::ExistingFile);
  auto* center = cmd->add_option("--center", o->center,
                                 "Lens centre X,Y in pixels (0-based, x = column; this or --center-radec with catalogues)");
  cmd->add_option("--center-radec", o->center_radec,
                  "Lens centre RA,DEC in degrees (ICRS), converted to pixels with the image WCS in the catalogue headers")
      ->excludes(center);
  CLI::Option* bins = cmd->add_option("--bins", o->bins, "linear:LO:HI:N, log:LO:HI:N or edges:A,B,C,...")
                          ->capture_default_str();
  cmd->add_option("--sums", o->sums_in, "Add the exact per-unit sums of earlier runs (--sums-out files; repeatable)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--sums-out", o->sums_out, "Write the exact per-unit sums, to stack with later runs");
  cmd->add_option("--bins-unit", o->bins_unit, "Unit of the bin edges: arcsec or mpc (physical, needs --z-lens)")
      ->check(CLI::IsMember({"arcsec", "mpc"}))
      ->capture_default_str();
  cmd->add_option("--z-lens", o->z_lens, "Lens redshift (for Mpc bins; recorded)")
      ->check(number_rule("--z-lens", config::NumberRule::kPositive));
  cmd->add_option("--cosmology", o->cosmology, "Cosmology for Mpc bins")->capture_default_str();
  cmd->add_option("--constants", o->constants, "Constants for Mpc bins: lenstronomy or codata")
      ->check(CLI::IsMember({"codata", "codata2018", "astropy", "lenstronomy"}))
      ->capture_default_str();
  // Not given = the catalogue's PIXSCALE; a given 0 is an error (number_rule), not "the header".
  cmd->add_option("--pixel-scale", o->pixel_scale, "Arcsec per pixel, > 0 (default: the catalogue's PIXSCALE)")
      ->check(number_rule("--pixel-scale", config::NumberRule::kPositive));
  cmd->add_option("--errors", o->errors,
                  "auto (jackknife for >= 2 catalogues, else shape), none, shape, jackknife or bootstrap:N")
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Bootstrap seed")->capture_default_str();
  cmd->add_option("--group-size", o->group_size,
                  "Consecutive catalogues per jackknife/bootstrap unit (2 keeps 90-degree pairs together)")
      ->check(number_rule("--group-size", 1, 1000000))
      ->capture_default_str();
  cmd->add_option("--sectors", o->sectors,
                  "Split every unit into N azimuthal sectors about the centre (jackknife within one catalogue)")
      ->check(number_rule("--sectors", 1, 100000))
      ->capture_default_str();
  cmd->add_option("--twins", o->twins, "Catalogues are twin pairs (rotation 0, 1), each pair in one unit: scene = positions and shapes turned by 90 deg (sectors turned with them), shape = shapes turned in place")
      ->check(CLI::IsMember({"none", "scene", "shape"}))
      ->capture_default_str();
  cmd->add_option("--covariance-out", o->covariance_out, "Write the N x N covariance of g_t (jackknife/bootstrap) as CSV");
  cmd->add_option("--model-out", o->model_out, "Forward-model node file (default OUTPUT.model)");
  cmd->add_flag("--no-model", o->no_model, "Do not write the forward-model node file");
  cmd->add_option("--subbin-nodes", o->subbin_nodes, "Forward-model nodes per sub-bin")
      ->check(number_rule("--subbin-nodes", 1, 32))
      ->capture_default_str();
  cmd->add_flag("--allow-outside-center", o->allow_outside_center, "Accept a centre outside the image");
  cmd->add_option("--format", o->format,
                  "Profile table: auto (from the extension: .ecsv = ECSV with units, else CSV), csv (one header "
                  "line, no comments: astropy ascii.csv, pandas), commented-csv (metadata as '# key: value' lines "
                  "first) or ecsv")
      ->check(CLI::IsMember({"auto", "csv", "commented-csv", "ecsv"}))
      ->capture_default_str();
  cmd->add_option("--style", o->style,
                  "Column names: anacal (theta_lo,theta_hi,theta_mean,g_t,...) or clmm (radius_min,radius,"
                  "radius_max,gt,gt_err,gx,gx_err,n_src, then ours)")
      ->check(CLI::IsMember({"anacal", "clmm"}))
      ->capture_default_str();
  cmd->add_option("--radius-unit", o->radius_unit,
                  "Unit of the radius columns: arcsec or mpc (physical, needs --z-lens; anacal style names them "
                  "r_lo,r_hi,r_mean)")
      ->check(CLI::IsMember({"arcsec", "mpc"}))
      ->capture_default_str();
  cmd->add_option("-o,--output", o->output, "Profile table (.csv or .ecsv, see --format)")->required()->each([](const std::string& v) {
    if (v.empty()) core::fail(core::ErrorCode::kInvalidArgument, "-o/--output: empty path (give a file name)");
  });
  cmd->add_flag("--overwrite", o->overwrite, "Replace existing outputs");
  cmd->callback([o, &global, bins] {
    o->bins_given = bins->count() > 0;
    run_profile(global, *o);
  });
}

}  // namespace anacal::cli
