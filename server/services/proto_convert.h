#pragma once
// anacal.v1 requests -> the plain core requests the CLI builds too (0 / empty = the documented
// default of each proto field), and core results -> responses. kInvalidArgument names the field.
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

cov::CovarianceRequest covariance_request(const v1::CovarianceRequest& request);

// Everything but a covariance computed for a richness bin (the caller adds it: it needs the core).
fit::ProfileFitRequest profile_fit_request(const v1::FitProfileRequest& request, const ServiceEnv& env);

void fill_fit_response(const fit::FitSummary& summary, v1::FitProfileResponse& response);

}  // namespace anacal::server
