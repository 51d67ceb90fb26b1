#pragma once
// anacal.v1.FitService: FitProfile (covariance inline, from a server path, or computed for a
// richness bin), ComputeCovariance and FitBias, through the same core functions and report
// writers as `anacal-cli fit profile|bias` and `anacal-cli covariance`, so the JSON/text in the
// responses is what the CLI prints. Each call takes an Admission slot; FitProfile's sampler
// threads are the slot's share unless the request asks for fewer.
#include <memory>

#include "anacal/v1/fit.grpc.pb.h"
#include "service_cores.h"
#include "service_env.h"

namespace anacal::server {

class FitServiceImpl final : public v1::FitService::Service {
 public:
  explicit FitServiceImpl(const ServiceEnv& env, std::shared_ptr<FitCore> core = default_fit_core());

  grpc::Status FitProfile(grpc::ServerContext* context, const v1::FitProfileRequest* request,
                          v1::FitProfileResponse* response) override;
  grpc::Status ComputeCovariance(grpc::ServerContext* context, const v1::CovarianceRequest* request,
                                 v1::CovarianceResponse* response) override;
  grpc::Status FitBias(grpc::ServerContext* context, const v1::FitBiasRequest* request,
                       v1::FitBiasResponse* response) override;

 private:
  const ServiceEnv& env_;
  std::shared_ptr<FitCore> core_;
};

// The work of the calls without the gRPC plumbing (JobService runs fits too). Throw core::Error.
void run_fit_profile(FitCore& core, const ServiceEnv& env, const v1::FitProfileRequest& request, int threads,
                     v1::FitProfileResponse& response);
void run_covariance(FitCore& core, const v1::CovarianceRequest& request, int threads, v1::CovarianceResponse& response);

}  // namespace anacal::server
