#include "services.h"

#include "info_service.h"

namespace anacal::server {
namespace {

template <class Service>
void add(grpc::ServerBuilder& builder, const ServiceEnv& env, std::vector<std::unique_ptr<grpc::Service>>& keep) {
  keep.push_back(std::make_unique<Service>(env));
  builder.RegisterService(keep.back().get());
}

}  // namespace

void register_services(grpc::ServerBuilder& builder, const ServiceEnv& env,
                       std::vector<std::unique_ptr<grpc::Service>>& keep) {
  add<InfoServiceImpl>(builder, env, keep);
}

}  // namespace anacal::server
