// `anacal-cli health [--service NAME]`: grpc.health.v1 Check against anacald. Exit 0 only when the
// status is SERVING; any other status (or no answer) is exit 4 with the status printed.
#include <iostream>

#include "commands.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "remote/remote.h"

namespace anacal::cli {
namespace {

struct HealthOptions {
  std::string service;
};

const char* status_name(grpc::health::v1::HealthCheckResponse::ServingStatus s) {
  using R = grpc::health::v1::HealthCheckResponse;
  switch (s) {
    case R::SERVING: return "SERVING";
    case R::NOT_SERVING: return "NOT_SERVING";
    case R::SERVICE_UNKNOWN: return "SERVICE_UNKNOWN";
    default: return "UNKNOWN";
  }
}

int run_health(const HealthOptions& o, const GlobalOptions& global) {
  auto stub = grpc::health::v1::Health::NewStub(remote::make_channel(global.remote));
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(o.service);
  grpc::health::v1::HealthCheckResponse response;
  remote::Call call(global.remote, std::chrono::seconds(10));
  const grpc::Status status = stub->Check(&call.context(), request, &response);
  const std::string who = remote::target(global.remote).display + (o.service.empty() ? "" : " service " + o.service);
  if (!status.ok()) {
    // NOT_FOUND = the server does not know the service name.
    std::cout << who << ": " << remote::grpc_code_name(status.error_code())
              << (status.error_message().empty() ? "" : ": " + status.error_message()) << '\n';
    return status.error_code() == grpc::StatusCode::CANCELLED ? 130 : 4;
  }
  std::cout << who << ": " << status_name(response.status()) << '\n';
  return response.status() == grpc::health::v1::HealthCheckResponse::SERVING ? 0 : 4;
}

}  // namespace

void register_health(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<HealthOptions>();
  CLI::App* cmd = app.add_subcommand("health", "Ask anacald whether it is serving (exit 0 = SERVING, else 4)");
  cmd->add_option("--service", o->service, "Service name (e.g. anacal.v1.MeasurementService; default: the server)");
  cmd->callback([o, &global] {
    const int rc = run_health(*o, global);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace anacal::cli
