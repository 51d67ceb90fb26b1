#include "settings_options.h"


#include "anacal/config/config_builder.h"
#include "anacal/core/error.h"

namespace anacal::cli {

void SettingsOptions::add_to(CLI::App& command) {
  std::string names;
  for (const auto& n : config::preset_names()) names += (names.empty() ? "" : "|") + n;
  command.add_option("--preset", preset, "Estimator preset (" + names + "); the same as --set preset=NAME")
      ->type_name("NAME");
  command.add_option("--config", config_files, "YAML settings file (repeatable; later files win)")
      ->check(CLI::ExistingFile);
  command.add_option("--set", overrides, "Override one setting, e.g. --set snr_min=10 (repeatable)")
      ->type_name("KEY=VALUE");
}

namespace {

config::ConfigBuilder layered(const SettingsOptions& o) {
  config::ConfigBuilder builder;
  if (!o.preset.empty()) builder.add_override("preset=" + o.preset, "--preset " + o.preset);
  for (const auto& file : o.config_files) builder.add_yaml_file(file);
  for (const auto& assignment : o.overrides) builder.add_override(assignment);
  return builder;
}

}  // namespace

config::Settings SettingsOptions::build() const { return layered(*this).build(); }

config::FpfsSettings SettingsOptions::build_fpfs_only(const std::string& command) const {
  const config::ConfigBuilder builder = layered(*this);
  for (const std::string& key : builder.keys())
    if (key != "preset" && key.rfind("fpfs.", 0) != 0)
      core::fail(core::ErrorCode::kInvalidArgument,
                 command + ": setting '" + key + "' does not apply (only the estimator's fpfs.* keys and preset do; " +
                     command + " simulates its own observation, see its options)");
  return builder.build().fpfs;
}

}  // namespace anacal::cli
