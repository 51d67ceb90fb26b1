#include "fit_remote.h"

#include <cstdlib>

#include "anacal/core/error.h"
#include "anacal/v1/fit.grpc.pb.h"
#include "anacal/proto_convert/fit.h"
#include "anacal/proto_repeated.h"
#include "remote/remote.h"

namespace anacal::cli {



v1::CovarianceResponse covariance_remote(const cov::CovarianceRequest& request, const GlobalOptions& global) {
  auto stub = v1::FitService::NewStub(remote::make_channel(global.remote));
  remote::Call call(global.remote, std::chrono::minutes(30));
  v1::CovarianceResponse response;
  remote::check(stub->ComputeCovariance(&call.context(), proto_convert::to_proto(request), &response), "ComputeCovariance", global.remote);
  return response;
}

v1::FitProfileResponse fit_profile_remote(const fit::ProfileFitRequest& request, const GlobalOptions& global,
                                          const fit::ReportNotes& notes) {
  v1::FitProfileRequest q = proto_convert::to_proto(request);
  for (const auto& [key, value] : notes) {
    auto* n = q.add_notes();
    n->set_key(key);
    n->set_value(value);
  }
  auto stub = v1::FitService::NewStub(remote::make_channel(global.remote));
  remote::Call call(global.remote, std::chrono::hours(2));
  v1::FitProfileResponse response;
  remote::check(stub->FitProfile(&call.context(), q, &response), "FitProfile", global.remote);
  return response;
}

v1::FitBiasResponse fit_bias_remote(std::span<const double> g_true, std::span<const double> m,
                                    std::span<const double> sigma_m, bool relative_sigma, const std::string& source,
                                    const GlobalOptions& global) {
  v1::FitBiasRequest q;
  repeated::assign(q.mutable_g_true(), g_true);
  repeated::assign(q.mutable_m(), m);
  repeated::assign(q.mutable_sigma_m(), sigma_m);
  q.set_relative_sigma(relative_sigma);
  q.set_source(source);
  auto stub = v1::FitService::NewStub(remote::make_channel(global.remote));
  remote::Call call(global.remote, std::chrono::minutes(10));
  v1::FitBiasResponse response;
  remote::check(stub->FitBias(&call.context(), q, &response), "FitBias", global.remote);
  return response;
}

}  // namespace anacal::cli
