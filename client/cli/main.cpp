// anacal-cli: the command-line front end of anacald. Results go to stdout or files, messages to
// stderr; exit codes are documented in docs/cli.md and exit_codes.h.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/core/version.h"
#include "anacal/io/atomic_file.h"
#include "commands.h"
#include "exit_codes.h"
#include "jobs_command.h"
#include "remote/remote.h"
#include "suggest.h"

namespace anacal::cli {

void note(const GlobalOptions& global, const std::string& message) {
  if (!global.quiet) std::cerr << message << '\n';
}

namespace {

// --help shows each option's default, except sentinels that mean "unset" (a 0 where the option
// must be > 0, -1, nan, an empty list), required options, and options whose description states
// the real default ("(default: from the header)"): there the captured value would mislead.
void tidy_help_defaults(CLI::App& app) {
  for (CLI::Option* opt : app.get_options()) {
    const std::string d = opt->get_default_str(), type = opt->get_type_name();
    const bool positive_only = type.find(":> 0") != std::string::npos || type.find("in [1") != std::string::npos;
    if (d.empty()) continue;
    if (opt->get_required() || d == "[]" || d == "nan" || d == "-1" || (d == "0" && positive_only) ||
        opt->get_description().find("(default") != std::string::npos)
      opt->default_str("");
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) tidy_help_defaults(*sub);
}

int run(int argc, char** argv) {
  CLI::App app{"anacal-cli: simulate cluster fields, measure shears with AnaCal/FPFS, fit masses"};
  app.require_subcommand(1);
  app.set_version_flag("--version",
                       "anacal-cli " + core::product_version() + " (git " + core::git_revision() + ")");
  // Every option shows its default in --help (subcommands copy these option defaults).
  app.option_defaults()->always_capture_default();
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
  tidy_help_defaults(app);
  // `anacal-cli --local fit profile ...`: the per-command --local may also come first.
  const std::vector<std::string> args = move_command_flags(app, {argv + 1, argv + argc}, {"--local"});
  std::vector<const char*> parse_argv = {argv[0]};
  for (const std::string& a : args) parse_argv.push_back(a.c_str());
  try {
    app.parse(static_cast<int>(parse_argv.size()), parse_argv.data());
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a command's own exit status (e.g. health: 4 = not serving)
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints help/version to stdout, usage errors to stderr
    if (rc == 0) return kExitOk;
    if (const auto hint = suggestion(app, args)) std::cerr << "anacal-cli: " << *hint << '\n';
    return kExitUsage;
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
