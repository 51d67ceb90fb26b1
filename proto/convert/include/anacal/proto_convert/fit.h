#pragma once
// anacal.v1 FitService messages <-> the core's plain requests and results, both directions in one
// place (the CLI sends what the daemon reads): from_proto(to_proto(r)) == r field for field. An
// unset proto field (0 / empty) means the core request's documented default; kInvalidArgument
// names a malformed field.
#include <functional>
#include <string>
#include <vector>

#include "anacal/cov/covariance_request.h"
#include "anacal/fit/fit_request.h"
#include "anacal/v1/fit.pb.h"

namespace anacal::proto_convert {

v1::CovarianceRequest to_proto(const cov::CovarianceRequest& request);
cov::CovarianceRequest from_proto(const v1::CovarianceRequest& request);

// Reads an n x n covariance named by a server path (the server confines the path first).
using CovarianceFileReader = std::function<std::vector<double>(const std::string& server_path, std::size_t n)>;

v1::FitProfileRequest to_proto(const fit::ProfileFitRequest& request);
// Everything but a covariance computed for a richness bin (covariance_for: the caller adds it). A
// covariance_server_path needs `read_covariance` (kUnimplemented without one).
fit::ProfileFitRequest from_proto(const v1::FitProfileRequest& request, const CovarianceFileReader& read_covariance = {});

void to_proto(const fit::FitSummary& summary, v1::FitProfileResponse& response);

}  // namespace anacal::proto_convert
