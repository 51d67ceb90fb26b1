#include "settings_options.h"

#include <cstdlib>

#include "anacal/config/config_builder.h"

namespace anacal::cli {

CLI::Validator number_rule(const std::string& option, config::NumberRule rule) {
  return CLI::Validator(
      [option, rule](std::string& text) {
        char* end = nullptr;
        const double value = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size()) return std::string();  // CLI11's conversion error
        config::require_number(option, value, rule);
        return std::string();
      },
      config::rule_text(rule));
}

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
