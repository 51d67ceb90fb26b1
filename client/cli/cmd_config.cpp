// `anacal-cli config dump`: the effective configuration as commented YAML (like `sex -d`), loadable
// again with --config, with its SHA-256 in a comment.
#include <iostream>

#include "anacal/config/config_builder.h"
#include "commands.h"
#include "settings_options.h"

namespace anacal::cli {
namespace {

struct DumpOptions {
  SettingsOptions settings;
  bool no_comments = false;
};

void run_dump(const DumpOptions& options) {
  const config::Settings settings = options.settings.build();
  // The commented dump states its SHA-256 in its header; the bare one gets it as a first line.
  if (options.no_comments) std::cout << "# sha256: " << config::settings_sha256(settings) << '\n';
  std::cout << config::dump_yaml(settings, !options.no_comments);
}

}  // namespace

void register_config(CLI::App& app, const GlobalOptions&) {
  CLI::App* config_cmd = app.add_subcommand("config", "Inspect the configuration");
  config_cmd->require_subcommand(1);
  auto options = std::make_shared<DumpOptions>();
  CLI::App* dump = config_cmd->add_subcommand("dump", "Print the effective configuration as YAML");
  options->settings.add_to(*dump);
  dump->add_flag("--no-comments", options->no_comments, "Values only");
  dump->callback([options] { run_dump(*options); });
}

}  // namespace anacal::cli
