#pragma once
// The table of configuration keys: canonical dotted name, dump comment, allowed values, and how
// each is parsed into, printed from and checked on Settings. Internal to core/config.
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "anacal/config/settings.h"
#include "scalar.h"

namespace anacal::config::detail {

struct KeySpec {
  std::string key;                   // canonical dotted key
  std::vector<std::string> comment;  // dump comment lines
  std::string allowed;               // allowed values, in words (messages and dump)
  std::string related_key;           // another key the check depends on ("" if none)
  std::function<void(Settings&, const ScalarValue&)> set;  // throws ValueError on a type error
  std::function<std::string(const Settings&)> yaml_value;  // canonical YAML scalar
  std::function<bool(const Settings&)> valid;              // range (and cross-key) check
};

const std::vector<KeySpec>& key_specs();  // dump order
const KeySpec* find_key(std::string_view canonical);

// Maps that group keys: "fpfs", "observation", "observation.psf".
bool is_section(std::string_view dotted);
// Names directly under a section ("" = top level), for messages.
std::string section_members(std::string_view section);

// Canonical key for `key`: exact, or with `allow_bare` a unique dotted suffix ("snr_min",
// "psf.fwhm"). nullopt if unknown; kInvalidArgument if ambiguous.
std::optional<std::string> resolve_key(std::string_view key, bool allow_bare, const std::string& origin);

// "; did you mean "fpfs.snr_min"?" or "" when no key is close.
std::string suggestion_for(std::string_view unknown);

struct Problem {
  const KeySpec* spec;
};
// The first key (in dump order) whose value is out of range.
std::optional<Problem> find_problem(const Settings& settings);
// "<key> = <value> (<origin>): must be <allowed>", plus the related key's value; origin_of(key)
// names where a key was set ("" = not recorded).
std::string problem_message(const KeySpec& spec, const Settings& settings,
                            const std::function<std::string(const std::string&)>& origin_of);

}  // namespace anacal::config::detail
