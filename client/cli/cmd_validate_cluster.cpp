// `anacal-cli validate cluster`: the seed paper's cluster test (core/validation (cluster_*)). Each
// realisation (a field and its 90-degree twin) is one small result file in --results-dir, so runs
// resume, --shard I/N splits the realisations between machines, and copying their files into one
// directory merges them; the analysis always reads every valid file of the configuration.
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>

#include "anacal/analysis/bins.h"
#include "anacal/core/error.h"
#include "anacal/lensing/paper_table.h"
#include "anacal/validation/cluster_validation.h"
#include "commands.h"
#include "settings_options.h"
#include "validate_remote.h"

namespace anacal::cli {
namespace {

using core::ErrorCode;

struct ValidateClusterOptions {
  std::vector<std::string> masses;  // "M" (the Table's c) or "M:c"
  int realisations = 4;
  std::int64_t size = 5000;
  std::string results_dir = "cluster_validation";
  std::string lens_mode = "both";
  std::string design = "scene";
  std::string render_fft = "galsim", noise_generator = "polar";
  std::vector<double> rmin_mpc = validation::ClusterValidationConfig{}.rmin_mpc;
  std::vector<double> cut_radii_mpc = validation::ClusterValidationConfig{}.cut_radii_mpc;
  int bootstrap = validation::ClusterValidationConfig{}.bootstrap_resamples;
  std::vector<std::string> bins;  // profile's grammar (linear:LO:HI:N, log:..., edges:...) or bare edges
  int threads = 0;
  std::string format = "text";
  bool local = false;
  int per_server = 1;
  std::string shard = "0/1";
  std::uint64_t seed = 0;
  double noise_sigma = -1;  // < 0: LSST i band
  double density = 0;
  int mcmc_steps = 0;
  bool analyse_only = false;
  SettingsOptions settings;  // the estimator: --preset, --config, --set (fpfs.* only)
};

std::vector<lensing::TableHalo> parse_masses(const std::vector<std::string>& items) {
  std::vector<lensing::TableHalo> out;
  if (items.empty()) return {lensing::kPaperTable.begin(), lensing::kPaperTable.end()};
  for (const std::string& item : items) {
    const auto colon = item.find(':');
    double m = 0, c = 0;
    try {
      m = std::stod(item.substr(0, colon));
      if (colon != std::string::npos) c = std::stod(item.substr(colon + 1));
    } catch (const std::exception&) {
      core::fail(ErrorCode::kInvalidArgument, "--masses: '" + item + "' is not M or M:c");
    }
    if (colon == std::string::npos) {
      const auto table = lensing::paper_table_concentration(m);
      if (!table)
        core::fail(ErrorCode::kInvalidArgument,
                   "--masses: " + item + " is not in the paper's Table (1e14 ... 1.1e15); give it as M:c");
      c = *table;
    }
    out.push_back({m, c});
  }
  return out;
}

std::pair<int, int> parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  int i = -1, n = 0;
  try {
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    std::size_t used = 0;
    i = std::stoi(text.substr(0, slash), &used);
    if (used != slash) throw std::invalid_argument("index");
    const std::string tail = text.substr(slash + 1);
    n = std::stoi(tail, &used);
    if (used != tail.size()) throw std::invalid_argument("count");
  } catch (const std::exception&) {
    core::fail(ErrorCode::kInvalidArgument, "--shard: '" + text + "' is not I/N");
  }
  if (n < 1 || i < 0 || i >= n) core::fail(ErrorCode::kInvalidArgument, "--shard " + text + ": need 0 <= I < N");
  return {i, n};
}

void run_validate_cluster(const ValidateClusterOptions& o, const GlobalOptions& global) {
  validation::ClusterValidationConfig c;
  c.haloes = parse_masses(o.masses);
  c.realisations = o.realisations;
  c.size = o.size;
  c.modes = o.lens_mode == "both" ? std::vector<validation::ClusterLensMode>{validation::ClusterLensMode::kExact,
                                                                             validation::ClusterLensMode::kNoKappa}
                                  : std::vector<validation::ClusterLensMode>{
                                        validation::cluster_lens_mode_from_string(o.lens_mode)};
  c.design = validation::cluster_design_from_string(o.design);
  c.render_fft = render::parse_fft_rule(o.render_fft);
  c.noise_generator = sim::parse_noise_generator(o.noise_generator);
  c.rmin_mpc = o.rmin_mpc;
  c.cut_radii_mpc = o.cut_radii_mpc;
  c.bootstrap_resamples = o.bootstrap;
  if (!o.bins.empty()) {
    // One --bins grammar with `profile` and `fit catalog`; a bare list of edges (as before) is edges:.
    std::string joined;
    for (const std::string& b : o.bins) joined += (joined.empty() ? "" : ",") + b;
    c.bin_edges_arcsec =
        analysis::BinSpec::parse(joined.find(':') != std::string::npos ? joined : "edges:" + joined).edges;
  }
  c.seed = o.seed;
  if (o.noise_sigma >= 0) c.noise_sigma = o.noise_sigma;
  if (o.density > 0) c.density_arcmin2 = o.density;
  c.mcmc_steps = o.mcmc_steps;
  c.fpfs = o.settings.build_fpfs_only("validate cluster");
  validation::validate_config(c);
  const auto [shard_index, shard_count] = parse_shard(o.shard);

  validation::ClusterRunReport report;
  if (!o.local && !o.analyse_only) {
    // Realisations run on the anacald servers of --server (a,b,c): each stores the same file a
    // local run stores, so the analysis below cannot tell the two apart.
    const auto all = validation::cluster_units(c, shard_index, shard_count);
    std::vector<validation::ClusterUnit> missing;
    for (const auto& u : all) {
      std::optional<validation::ClusterRealisationResult> r;
      try {
        r = validation::read_cluster_result(o.results_dir, c, u);
      } catch (const core::Error& e) {
        if (e.code() != ErrorCode::kDataLoss) throw;  // corrupt: recompute
      }
      if (!r) missing.push_back(u);
    }
    RemoteRunOptions rr;
    rr.per_server = o.per_server;
    rr.threads = o.threads;
    const RemoteRunReport rep =
        run_cluster_units_remote(c, missing, remote_targets(global.remote.server, global.remote), o.results_dir, rr);
    report.computed = rep.computed;
    report.resumed = static_cast<int>(all.size() - missing.size());
    report.seconds = rep.seconds;
  } else if (!o.analyse_only) {
    validation::ClusterRunOptions ro;
    ro.results_dir = o.results_dir;
    ro.shard_index = shard_index;
    ro.shard_count = shard_count;
    ro.threads = o.threads;
    ro.progress = [&global](const validation::ClusterUnit&, bool computed, const validation::ClusterRealisationResult& r) {
      std::ostringstream m;
      m.precision(4);
      m << (computed ? "computed " : "resumed ") << validation::cluster_result_file_name(r.mass, r.mode, r.realisation);
      if (computed) m << " (simulate " << r.simulate_seconds << " s, measure " << r.measure_seconds << " s)";
      note(global, m.str());
    };
    report = validation::run_cluster_validation(c, ro);
  }
  const auto results = validation::load_cluster_results(c, o.results_dir);
  if (results.empty())
    core::fail(ErrorCode::kFailedPrecondition, o.results_dir + ": no results of this configuration to analyse");
  const validation::ClusterValidationSummary summary = validation::summarise_cluster_validation(c, results);
  const validation::ClusterRunReport* rp = o.analyse_only ? nullptr : &report;
  if (o.format == "json") {
    std::cout << validation::cluster_summary_json(summary, c, rp);
  } else {
    std::cout << validation::cluster_summary_text(summary, rp);
  }
}

}  // namespace

CLI::App& validate_parent(CLI::App& app) {
  for (CLI::App* s : app.get_subcommands([](CLI::App*) { return true; }))
    if (s->get_name() == "validate") return *s;
  return *app.add_subcommand("validate", "Validation runs of the estimator and the mass fits on simulations");
}

void register_validate_cluster(CLI::App& validate, const GlobalOptions& global) {
  auto o = std::make_shared<ValidateClusterOptions>();
  CLI::App* cmd = validate.add_subcommand(
      "cluster", "The paper's cluster test: realisations (+ 90-degree twins) per mass, profiles, shear bias, "
                 "response trends, NFW fits; resumable and shardable");
  cmd->add_option("--masses", o->masses, "M200c list (Msun), each M (the Table's c) or M:c; default the paper's Table")
      ->delimiter(',');
  cmd->add_option("--realisations", o->realisations, "Realisations per mass (each a field and its twin)")
      ->check(number_rule("--realisations", 1, 1000000));
  cmd->add_option("--size", o->size, "Field side in pixels (the paper: 5000)")->check(number_rule("--size", 128, 20000));
  cmd->add_option("--results-dir", o->results_dir, "One result file per realisation (created; resumed from)");
  cmd->add_option("--lens-mode", o->lens_mode, "exact, no-kappa or both")
      ->check(CLI::IsMember({"exact", "no-kappa", "both"}));
  cmd->add_option("--design", o->design,
                  "scene (the paper's: a field and its 90-degree twin) or noise-cancelling (4 images: shape twins lensed "
                  "with +gamma and -gamma; reports the paper's estimator and the odd part)")
      ->check(CLI::IsMember({"scene", "noise-cancelling"}))
      ->capture_default_str();
  cmd->add_option("--render-fft", o->render_fft,
                  "galsim (GalSim's FFT sizes, the default) or compact (faster; folding < 1e-5 of each stamp's peak; "
                  "a new fingerprint)")
      ->check(CLI::IsMember({"galsim", "compact"}));
  cmd->add_option("--noise-generator", o->noise_generator,
                  "polar (the default) or boxmuller (vectorised, faster; other noise fields; a new fingerprint)")
      ->check(CLI::IsMember({"polar", "boxmuller"}));
  cmd->add_option("--rmin-mpc", o->rmin_mpc,
                  "Inner scale cuts of the fits, physical Mpc (each a --cut-radii-mpc value or a bin edge)")
      ->check(number_rule("--rmin-mpc", config::NumberRule::kNonNegative))
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--cut-radii-mpc", o->cut_radii_mpc,
                  "Radii (physical Mpc) where the stored sums are split, so that cuts there are per galaxy "
                  "(changes the stored results: a new run)")
      ->check(number_rule("--cut-radii-mpc", config::NumberRule::kPositive))
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--bootstrap", o->bootstrap, "Bootstrap resamples of the realisations per mass (the weights across masses)")
      ->check(number_rule("--bootstrap", 0, 100000))
      ->capture_default_str();
  cmd->add_option("--bins", o->bins,
                  "Radial bins in arcsec, as for profile: linear:LO:HI:N, log:LO:HI:N or edges:A,B,... (a bare list "
                  "of edges is edges:; default the paper's linear:15:495:15)")
      ->type_name("SPEC");
  cmd->add_option("--seed", o->seed, "Base seed (the field of a mass and realisation is fixed by it)");
  cmd->add_option("--noise-sigma", o->noise_sigma, "Pixel noise sigma (default LSST i band 0.59574; 0 = noiseless)")
      ->check(number_rule("--noise-sigma", config::NumberRule::kNonNegative));
  cmd->add_option("--density", o->density, "Sources per arcmin^2 (default 238.3)")->check(number_rule("--density", config::NumberRule::kPositive));
  cmd->add_option("--mcmc-steps", o->mcmc_steps, "Also run the sampler for the stack fits (0 = optimiser only)")
      ->check(number_rule("--mcmc-steps", 0, 100000));
  cmd->add_option("--threads", o->threads, "Worker threads (0 = the CPUs this process may use)")->check(number_rule("--threads", 0, 1024));
  cmd->add_option("--format", o->format, "json or text")->check(CLI::IsMember({"json", "text"}));
  cmd->add_flag("--local", o->local, "Run the realisations in this process (default: on the anacald servers of --server)");
  cmd->add_option("--per-server", o->per_server, "Realisations in flight per server")->check(number_rule("--per-server", 1, 64));
  cmd->add_option("--shard", o->shard, "Compute only shard I of N (0-based) of the realisations");
  cmd->add_flag("--analyse-only", o->analyse_only, "Compute nothing; analyse the results already in --results-dir");
  o->settings.add_to(*cmd);
  cmd->callback([o, &global] { run_validate_cluster(*o, global); });
}

}  // namespace anacal::cli
