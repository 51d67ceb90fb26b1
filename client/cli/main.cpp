// anacal-cli: the command-line front end of anacald. Results go to stdout or files, messages to
// stderr; exit codes are documented in docs/cli.md and exit_codes.h.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

#include "anacal/core/error.h"
#include "anacal/core/version.h"
#include "anacal/io/atomic_file.h"
#include "commands.h"
#include "exit_codes.h"
#include "jobs_command.h"
#include "remote/remote.h"

namespace anacal::cli {

void note(const GlobalOptions& global, const std::string& message) {
  if (!global.quiet) std::cerr << message << '\n';
}

namespace {

int run(int argc, char** argv) {
  CLI::App app{"anacal-cli: simulate cluster fields, measure shears with AnaCal/FPFS, fit masses"};
  app.require_subcommand(1);
  app.set_version_flag("--version",
                       "anacal-cli " + core::product_version() + " (git " + core::git_revision() + ")");
  GlobalOptions global;
  app.add_flag("-q,--quiet", global.quiet, "Print only errors");
  app.add_flag("-v,--verbose", global.verbose, "Also print the effective configuration");
  remote::add_remote_options(app, global.remote);
  app.fallthrough();  // global options (-q, --server, --progress, ...) also after the command
  app.footer("Exit codes: 0 ok, 1 failed, 2 usage, 3 bad input, 4 server unavailable, "
             "5 resource limit, 130 interrupted (docs/cli.md).");
  register_info(app, global);
  register_health(app, global);
  register_config(app, global);
  register_psf(app, global);
  register_model(app, global);
  register_measure(app, global);
  register_shear(app, global);
  register_profile(app, global);
  register_fit(app, global);
  register_covariance(app, global);
  register_validate(app, global);
  register_simulate(app, global);
  register_simulate_fields(*app.get_subcommand("simulate"), global);
  register_jobs(app, global);
  register_validate_cluster(validate_parent(app), global);
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a command's own exit status (e.g. health: 4 = not serving)
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints help/version to stdout, usage errors to stderr
    return rc == 0 ? kExitOk : kExitUsage;
  }
  return kExitOk;
}

}  // namespace
}  // namespace anacal::cli

int main(int argc, char** argv) {
  using namespace anacal;
  // A SIGINT/SIGTERM/SIGHUP while an output is being written removes its temporary file before the
  // signal ends the process (a remote call's Ctrl-C handling takes SIGINT over while it lives).
  io::remove_temp_outputs_on_signals();
  try {
    return cli::run(argc, argv);
  } catch (const cli::remote::RemoteError& e) {
    std::cerr << "anacal-cli: error: " << e.what() << '\n';
    return e.exit_code();
  } catch (const core::Error& e) {
    std::cerr << "anacal-cli: error: " << e.what() << '\n';
    return cli::exit_code_for(e.code());
  } catch (const std::bad_alloc&) {
    std::cerr << "anacal-cli: error: out of memory\n";
    return cli::kExitResourceLimit;
  } catch (const std::exception& e) {
    std::cerr << "anacal-cli: internal error: " << e.what() << '\n';
    return cli::kExitFailed;
  }
}
