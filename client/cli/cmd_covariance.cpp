// `anacal-cli covariance`: the Gaussian covariance of the g_T profile for one richness bin
// (core/cov; docs/design/lensing.md §7), written as the N×N CSV that `fit profile --covariance` reads, or as
// JSON with the inputs, the matrix, σ and each term's diagonal.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "anacal/core/clock.h"
#include "anacal/core/error.h"
#include "anacal/cov/covariance_file.h"
#include "anacal/cov/covariance_request.h"
#include "anacal/cov/gaussian_covariance.h"
#include "anacal/io/atomic_file.h"
#include "commands.h"
#include "settings_options.h"
#include "fit_remote.h"
#include "remote/remote.h"

namespace anacal::cli {
namespace {

struct CovarianceOptions {
  std::vector<double> richness_bin;
  std::string bins = "linear:15:495:15";
  std::vector<double> z_lens_range = {0.2, 0.4};
  double z_source = 1.0;
  std::string variant = "paper";
  double n_clusters = NAN, mean_bias = NAN;
  std::vector<double> counts_z_range = {0.2, 0.85};
  int counts_z_shells = 1;
  double area_deg2 = 18000, n_source = 27, sigma_gamma = 0.3;
  int threads = 0;
  std::string output;
  bool overwrite = false;
  std::string format = "csv";
  bool local = false;
};

void require_pair(const std::string& option, const std::vector<double>& v) {
  if (v.size() != 2) core::fail(core::ErrorCode::kInvalidArgument, option + " needs two comma-separated values (LO,HI)");
}

// The whole text goes through io::AtomicOutput: the file appears complete or not at all.
void write_text(const std::string& path, const std::string& text, bool overwrite) {
  io::AtomicOutput out(path, overwrite);
  {
    std::ofstream f(out.temp_path());
    if (!f) core::fail(core::ErrorCode::kPermissionDenied, path + ": cannot write the temporary file");
    f << text;
    f.flush();
    if (!f) core::fail(core::ErrorCode::kDataLoss, path + ": write failed");
  }
  out.commit();
}

void run_covariance(const CovarianceOptions& o, const GlobalOptions& global) {
  require_pair("--richness-bin", o.richness_bin);
  require_pair("--z-lens-range", o.z_lens_range);
  require_pair("--counts-z-range", o.counts_z_range);
  cov::CovarianceRequest q;
  q.richness_lo = o.richness_bin[0], q.richness_hi = o.richness_bin[1];
  q.bins = o.bins;
  q.z_lens_min = o.z_lens_range[0], q.z_lens_max = o.z_lens_range[1];
  q.z_source = o.z_source;
  q.variant = o.variant;
  if (!std::isnan(o.n_clusters)) q.n_clusters = o.n_clusters;
  if (!std::isnan(o.mean_bias)) q.mean_bias = o.mean_bias;
  q.counts_z_min = o.counts_z_range[0], q.counts_z_max = o.counts_z_range[1];
  q.counts_z_shells = o.counts_z_shells;
  q.area_deg2 = o.area_deg2;
  q.n_source = o.n_source;
  q.sigma_gamma = o.sigma_gamma;
  q.threads = o.threads;
  const cov::CovarianceConfig c = cov::covariance_config(q);
  if (!o.local && remote::server_named(global.remote)) {  // anacald's FitService computes the same matrix and returns the same files
    { const io::AtomicOutput refuse_existing(o.output, o.overwrite); }  // before the call, not after it
    const v1::CovarianceResponse resp = covariance_remote(q, global);
    write_text(o.output, o.format == "json" ? resp.json() : resp.csv(), o.overwrite);
    std::ostringstream msg;
    msg.precision(6);
    msg << "covariance: richness [" << c.lambda_lo << ", " << c.lambda_hi << "), N_cl " << resp.n_clusters() << ", b "
        << resp.mean_bias() << (resp.counts_from_halo() ? " (core/halo)" : " (given)") << ", " << resp.n() << " bins, "
        << o.variant << ", sigma[0] " << (resp.matrix_size() > 0 ? std::sqrt(resp.matrix(0)) : 0.0) << ", "
        << resp.seconds() << " s on anacald -> " << o.output;
    note(global, msg.str());
    return;
  }

  const auto t0 = std::chrono::steady_clock::now();
  const cov::CovarianceResult r = cov::gaussian_covariance(c);
  const double seconds = core::seconds_since(t0);
  write_text(o.output, o.format == "json" ? cov::covariance_json(r) : cov::covariance_csv(r), o.overwrite);

  std::ostringstream msg;
  msg.precision(6);
  msg << "covariance: richness [" << c.lambda_lo << ", " << c.lambda_hi << "), N_cl " << r.n_clusters << ", b " << r.mean_bias
      << (r.counts_from_halo ? " (core/halo)" : " (given)") << ", " << r.n << " bins, " << o.variant << ", sigma[0] "
      << r.sigma().front() << ", " << seconds << " s -> " << o.output;
  note(global, msg.str());
  if (global.verbose)
    for (const auto& [key, value] : cov::describe(r)) note(global, "  " + key + ": " + value);
}

}  // namespace

void register_covariance(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<CovarianceOptions>();
  CLI::App* cmd = app.add_subcommand(
      "covariance", "Gaussian covariance of the g_T profile for a richness bin (Wu et al. 2019; N_cl, b from Tinker08/10)");
  cmd->add_option("--richness-bin", o->richness_bin, "Richness bin LO,HI (lambda)")->required()->check(number_rule("--richness-bin", config::NumberRule::kNonNegative))->delimiter(',')->type_name("LO,HI");
  cmd->add_option("--bins", o->bins, "Angular bins in arcsec: linear:LO:HI:N, log:LO:HI:N or edges:A,B,C,...")
      ->capture_default_str();
  cmd->add_option("--z-lens-range", o->z_lens_range, "Halo slab for C_hh and C_hk, ZMIN,ZMAX")
      ->check(number_rule("--z-lens-range", config::NumberRule::kNonNegative))->delimiter(',')->type_name("ZMIN,ZMAX")->capture_default_str();
  cmd->add_option("--z-source", o->z_source, "Source plane redshift")->check(number_rule("--z-source", config::NumberRule::kPositive))->capture_default_str();
  cmd->add_option("--variant", o->variant, "paper (with C_hk^2, C_kk from z = 0) or codelike (no C_hk^2, C_kk from z = 0.1)")
      ->check(CLI::IsMember({"paper", "codelike"}))->capture_default_str();
  cmd->add_option("--n-clusters", o->n_clusters, "Cluster count of the bin (with --mean-bias; default: from the mass function)")
      ->check(number_rule("--n-clusters", config::NumberRule::kPositive));
  cmd->add_option("--mean-bias", o->mean_bias, "Mean halo bias of the bin (with --n-clusters)")
      ->check(number_rule("--mean-bias", config::NumberRule::kPositive));
  cmd->add_option("--counts-z-range", o->counts_z_range, "Redshift range of the cluster counts, ZMIN,ZMAX")
      ->check(number_rule("--counts-z-range", config::NumberRule::kNonNegative))->delimiter(',')->type_name("ZMIN,ZMAX")->capture_default_str();
  cmd->add_option("--counts-z-shells", o->counts_z_shells, "Redshift shells of the cluster counts")->capture_default_str();
  cmd->add_option("--area", o->area_deg2, "Survey area in deg^2 (f_sky and the counts)")->check(number_rule("--area", config::NumberRule::kPositive))->capture_default_str();
  cmd->add_option("--n-source", o->n_source, "Source density per arcmin^2")->check(number_rule("--n-source", config::NumberRule::kPositive))->capture_default_str();
  cmd->add_option("--sigma-gamma", o->sigma_gamma, "Shape noise per component")->check(number_rule("--sigma-gamma", config::NumberRule::kNonNegative))->capture_default_str();
  cmd->add_option("--threads", o->threads, "Threads (0 = all available CPUs)")->check(number_rule("--threads", 0, 1024))->capture_default_str();
  cmd->add_option("-o,--output", o->output, "Output file (CSV: N rows of N values, # header)")->required();
  cmd->add_flag("--overwrite", o->overwrite, "Replace an existing output");
  cmd->add_option("--format", o->format, "csv (the fit's covariance file) or json (inputs, matrix, sigma, terms)")
      ->check(CLI::IsMember({"csv", "json"}))->capture_default_str();
  cmd->add_flag("--local", o->local, "Compute in this process (the default unless --server or ANACAL_SERVER names an anacald)");
  cmd->callback([o, &global] { run_covariance(*o, global); });
}

}  // namespace anacal::cli
