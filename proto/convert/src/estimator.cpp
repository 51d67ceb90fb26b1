#include "anacal/proto_convert/estimator.h"

#include <cmath>

#include "anacal/config/config_builder.h"
#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/proto_convert/fpfs_settings.h"

namespace anacal::proto_convert {
namespace {

using core::ErrorCode;
using core::fail;
using google::protobuf::FieldDescriptor;

bool is_fpfs_field_name(const std::string& name) {
  return v1::FpfsSettings::descriptor()->FindFieldByName(name) != nullptr;
}

// Set, and for an enum not UNSPECIFIED (which means "not given").
bool given(const v1::FpfsSettings& m, const FieldDescriptor* f) {
  const google::protobuf::Reflection& r = *m.GetReflection();
  if (!r.HasField(m, f)) return false;
  return f->cpp_type() != FieldDescriptor::CPPTYPE_ENUM || r.GetEnumValue(m, f) != 0;
}

std::string value_text(const v1::FpfsSettings& m, const FieldDescriptor* f) {
  const google::protobuf::Reflection& r = *m.GetReflection();
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_INT32: return std::to_string(r.GetInt32(m, f));
    case FieldDescriptor::CPPTYPE_DOUBLE: return core::format_shortest(r.GetDouble(m, f));
    case FieldDescriptor::CPPTYPE_ENUM: {
      const auto* v = f->enum_type()->FindValueByNumber(r.GetEnumValue(m, f));
      return v ? v->name() : std::to_string(r.GetEnumValue(m, f));
    }
    default: return "?";
  }
}

bool same_setting(const v1::FpfsSettings& a, const v1::FpfsSettings& b, const FpfsSettingsField& f) {
  const google::protobuf::Reflection& r = *a.GetReflection();
  switch (f.field->cpp_type()) {
    case FieldDescriptor::CPPTYPE_INT32: return r.GetInt32(a, f.field) == r.GetInt32(b, f.field);
    case FieldDescriptor::CPPTYPE_ENUM: return r.GetEnumValue(a, f.field) == r.GetEnumValue(b, f.field);
    case FieldDescriptor::CPPTYPE_DOUBLE: {
      const double x = r.GetDouble(a, f.field), y = r.GetDouble(b, f.field);
      auto none = [&](double v) { return std::isnan(v) || (f.key == "fpfs.m00_max" && v < 0); };
      return x == y || (none(x) && none(y));  // m00_max: -1 and NaN both say "no cut"
    }
    default: return false;
  }
}

// A setting given both in a deprecated flat field and in .fpfs must agree.
void refuse_conflicts(const v1::FpfsSettings& flat, const v1::FpfsSettings& fpfs) {
  for (const FpfsSettingsField& f : fpfs_settings_fields()) {
    if (!given(flat, f.field) || !given(fpfs, f.field) || same_setting(flat, fpfs, f)) continue;
    const std::string& name = f.field->name();
    fail(ErrorCode::kInvalidArgument, "estimator." + name + " = " + value_text(flat, f.field) + " and estimator.fpfs." +
                                          name + " = " + value_text(fpfs, f.field) + " differ: give " + name +
                                          " once, in estimator.fpfs (estimator." + name + " is deprecated)");
  }
}

}  // namespace

v1::FpfsSettings deprecated_fpfs_fields(const v1::EstimatorConfig& e) {
  v1::FpfsSettings out;
  const google::protobuf::Reflection& from = *e.GetReflection();
  const google::protobuf::Reflection& to = *out.GetReflection();
  const google::protobuf::Descriptor& d = *v1::EstimatorConfig::descriptor();
  for (int i = 0; i < d.field_count(); ++i) {
    const FieldDescriptor* f = d.field(i);
    const FieldDescriptor* target = v1::FpfsSettings::descriptor()->FindFieldByName(f->name());
    if (!target || !from.HasField(e, f)) continue;  // proto3 `preset` (no presence): "has" = not UNSPECIFIED
    if (target->cpp_type() != f->cpp_type() || f->is_repeated())
      fail(ErrorCode::kInternal, "EstimatorConfig." + f->name() + " and FpfsSettings." + f->name() + " differ in type");
    switch (f->cpp_type()) {
      case FieldDescriptor::CPPTYPE_INT32: to.SetInt32(&out, target, from.GetInt32(e, f)); break;
      case FieldDescriptor::CPPTYPE_DOUBLE: to.SetDouble(&out, target, from.GetDouble(e, f)); break;
      case FieldDescriptor::CPPTYPE_ENUM: to.SetEnumValue(&out, target, from.GetEnumValue(e, f)); break;
      default: fail(ErrorCode::kInternal, "EstimatorConfig." + f->name() + " has a type the settings mapping lacks");
    }
  }
  return out;
}

config::Settings layered_settings(const config::Settings& defaults, const v1::EstimatorConfig& e) {
  config::ConfigBuilder builder = config::ConfigBuilder::from_settings(defaults, "server defaults");
  for (int i = 0; i < e.yaml_size(); ++i) builder.add_yaml_text(e.yaml(i), "estimator.yaml[" + std::to_string(i) + "]");
  for (const auto& o : e.overrides()) builder.add_override(o);
  // The typed fields last (they win, as anacal-cli's dedicated options over --set). The flat
  // FPFS fields and .fpfs may both be given only with equal values, so their order is moot.
  const v1::FpfsSettings flat = deprecated_fpfs_fields(e);
  refuse_conflicts(flat, e.fpfs());
  add_fpfs_settings(builder, flat, "estimator.");
  add_fpfs_settings(builder, e.fpfs(), "estimator.fpfs.");
  const google::protobuf::Reflection& reflection = *e.GetReflection();
  for (const EstimatorField& f : estimator_fields()) {
    if (!reflection.HasField(e, f.field)) continue;
    const std::string origin = "estimator." + f.field->name();
    switch (f.field->cpp_type()) {
      case FieldDescriptor::CPPTYPE_INT32:
        builder.set_integer(f.key, reflection.GetInt32(e, f.field), origin);
        break;
      case FieldDescriptor::CPPTYPE_DOUBLE:
        builder.set_number(f.key, reflection.GetDouble(e, f.field), origin);
        break;
      default:
        fail(ErrorCode::kInternal, "EstimatorConfig." + f.field->name() + " has a type the settings mapping lacks");
    }
  }
  return builder.build();
}

const std::vector<EstimatorField>& estimator_fields() {
  static const std::vector<EstimatorField> fields = [] {
    const std::vector<std::string> keys = config::known_keys();
    const google::protobuf::Descriptor& d = *v1::EstimatorConfig::descriptor();
    std::vector<EstimatorField> out;
    for (int i = 0; i < d.field_count(); ++i) {
      const FieldDescriptor* f = d.field(i);
      // yaml, overrides, .fpfs and the deprecated FPFS fields: above
      if (f->is_repeated() || f->message_type() || is_fpfs_field_name(f->name())) continue;
      std::vector<std::string> match;
      for (const std::string& k : keys)
        if (k == f->name() || k.ends_with("." + f->name()))
          match.push_back(k);
      if (match.size() != 1)
        fail(ErrorCode::kInternal, "EstimatorConfig." + f->name() + " matches " + std::to_string(match.size()) +
                                       " settings keys (needs exactly one)");
      out.push_back({f, match[0]});
    }
    return out;
  }();
  return fields;
}

}  // namespace anacal::proto_convert
