#pragma once
// Settings from layered sources: built-in defaults, then YAML files, then `key=value` overrides,
// in the order added. A `preset` key (wherever given; the last one wins) first resets the fpfs
// block to that preset, then every other key is applied in order. Keys may be dotted
// ("fpfs.snr_min", "observation.psf.fwhm") or bare when unambiguous ("snr_min", "fwhm").
// Unknown keys, wrong types and out-of-range values are kInvalidArgument errors that name the key
// and its source (file:line or --set).
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "anacal/config/settings.h"

namespace anacal::config {

class ConfigBuilder {
 public:
  // Layers over the built-in defaults.
  ConfigBuilder() = default;
  // Layers over `base` (e.g. a server's configured defaults), named `base_origin` in messages. A
  // preset given to the builder still resets the whole fpfs block, base's included.
  static ConfigBuilder from_settings(const Settings& base, std::string base_origin);

  void add_yaml_file(const std::string& path);  // kNotFound if missing
  void add_yaml_text(std::string_view text, std::string_view origin);
  // "key=value"; value parsed as YAML scalar. Errors name `origin` (default "--set key=value").
  void add_override(std::string_view assignment, std::string_view origin = {});
  // Typed values for a key (canonical or bare when unambiguous), with a --set's type and range
  // checks and its precedence (in order with the other entries); nothing is printed and re-parsed.
  // A NaN number means "none" (no value) for the optional keys. The origin names the source.
  void set_number(std::string_view key, double value, std::string_view origin);
  void set_integer(std::string_view key, std::int64_t value, std::string_view origin);
  void set_string(std::string_view key, std::string_view value, std::string_view origin);
  Settings build() const;  // validated
  // The canonical dotted keys given so far (files and overrides, in order; "preset" for a preset),
  // e.g. for a command that uses only part of the settings and must refuse the rest.
  std::vector<std::string> keys() const;

 private:
  struct Entry {
    std::string key;  // canonical dotted key
    std::string value;
    std::string origin;
  };
  void add_scalar(std::string_view key, int form, std::string text, std::string_view origin);
  std::vector<Entry> entries_;
  bool has_base_ = false;
  Settings base_;
  std::string base_origin_ = "default";
};

// Throws kInvalidArgument naming the first offending key.
void validate(const Settings& settings);

// Every key with its value, as canonical YAML. With comments, each key carries a one-line
// description (the `config dump` output, like `sex -d`). The SHA-256 is over the dump without
// comments, so it identifies the effective values only.
std::string dump_yaml(const Settings& settings, bool with_comments = true);
std::string settings_sha256(const Settings& settings);

// All canonical dotted keys, in dump order (for help texts and completion).
std::vector<std::string> known_keys();

}  // namespace anacal::config
