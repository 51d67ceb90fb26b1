#pragma once
// Which anacal.v1 services this daemon serves. services.cpp holds one line per service, so that
// adding one is a one-line change.
#include <memory>
#include <string>
#include <vector>

#include <grpcpp/impl/codegen/service_type.h>
#include <grpcpp/server_builder.h>

#include "service_env.h"

namespace anacal::server {

void register_services(grpc::ServerBuilder& builder, const ServiceEnv& env,
                       std::vector<std::unique_ptr<grpc::Service>>& keep);

// Full names ("anacal.v1.InfoService") of the registered services, for the health service.
std::vector<std::string> service_names(const std::vector<std::unique_ptr<grpc::Service>>& services);
// What GetServerInfo reports as features, from the services present and the path policy.
std::vector<std::string> service_features(const std::vector<std::unique_ptr<grpc::Service>>& services,
                                          const ServiceEnv& env);

}  // namespace anacal::server
