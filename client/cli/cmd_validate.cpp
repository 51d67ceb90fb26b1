// `anacal-cli validate constant-shear`: the +g/-g constant-shear test of the estimator
// (core/validation), printing m and c with group-jackknife errors and the m = a + b g^2 fit.
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/core/threads.h"
#include "anacal/core/version.h"
#include "anacal/validation/constant_shear.h"
#include "commands.h"
#include "settings_options.h"
#include "validate_remote.h"

namespace anacal::cli {
namespace {

using core::ErrorCode;
using validation::Population;

// --quick: one shear (0.02, kappa 0), both populations, sized to finish in <= 5 minutes on 2 cores
// with sigma_m <= 2e-3 for the forced isolated estimate (docs/benchmarks.md).
// The isolated part uses AnaCal's grid galaxies there: the CatSim-like isolated population has a
// heavier-tailed per-galaxy response noise and would need ~4x the galaxies (docs/benchmarks.md).
constexpr int kQuickGroups = 200;
constexpr int kQuickIsolatedCells = 46;  // 200 x 46^2 = 423,200 galaxy images per sign
constexpr int kQuickBlendedSize = 256;

struct ValidateOptions {
  bool quick = false;
  std::vector<double> gammas, kappas;
  std::string population = "both";
  int groups = 0;
  std::uint64_t seed = 0;
  int threads = 0;
  std::string results_dir;
  std::string format = "text";
  bool local = false;
  int per_server = 1;
  int isolated_cells = 0, blended_size = 0;
  double noise_sigma = -1;
  double isolated_mag_max = 0;
  std::string isolated_population;  // "" = the default (catsim; anacal-grid with --quick)
  std::string blended_positions = "sheared";
  bool unit_weight = false;
  double threshold_noise_sigma = 0;
  std::string render_fft = "galsim", noise_generator = "polar";
  SettingsOptions settings;         // the estimator: --preset, --config, --set (fpfs.* only)
};

validation::ConstantShearConfig make_config(const ValidateOptions& o) {
  validation::ConstantShearConfig c;
  if (o.quick) {
    c.gammas = {0.02};
    c.kappas = {0.0};
    c.groups = kQuickGroups;
    c.isolated_cells = kQuickIsolatedCells;
    c.blended_size = kQuickBlendedSize;
    c.isolated_anacal_grid = true;
  }
  if (!o.isolated_population.empty()) c.isolated_anacal_grid = o.isolated_population == "anacal-grid";
  if (!o.gammas.empty()) c.gammas = o.gammas;
  if (!o.kappas.empty()) c.kappas = o.kappas;
  if (o.population == "isolated") c.populations = {Population::kIsolated};
  if (o.population == "blended") c.populations = {Population::kBlended};
  if (o.groups > 0) c.groups = o.groups;
  if (o.isolated_cells > 0) c.isolated_cells = o.isolated_cells;
  if (o.blended_size > 0) c.blended_size = o.blended_size;
  if (o.noise_sigma >= 0) c.noise_sigma = o.noise_sigma;
  if (o.isolated_mag_max > 0) c.isolated_mag_max = o.isolated_mag_max;
  c.blended_positions = validation::blended_positions_from_string(o.blended_positions);
  c.unit_weight = o.unit_weight;
  c.threshold_noise_sigma = o.threshold_noise_sigma;
  c.render_fft = render::parse_fft_rule(o.render_fft);
  c.noise_generator = sim::parse_noise_generator(o.noise_generator);
  c.seed = o.seed;
  c.fpfs = o.settings.build_fpfs_only("validate constant-shear");
  validation::validate(c);
  return c;
}

nlohmann::json bias_json(const validation::BiasEstimate& b) {
  return {{"m", b.value.m},       {"m_err", b.m_err},     {"c", b.value.c},
          {"c_err", b.c_err},     {"c2", b.value.c2},     {"c2_err", b.c2_err},
          {"rows_plus", b.rows_plus}, {"rows_minus", b.rows_minus},
          {"w_positive_plus", b.w_positive_plus}, {"w_positive_minus", b.w_positive_minus}};
}

// The headline entry: the first population (isolated when run), the smallest |gamma| and kappa.
const validation::EntryResult& headline(const validation::ConstantShearSummary& s) {
  const validation::EntryResult* best = &s.entries.front();
  for (const auto& e : s.entries)
    if (e.key.population == best->key.population &&
        (e.key.gamma < best->key.gamma || (e.key.gamma == best->key.gamma && e.key.kappa < best->key.kappa)))
      best = &e;
  return *best;
}

// The fit quoted at the top: the headline population, all kappas together when several were run.
const validation::BiasFit* headline_fit(const validation::ConstantShearSummary& s, Population p, bool detect, bool several_kappa) {
  for (const auto& f : s.fits)
    if (f.population == p && f.detect == detect && f.kappa.has_value() != several_kappa) return &f;
  return nullptr;
}

nlohmann::json summary_json(const validation::ConstantShearConfig& c, const validation::ConstantShearSummary& s, int threads) {
  const validation::EntryResult& h = headline(s);
  nlohmann::json j;
  j["command"] = "validate constant-shear";
  j["version"] = core::product_version();
  j["git"] = core::git_revision();
  j["headline"] = {{"population", validation::to_string(h.key.population)}, {"gamma", h.key.gamma}, {"kappa", h.key.kappa},
                   {"g_true", h.g_true}, {"estimate", "forced at the true centres"}};
  j["m"] = h.forced.value.m;
  j["m_err"] = h.forced.m_err;
  j["c"] = h.forced.value.c;
  j["c_err"] = h.forced.c_err;
  j["c2"] = h.forced.value.c2;
  j["c2_err"] = h.forced.c2_err;
  j["m_detect"] = h.detect.value.m;
  j["m_detect_err"] = h.detect.m_err;
  j["c_detect"] = h.detect.value.c;
  j["c_detect_err"] = h.detect.c_err;
  j["galaxies"] = h.galaxies;
  j["c_definition"] = "c = (sum we1+ + sum we1-)/(sum R11+ + sum R11-) on the sheared component; c2 the same on component 2";
  const bool several_kappa = c.kappas.size() > 1;
  if (const auto* f = headline_fit(s, h.key.population, false, several_kappa)) {
    j["a"] = f->a;
    j["a_err"] = f->a_err;
    j["b"] = f->b;
    j["b_err"] = f->b_err;
  }
  if (const auto* f = headline_fit(s, h.key.population, true, several_kappa)) {
    j["a_detect"] = f->a;
    j["a_detect_err"] = f->a_err;
    j["b_detect"] = f->b;
    j["b_detect_err"] = f->b_err;
  }
  j["groups"] = s.groups;
  j["groups_computed"] = s.groups_computed;
  j["groups_resumed"] = s.groups_resumed;
  j["seconds"] = s.seconds;
  j["group_seconds"] = s.group_seconds;
  j["threads"] = threads;
  j["fingerprint"] = s.fingerprint;
  nlohmann::json entries = nlohmann::json::array();
  for (const auto& e : s.entries)
    entries.push_back({{"population", validation::to_string(e.key.population)}, {"gamma", e.key.gamma},
                       {"kappa", e.key.kappa}, {"g_true", e.g_true}, {"galaxies", e.galaxies},
                       {"forced", bias_json(e.forced)}, {"detect", bias_json(e.detect)}});
  j["entries"] = entries;
  nlohmann::json fits = nlohmann::json::array();
  for (const auto& f : s.fits) {
    nlohmann::json fj = {{"population", validation::to_string(f.population)}, {"estimate", f.detect ? "detect" : "forced"},
                         {"points", f.points}, {"a", f.a}, {"a_err", f.a_err}, {"b", f.b}, {"b_err", f.b_err},
                         {"a_err_formal", f.a_err_formal}, {"b_err_formal", f.b_err_formal}, {"chi2", f.chi2}};
    if (f.kappa) fj["kappa"] = *f.kappa;
    else fj["kappa"] = "all";
    fits.push_back(fj);
  }
  j["fits"] = fits;
  nlohmann::json pops = nlohmann::json::array();
  for (Population p : c.populations) pops.push_back(validation::to_string(p));
  j["config"] = {{"gammas", c.gammas}, {"kappas", c.kappas}, {"populations", pops}, {"seed", c.seed},
                 {"noise_sigma", c.noise_sigma}, {"renoise", c.renoise}, {"pixel_scale", c.pixel_scale},
                 {"psf", {{"model", "moffat"}, {"fwhm", c.psf_fwhm}, {"beta", c.psf_beta}}},
                 {"isolated_cells", c.isolated_cells}, {"cell_pixels", c.cell_pixels},
                 {"isolated_mag_min", c.isolated_mag_min}, {"isolated_mag_max", c.isolated_mag_max},
                 {"isolated_population", c.isolated_anacal_grid ? "anacal-grid" : "catsim"}, {"blended_size", c.blended_size},
                 {"blended_density", c.blended_density}, {"margin_pixels", c.margin_pixels},
                 {"blended_positions", validation::to_string(c.blended_positions)}, {"unit_weight", c.unit_weight},
                 {"threshold_noise_sigma", c.threshold_noise_sigma},
                 {"rotations", 4}, {"shear_component", 1}, {"fpfs_preset", c.fpfs.preset}};
  // The opt-in speed options, only when used (the default reports stay as they were).
  if (c.render_fft != render::FftRule::kGalSim) j["config"]["render_fft"] = render::fft_rule_name(c.render_fft);
  if (c.noise_generator != sim::NoiseGenerator::kPolar)
    j["config"]["noise_generator"] = sim::noise_generator_name(c.noise_generator);
  return j;
}

std::string pm(double v, double e, int digits = 5) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%+.*f +- %.*f", digits, v, digits, e);
  return buf;
}

void print_text(const validation::ConstantShearSummary& s) {
  std::ostringstream out;
  out << "constant-shear validation: " << s.groups << " groups (" << s.groups_computed << " computed, " << s.groups_resumed
      << " resumed), " << s.seconds << " s\n";
  out << "population  gamma   kappa   g_true   galaxies/sign  estimate  m                      c                      c2\n";
  for (const auto& e : s.entries)
    for (bool detect : {false, true}) {
      const validation::BiasEstimate& b = detect ? e.detect : e.forced;
      char head[128];
      std::snprintf(head, sizeof head, "%-10s  %.4f  %.4f  %.5f  %13lld  %-8s  ", std::string(validation::to_string(e.key.population)).c_str(),
                    e.key.gamma, e.key.kappa, e.g_true, static_cast<long long>(e.galaxies), detect ? "detect" : "forced");
      out << head << pm(b.value.m, b.m_err) << "  " << pm(b.value.c, b.c_err) << "  " << pm(b.value.c2, b.c2_err) << '\n';
    }
  if (!s.fits.empty()) out << "fits m = a + b g^2 (jackknife errors):\n";
  for (const auto& f : s.fits) {
    out << "  " << validation::to_string(f.population) << ' ' << (f.detect ? "detect" : "forced") << " kappa "
        << (f.kappa ? core::format_significant(*f.kappa, 6) : std::string("all")) << ": a = " << pm(f.a, f.a_err) << ", b = " << pm(f.b, f.b_err, 3)
        << " (" << f.points << " points)\n";
  }
  std::cout << out.str();
}

void run_constant_shear(const ValidateOptions& o, const GlobalOptions& global) {
  const validation::ConstantShearConfig c = make_config(o);
  if (!o.local) {
    // Groups run on anacald servers (--server a,b,c): each stored group file is what a local run
    // writes, so the summary below resumes from the files exactly as a local run would.
    if (o.results_dir.empty())
      core::fail(ErrorCode::kInvalidArgument, "validate constant-shear through servers needs --results-dir");
    std::vector<int> missing;
    for (int g = 0; g < c.groups; ++g) {
      const auto r = validation::read_group_file(o.results_dir, g);
      bool complete = r.has_value();
      for (const auto& e : validation::entries_of(c)) complete = complete && r->find(e) != nullptr;
      if (!complete) missing.push_back(g);
    }
    RemoteRunOptions rr;
    rr.per_server = o.per_server;
    rr.threads = o.threads;
    const RemoteRunReport rep = run_constant_shear_groups_remote(
        c, missing, remote_targets(global.remote.server, global.remote), o.results_dir, rr);
    note(global, "validate constant-shear: " + std::to_string(rep.computed) + " groups computed on servers, " +
                     std::to_string(c.groups - static_cast<int>(missing.size())) + " already stored");
  }
  validation::RunOptions ro;
  ro.threads = o.threads;
  ro.results_dir = o.results_dir;
  int last_percent = -1;
  ro.progress = [&](int done, int total, bool loaded) {
    const int percent = 100 * done / total;
    if (percent / 10 != last_percent / 10 || done == total) {
      last_percent = percent;
      note(global, "validate constant-shear: " + std::to_string(done) + "/" + std::to_string(total) + " groups" +
                       (loaded ? " (resumed from " + o.results_dir + ")" : ""));
    }
  };
  const validation::ConstantShearSummary s = validation::run_constant_shear(c, ro);
  if (o.format == "json")
    std::cout << summary_json(c, s, core::resolve_threads(o.threads)).dump(2) << '\n';
  else
    print_text(s);
}

}  // namespace

void register_validate(CLI::App& app, const GlobalOptions& global) {
  // `validate` may already exist (validate cluster registers on the same parent).
  CLI::App* validate = nullptr;
  for (CLI::App* s : app.get_subcommands([](CLI::App*) { return true; }))
    if (s->get_name() == "validate") validate = s;
  if (!validate) validate = app.add_subcommand("validate", "Validation runs of the estimator and the mass fits on simulations");
  validate->require_subcommand(1);
  auto o = std::make_shared<ValidateOptions>();
  CLI::App* cs = validate->add_subcommand(
      "constant-shear", "+g/-g constant-shear test (shared noise, 4 rotations, random sub-pixel centres): m, c, m = a + b g^2");
  cs->add_flag("--quick", o->quick,
               "g 0.02, kappa 0, " + std::to_string(kQuickGroups) + " groups, isolated anacal-grid galaxies (about 4 minutes on 2 idle cores; sigma_m <= 2e-3 isolated forced)");
  cs->add_option("--g", o->gammas, "Comma-separated |gamma| values (default 0.02,0.08,0.14)")
      ->check(number_rule("--g", config::NumberRule::kFinite))
      ->delimiter(',');
  cs->add_option("--kappa", o->kappas, "Comma-separated kappa values (default 0,0.05,0.1)")
      ->check(number_rule("--kappa", config::NumberRule::kFinite))
      ->delimiter(',');
  cs->add_option("--population", o->population, "isolated, blended or both")->check(CLI::IsMember({"isolated", "blended", "both"}));
  cs->add_option("--groups", o->groups, "Jackknife groups (units of work; default 64, --quick " + std::to_string(kQuickGroups) + ")")
      ->check(number_rule("--groups", 2, 1000000));
  cs->add_option("--seed", o->seed, "Seed of the galaxies and noise");
  cs->add_option("--threads", o->threads, "Worker threads (0 = the CPUs this process may use)")->check(number_rule("--threads", 0, 1024));
  cs->add_option("--results-dir", o->results_dir, "Store one file per group here and resume from those already stored");
  cs->add_option("--format", o->format, "text or json")->check(CLI::IsMember({"text", "json"}));
  cs->add_flag("--local", o->local, "Run in this process (default: on the anacald servers of --server, needs --results-dir)");
  cs->add_option("--per-server", o->per_server, "Groups in flight per server")->check(number_rule("--per-server", 1, 64));
  cs->add_option("--isolated-cells", o->isolated_cells, "Isolated grid cells per side per group (even; 4 rotations per galaxy)")
      ->check(number_rule("--isolated-cells", 2, 4096));
  cs->add_option("--blended-size", o->blended_size, "Blended image side per group, pixels")->check(number_rule("--blended-size", 64, 20000));
  cs->add_option("--noise-sigma", o->noise_sigma, "Pixel noise sigma (default LSST i band 0.59574; 0 = noiseless)")
      ->check(number_rule("--noise-sigma", config::NumberRule::kNonNegative));
  cs->add_option("--isolated-mag-max", o->isolated_mag_max, "Isolated catsim population: bins below this magnitude (default 25.5)")
      ->check(number_rule("--isolated-mag-max", 20.5, 28.5));
  cs->add_option("--isolated-population", o->isolated_population,
                 "catsim (the CatSim stand-in, 22.5 <= i < 25.5; the default) or anacal-grid (fpfs.md 9.1's exponentials; "
                 "the --quick default)")
      ->check(CLI::IsMember({"catsim", "anacal-grid"}));
  cs->add_option("--blended-positions", o->blended_positions,
                 "sheared (the default: the lensed scene, sources move with the shear, the paper's blends) or fixed "
                 "(the same image positions in the +g and -g images, only the shapes sheared)")
      ->check(CLI::IsMember({"sheared", "fixed"}));
  cs->add_flag("--unit-weight", o->unit_weight,
               "Ablation: every measured row counts with w = 1 and dw/dg = 0 (no selection weight)");
  cs->add_option("--threshold-noise-sigma", o->threshold_noise_sigma,
                 "Pixel noise sigma the estimator's thresholds assume (default 0 = the image noise): one selection "
                 "for a noise scan")
      ->check(number_rule("--threshold-noise-sigma", config::NumberRule::kNonNegative));
  cs->add_option("--render-fft", o->render_fft,
                 "galsim (GalSim's FFT sizes, the default) or compact (faster; folding < 1e-5 of each stamp's peak; "
                 "a new fingerprint)")
      ->check(CLI::IsMember({"galsim", "compact"}));
  cs->add_option("--noise-generator", o->noise_generator,
                 "polar (the default) or boxmuller (vectorised, faster; other noise fields; a new fingerprint)")
      ->check(CLI::IsMember({"polar", "boxmuller"}));
  o->settings.add_to(*cs);
  cs->callback([o, &global] { run_constant_shear(*o, global); });
}

}  // namespace anacal::cli
