#pragma once
// The --config FILE and --set key=value options shared by every command that uses settings.
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "anacal/config/settings.h"
#include "remote/number_rule.h"  // number_rule(), used with these options

namespace anacal::cli {

struct SettingsOptions {
  std::string preset;  // --preset NAME: the same as --set preset=NAME
  std::vector<std::string> config_files;
  std::vector<std::string> overrides;

  void add_to(CLI::App& command);
  // Defaults < --preset < each --config file (in order) < each --set (in order); validated. A
  // preset given in a file or a --set wins over --preset (the last preset key wins).
  config::Settings build() const;
  // The same for commands that simulate their own observation (validate): only the estimator's
  // keys (fpfs.*, preset) are allowed; any other key is kInvalidArgument naming it and `command`.
  config::FpfsSettings build_fpfs_only(const std::string& command) const;
};

}  // namespace anacal::cli
