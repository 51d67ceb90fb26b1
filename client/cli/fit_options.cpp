#include "fit_options.h"

#include <filesystem>

#include "anacal/core/error.h"
#include "anacal/io/atomic_file.h"
#include "settings_options.h"

namespace anacal::cli {

void FitModelOptions::add_redshifts(CLI::App& cmd) {
  cmd.add_option("--z-lens", z_lens, "Lens redshift")->required()->check(number_rule("--z-lens", config::NumberRule::kPositive));
  cmd.add_option("--z-source", z_source, "Source redshift (> z-lens)")
      ->required()
      ->check(number_rule("--z-source", config::NumberRule::kPositive));
}

void FitModelOptions::add_concentration(CLI::App& cmd) {
  cmd.add_option("--concentration", concentration, "free, fixed:C or relation")->capture_default_str();
  cmd.add_option("--relation", relation, "c(M) for --concentration relation: table (z = 0.25), ishiyama21, ishiyama21-physical")
      ->check(CLI::IsMember({"table", "ishiyama21", "ishiyama21-physical"}))
      ->capture_default_str();
}

void FitModelOptions::add_model(CLI::App& cmd, const std::string& help) {
  cmd.add_option("--model", model, help)->check(CLI::IsMember({"area-average", "galaxies"}))->capture_default_str();
}

void FitModelOptions::add_scale_cut(CLI::App& cmd) {
  auto* mpc = cmd.add_option("--rmin-mpc", rmin_mpc, "Scale cut: use bins with theta_lo >= R (physical Mpc at z-lens)")
                  ->check(number_rule("--rmin-mpc", config::NumberRule::kNonNegative));
  auto* arcsec = cmd.add_option("--rmin-arcsec", rmin_arcsec, "Scale cut: use bins with theta_lo >= R arcsec")
                     ->check(number_rule("--rmin-arcsec", config::NumberRule::kNonNegative));
  mpc->excludes(arcsec);
  cmd.add_option("--constants", constants, "Constants: lenstronomy or codata")
      ->check(CLI::IsMember({"codata", "codata2018", "astropy", "lenstronomy"}))
      ->capture_default_str();
  cmd.add_option("--cosmology", cosmology, "Cosmology for distances")->capture_default_str();
}

void FitModelOptions::add_sampler(CLI::App& cmd) {
  cmd.add_option("--walkers", walkers, "Ensemble walkers (even)")->capture_default_str();
  cmd.add_option("--steps", steps, "Steps per walker, burn-in included")->capture_default_str();
  cmd.add_option("--burn", burn, "Burn-in steps dropped")->capture_default_str();
  cmd.add_option("--thin", thin, "Keep every N-th step after burn-in")->capture_default_str();
  cmd.add_option("--seed", seed, "Sampler seed")->capture_default_str();
}

void FitModelOptions::add_run(CLI::App& cmd) {
  cmd.add_option("--threads", threads, "Threads (0 = all available CPUs)")
      ->check(number_rule("--threads", 0, 1024))
      ->capture_default_str();
  cmd.add_flag("--optimize-only", optimize_only, "Only the maximum-posterior optimiser (no MCMC)");
}

void FitModelOptions::apply(fit::ProfileFitRequest& r) const {
  r.z_lens = z_lens, r.z_source = z_source;
  r.concentration = concentration;
  r.relation = relation;
  r.model = model;
  r.rmin_mpc = rmin_mpc, r.rmin_arcsec = rmin_arcsec;
  r.constants = constants;
  r.cosmology = cosmology;
  r.walkers = walkers, r.steps = steps, r.burn = burn, r.thin = thin;
  r.seed = seed;
  r.threads = threads;
  r.optimize_only = optimize_only;
}

void FitModelOptions::check_chain_out(const std::string& path, bool local, bool overwrite,
                                      const std::vector<std::string>& inputs) const {
  if (path.empty()) return;
  if (optimize_only)
    core::fail(core::ErrorCode::kInvalidArgument, "--chain-out needs the MCMC: drop --optimize-only (and keep --steps > --burn)");
  if (!local)
    core::fail(core::ErrorCode::kInvalidArgument,
               "--chain-out needs the fit in this process (--local, or no --server/ANACAL_SERVER): anacald's fit "
               "returns the summary, not the chain");
  if (steps <= burn)
    core::fail(core::ErrorCode::kInvalidArgument, "--chain-out needs steps after burn-in (--steps " + std::to_string(steps) +
                                                      " <= --burn " + std::to_string(burn) + ")");
  io::check_output_not_input(path, inputs);
  if (!overwrite && std::filesystem::exists(path))
    core::fail(core::ErrorCode::kAlreadyExists, path + " exists (use --overwrite to replace it)");
}

}  // namespace anacal::cli
