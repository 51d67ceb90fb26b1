#include "anacal/proto_convert/estimator.h"

#include <cmath>

#include "anacal/config/config_builder.h"
#include "anacal/core/error.h"

namespace anacal::proto_convert {

using core::ErrorCode;
using core::fail;

config::Settings layered_settings(const config::Settings& defaults, const v1::EstimatorConfig& e) {
  config::ConfigBuilder builder = config::ConfigBuilder::from_settings(defaults, "server defaults");
  for (int i = 0; i < e.yaml_size(); ++i) builder.add_yaml_text(e.yaml(i), "estimator.yaml[" + std::to_string(i) + "]");
  for (const auto& o : e.overrides()) builder.add_override(o);
  if (e.preset() == v1::ESTIMATOR_PRESET_ANACAL_071) builder.add_override("preset=anacal071", "estimator.preset");
  if (e.preset() == v1::ESTIMATOR_PRESET_PAPER_TABLE1) builder.add_override("preset=paper_table1", "estimator.preset");
  // The typed fields last (they win, as anacal-cli's dedicated options over --set), each to the
  // settings key of its name, by reflection: a field added to EstimatorConfig maps without code
  // here, and one that names no key fails every request and the test that lists the fields.
  const google::protobuf::Reflection& reflection = *e.GetReflection();
  for (const EstimatorField& f : estimator_fields()) {
    if (!reflection.HasField(e, f.field)) continue;
    const std::string origin = "estimator." + f.field->name();
    switch (f.field->cpp_type()) {
      case google::protobuf::FieldDescriptor::CPPTYPE_INT32:
        builder.set_integer(f.key, reflection.GetInt32(e, f.field), origin);
        break;
      case google::protobuf::FieldDescriptor::CPPTYPE_DOUBLE: {
        double v = reflection.GetDouble(e, f.field);
        if (f.negative_means_none && v < 0) v = std::nan("");  // m00_max: NaN or negative = no upper cut
        builder.set_number(f.key, v, origin);
        break;
      }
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
      const google::protobuf::FieldDescriptor* f = d.field(i);
      if (f->is_repeated() || f->name() == "preset") continue;  // yaml, overrides, the preset enum: above
      std::vector<std::string> match;
      for (const std::string& k : keys)
        if (k == f->name() || k.ends_with("." + f->name()))
          match.push_back(k);
      if (match.size() != 1)
        fail(ErrorCode::kInternal, "EstimatorConfig." + f->name() + " matches " + std::to_string(match.size()) +
                                       " settings keys (needs exactly one)");
      out.push_back({f, match[0], f->name() == "m00_max"});
    }
    return out;
  }();
  return fields;
}

}  // namespace anacal::proto_convert
