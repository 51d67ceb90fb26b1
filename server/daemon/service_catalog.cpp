// Service names and features of the registered services (for health and GetServerInfo).
#include "anacal/v1/fit.grpc.pb.h"
#include "anacal/v1/info.grpc.pb.h"
#include "anacal/v1/jobs.grpc.pb.h"
#include "anacal/v1/measure.grpc.pb.h"
#include "anacal/v1/simulate.grpc.pb.h"
#include "anacal/v1/validate.grpc.pb.h"
#include "services.h"

#include <memory>
#include <string>
#include <vector>

namespace anacal::server {
namespace {

template <class Base>
bool has(const std::vector<std::unique_ptr<grpc::Service>>& services) {
  for (const auto& s : services)
    if (dynamic_cast<const Base*>(s.get())) return true;
  return false;
}

}  // namespace

// The generated classes name their service (service_full_name()); a registered grpc::Service is
// matched to them by type, so every anacal.v1 service registered in services.cpp gets a health entry.
template <class Generated>
void add_name_if_present(const std::vector<std::unique_ptr<grpc::Service>>& services, std::vector<std::string>& names) {
  if (has<typename Generated::Service>(services)) names.emplace_back(Generated::service_full_name());
}

std::vector<std::string> service_names(const std::vector<std::unique_ptr<grpc::Service>>& services) {
  std::vector<std::string> names;
  add_name_if_present<v1::InfoService>(services, names);
  add_name_if_present<v1::MeasurementService>(services, names);
  add_name_if_present<v1::SimulationService>(services, names);
  add_name_if_present<v1::FitService>(services, names);
  add_name_if_present<v1::JobService>(services, names);
  add_name_if_present<v1::ValidationService>(services, names);
  return names;
}

std::vector<std::string> service_features(const std::vector<std::unique_ptr<grpc::Service>>& services,
                                          const ServiceEnv& env) {
  std::vector<std::string> f = {"info", "health", "reflection"};
  if (has<v1::MeasurementService::Service>(services)) f.insert(f.end(), {"upload", "measure", "fits_output", "ecsv_output"});
  if (has<v1::SimulationService::Service>(services)) f.push_back("simulate");
  if (has<v1::FitService::Service>(services)) f.push_back("fit");
  if (has<v1::JobService::Service>(services)) f.push_back("jobs");
  if (has<v1::ValidationService::Service>(services)) f.push_back("validate");
  if (env.paths.enabled()) f.push_back("server_path");
  return f;
}

}  // namespace anacal::server
