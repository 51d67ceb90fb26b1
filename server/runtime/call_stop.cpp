#include "call_stop.h"
#include "status_mapping.h"

namespace anacal::server {
using core::ErrorCode;

CallStop::CallStop(const grpc::ServerContext* context, std::stop_token server_stop, std::chrono::milliseconds poll) {
  server_callback_.emplace(server_stop, std::function<void()>([this] { trip(Reason::kServerShutdown); }));
  if (!context) return;
  const auto deadline = context->deadline();
  watcher_ = std::jthread([this, context, deadline, poll](std::stop_token own) {
    while (!own.stop_requested() && !source_.stop_requested()) {
      if (context->IsCancelled()) {
        // IsCancelled() is also true once the deadline has passed; tell the two apart.
        trip(std::chrono::system_clock::now() >= deadline ? Reason::kDeadline : Reason::kClientCancelled);
        return;
      }
      if (std::chrono::system_clock::now() >= deadline) {
        trip(Reason::kDeadline);
        return;
      }
      std::this_thread::sleep_for(poll);
    }
  });
}

CallStop::~CallStop() {
  if (watcher_.joinable()) {
    watcher_.request_stop();
    watcher_.join();
  }
  server_callback_.reset();
}

void CallStop::trip(Reason r) {
  Reason expected = Reason::kNone;
  reason_.compare_exchange_strong(expected, r);
  source_.request_stop();
}

std::optional<core::Error> CallStop::stop_error() const {
  switch (reason_.load()) {
    case Reason::kNone: return std::nullopt;
    case Reason::kClientCancelled: return core::Error(ErrorCode::kCancelled, "cancelled by the client");
    case Reason::kWriteFailed: return core::Error(ErrorCode::kCancelled, "the client went away (stream write failed)");
    case Reason::kDeadline: return core::Error(ErrorCode::kDeadlineExceeded, "the call's deadline passed; the work was stopped");
    case Reason::kServerShutdown:
      return core::Error(ErrorCode::kUnavailable, "the server is shutting down and stopped the work at its exit timeout");
  }
  return std::nullopt;
}

grpc::Status status_of_current_exception(const std::shared_ptr<spdlog::logger>& logger, const CallStop& stop,
                                         const std::string& log_what, const std::string& status_what) {
  return status_of_current_exception(
      ExceptionPolicy{.call = status_what, .log_what = log_what, .logger = logger, .stopped = stop.stop_error()});
}

}  // namespace anacal::server
