#include "proto_convert.h"

#include "anacal/core/error.h"
#include "anacal/core/number_text.h"
#include "anacal/fit/fit_io.h"
#include "anacal/proto_convert/field_rules.h"
#include "anacal/proto_convert/fit.h"
#include "anacal/proto_convert/simulate.h"
#include "anacal/proto_repeated.h"

namespace anacal::server {
namespace {

using core::ErrorCode;
using proto_convert::bad_field;
using proto_convert::or_default;

std::string input_path(const v1::ImageSource& source, const ServiceEnv& env, const std::string& field) {
  if (source.has_server_path()) return env.paths.input(source.server_path()).string();
  if (source.has_upload_id())
    core::fail(ErrorCode::kUnimplemented, field + ": uploads are not accepted here; give a server_path");
  bad_field(field + ": no server_path given");
}

}  // namespace

pipeline::SimulationRequest simulation_request(const v1::SimulateFieldRequest& in, const ServiceEnv& env) {
  pipeline::SimulationRequest r = proto_convert::from_proto(
      in, [&env](const v1::ImageSource& source, const std::string& field) { return input_path(source, env, field); });
  r.max_pixels = env.limits.max_pixels;
  pipeline::validate_simulation_request(r);
  return r;
}

fit::ProfileFitRequest profile_fit_request(const v1::FitProfileRequest& request, const ServiceEnv& env) {
  return proto_convert::from_proto(request, [&env](const std::string& path, std::size_t n) {
    return fit::read_covariance_csv(env.paths.input(path).string(), n);
  });
}

}  // namespace anacal::server
