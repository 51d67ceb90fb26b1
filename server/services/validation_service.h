#pragma once
// anacal.v1.ValidationService: one validation unit per call (a constant-shear group, a cluster
// realisation), run by the same core functions as `anacal-cli validate ... --local`, so the result
// text is the file a local run stores. Each call validates the configuration (INVALID_ARGUMENT),
// takes an Admission slot and runs with a CallStop token (client cancel, deadline, server drain).
#include "anacal/v1/validate.grpc.pb.h"
#include "service_env.h"

namespace anacal::server {

class ValidationServiceImpl final : public v1::ValidationService::Service {
 public:
  explicit ValidationServiceImpl(const ServiceEnv& env) : env_(env) {}

  grpc::Status RunConstantShearGroup(grpc::ServerContext* context, const v1::ConstantShearGroupRequest* request,
                                     v1::ValidationUnitResult* response) override;
  grpc::Status RunClusterRealisation(grpc::ServerContext* context, const v1::ClusterRealisationRequest* request,
                                     v1::ValidationUnitResult* response) override;

 private:
  const ServiceEnv& env_;
};

}  // namespace anacal::server
