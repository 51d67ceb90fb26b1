#pragma once
// anacal.v1 FpfsSettings <-> config::FpfsSettings: the one conversion of the FPFS settings, used by
// measurement (layered_settings, EstimatorConfig.fpfs and its deprecated flat fields) and by the
// validation configs (fpfs_settings and the deprecated ValidationFpfsSettings).
#include <google/protobuf/descriptor.h>

#include <string>
#include <vector>

#include "anacal/config/config_builder.h"
#include "anacal/config/settings.h"
#include "anacal/v1/common.pb.h"

namespace anacal::proto_convert {

// Every field set (m00_max none = -1), so applying it over any base gives `s` back.
v1::FpfsSettings to_proto(const config::FpfsSettings& s);

// Adds the fields of `m` that are set to `builder` through its typed setters (--set's type and
// range checks, its precedence; a preset as the `preset` key, which resets the fpfs block first).
// Each entry's origin is `origin_prefix` + the field name (e.g. "estimator.fpfs.snr_min").
// An enum value outside the enum is kInvalidArgument naming the field; UNSPECIFIED = not given.
void add_fpfs_settings(config::ConfigBuilder& builder, const v1::FpfsSettings& m, const std::string& origin_prefix);

// FpfsSettings' semantics on their own: the preset's values (or `base` when no preset is set),
// then every field that is set; checked as --set checks (kInvalidArgument naming `field`.<name>).
config::FpfsSettings fpfs_settings_over(const config::FpfsSettings& base, const v1::FpfsSettings& m,
                                        const std::string& field);

// Every field of FpfsSettings with the settings key of its name (found by reflection against
// config::known_keys(); kInternal if a field matches no key or several).
struct FpfsSettingsField {
  const google::protobuf::FieldDescriptor* field;
  std::string key;  // canonical key: "preset" or "fpfs.<name>"
};
const std::vector<FpfsSettingsField>& fpfs_settings_fields();

// The EstimatorPreset of a preset name ("paper_table1"); kInvalidArgument naming `field` if none.
v1::EstimatorPreset preset_to_proto(const std::string& name, const std::string& field);

// The settings text of an enum value of FpfsSettings ("paper_table1", "sigma"); "" for
// UNSPECIFIED and for a value this table lacks (the reflection test lists them all).
std::string enum_setting_text(const google::protobuf::EnumValueDescriptor& value);

}  // namespace anacal::proto_convert
