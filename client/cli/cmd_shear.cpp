// `anacal-cli shear CAT.fits [CAT2.fits ...]`: the FPFS shear estimate per component,
// Σ w e / Σ (dw/dg e + w de/dg), with a jackknife error over spatial groups of rows.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <nlohmann/json.hpp>

#include "anacal/io/table.h"
#include "anacal/pipeline/measure.h"
#include "anacal/pipeline/shear.h"
#include "commands.h"
#include "settings_options.h"

namespace anacal::cli {
namespace {

struct ShearOptions {
  std::vector<std::string> catalogues;
  int groups = 64;
  std::string format = "text";
};

void run_shear(const ShearOptions& o, const GlobalOptions& global) {
  std::vector<pipeline::ShearColumns> columns;
  for (const auto& path : o.catalogues) pipeline::check_fits_input(path, "catalogue");  // no FIFO, not truncated
  for (const auto& path : o.catalogues)
    columns.push_back(pipeline::ShearColumns::from_table(io::read_catalogue(path), path));
  const pipeline::ShearSummary s = pipeline::estimate_shear(columns, o.groups);
  // No row with w > 0 (or no response): there is no estimate, which is said, not printed as NaN.
  const bool usable = s.w_positive > 0 && std::isfinite(s.g1.g) && std::isfinite(s.g2.g);
  if (!usable) note(global, "warning: no usable detections (no row with fpfs_w > 0): no shear estimate");
  if (o.format == "json") {
    nlohmann::ordered_json j;
    j["catalogues"] = o.catalogues.size();
    j["rows"] = s.rows;
    j["w_positive"] = s.w_positive;
    j["jackknife_groups"] = s.groups;
    j["sum_w"] = s.sum_w;
    j["usable"] = usable;
    j["g1"] = s.g1.g;
    j["g1_err"] = s.g1.g_err;
    j["sum_we1"] = s.g1.sum_we;
    j["sum_r11"] = s.g1.sum_r;
    j["g2"] = s.g2.g;
    j["g2_err"] = s.g2.g_err;
    j["sum_we2"] = s.g2.sum_we;
    j["sum_r22"] = s.g2.sum_r;
    if (!usable)
      for (const char* k : {"g1", "g1_err", "g2", "g2_err"}) j[k] = nullptr;
    // One usable jackknife group (e.g. a single row) has no error: null, not NaN.
    if (!std::isfinite(s.g1.g_err)) j["g1_err"] = nullptr;
    if (!std::isfinite(s.g2.g_err)) j["g2_err"] = nullptr;
    std::cout << j.dump(2) << '\n';
    return;
  }
  std::printf("rows %zu (w > 0: %zu) in %zu catalogue(s), %zu jackknife groups\n", s.rows, s.w_positive,
              o.catalogues.size(), s.groups);
  if (!usable) {
    std::printf("no usable detections (no row with w > 0): no shear estimate\n");
    return;
  }
  // The jackknife error needs two groups with rows; without them it is said to be undefined, not printed as nan.
  auto error_text = [](double err) {
    char buf[64];
    if (!std::isfinite(err)) return std::string("undefined (fewer than 2 jackknife groups with rows)");
    std::snprintf(buf, sizeof buf, "%.2e", err);
    return std::string(buf);
  };
  std::printf("g1 = %.6e +- %s   (sum w e1 = %.9g, sum R11 = %.9g)\n", s.g1.g, error_text(s.g1.g_err).c_str(), s.g1.sum_we, s.g1.sum_r);
  std::printf("g2 = %.6e +- %s   (sum w e2 = %.9g, sum R22 = %.9g)\n", s.g2.g, error_text(s.g2.g_err).c_str(), s.g2.sum_we, s.g2.sum_r);
}

}  // namespace

void register_shear(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<ShearOptions>();
  CLI::App* cmd = app.add_subcommand("shear", "Shear estimate of FPFS catalogues with a jackknife error");
  cmd->add_option("catalogues", o->catalogues, "FPFS catalogues (FITS or ECSV)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--jackknife-groups", o->groups, "Spatial jackknife groups per catalogue")->check(number_rule("--jackknife-groups", 2, 100000));
  cmd->add_option("--format", o->format, "text or json")->check(CLI::IsMember({"text", "json"}));
  cmd->callback([o, &global] { run_shear(*o, global); });
}

}  // namespace anacal::cli
