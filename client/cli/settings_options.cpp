#include "settings_options.h"

#include <cstdlib>
#include <functional>

#include "anacal/config/config_builder.h"

namespace anacal::cli {

namespace {

// `check` runs on the option's text when it is a number (strtod reads all of it); other text is
// left to CLI11's conversion (a usage error, exit 2).
CLI::Validator numeric_check(std::function<void(double)> check, const std::string& description) {
  return CLI::Validator(
      [check](std::string& text) {
        char* end = nullptr;
        const double value = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size()) return std::string();  // CLI11's conversion error
        check(value);
        return std::string();
      },
      description);
}

}  // namespace

CLI::Validator number_rule(const std::string& option, config::NumberRule rule) {
  return numeric_check([option, rule](double value) { config::require_number(option, value, rule); },
                       config::rule_text(rule));
}

CLI::Validator number_rule(const std::string& option, double lo, double hi) {
  return numeric_check([option, lo, hi](double value) { config::require_number(option, value, lo, hi); },
                       config::range_text(lo, hi));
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
