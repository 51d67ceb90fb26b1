#pragma once
// The --config FILE and --set key=value options shared by every command that uses settings.
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "anacal/config/settings.h"
#include "remote/number_rule.h"  // number_rule(), used with these options

namespace anacal::cli {

struct SettingsOptions {
  std::vector<std::string> config_files;
  std::vector<std::string> overrides;

  void add_to(CLI::App& command);
  // Defaults < each --config file (in order) < each --set (in order); validated.
  config::Settings build() const;
};

}  // namespace anacal::cli
