#pragma once
// The --config FILE and --set key=value options shared by every command that uses settings.
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "anacal/config/numbers.h"
#include "anacal/config/settings.h"

namespace anacal::cli {

// The shared number rule (config/numbers.h: finite, not subnormal, > 0 or >= 0 where needed) as a
// CLI11 check on a numeric option. A violation is a core::Error (kInvalidArgument, exit 3) naming
// the option, like a bad --set value; text that is not a number is left to CLI11 (usage, exit 2).
CLI::Validator number_rule(const std::string& option, config::NumberRule rule);
// The same with bounds lo <= value <= hi (also for integer options: sizes, counts), exit 3 outside.
CLI::Validator number_rule(const std::string& option, double lo, double hi);

struct SettingsOptions {
  std::vector<std::string> config_files;
  std::vector<std::string> overrides;

  void add_to(CLI::App& command);
  // Defaults < each --config file (in order) < each --set (in order); validated.
  config::Settings build() const;
};

}  // namespace anacal::cli
