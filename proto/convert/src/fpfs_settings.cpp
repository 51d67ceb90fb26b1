#include "anacal/proto_convert/fpfs_settings.h"

#include <cmath>
#include <map>

#include "anacal/core/error.h"

namespace anacal::proto_convert {
namespace {

using core::ErrorCode;
using core::fail;
using google::protobuf::FieldDescriptor;

// The settings text of each enum value; the names differ from the value names (anacal071), so
// they are listed, and the reflection test checks every value of the enums is here.
const std::map<std::string, std::string>& enum_texts() {
  static const std::map<std::string, std::string> texts = {
      {"ESTIMATOR_PRESET_ANACAL_071", "anacal071"},
      {"ESTIMATOR_PRESET_PAPER_TABLE1", "paper_table1"},
      {"FPFS_THRESHOLD_UNITS_ABSOLUTE", "absolute"},
      {"FPFS_THRESHOLD_UNITS_SIGMA", "sigma"},
  };
  return texts;
}

}  // namespace

std::string enum_setting_text(const google::protobuf::EnumValueDescriptor& value) {
  auto it = enum_texts().find(value.name());
  return it == enum_texts().end() ? std::string() : it->second;
}

v1::EstimatorPreset preset_to_proto(const std::string& name, const std::string& field) {
  const google::protobuf::EnumDescriptor& e = *v1::EstimatorPreset_descriptor();
  for (int i = 0; i < e.value_count(); ++i)
    if (enum_setting_text(*e.value(i)) == name) return static_cast<v1::EstimatorPreset>(e.value(i)->number());
  std::string known;
  for (const std::string& n : config::preset_names()) known += (known.empty() ? "" : ", ") + n;
  fail(ErrorCode::kInvalidArgument, field + ": unknown preset \"" + name + "\" (known: " + known + ")");
}

v1::FpfsSettings to_proto(const config::FpfsSettings& s) {
  v1::FpfsSettings p;
  p.set_preset(preset_to_proto(s.preset, "preset"));
  p.set_npix(s.npix);
  p.set_kmax_thres(s.kmax_thres);
  p.set_bound(s.bound);
  p.set_sigma_shapelets(s.sigma_shapelets);
  p.set_sigma_shapelets1(s.sigma_shapelets1);
  p.set_sigma_shapelets2(s.sigma_shapelets2);
  p.set_pthres(s.pthres);
  p.set_fthres(s.fthres);
  p.set_omega_r2(s.omega_r2);
  p.set_r2_min(s.r2_min);
  p.set_omega_v(s.omega_v);
  p.set_v_min(s.v_min);
  p.set_snr_min(s.snr_min);
  p.set_c0(s.c0);
  p.set_m00_max(s.m00_max ? *s.m00_max : -1.0);
  p.set_threshold_units(s.threshold_units == config::ThresholdUnits::kSigma ? v1::FPFS_THRESHOLD_UNITS_SIGMA
                                                                             : v1::FPFS_THRESHOLD_UNITS_ABSOLUTE);
  return p;
}

void add_fpfs_settings(config::ConfigBuilder& builder, const v1::FpfsSettings& m, const std::string& origin_prefix) {
  // Each field to the settings key of its name, by reflection: a field added to FpfsSettings maps
  // without code here, and one that names no key fails every request and the reflection test.
  const google::protobuf::Reflection& reflection = *m.GetReflection();
  for (const FpfsSettingsField& f : fpfs_settings_fields()) {
    if (!reflection.HasField(m, f.field)) continue;
    const std::string origin = origin_prefix + f.field->name();
    switch (f.field->cpp_type()) {
      case FieldDescriptor::CPPTYPE_INT32:
        builder.set_integer(f.key, reflection.GetInt32(m, f.field), origin);
        break;
      case FieldDescriptor::CPPTYPE_DOUBLE: {
        double v = reflection.GetDouble(m, f.field);
        if (f.key == "fpfs.m00_max" && v < 0) v = std::nan("");  // NaN or negative = no upper cut
        builder.set_number(f.key, v, origin);
        break;
      }
      case FieldDescriptor::CPPTYPE_ENUM: {
        const int number = reflection.GetEnumValue(m, f.field);
        if (number == 0) break;  // UNSPECIFIED: not given
        const google::protobuf::EnumValueDescriptor* value = f.field->enum_type()->FindValueByNumber(number);
        const std::string text = value ? enum_setting_text(*value) : std::string();
        if (text.empty()) fail(ErrorCode::kInvalidArgument, origin + ": unknown enum value " + std::to_string(number));
        builder.set_string(f.key, text, origin);
        break;
      }
      default:
        fail(ErrorCode::kInternal, "FpfsSettings." + f.field->name() + " has a type the settings mapping lacks");
    }
  }
}

config::FpfsSettings fpfs_settings_over(const config::FpfsSettings& base, const v1::FpfsSettings& m,
                                        const std::string& field) {
  config::Settings settings;
  settings.fpfs = base;
  config::ConfigBuilder builder = config::ConfigBuilder::from_settings(settings, "the defaults");
  add_fpfs_settings(builder, m, field + ".");
  return builder.build().fpfs;
}

const std::vector<FpfsSettingsField>& fpfs_settings_fields() {
  static const std::vector<FpfsSettingsField> fields = [] {
    std::vector<std::string> keys;  // the fpfs block: `preset` and fpfs.*
    for (const std::string& k : config::known_keys())
      if (k == "preset" || k.starts_with("fpfs.")) keys.push_back(k);
    const google::protobuf::Descriptor& d = *v1::FpfsSettings::descriptor();
    std::vector<FpfsSettingsField> out;
    for (int i = 0; i < d.field_count(); ++i) {
      const FieldDescriptor* f = d.field(i);
      std::vector<std::string> match;
      for (const std::string& k : keys)
        if (k == f->name() || k == "fpfs." + f->name()) match.push_back(k);
      if (match.size() != 1)
        fail(ErrorCode::kInternal, "FpfsSettings." + f->name() + " matches " + std::to_string(match.size()) +
                                       " settings keys (needs exactly one)");
      out.push_back({f, match[0]});
    }
    return out;
  }();
  return fields;
}

}  // namespace anacal::proto_convert
