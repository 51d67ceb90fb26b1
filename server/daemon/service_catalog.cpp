// Service names and features of the registered services, so that the daemon needs no list of its
// own besides services.cpp.
#include "anacal/v1/fit.grpc.pb.h"
#include "anacal/v1/info.grpc.pb.h"
#include "anacal/v1/jobs.grpc.pb.h"
#include "anacal/v1/measure.grpc.pb.h"
#include "anacal/v1/simulate.grpc.pb.h"
#include "anacal/v1/validate.grpc.pb.h"
#include "services.h"

#include <algorithm>
#include <cctype>

#include <grpcpp/impl/rpc_service_method.h>

namespace anacal::server {
namespace {

// grpc::Service keeps its methods ("/anacal.v1.FitService/FitProfile", ...) private and has no
// name accessor. An explicit instantiation may name a private member (C++20 [temp.spec]/6), which
// reads the names without a hand-kept list, so services added to services.cpp get health entries.
using MethodList = std::vector<std::unique_ptr<grpc::internal::RpcServiceMethod>>;
const MethodList& methods_of(const grpc::Service& service);
template <MethodList grpc::Service::*Member>
struct MethodsAccess {
  friend const MethodList& methods_of(const grpc::Service& service) { return service.*Member; }
};
template struct MethodsAccess<&grpc::Service::methods_>;

std::string service_of_method(const char* method) {
  const std::string m = method ? method : "";
  const auto slash = m.find('/', 1);
  return m.size() > 1 && m[0] == '/' && slash != std::string::npos ? m.substr(1, slash - 1) : "";
}

template <class Base>
bool has(const std::vector<std::unique_ptr<grpc::Service>>& services) {
  for (const auto& s : services)
    if (dynamic_cast<const Base*>(s.get())) return true;
  return false;
}

}  // namespace

std::vector<std::string> service_names(const std::vector<std::unique_ptr<grpc::Service>>& services) {
  std::vector<std::string> names;
  for (const auto& s : services) {
    for (const auto& m : methods_of(*s)) {
      if (!m) continue;
      const std::string name = service_of_method(m->name());
      if (!name.empty() && std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
  }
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
  // Services this list does not know yet: their name ("anacal.v1.ValidationService" -> "validation").
  static const std::vector<std::string> known = {"InfoService", "MeasurementService", "SimulationService", "FitService",
                                                 "JobService"};
  for (const auto& name : service_names(services)) {
    if (name.rfind("anacal.", 0) != 0) continue;
    std::string base = name.substr(name.rfind('.') + 1);
    if (std::find(known.begin(), known.end(), base) != known.end()) continue;
    if (base.size() > 7 && base.compare(base.size() - 7, 7, "Service") == 0) base.resize(base.size() - 7);
    std::transform(base.begin(), base.end(), base.begin(), [](unsigned char c) { return std::tolower(c); });
    if (!base.empty()) f.push_back(base);
  }
  if (env.paths.enabled()) f.push_back("server_path");
  return f;
}

}  // namespace anacal::server
