#include "anacal/analysis/profile_run.h"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <set>
#include <string>

#include "anacal/analysis/model.h"
#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/core/version.h"
#include "anacal/cosmology/constants.h"
#include "anacal/cosmology/cosmology.h"
#include "anacal/io/table.h"

namespace anacal::analysis {
namespace {

using core::ErrorCode;

// The shortest text that reads back to the same double.

std::string file_name(const std::string& path) { return std::filesystem::path(path).filename().string(); }

// "4,5": the empty bins of the profile.
std::string empty_list(const ProfileRun& run) {
  std::string list;
  for (std::size_t b : run.profile.empty_bins) list += (list.empty() ? "" : ",") + std::to_string(b);
  return list;
}

std::vector<std::size_t> filled_bins(const ProfileRun& run) {
  std::vector<std::size_t> keep;
  for (std::size_t b = 0; b < run.profile.bins.size(); ++b)
    if (run.profile.bins[b].n_sources > 0) keep.push_back(b);
  return keep;
}

}  // namespace

std::size_t ProfileRun::units() const {
  std::size_t file_units = 0;
  for (const SumsFile& f : sums_files) file_units += f.units.size();
  return request.catalogues.size() / static_cast<std::size_t>(request.group_size) *
             static_cast<std::size_t>(request.sectors) +
         file_units;
}

ProfileRun prepare_profile(const ProfileRequest& o) {
  ProfileRun run;
  run.request = o;
  if (o.catalogues.empty() && o.sums_files.empty())
    core::fail(ErrorCode::kInvalidArgument, "profile needs catalogues or --sums files");
  if (!o.catalogues.empty() && !o.center)
    core::fail(ErrorCode::kInvalidArgument, "--center X,Y is required with catalogues");
  const BinUnit unit = parse_bin_unit(o.bins_unit);
  const BinSpec spec = BinSpec::parse(o.bins);
  const bool have_z = o.z_lens != 0;
  if (have_z && (!std::isfinite(o.z_lens) || o.z_lens <= 0))
    core::fail(ErrorCode::kInvalidArgument, "--z-lens must be finite and > 0 (got " + core::format_shortest(o.z_lens) + ")");
  if (unit == BinUnit::kMpc && !have_z)
    core::fail(ErrorCode::kInvalidArgument, "--bins-unit mpc needs --z-lens to convert the edges to arcsec");
  const cosmology::Cosmology cosmo = cosmology::Cosmology::named(o.cosmology);
  const cosmology::ConstantSet constants = cosmology::parse_constant_set(o.constants, "--constants");
  run.bins = RadialBins::from_spec(spec, unit, have_z ? std::optional<double>(o.z_lens) : std::nullopt, cosmo, constants);
  run.grid.nodes_per_subbin = o.subbin_nodes;
  for (const std::string& path : o.sums_files) run.sums_files.push_back(read_sums_file(path));
  if (o.catalogues.empty() && !o.bins_given) {  // a pure merge takes its bins from the files
    run.bins = run.sums_files.front().units.front().bins();
    run.grid = run.sums_files.front().units.front().grid().options();
  }
  for (std::size_t f = 0; f < run.sums_files.size(); ++f)
    for (const ProfileSums& u : run.sums_files[f].units)
      if (!(u.bins() == run.bins) || !(u.grid().options() == run.grid))
        core::fail(ErrorCode::kInvalidArgument, o.sums_files[f] + ": its bins or model grid differ from this run's (" +
                                                    spec.text + ", " + std::to_string(run.grid.nodes_per_subbin) +
                                                    " nodes per sub-bin)");
  if (o.pixel_scale != 0 && (!std::isfinite(o.pixel_scale) || o.pixel_scale <= 0))
    core::fail(ErrorCode::kInvalidArgument, "--pixel-scale must be finite and > 0 (got " + core::format_shortest(o.pixel_scale) + ")");
  if (o.group_size < 1 || o.sectors < 1)
    core::fail(ErrorCode::kInvalidArgument, "--group-size and --sectors must be >= 1");
  if (o.twins != "none" && o.twins != "scene" && o.twins != "shape")
    core::fail(ErrorCode::kInvalidArgument, "--twins '" + o.twins + "': expected none, scene or shape");
  if (o.twins != "none") {
    if (o.catalogues.empty())
      core::fail(ErrorCode::kInvalidArgument, "--twins " + o.twins + " needs catalogues (rotation 0, rotation 1 pairs)");
    if (o.group_size % 2 != 0 && o.group_size != 1)
      core::fail(ErrorCode::kInvalidArgument, "--twins " + o.twins + " keeps each twin pair in one unit: --group-size " +
                                                  std::to_string(o.group_size) + " must be even (or 1, taken as 2)");
    if (o.catalogues.size() % 2 != 0)
      core::fail(ErrorCode::kInvalidArgument, "--twins " + o.twins + " takes the catalogues in pairs (rotation 0, " +
                                                  "rotation 1): got " + std::to_string(o.catalogues.size()) + " catalogues");
    if (o.group_size == 1) run.request.group_size = 2;
  }
  const ProfileRequest& q = run.request;
  if (q.catalogues.size() % static_cast<std::size_t>(q.group_size) != 0)
    core::fail(ErrorCode::kInvalidArgument, "--group-size " + std::to_string(q.group_size) + " does not divide the " +
                                                std::to_string(q.catalogues.size()) + " catalogues");
  run.errors_text = q.errors == "auto" ? (run.units() > 1 ? "jackknife" : "shape") : q.errors;
  run.errors = ErrorOptions::parse(run.errors_text, q.seed);
  return run;
}

void compute_profile(ProfileRun& run) {
  const ProfileRequest& o = run.request;
  const LensCenter center = o.center.value_or(LensCenter{});
  const std::optional<double> pixel_scale = o.pixel_scale != 0 ? std::optional<double>(o.pixel_scale) : std::nullopt;
  // One resampling unit per group of consecutive catalogues (e.g. 2 for a 90° pair) and
  // azimuthal sector: unit (g, k) sums sector k of every catalogue of group g. A scene twin's
  // sectors turn with its scene, so sector k holds the twins of the first member's sector k.
  run.parts.clear();
  run.names.clear();
  run.rows = run.outside = 0;
  std::set<double> scales;
  const auto group = static_cast<std::size_t>(o.group_size), nsec = static_cast<std::size_t>(o.sectors);
  for (std::size_t i = 0; i < o.catalogues.size(); ++i) {
    const std::string& path = o.catalogues[i];
    const SourceColumns src = SourceColumns::from_table(io::read_catalogue(path), path, pixel_scale);
    scales.insert(src.pixel_scale);
    run.rows += static_cast<std::int64_t>(src.size());
    const int quarter_turns = o.twins == "scene" && i % 2 == 1 ? 1 : 0;
    std::vector<ProfileSums> sums =
        catalogue_sector_sums(src, center, run.bins, o.sectors, run.grid, o.allow_outside_center, quarter_turns);
    for (std::size_t k = 0; k < nsec; ++k) {
      run.outside += sums[k].outside();
      if (i % group == 0) {
        run.parts.push_back(std::move(sums[k]));
        run.names.push_back(file_name(path) + (group > 1 ? "+" : "") + (nsec > 1 ? "#sector" + std::to_string(k) : ""));
      } else {
        run.parts[(i / group) * nsec + k] += sums[k];
      }
    }
  }
  for (const SumsFile& f : run.sums_files)
    for (std::size_t u = 0; u < f.units.size(); ++u) {
      run.parts.push_back(f.units[u]);
      run.names.push_back(f.names[u]);
      run.outside += run.parts.back().outside();
    }
  run.profile = estimate_profile(run.parts, run.errors);
  run.all = total(run.parts);
  run.binned = 0;
  for (const auto& b : run.profile.bins) run.binned += b.n_sources;

  Metadata& meta = run.meta;
  meta.clear();
  meta.emplace_back("anacal_version", core::product_version() + " (git " + core::git_revision() + ")");
  if (!o.catalogues.empty()) {
    meta.emplace_back("center_x", core::format_shortest(center.x));
    meta.emplace_back("center_y", core::format_shortest(center.y));
    meta.emplace_back("center_unit", "pixel (0-based, x = column)");
  }
  if (o.z_lens != 0) meta.emplace_back("z_lens", core::format_shortest(o.z_lens));
  meta.emplace_back("bins", o.catalogues.empty() && !o.bins_given ? "from the sums files" : BinSpec::parse(o.bins).text);
  meta.emplace_back("bins_unit", o.bins_unit);
  if (parse_bin_unit(o.bins_unit) == BinUnit::kMpc)
    meta.emplace_back("bins_conversion",
                      o.cosmology + ", " +
                          std::string(cosmology::to_string(cosmology::parse_constant_set(o.constants, "--constants"))) +
                          " constants");
  std::string edges, scale_list, cats;
  for (double e : run.bins.edges()) edges += (edges.empty() ? "" : ",") + core::format_shortest(e);
  for (double s : scales) scale_list += (scale_list.empty() ? "" : ",") + core::format_shortest(s);
  for (const auto& c : o.catalogues) cats += (cats.empty() ? "" : ", ") + file_name(c);
  meta.emplace_back("edges_arcsec", edges);
  meta.emplace_back("pixel_scale", scale_list);
  meta.emplace_back("pixel_scale_source", pixel_scale ? "--pixel-scale" : "catalogue PIXSCALE");
  meta.emplace_back("catalogues", cats);
  meta.emplace_back("num_catalogues", std::to_string(o.catalogues.size()));
  meta.emplace_back("group_size", std::to_string(o.group_size));
  meta.emplace_back("sectors", std::to_string(o.sectors));
  if (o.twins != "none")
    meta.emplace_back("twins", o.twins == "scene" ? "scene (pairs in one unit; the second's sectors turned by +90 deg)"
                                                  : "shape (pairs in one unit)");
  if (!o.sums_files.empty()) {
    std::string files;
    for (const auto& f : o.sums_files) files += (files.empty() ? "" : ", ") + file_name(f);
    meta.emplace_back("sums_files", files);
  }
  meta.emplace_back("rows", std::to_string(run.rows));
  meta.emplace_back("rows_outside_bins", std::to_string(run.outside));
  meta.emplace_back("conventions", "phi = atan2(y - Y, x - X); e_T = -(e1 cos2phi + e2 sin2phi) of w e; "
                                   "R_T = R11 cos^2 2phi + R22 sin^2 2phi");
}

ProfileRun run_profile(const ProfileRequest& request) {
  ProfileRun run = prepare_profile(request);
  compute_profile(run);
  return run;
}

ProfileModel galaxy_model(const ProfileRun& run) {
  // Through from_nodes, as read_model_csv builds it from the (exactly round-tripping) model file.
  const ProfileModel m = ProfileModel::from_sums(run.all, true);  // the bins with sources
  std::vector<double> lo, hi;
  std::vector<std::vector<ModelNode>> nodes;
  for (std::size_t b = 0; b < m.num_bins(); ++b) {
    lo.push_back(m.theta_lo(b));
    hi.push_back(m.theta_hi(b));
    nodes.push_back(m.nodes(b));
  }
  return ProfileModel::from_nodes(std::move(lo), std::move(hi), nodes, m.kind());
}

LensCenter parse_lens_center(std::string_view text) {
  const std::size_t comma = text.find(',');
  LensCenter c;
  auto number = [&](std::string_view s, double& v) {
    const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    return !s.empty() && ec == std::errc() && p == s.data() + s.size() && std::isfinite(v);
  };
  if (comma == std::string_view::npos || !number(text.substr(0, comma), c.x) || !number(text.substr(comma + 1), c.y))
    core::fail(ErrorCode::kInvalidArgument, "--center '" + std::string(text) + "': expected X,Y in pixels (finite numbers)");
  return c;
}

ProfileTableOptions profile_table_options(const ProfileRequest& request, const std::string& path,
                                          const std::string& format, const std::string& style,
                                          const std::string& radius_unit) {
  ProfileTableOptions t;
  t.format = parse_profile_format(format, path);
  t.style = parse_profile_style(style);
  if (radius_unit == "mpc") {
    if (request.z_lens == 0)
      core::fail(ErrorCode::kInvalidArgument, "--radius-unit mpc needs --z-lens to convert the radii to Mpc");
    const cosmology::Cosmology cosmo = cosmology::Cosmology::named(request.cosmology);
    const cosmology::ConstantSet constants = cosmology::parse_constant_set(request.constants, "--constants");
    t.radius_mpc = true;
    t.arcsec_per_mpc = cosmo.mpc_to_arcsec(1.0, request.z_lens, constants);
  } else if (radius_unit != "arcsec") {
    core::fail(ErrorCode::kInvalidArgument, "--radius-unit '" + radius_unit + "': expected arcsec or mpc");
  }
  return t;
}

std::string empty_bins_warning(const ProfileRun& run) {
  const auto& empty = run.profile.empty_bins;
  if (empty.empty()) return "";
  std::string list;
  for (std::size_t b : empty)
    list += (list.empty() ? "" : ", ") + std::to_string(b) + " [" + core::format_shortest(run.bins.lo(b)) + ", " +
            core::format_shortest(run.bins.hi(b)) + ")";
  return std::string(empty.size() == 1 ? "bin " : "bins ") + list + " arcsec " + (empty.size() == 1 ? "has" : "have") +
         " no sources: " + (empty.size() == 1 ? "its row is" : "their rows are") +
         " n = 0 and NaN (left out of the model, the covariance and the fits); widen the bins to fill them";
}

void check_profile_outputs(const ProfileRun& run, const ProfileOutputs& out) {
  if (!out.covariance.empty() && run.errors.method != ErrorMethod::kJackknife &&
      run.errors.method != ErrorMethod::kBootstrap)
    core::fail(ErrorCode::kInvalidArgument,
               "--covariance-out needs --errors jackknife or bootstrap:N (got " + run.errors_text + ")");
  // Refuse before any work if an output exists: all files appear, or none.
  for (const std::string& path : {out.profile, out.model, out.covariance, out.sums})
    if (!path.empty() && !out.overwrite && std::filesystem::exists(path))
      core::fail(ErrorCode::kAlreadyExists, path + " exists (use --overwrite to replace it)");
}

void write_profile_outputs(const ProfileRun& run, const ProfileOutputs& out) {
  Metadata meta = run.meta;
  if (!out.model.empty()) meta.emplace_back("model", file_name(out.model));
  if (!out.covariance.empty()) meta.emplace_back("covariance", file_name(out.covariance));
  if (!out.sums.empty()) {
    Metadata sm;
    for (const auto& kv : meta)
      if (kv.first != "model" && kv.first != "covariance" && kv.first != "edges_arcsec") sm.push_back(kv);
    write_sums_file(out.sums, run.parts, run.names, sm, out.overwrite);
  }
  if (!out.model.empty()) {
    Metadata mm = {{"profile", file_name(out.profile)},
                   {"nodes_per_subbin", std::to_string(run.grid.nodes_per_subbin)},
                   {"max_subbin_ratio", core::format_shortest(run.grid.max_subbin_ratio)}};
    if (!empty_list(run).empty()) mm.emplace_back("empty_bins", empty_list(run) + " (no sources; left out)");
    write_model_csv(out.model, ProfileModel::from_sums(run.all, true), mm, out.overwrite);
  }
  if (!out.covariance.empty()) {
    Metadata cm = {{"profile", file_name(out.profile)},
                   {"error_method", to_string(run.errors.method)},
                   {"resampling_units", std::to_string(run.parts.size())}};
    if (run.errors.method == ErrorMethod::kBootstrap) {
      cm.emplace_back("bootstrap_samples", std::to_string(run.errors.bootstrap_samples));
      cm.emplace_back("bootstrap_seed", std::to_string(run.errors.seed));
    }
    // Only the bins with sources: an empty bin's row and column are NaN.
    const std::vector<std::size_t> keep = filled_bins(run);
    std::vector<double> cov;
    for (std::size_t i : keep)
      for (std::size_t j : keep) cov.push_back(run.profile.cov_t[i * run.bins.size() + j]);
    if (keep.size() != run.bins.size()) cm.emplace_back("empty_bins", empty_list(run) + " (no sources; left out)");
    write_covariance_csv(out.covariance, {keep.size(), cov, {}}, cm, out.overwrite);
  }
  write_profile_table(out.profile, run.profile, meta, out.table, out.overwrite);
}

}  // namespace anacal::analysis
