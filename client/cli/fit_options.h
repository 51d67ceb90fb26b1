#pragma once
// The fit settings that `fit profile` and `fit catalog` share: redshifts, concentration, forward
// model, scale cut, constants and cosmology, sampler and threads. Each add_* registers one group
// of options (the two commands list the groups in different orders, so --help keeps each
// command's order); apply() copies them into the core's request.
#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>
#include <utility>

#include "anacal/fit/fit_request.h"

namespace anacal::cli {

struct FitModelOptions {
  // The default of --model differs: area-average for `fit profile`, galaxies for `fit catalog`.
  explicit FitModelOptions(std::string default_model) : model(std::move(default_model)) {}

  double z_lens = 0, z_source = 0;
  std::string concentration = "free";
  std::string relation = "table";
  std::string model;
  double rmin_mpc = 0, rmin_arcsec = 0;
  std::string constants = "lenstronomy";
  std::string cosmology = "planck18";
  int walkers = 32, steps = 10000, burn = 5000, thin = 1;
  std::uint64_t seed = 1;
  int threads = 0;
  bool optimize_only = false;

  void add_redshifts(CLI::App& command);      // --z-lens, --z-source (both required)
  void add_concentration(CLI::App& command);  // --concentration, --relation
  // --model; the help differs between the commands.
  void add_model(CLI::App& command, const std::string& help);
  void add_scale_cut(CLI::App& command);  // --rmin-mpc | --rmin-arcsec, --constants, --cosmology
  void add_sampler(CLI::App& command);    // --walkers, --steps, --burn, --thin, --seed
  void add_run(CLI::App& command);        // --threads, --optimize-only

  // Every setting above into `request` (its data, labels and galaxy model are the caller's).
  void apply(fit::ProfileFitRequest& request) const;
  // --chain-out FILE: refused (exit 3) with --optimize-only or when the fit runs on anacald
  // (`local` false: anacald returns the summary, not the chain), and when FILE exists without overwrite or is one of `inputs`.
  void check_chain_out(const std::string& path, bool local, bool overwrite, const std::vector<std::string>& inputs) const;
};

}  // namespace anacal::cli
