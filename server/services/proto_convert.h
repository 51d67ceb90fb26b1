#pragma once
// anacal.v1 requests -> core requests where the server's environment is needed (paths through
// env.paths, limits); the environment-free conversions are proto/convert's. kInvalidArgument names
// the field.
#include "anacal/cov/covariance_request.h"
#include "anacal/fit/fit_request.h"
#include "anacal/pipeline/measure.h"
#include "anacal/pipeline/simulate.h"
#include "anacal/v1/fit.pb.h"
#include "anacal/v1/measure.pb.h"
#include "anacal/v1/simulate.pb.h"
#include "service_env.h"

namespace anacal::server {

// Input paths (the population catalogue) go through env.paths; size^2 is checked against max_pixels.
pipeline::SimulationRequest simulation_request(const v1::SimulateFieldRequest& request, const ServiceEnv& env);

// The fit request of a FitProfileRequest (proto_convert::from_proto), a covariance_server_path
// confined by env.paths and read there.
fit::ProfileFitRequest profile_fit_request(const v1::FitProfileRequest& request, const ServiceEnv& env);

}  // namespace anacal::server
