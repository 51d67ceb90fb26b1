#include "validation_service.h"

#include <unistd.h>

#include <chrono>
#include <cmath>

#include "anacal/core/clock.h"
#include "anacal/core/error.h"
#include "call_stop.h"
#include "status_mapping.h"
#include "anacal/proto_convert/validation.h"

namespace anacal::server {
namespace {

using core::ErrorCode;
using Clock = std::chrono::steady_clock;
using proto_convert::from_proto;

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "";
  return buf;
}

// Validates (before queueing), then runs `work(threads, stop)` in an Admission slot; errors and
// stops become the status.
template <class Validate, class Work>
grpc::Status admitted(const ServiceEnv& env, grpc::ServerContext* context, const char* what, int asked,
                      v1::ValidationUnitResult& response, Validate&& check, Work&& work) {
  const auto t0 = Clock::now();
  CallStop stop(context, env.shutdown);
  try {
    check();
    int threads = asked > 0 ? asked : std::max(1, env.cpus);
    double queued = 0;
    Admission::Slot slot;
    if (env.admission) {
      slot = env.admission->acquire(stop.token(), context ? context->deadline() : Admission::Clock::time_point::max());
      threads = asked <= 0 || asked > slot.threads() ? slot.threads() : asked;
      queued = slot.queued_seconds();
    }
    const auto t1 = Clock::now();
    work(threads, stop.token());
    if (const auto why = stop.stop_error()) return to_grpc_status(*why);
    response.set_threads(threads);
    response.set_host(host_name());
    response.mutable_timings()->set_queued_s(queued);
    response.mutable_timings()->set_compute_s(core::seconds_since(t1));
    response.mutable_timings()->set_total_s(core::seconds_since(t0));
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current_exception(env.logger, stop, what, what);
  }
}

}  // namespace

grpc::Status ValidationServiceImpl::RunConstantShearGroup(grpc::ServerContext* context,
                                                          const v1::ConstantShearGroupRequest* request,
                                                          v1::ValidationUnitResult* response) {
  validation::ConstantShearConfig config;
  return admitted(
      env_, context, "RunConstantShearGroup", request->threads(), *response,
      [&] {
        if (!request->has_config()) core::fail(ErrorCode::kInvalidArgument, "config: missing");
        config = from_proto(request->config());
        validation::validate(config);
        if (request->group() < 0 || request->group() >= config.groups)
          core::fail(ErrorCode::kInvalidArgument, "group: " + std::to_string(request->group()) + " is outside 0 .. " +
                                                      std::to_string(config.groups - 1));
      },
      [&](int threads, std::stop_token stop) {
        const validation::GroupRunner runner(config);
        const validation::GroupResult r =
            runner.run(request->group(), validation::entries_of(config), threads, stop);
        if (stop.stop_requested()) return;  // the CallStop reason becomes the status
        response->set_result_text(validation::format_group(r));
        response->set_file_name(validation::group_file_name(r.group));
        response->set_fingerprint(runner.fingerprint());
      });
}

grpc::Status ValidationServiceImpl::RunClusterRealisation(grpc::ServerContext* context,
                                                          const v1::ClusterRealisationRequest* request,
                                                          v1::ValidationUnitResult* response) {
  validation::ClusterValidationConfig config;
  validation::ClusterUnit unit;
  return admitted(
      env_, context, "RunClusterRealisation", request->threads(), *response,
      [&] {
        if (!request->has_config()) core::fail(ErrorCode::kInvalidArgument, "config: missing");
        config = from_proto(request->config());
        validation::validate_config(config);
        unit.halo = -1;
        for (std::size_t i = 0; i < config.haloes.size(); ++i)
          if (config.haloes[i].m200c_msun == request->mass()) unit.halo = static_cast<int>(i);
        if (unit.halo < 0)
          core::fail(ErrorCode::kInvalidArgument, "mass: " + std::to_string(request->mass()) + " is not one of config.haloes");
        unit.mode = from_proto(request->mode(), "mode");
        bool listed = false;
        for (validation::ClusterLensMode m : config.modes) listed = listed || m == unit.mode;
        if (!listed) core::fail(ErrorCode::kInvalidArgument, "mode: not one of config.modes");
        unit.realisation = request->realisation();
        if (unit.realisation < 0 || unit.realisation >= config.realisations)
          core::fail(ErrorCode::kInvalidArgument, "realisation: " + std::to_string(unit.realisation) +
                                                      " is outside 0 .. " + std::to_string(config.realisations - 1));
      },
      [&](int threads, std::stop_token stop) {
        const validation::ClusterRealisationResult r = validation::run_cluster_unit(config, unit, threads, stop);
        if (stop.stop_requested()) return;
        response->set_result_text(validation::format_cluster_result(r));
        response->set_file_name(validation::cluster_result_file_name(r.mass, r.mode, r.realisation));
        response->set_fingerprint(validation::cluster_fingerprint(config));
      });
}

}  // namespace anacal::server
