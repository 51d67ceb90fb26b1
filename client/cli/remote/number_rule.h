#pragma once
// The shared number rule (config/numbers.h: finite, not subnormal, > 0 or >= 0 where needed, or
// within bounds) as a CLI11 check on a numeric option, for every anacal-cli option including the
// global ones of this layer (--deadline). A violation is a core::Error (kInvalidArgument, exit 3)
// naming the option, like a bad --set value; text that is not a number is left to CLI11 (usage,
// exit 2).
#include <CLI/CLI.hpp>

#include <string>

#include "anacal/config/numbers.h"

namespace anacal::cli {

CLI::Validator number_rule(const std::string& option, config::NumberRule rule);
// The same with bounds lo <= value <= hi (also for integer options: sizes, counts), exit 3 outside.
CLI::Validator number_rule(const std::string& option, double lo, double hi);

}  // namespace anacal::cli
