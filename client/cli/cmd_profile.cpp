// `anacal-cli profile CAT.fits [CAT2.fits ...] --center X,Y -o profile.csv`: the binned tangential
// shear profile of FPFS catalogues about a lens centre (core/analysis), with the response of each
// bin, errors from shape noise, a delete-one-catalogue jackknife or a bootstrap over catalogues,
// the forward-model nodes beside it (PROFILE.model) and optionally the covariance of g_t.
#include <charconv>
#include <cmath>
#include <filesystem>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "anacal/analysis/model.h"
#include "anacal/analysis/profile.h"
#include "anacal/analysis/profile_io.h"
#include "anacal/core/error.h"
#include "anacal/core/version.h"
#include "anacal/cosmology/constants.h"
#include "anacal/cosmology/cosmology.h"
#include "anacal/io/table.h"
#include "commands.h"

namespace anacal::cli {
namespace {

using core::ErrorCode;

struct ProfileOptions {
  std::vector<std::string> catalogues;
  std::string center;
  std::string bins = "linear:15:495:15";
  std::string bins_unit = "arcsec";
  double z_lens = 0;
  std::string cosmology = "planck18";
  std::string constants = "lenstronomy";
  double pixel_scale = 0;
  std::string errors = "auto";
  int group_size = 1;
  int sectors = 1;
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
  bool overwrite = false;
};

// The shortest text that reads back to the same double.
std::string full(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

analysis::LensCenter parse_center(const std::string& text) {
  const std::size_t comma = text.find(',');
  analysis::LensCenter c;
  auto number = [&](std::string_view s, double& v) {
    const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    return !s.empty() && ec == std::errc() && p == s.data() + s.size() && std::isfinite(v);
  };
  if (comma == std::string::npos || !number(std::string_view(text).substr(0, comma), c.x) ||
      !number(std::string_view(text).substr(comma + 1), c.y))
    core::fail(ErrorCode::kInvalidArgument, "--center '" + text + "': expected X,Y in pixels (finite numbers)");
  return c;
}

void run_profile(const GlobalOptions& global, const ProfileOptions& o) {
  if (o.catalogues.empty() && o.sums_in.empty())
    core::fail(ErrorCode::kInvalidArgument, "profile needs catalogues or --sums files");
  if (!o.catalogues.empty() && o.center.empty())
    core::fail(ErrorCode::kInvalidArgument, "--center X,Y is required with catalogues");
  const analysis::LensCenter center = o.center.empty() ? analysis::LensCenter{} : parse_center(o.center);
  const analysis::BinUnit unit = analysis::parse_bin_unit(o.bins_unit);
  const analysis::BinSpec spec = analysis::BinSpec::parse(o.bins);
  const bool have_z = o.z_lens != 0;
  if (have_z && (!std::isfinite(o.z_lens) || o.z_lens <= 0))
    core::fail(ErrorCode::kInvalidArgument, "--z-lens must be finite and > 0 (got " + full(o.z_lens) + ")");
  if (unit == analysis::BinUnit::kMpc && !have_z)
    core::fail(ErrorCode::kInvalidArgument, "--bins-unit mpc needs --z-lens to convert the edges to arcsec");
  const cosmology::Cosmology cosmo = cosmology::Cosmology::named(o.cosmology);
  const cosmology::ConstantSet constants = cosmology::parse_constant_set(o.constants, "--constants");
  analysis::RadialBins bins = analysis::RadialBins::from_spec(
      spec, unit, have_z ? std::optional<double>(o.z_lens) : std::nullopt, cosmo, constants);
  analysis::ModelGridOptions grid;
  grid.nodes_per_subbin = o.subbin_nodes;
  std::vector<analysis::SumsFile> sums_files;
  for (const std::string& path : o.sums_in) sums_files.push_back(analysis::read_sums_file(path));
  if (o.catalogues.empty() && !o.bins_given) {  // a pure merge takes its bins from the files
    bins = sums_files.front().units.front().bins();
    grid = sums_files.front().units.front().grid().options();
  }
  std::size_t file_units = 0;
  for (std::size_t f = 0; f < sums_files.size(); ++f)
    for (const analysis::ProfileSums& u : sums_files[f].units) {
      ++file_units;
      if (!(u.bins() == bins) || !(u.grid().options() == grid))
        core::fail(ErrorCode::kInvalidArgument, o.sums_in[f] + ": its bins or model grid differ from this run's (" +
                                                    spec.text + ", " + std::to_string(grid.nodes_per_subbin) +
                                                    " nodes per sub-bin)");
    }
  std::optional<double> pixel_scale;
  if (o.pixel_scale != 0) {
    if (!std::isfinite(o.pixel_scale) || o.pixel_scale <= 0)
      core::fail(ErrorCode::kInvalidArgument, "--pixel-scale must be finite and > 0 (got " + full(o.pixel_scale) + ")");
    pixel_scale = o.pixel_scale;
  }
  if (o.catalogues.size() % static_cast<std::size_t>(o.group_size) != 0)
    core::fail(ErrorCode::kInvalidArgument, "--group-size " + std::to_string(o.group_size) + " does not divide the " +
                                                std::to_string(o.catalogues.size()) + " catalogues");
  const std::size_t units =
      o.catalogues.size() / static_cast<std::size_t>(o.group_size) * static_cast<std::size_t>(o.sectors) + file_units;
  const std::string errors_text = o.errors == "auto" ? (units > 1 ? "jackknife" : "shape") : o.errors;
  const analysis::ErrorOptions errors = analysis::ErrorOptions::parse(errors_text, o.seed);
  if (!o.covariance_out.empty() && errors.method != analysis::ErrorMethod::kJackknife &&
      errors.method != analysis::ErrorMethod::kBootstrap)
    core::fail(ErrorCode::kInvalidArgument, "--covariance-out needs --errors jackknife or bootstrap:N (got " + errors_text + ")");
  const std::string model_path = o.no_model ? "" : (o.model_out.empty() ? o.output + ".model" : o.model_out);

  // Refuse before any work if an output exists: all files appear, or none.
  for (const std::string& path : {o.output, model_path, o.covariance_out, o.sums_out})
    if (!path.empty() && !o.overwrite && std::filesystem::exists(path))
      core::fail(ErrorCode::kAlreadyExists, path + " exists (use --overwrite to replace it)");

  // One resampling unit per group of consecutive catalogues (e.g. 2 for a 90° pair) and
  // azimuthal sector: unit (g, k) sums sector k of every catalogue of group g.
  std::vector<analysis::ProfileSums> parts;
  std::vector<std::string> names;
  std::set<double> scales;
  std::int64_t rows = 0, outside = 0;
  const auto group = static_cast<std::size_t>(o.group_size), nsec = static_cast<std::size_t>(o.sectors);
  for (std::size_t i = 0; i < o.catalogues.size(); ++i) {
    const std::string& path = o.catalogues[i];
    const analysis::SourceColumns src =
        analysis::SourceColumns::from_table(io::read_fits_table(path), path, pixel_scale);
    scales.insert(src.pixel_scale);
    rows += static_cast<std::int64_t>(src.size());
    std::vector<analysis::ProfileSums> sums =
        analysis::catalogue_sector_sums(src, center, bins, o.sectors, grid, o.allow_outside_center);
    for (std::size_t k = 0; k < nsec; ++k) {
      outside += sums[k].outside();
      if (i % group == 0) {
        parts.push_back(std::move(sums[k]));
        names.push_back(std::filesystem::path(path).filename().string() + (group > 1 ? "+" : "") +
                        (nsec > 1 ? "#sector" + std::to_string(k) : ""));
      } else {
        parts[(i / group) * nsec + k] += sums[k];
      }
    }
  }
  for (std::size_t f = 0; f < sums_files.size(); ++f)
    for (std::size_t u = 0; u < sums_files[f].units.size(); ++u) {
      parts.push_back(sums_files[f].units[u]);
      names.push_back(sums_files[f].names[u]);
      outside += parts.back().outside();
    }
  const analysis::Profile profile = analysis::estimate_profile(parts, errors);
  const analysis::ProfileSums all = analysis::total(parts);

  analysis::Metadata meta;
  meta.emplace_back("anacal_version", core::product_version() + " (git " + core::git_revision() + ")");
  if (!o.catalogues.empty()) {
    meta.emplace_back("center_x", full(center.x));
    meta.emplace_back("center_y", full(center.y));
    meta.emplace_back("center_unit", "pixel (0-based, x = column)");
  }
  if (have_z) meta.emplace_back("z_lens", full(o.z_lens));
  meta.emplace_back("bins", o.catalogues.empty() && !o.bins_given ? "from the sums files" : spec.text);
  meta.emplace_back("bins_unit", o.bins_unit);
  if (unit == analysis::BinUnit::kMpc)
    meta.emplace_back("bins_conversion", o.cosmology + ", " + std::string(cosmology::to_string(constants)) + " constants");
  std::string edges, scale_list, cats;
  for (double e : bins.edges()) edges += (edges.empty() ? "" : ",") + full(e);
  for (double s : scales) scale_list += (scale_list.empty() ? "" : ",") + full(s);
  for (const auto& c : o.catalogues) cats += (cats.empty() ? "" : ", ") + std::filesystem::path(c).filename().string();
  meta.emplace_back("edges_arcsec", edges);
  meta.emplace_back("pixel_scale", scale_list);
  meta.emplace_back("pixel_scale_source", pixel_scale ? "--pixel-scale" : "catalogue PIXSCALE");
  meta.emplace_back("catalogues", cats);
  meta.emplace_back("num_catalogues", std::to_string(o.catalogues.size()));
  meta.emplace_back("group_size", std::to_string(o.group_size));
  meta.emplace_back("sectors", std::to_string(o.sectors));
  if (!o.sums_in.empty()) {
    std::string files;
    for (const auto& f : o.sums_in) files += (files.empty() ? "" : ", ") + std::filesystem::path(f).filename().string();
    meta.emplace_back("sums_files", files);
  }
  meta.emplace_back("rows", std::to_string(rows));
  meta.emplace_back("rows_outside_bins", std::to_string(outside));
  meta.emplace_back("conventions", "phi = atan2(y - Y, x - X); e_T = -(e1 cos2phi + e2 sin2phi) of w e; "
                                   "R_T = R11 cos^2 2phi + R22 sin^2 2phi");
  if (!model_path.empty()) meta.emplace_back("model", std::filesystem::path(model_path).filename().string());
  if (!o.covariance_out.empty())
    meta.emplace_back("covariance", std::filesystem::path(o.covariance_out).filename().string());

  // Sums, model and covariance first, the profile (which names them) last.
  if (!o.sums_out.empty()) {
    analysis::Metadata sm;
    for (const auto& kv : meta)
      if (kv.first != "model" && kv.first != "covariance" && kv.first != "edges_arcsec") sm.push_back(kv);
    analysis::write_sums_file(o.sums_out, parts, names, sm, o.overwrite);
  }
  // Model and covariance, then the profile.
  if (!model_path.empty()) {
    analysis::Metadata mm = {{"profile", std::filesystem::path(o.output).filename().string()},
                             {"nodes_per_subbin", std::to_string(grid.nodes_per_subbin)},
                             {"max_subbin_ratio", full(grid.max_subbin_ratio)}};
    analysis::write_model_csv(model_path, analysis::ProfileModel::from_sums(all), mm, o.overwrite);
  }
  if (!o.covariance_out.empty()) {
    analysis::Metadata cm = {{"profile", std::filesystem::path(o.output).filename().string()},
                             {"error_method", analysis::to_string(errors.method)},
                             {"resampling_units", std::to_string(parts.size())}};
    if (errors.method == analysis::ErrorMethod::kBootstrap) {
      cm.emplace_back("bootstrap_samples", std::to_string(errors.bootstrap_samples));
      cm.emplace_back("bootstrap_seed", std::to_string(errors.seed));
    }
    analysis::write_covariance_csv(o.covariance_out, {bins.size(), profile.cov_t}, cm, o.overwrite);
  }
  analysis::write_profile_csv(o.output, profile, meta, o.overwrite);

  std::int64_t binned = 0;
  for (const auto& b : profile.bins) binned += b.n_sources;
  note(global, "profile: " + std::to_string(bins.size()) + " bins, " + std::to_string(binned) + " of " +
                   std::to_string(rows) + " sources in bins, " + std::to_string(o.catalogues.size()) + " catalogue(s) in " +
                   std::to_string(parts.size()) + " unit(s), " +
                   analysis::to_string(errors.method) + " errors -> " + o.output);
}

}  // namespace

void register_profile(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<ProfileOptions>();
  CLI::App* cmd = app.add_subcommand("profile", "Tangential shear profile of FPFS catalogues about a lens centre");
  cmd->add_option("catalogues", o->catalogues, "FPFS catalogues (FITS) from anacal-cli measure, stacked")
      ->check(CLI::ExistingFile);
  cmd->add_option("--center", o->center, "Lens centre X,Y in pixels (0-based, x = column; required with catalogues)");
  CLI::Option* bins = cmd->add_option("--bins", o->bins, "linear:LO:HI:N, log:LO:HI:N or edges:A,B,C,...")
                          ->capture_default_str();
  cmd->add_option("--sums", o->sums_in, "Add the exact per-unit sums of earlier runs (--sums-out files; repeatable)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--sums-out", o->sums_out, "Write the exact per-unit sums, to stack with later runs");
  cmd->add_option("--bins-unit", o->bins_unit, "Unit of the bin edges: arcsec or mpc (physical, needs --z-lens)")
      ->check(CLI::IsMember({"arcsec", "mpc"}))
      ->capture_default_str();
  cmd->add_option("--z-lens", o->z_lens, "Lens redshift (for Mpc bins; recorded)");
  cmd->add_option("--cosmology", o->cosmology, "Cosmology for Mpc bins")->capture_default_str();
  cmd->add_option("--constants", o->constants, "Constants for Mpc bins: lenstronomy or codata")
      ->check(CLI::IsMember({"codata", "codata2018", "astropy", "lenstronomy"}))
      ->capture_default_str();
  cmd->add_option("--pixel-scale", o->pixel_scale, "Arcsec per pixel (default: the catalogue's PIXSCALE)");
  cmd->add_option("--errors", o->errors,
                  "auto (jackknife for >= 2 catalogues, else shape), none, shape, jackknife or bootstrap:N")
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Bootstrap seed")->capture_default_str();
  cmd->add_option("--group-size", o->group_size,
                  "Consecutive catalogues per jackknife/bootstrap unit (2 keeps 90-degree pairs together)")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd->add_option("--sectors", o->sectors,
                  "Split every unit into N azimuthal sectors about the centre (jackknife within one catalogue)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_option("--covariance-out", o->covariance_out, "Write the N x N covariance of g_t (jackknife/bootstrap) as CSV");
  cmd->add_option("--model-out", o->model_out, "Forward-model node file (default OUTPUT.model)");
  cmd->add_flag("--no-model", o->no_model, "Do not write the forward-model node file");
  cmd->add_option("--subbin-nodes", o->subbin_nodes, "Forward-model nodes per sub-bin")
      ->check(CLI::Range(1, 32))
      ->capture_default_str();
  cmd->add_flag("--allow-outside-center", o->allow_outside_center, "Accept a centre outside the image");
  cmd->add_option("-o,--output", o->output, "Profile CSV")->required();
  cmd->add_flag("--overwrite", o->overwrite, "Replace existing outputs");
  cmd->callback([o, &global, bins] {
    o->bins_given = bins->count() > 0;
    run_profile(global, *o);
  });
}

}  // namespace anacal::cli
