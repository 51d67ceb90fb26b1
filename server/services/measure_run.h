#pragma once
// The steps of MeasureImage between the prepared request and the catalogue: the thread and
// memory budget, the dry-run answer, and the run itself — an admission slot, the core on its own
// thread with the call's stop token, progress events while it works, the slot given back before
// the catalogue streams (a client that reads slowly does not hold the server's work capacity).
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include "anacal/pipeline/measure.h"
#include "anacal/v1/measure.pb.h"
#include "call_stop.h"
#include "service_env.h"

namespace anacal::server {

// The work behind MeasureImage; tests replace it with a gMock.
class MeasurementCore {
 public:
  virtual ~MeasurementCore() = default;
  virtual pipeline::MeasureOutcome measure(const pipeline::MeasureRequest& request) = 0;
  // Before any work: the peak memory (pipeline::estimate_measure_memory reads only the header).
  virtual pipeline::MemoryEstimate estimate(const pipeline::MeasureRequest& request) = 0;
};

struct MeasureBudget {
  int asked_threads = 0;  // the request's (0 = the budget's)
  pipeline::MemoryEstimate memory;
};

// Sets request.threads within the server's CPUs and estimates the peak memory;
// kResourceExhausted naming `image` when it exceeds limits.max_request_bytes.
MeasureBudget budget_measure(MeasurementCore& core, const ServiceEnv& env, pipeline::MeasureRequest& request,
                             const std::string& image);

// What a dry run reports: inputs, settings and limits are valid, and what would run.
v1::MeasureSummary dry_run_summary(const pipeline::MeasureRequest& request, const MeasureBudget& budget,
                                   double elapsed_s);

// A "measure" progress event: the core's stage, done of total.
using MeasureProgress = std::function<void(const std::string& stage, std::int64_t done, std::int64_t total)>;

struct MeasureRun {
  pipeline::MeasureOutcome outcome;
  double queued_s = 0;
};

// Admission, the core with threads within the slot's share and `stop`'s token, progress every
// 500 ms. The call's stop error (CANCELLED / DEADLINE_EXCEEDED / UNAVAILABLE) when it was stopped.
MeasureRun run_admitted(MeasurementCore& core, const ServiceEnv& env, pipeline::MeasureRequest& request,
                        const MeasureBudget& budget, const CallStop& stop,
                        std::chrono::system_clock::time_point deadline, const MeasureProgress& progress);

// Throws the call's stop error, or kCancelled.
[[noreturn]] void throw_stopped(const CallStop& stop);

}  // namespace anacal::server
