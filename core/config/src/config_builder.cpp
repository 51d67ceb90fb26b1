#include "anacal/config/config_builder.h"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "keys.h"
#include "scalar.h"

namespace anacal::config {
namespace {

using core::ErrorCode;
using detail::KeySpec;
using detail::ScalarValue;

[[noreturn]] void invalid(const std::string& message) { core::fail(ErrorCode::kInvalidArgument, message); }

std::string at_line(const std::string& origin, const YAML::Mark& mark) {
  return mark.is_null() ? origin : origin + ":" + std::to_string(mark.line + 1);
}

ScalarValue scalar_of(const YAML::Node& node) {
  if (node.IsNull()) return {ScalarValue::Form::kNull, ""};
  // "?" = plain (type from the text), "!" = quoted; an explicit !!str also forces a string.
  const std::string& tag = node.Tag();
  bool quoted = tag == "!" || tag == "tag:yaml.org,2002:str";
  return {quoted ? ScalarValue::Form::kQuoted : ScalarValue::Form::kPlain, node.Scalar()};
}

std::string kind_of(const YAML::Node& node) {
  return node.IsMap() ? "a map" : node.IsSequence() ? "a list" : "a value of unknown type";
}

// Entry values are stored as YAML scalar text, so file values and --set values are read back by
// one parser in build().
ScalarValue decode(const std::string& text) { return scalar_of(YAML::Load(text)); }

std::string encode(const ScalarValue& value) {
  switch (value.form) {
    case ScalarValue::Form::kNull:
      return "~";
    case ScalarValue::Form::kQuoted:
      return detail::double_quoted(value.text);
    case ScalarValue::Form::kPlain:
      break;
  }
  // A plain scalar from a nested context may not read back the same on its own (e.g. "---").
  try {
    ScalarValue back = decode(value.text);
    if (back.form == ScalarValue::Form::kPlain && back.text == value.text) return value.text;
  } catch (const YAML::Exception&) {
  }
  return detail::double_quoted(value.text);
}

// Type check at add time, so the error names the line the value came from.
void check_type(const KeySpec& spec, const ScalarValue& value, const std::string& origin) {
  Settings scratch;
  try {
    spec.set(scratch, value);
  } catch (const detail::ValueError& e) {
    invalid(spec.key + " (" + origin + "): " + e.what());
  }
}

[[noreturn]] void unknown_key(const std::string& key, const std::string& origin, const std::string& section,
                              bool bare_allowed) {
  std::string message = "unknown key \"" + key + "\" (" + origin + ")";
  std::string hint = detail::suggestion_for(key);
  if (!hint.empty()) invalid(message + hint);
  if (bare_allowed && section.empty()) invalid(message + "; `anacal-cli config dump` lists every key");
  invalid(message + "; known keys " + (section.empty() ? "at the top level" : "under " + section) + ": " +
          detail::section_members(section));
}

std::string longest_known_section(const std::string& key) {
  std::string best;
  for (std::string_view s : {"fpfs", "observation", "observation.psf"})
    if (key.size() > s.size() && key.compare(0, s.size(), s) == 0 && key[s.size()] == '.') best = std::string(s);
  return best;
}

struct FlatEntry {
  std::string key;
  std::string value;
  std::string origin;
};

void flatten(const YAML::Node& map, const std::string& prefix, const std::string& origin,
             std::vector<FlatEntry>& out) {
  for (const auto& pair : map) {  // the iterator yields values; it->first would dangle
    const YAML::Node key_node = pair.first;
    const YAML::Node value = pair.second;
    std::string where = at_line(origin, key_node.Mark());
    if (!key_node.IsScalar()) invalid(where + ": keys must be names, got " + kind_of(key_node));
    std::string key = prefix.empty() ? key_node.Scalar() : prefix + "." + key_node.Scalar();
    if (const KeySpec* spec = detail::find_key(key)) {
      if (!value.IsNull() && !value.IsScalar())
        invalid(key + " (" + where + "): expects a single value (" + spec->allowed + "), got " + kind_of(value));
      ScalarValue scalar = scalar_of(value);
      check_type(*spec, scalar, where);
      out.push_back({key, encode(scalar), where});
    } else if (detail::is_section(key)) {
      if (value.IsNull()) continue;  // an empty section
      if (!value.IsMap())
        invalid(key + " (" + where + ") is a section: expected a map of its keys (" + detail::section_members(key) +
                "), got " + (value.IsScalar() ? "a single value" : kind_of(value)));
      flatten(value, key, origin, out);
    } else {
      unknown_key(key, where, prefix, false);
    }
  }
}

std::string trim(std::string_view text) {
  const char* space = " \t\r\n";
  auto begin = text.find_first_not_of(space);
  if (begin == std::string_view::npos) return "";
  auto end = text.find_last_not_of(space);
  return std::string(text.substr(begin, end - begin + 1));
}

// The key a --set or a typed value names (canonical, or bare when unambiguous); a section or an
// unknown key is refused naming `origin`.
const KeySpec& spec_for(const std::string& key, const std::string& origin) {
  if (detail::is_section(key))
    invalid("\"" + key + "\" (" + origin + ") is a section; set one of its keys: " + detail::section_members(key));
  auto canonical = detail::resolve_key(key, true, origin);
  if (!canonical) unknown_key(key, origin, longest_known_section(key), true);
  return *detail::find_key(*canonical);
}

}  // namespace

void ConfigBuilder::add_yaml_file(const std::string& path) {
  std::error_code ec;
  auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) core::fail(ErrorCode::kNotFound, "config file not found: " + path);
  if (std::filesystem::is_directory(status)) invalid("config file " + path + " is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) core::fail(ErrorCode::kPermissionDenied, "cannot read config file " + path);
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) core::fail(ErrorCode::kPermissionDenied, "cannot read config file " + path);
  add_yaml_text(text.str(), path);
}

namespace {
// Notes where each document starts; the events themselves are not needed.
class DocumentStarts : public YAML::EventHandler {
 public:
  std::vector<YAML::Mark> starts;
  void OnDocumentStart(const YAML::Mark& mark) override { starts.push_back(mark); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};
}  // namespace

void ConfigBuilder::add_yaml_text(std::string_view text, std::string_view origin_view) {
  const std::string origin(origin_view);
  std::vector<YAML::Node> documents;
  try {
    // Not YAML::LoadAll: yaml-cpp 0.7 loops there forever, allocating, on a token no node can
    // start with (a stray ',': its issue #1040, fixed in 0.8). Its parser reports that token as
    // an empty document again and again, so documents are counted up to three, one that starts
    // where the previous one did is that error, and the one document is loaded on its own.
    std::istringstream in{std::string(text)};
    YAML::Parser parser(in);
    DocumentStarts counter;
    while (counter.starts.size() < 3 && parser.HandleNextDocument(counter)) {
    }
    const auto& starts = counter.starts;
    for (std::size_t i = 1; i < starts.size(); ++i)
      if (starts[i].pos == starts[i - 1].pos)
        invalid(origin + ":" + std::to_string(starts[i].line + 1) + ":" + std::to_string(starts[i].column + 1) +
                ": malformed YAML: unexpected token");
    if (starts.size() > 1)
      invalid(origin + ": expected one YAML document, found " + (starts.size() > 2 ? "3 or more" : "2"));
    if (starts.size() == 1) documents.push_back(YAML::Load(std::string(text)));
  } catch (const YAML::ParserException& e) {
    std::string where = e.mark.is_null() ? origin
                                         : origin + ":" + std::to_string(e.mark.line + 1) + ":" +
                                               std::to_string(e.mark.column + 1);
    invalid(where + ": malformed YAML: " + e.msg);
  } catch (const YAML::Exception& e) {
    invalid(origin + ": malformed YAML: " + e.what());
  }
  if (documents.size() > 1)
    invalid(origin + ": expected one YAML document, found " + std::to_string(documents.size()));
  if (documents.empty() || documents.front().IsNull()) return;
  const YAML::Node& root = documents.front();
  if (!root.IsMap())
    invalid(at_line(origin, root.Mark()) + ": the top level must be a map of keys (" + detail::section_members("") +
            "), got " + (root.IsScalar() ? "a single value" : kind_of(root)));

  std::vector<FlatEntry> flat;
  try {
    flatten(root, "", origin, flat);
  } catch (const YAML::Exception& e) {  // should not happen on a parsed tree; keep the promise of typed errors
    invalid(origin + ": " + e.what());
  }
  // Within one file a repeated key is almost always a mistake; across sources, later ones win.
  std::map<std::string, std::string> first_seen;
  for (const auto& entry : flat) {
    auto [it, inserted] = first_seen.emplace(entry.key, entry.origin);
    if (!inserted) invalid("duplicate key \"" + entry.key + "\" (" + entry.origin + "), first given at " + it->second);
  }
  for (auto& entry : flat) entries_.push_back({std::move(entry.key), std::move(entry.value), std::move(entry.origin)});
}

void ConfigBuilder::add_override(std::string_view assignment, std::string_view origin_text) {
  const std::string origin = origin_text.empty() ? "--set " + std::string(assignment) : std::string(origin_text);
  auto eq = assignment.find('=');
  std::string key = eq == std::string_view::npos ? "" : trim(assignment.substr(0, eq));
  if (key.empty())
    invalid("--set expects key=value (for example --set snr_min=10 or --set observation.psf.fwhm=0.9), got \"" +
            std::string(assignment) + "\"");
  const KeySpec& spec = spec_for(key, origin);

  const std::string value_text(assignment.substr(eq + 1));
  YAML::Node node;
  try {
    node = YAML::Load(value_text);
  } catch (const YAML::Exception& e) {
    invalid(spec.key + " (" + origin + "): the value is not a valid YAML scalar: " + e.msg);
  }
  if (!node.IsNull() && !node.IsScalar())
    invalid(spec.key + " (" + origin + "): expects a single value (" + spec.allowed + "), got " + kind_of(node) +
            "; quote it if it is text");
  ScalarValue scalar = scalar_of(node);
  check_type(spec, scalar, origin);
  entries_.push_back({spec.key, encode(scalar), origin});
}

ConfigBuilder ConfigBuilder::from_settings(const Settings& base, std::string base_origin) {
  ConfigBuilder builder;
  builder.has_base_ = true;
  builder.base_ = base;
  builder.base_origin_ = std::move(base_origin);
  return builder;
}

void ConfigBuilder::add_scalar(std::string_view key_view, int form, std::string text, std::string_view origin_view) {
  const std::string origin(origin_view);
  const KeySpec& spec = spec_for(trim(key_view), origin);
  const ScalarValue scalar{static_cast<ScalarValue::Form>(form), std::move(text)};
  check_type(spec, scalar, origin);
  entries_.push_back({spec.key, encode(scalar), origin});
}

void ConfigBuilder::set_number(std::string_view key, double value, std::string_view origin) {
  if (std::isnan(value)) return add_scalar(key, static_cast<int>(ScalarValue::Form::kNull), "", origin);
  // The shortest text that reads back exactly.
  add_scalar(key, static_cast<int>(ScalarValue::Form::kPlain), core::format_shortest(value), origin);
}

void ConfigBuilder::set_integer(std::string_view key, std::int64_t value, std::string_view origin) {
  add_scalar(key, static_cast<int>(ScalarValue::Form::kPlain), std::to_string(value), origin);
}

void ConfigBuilder::set_string(std::string_view key, std::string_view value, std::string_view origin) {
  add_scalar(key, static_cast<int>(ScalarValue::Form::kQuoted), std::string(value), origin);
}

std::vector<std::string> ConfigBuilder::keys() const {
  std::vector<std::string> out;
  for (const auto& entry : entries_) out.push_back(entry.key);
  return out;
}

Settings ConfigBuilder::build() const {
  Settings settings = has_base_ ? base_ : Settings{};
  std::map<std::string, std::string> origin_of;

  const Entry* preset = nullptr;
  for (const auto& entry : entries_)
    if (entry.key == "preset") preset = &entry;
  std::string preset_origin;
  if (preset) {
    try {
      settings.fpfs = fpfs_preset(detail::parse_choice(decode(preset->value), preset_names()));
    } catch (const detail::ValueError& e) {
      invalid("preset (" + preset->origin + "): " + e.what());
    }
    origin_of["preset"] = preset->origin;
    preset_origin = "from preset " + settings.fpfs.preset;
  }

  for (const auto& entry : entries_) {
    if (&entry == preset || entry.key == "preset") continue;
    const KeySpec* spec = detail::find_key(entry.key);
    if (!spec) invalid("unknown key \"" + entry.key + "\" (" + entry.origin + ")");
    try {
      spec->set(settings, decode(entry.value));
    } catch (const detail::ValueError& e) {
      invalid(entry.key + " (" + entry.origin + "): " + e.what());
    } catch (const YAML::Exception& e) {
      invalid(entry.key + " (" + entry.origin + "): " + e.what());
    }
    origin_of[entry.key] = entry.origin;
  }

  if (auto problem = detail::find_problem(settings)) {
    auto origin = [&](const std::string& key) -> std::string {
      if (auto it = origin_of.find(key); it != origin_of.end()) return it->second;
      if (key.rfind("fpfs.", 0) == 0 && !preset_origin.empty()) return preset_origin;
      return base_origin_;
    };
    invalid(detail::problem_message(*problem->spec, settings, origin));
  }
  return settings;
}

void validate(const Settings& settings) {
  if (auto problem = detail::find_problem(settings))
    invalid(detail::problem_message(*problem->spec, settings, [](const std::string&) { return std::string(); }));
}

std::vector<std::string> known_keys() {
  std::vector<std::string> keys;
  for (const auto& spec : detail::key_specs()) keys.push_back(spec.key);
  return keys;
}

}  // namespace anacal::config
