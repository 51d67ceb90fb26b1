#pragma once
// validation configs <-> anacal.v1 (validate.proto), both directions in one place so the client
// and the server cannot drift: from_proto(to_proto(c)) == c field for field. from_proto throws
// kInvalidArgument naming the field for a missing message or an UNSPECIFIED enum; the core's own
// validate functions check the values.
#include "anacal/v1/validate.pb.h"
#include "anacal/validation/cluster_validation.h"
#include "anacal/validation/constant_shear.h"

namespace anacal::proto_convert {

// The deprecated ValidationFpfsSettings (a complete set; preset "" = the anacal071 defaults'),
// read through fpfs_settings_over as an FpfsSettings with every field set. The configs' to_proto
// sends fpfs_settings (fpfs_settings.h's to_proto: every field set); from_proto takes exactly one
// of fpfs_settings and the deprecated fpfs.
config::FpfsSettings from_proto(const v1::ValidationFpfsSettings& s, const std::string& field);

v1::ConstantShearValidationConfig to_proto(const validation::ConstantShearConfig& c);
validation::ConstantShearConfig from_proto(const v1::ConstantShearValidationConfig& c);

v1::ClusterValidationConfig to_proto(const validation::ClusterValidationConfig& c);
validation::ClusterValidationConfig from_proto(const v1::ClusterValidationConfig& c);

v1::ValidationLensMode to_proto(validation::ClusterLensMode mode);
validation::ClusterLensMode from_proto(v1::ValidationLensMode mode, const std::string& field);

}  // namespace anacal::proto_convert
