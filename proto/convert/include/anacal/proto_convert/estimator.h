#pragma once
// anacal.v1 EstimatorConfig -> config::Settings, the one conversion MeasureImage and measure jobs
// use. Typed fields are applied typed (never printed into settings text and re-parsed).
#include <google/protobuf/descriptor.h>

#include <string>
#include <vector>

#include "anacal/config/settings.h"
#include "anacal/v1/common.pb.h"

namespace anacal::proto_convert {

// The estimator settings of a request: env defaults < EstimatorConfig.yaml (in order) <
// .overrides (in order) < the typed fields (.fpfs, add_fpfs_settings, and the observation scalars
// below), the same precedence anacal-cli gives --config < --set < dedicated options. A preset
// anywhere in the request resets the fpfs block of the defaults (as a preset does in
// ConfigBuilder). The deprecated flat FPFS fields (1-14) are read as the fpfs field of their
// name; one set both ways with different values is kInvalidArgument naming both. Paths in the
// result are not yet confined (prepare_measure does).
config::Settings layered_settings(const config::Settings& defaults, const v1::EstimatorConfig& estimator);

// The deprecated flat FPFS fields of `estimator` (those named as an FpfsSettings field) as an
// FpfsSettings message, found by reflection (kInternal for a same-named field of another type).
v1::FpfsSettings deprecated_fpfs_fields(const v1::EstimatorConfig& estimator);

// The other typed scalar fields of EstimatorConfig (mag_zero, noise_variance, pixel_scale) with
// the settings key of the same name (found by reflection against config::known_keys(); kInternal
// if a field matches no key or several).
struct EstimatorField {
  const google::protobuf::FieldDescriptor* field;
  std::string key;  // canonical dotted key, e.g. "observation.mag_zero"
};
const std::vector<EstimatorField>& estimator_fields();

}  // namespace anacal::proto_convert
