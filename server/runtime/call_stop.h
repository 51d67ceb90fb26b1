#pragma once
// Bridges a gRPC call to the core's stop token (docs/design/service.md §2.3): a watcher polls
// ServerContext::IsCancelled() and the call's deadline, and the server's own shutdown token (the
// drain deadline after SIGTERM) is chained in. Whichever trips first is remembered, so the
// handler reports CANCELLED, DEADLINE_EXCEEDED or UNAVAILABLE instead of the core's generic
// "cancelled".
#include <atomic>
#include <functional>
#include <chrono>
#include <optional>
#include <stop_token>
#include <thread>

#include <grpcpp/server_context.h>
#include <spdlog/logger.h>

#include "anacal/core/error.h"

namespace anacal::server {

class CallStop {
 public:
  enum class Reason { kNone, kClientCancelled, kDeadline, kServerShutdown, kWriteFailed };

  // `context` may be null (jobs: no call); `server_stop` trips on forced shutdown.
  CallStop(const grpc::ServerContext* context, std::stop_token server_stop,
           std::chrono::milliseconds poll = std::chrono::milliseconds(20));
  ~CallStop();
  CallStop(const CallStop&) = delete;
  CallStop& operator=(const CallStop&) = delete;

  std::stop_token token() const { return source_.get_token(); }
  bool stopped() const { return source_.stop_requested(); }
  Reason reason() const { return reason_.load(); }

  // Writer::Write() returned false: the client is gone.
  void write_failed() { trip(Reason::kWriteFailed); }
  // Stop for a reason of the caller's (e.g. a job's CancelJob).
  void cancel() { trip(Reason::kClientCancelled); }

  // If the call was stopped, the error to report for it (overrides a core kCancelled).
  std::optional<core::Error> stop_error() const;

 private:
  void trip(Reason r);
  std::stop_source source_;
  std::atomic<Reason> reason_{Reason::kNone};
  std::optional<std::stop_callback<std::function<void()>>> server_callback_;
  std::jthread watcher_;
};

// For a handler's catch block: server::status_of_current_exception(ExceptionPolicy) with the
// call's stop reason, logging "LOG_WHAT failed: message" and answering INTERNAL errors with
// "STATUS_WHAT: message". `logger` may be null.
grpc::Status status_of_current_exception(const std::shared_ptr<spdlog::logger>& logger, const CallStop& stop,
                                         const std::string& log_what, const std::string& status_what);

}  // namespace anacal::server
