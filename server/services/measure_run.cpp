#include "measure_run.h"

#include <algorithm>
#include <future>

#include "anacal/config/config_builder.h"
#include "anacal/core/error.h"

namespace anacal::server {
namespace {

using core::ErrorCode;
using Clock = std::chrono::steady_clock;

// The request's threads within a budget.
int threads_within(int asked, int budget) { return asked > 0 ? std::min(asked, budget) : budget; }

}  // namespace

void throw_stopped(const CallStop& stop) {
  if (auto err = stop.stop_error()) throw *err;
  core::fail(ErrorCode::kCancelled, "the call was stopped");
}

MeasureBudget budget_measure(MeasurementCore& core, const ServiceEnv& env, pipeline::MeasureRequest& request,
                             const std::string& image) {
  // The CPUs for the estimate, the slot's share to run.
  MeasureBudget budget{.asked_threads = request.threads, .memory = {}};
  request.threads = threads_within(budget.asked_threads, std::max(1, env.cpus));
  budget.memory = core.estimate(request);
  if (env.limits.max_request_bytes > 0 && budget.memory.total() > env.limits.max_request_bytes)
    core::fail(ErrorCode::kResourceExhausted, "MeasureImage " + image + ": estimated peak memory " +
                                                  pipeline::describe(budget.memory) + " exceeds max_request_bytes " +
                                                  std::to_string(env.limits.max_request_bytes) +
                                                  " (use a smaller image, renoise none, or a server with a larger budget)");
  return budget;
}

v1::MeasureSummary dry_run_summary(const pipeline::MeasureRequest& request, const MeasureBudget& budget,
                                   double elapsed_s) {
  v1::MeasureSummary s;
  s.set_nx(budget.memory.nx);
  s.set_ny(budget.memory.ny);
  s.set_threads(request.threads);
  s.set_memory_estimate_bytes(budget.memory.total());
  s.set_settings_sha256(config::settings_sha256(request.settings));
  s.mutable_timings()->set_total_s(elapsed_s);
  return s;
}

MeasureRun run_admitted(MeasurementCore& core, const ServiceEnv& env, pipeline::MeasureRequest& request,
                        const MeasureBudget& budget, const CallStop& stop,
                        std::chrono::system_clock::time_point deadline, const MeasureProgress& progress) {
  MeasureRun run;
  {
    Admission::Slot slot;
    if (env.admission) slot = env.admission->acquire(stop.token(), deadline);
    run.queued_s = slot ? slot.queued_seconds() : 0;
    request.threads = threads_within(budget.asked_threads, slot ? slot.threads() : std::max(1, env.cpus));
    request.stop = stop.token();
    core::Progress core_progress;
    request.progress = &core_progress;
    progress("measure", 0, 0);
    auto task = std::async(std::launch::async, [&core, &request] { return core.measure(request); });
    auto last = Clock::now();
    while (task.wait_for(std::chrono::milliseconds(100)) != std::future_status::ready) {
      if (Clock::now() - last >= std::chrono::milliseconds(500)) {
        const core::Progress::Snapshot p = core_progress.snapshot();  // per patch / source batch
        progress(p.stage.empty() ? "measure" : p.stage, p.done, p.total);
        last = Clock::now();
      }
    }
    try {
      run.outcome = task.get();
    } catch (const core::Error&) {
      if (stop.stopped()) throw_stopped(stop);
      throw;
    }
    request.progress = nullptr;
  }
  if (stop.stopped()) throw_stopped(stop);
  return run;
}

}  // namespace anacal::server
