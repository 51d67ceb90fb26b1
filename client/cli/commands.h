#pragma once
// Each subcommand registers itself on the app and runs through a callback; errors propagate as
// core::Error and become exit codes in main().
#include <CLI/CLI.hpp>

#include "remote/remote_options.h"

namespace anacal::cli {

struct GlobalOptions {
  bool quiet = false;    // -q: only errors
  bool verbose = false;  // -v: also the effective configuration
  remote::RemoteOptions remote;  // --server, --token-file, --tls-ca, --progress, --deadline (remote/remote.h)
};

void register_info(CLI::App& app, const GlobalOptions& global);
void register_health(CLI::App& app, const GlobalOptions& global);
void register_config(CLI::App& app, const GlobalOptions& global);
void register_psf(CLI::App& app, const GlobalOptions& global);
void register_model(CLI::App& app, const GlobalOptions& global);
void register_measure(CLI::App& app, const GlobalOptions& global);
void register_shear(CLI::App& app, const GlobalOptions& global);
void register_profile(CLI::App& app, const GlobalOptions& global);
void register_fit(CLI::App& app, const GlobalOptions& global);
void register_covariance(CLI::App& app, const GlobalOptions& global);
void register_validate(CLI::App& app, const GlobalOptions& global);
// Creates `simulate` with its `catalog` subcommand (cmd_simulate.cpp).
void register_simulate(CLI::App& app, const GlobalOptions& global);
// Adds `cluster` and `constant-shear` to the `simulate` command.
void register_simulate_fields(CLI::App& simulate, const GlobalOptions& global);
// Adds `cluster` to the `validate` command (cmd_validate_cluster.cpp); validate_parent() returns
// that command, creating it if no one has registered it yet.
void register_validate_cluster(CLI::App& validate, const GlobalOptions& global);
CLI::App& validate_parent(CLI::App& app);

// One line on stderr unless -q.
void note(const GlobalOptions& global, const std::string& message);

}  // namespace anacal::cli
