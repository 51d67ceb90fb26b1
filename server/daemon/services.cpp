#include "services.h"

#include "fit_service.h"
#include "info_service.h"
#include "job_service.h"
#include "measurement_service.h"
#include "simulation_service.h"
#include "validation_service.h"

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
  add<SimulationServiceImpl>(builder, env, keep);
  add<FitServiceImpl>(builder, env, keep);
  add<JobServiceImpl>(builder, env, keep);
  add<MeasurementServiceImpl>(builder, env, keep);
  add<ValidationServiceImpl>(builder, env, keep);
}

}  // namespace anacal::server
