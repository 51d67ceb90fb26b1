#include "settings_options.h"


#include "anacal/config/config_builder.h"

namespace anacal::cli {

void SettingsOptions::add_to(CLI::App& command) {
  command.add_option("--config", config_files, "YAML settings file (repeatable; later files win)")
      ->check(CLI::ExistingFile);
  command.add_option("--set", overrides, "Override one setting, e.g. --set snr_min=10 (repeatable)")
      ->type_name("KEY=VALUE");
}

config::Settings SettingsOptions::build() const {
  config::ConfigBuilder builder;
  for (const auto& file : config_files) builder.add_yaml_file(file);
  for (const auto& assignment : overrides) builder.add_override(assignment);
  return builder.build();
}

}  // namespace anacal::cli
