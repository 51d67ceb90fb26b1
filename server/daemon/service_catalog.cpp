// Service names and features from the generated base classes, so that the daemon needs no list of
// its own besides services.cpp.
#include "anacal/v1/fit.grpc.pb.h"
#include "anacal/v1/info.grpc.pb.h"
#include "anacal/v1/jobs.grpc.pb.h"
#include "anacal/v1/measure.grpc.pb.h"
#include "anacal/v1/simulate.grpc.pb.h"
#include "services.h"

namespace anacal::server {
namespace {

template <class Base>
bool has(const std::vector<std::unique_ptr<grpc::Service>>& services) {
  for (const auto& s : services)
    if (dynamic_cast<const Base*>(s.get())) return true;
  return false;
}

}  // namespace

std::vector<std::string> service_names(const std::vector<std::unique_ptr<grpc::Service>>& services) {
  std::vector<std::string> names;
  if (has<v1::InfoService::Service>(services)) names.push_back(v1::InfoService::service_full_name());
  if (has<v1::MeasurementService::Service>(services)) names.push_back(v1::MeasurementService::service_full_name());
  if (has<v1::SimulationService::Service>(services)) names.push_back(v1::SimulationService::service_full_name());
  if (has<v1::FitService::Service>(services)) names.push_back(v1::FitService::service_full_name());
  if (has<v1::JobService::Service>(services)) names.push_back(v1::JobService::service_full_name());
  return names;
}

std::vector<std::string> service_features(const std::vector<std::unique_ptr<grpc::Service>>& services,
                                          const ServiceEnv& env) {
  std::vector<std::string> f = {"info", "health", "reflection"};
  if (has<v1::MeasurementService::Service>(services)) f.insert(f.end(), {"upload", "measure", "fits_output", "ecsv_output"});
  if (has<v1::SimulationService::Service>(services)) f.push_back("simulate");
  if (has<v1::FitService::Service>(services)) f.push_back("fit");
  if (has<v1::JobService::Service>(services)) f.push_back("jobs");
  if (env.paths.enabled()) f.push_back("server_path");
  return f;
}

}  // namespace anacal::server
