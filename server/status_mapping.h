#pragma once
// The one place where core errors become gRPC status codes (docs/design/service.md §3), and the one policy
// for the exception a handler caught (status_of_current_exception).
#include <grpcpp/support/status.h>
#include <spdlog/logger.h>

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "anacal/core/error.h"

namespace anacal::server {

inline constexpr std::size_t kMaxStatusMessageBytes = 1024;  // full text goes to the server log

grpc::StatusCode to_grpc_code(core::ErrorCode code);
grpc::Status to_grpc_status(const core::Status& status);
grpc::Status to_grpc_status(const core::Error& error);

// How a handler's catch block turns the exception in flight into a status.
struct ExceptionPolicy {
  std::string call{};      // names the call in internal errors' statuses: "MeasureImage: <what>"
  std::string log_what{};  // names the call in log lines ("" = `call`), e.g. "[req-7] MeasureImage"
  std::shared_ptr<spdlog::logger> logger{};  // null: nothing logged
  // Why the call was stopped (CallStop::stop_error()), if it was: reported instead of whatever
  // the stop made the work throw.
  std::optional<core::Error> stopped{};
  // Rewrites the status message (never the log line), e.g. spool paths -> the client's file names.
  std::function<std::string(std::string)> scrub{};
  // std::bad_alloc -> RESOURCE_EXHAUSTED "CALL: out of memory" (else INTERNAL like any exception).
  bool bad_alloc_is_resource_exhausted = false;
};

// For `catch (...)`: a core::Error keeps its code and message; another std::exception is INTERNAL
// "CALL: what()"; an exception of any other type is INTERNAL "CALL: an exception of unknown type"
// (it has no text to give). Logged as "LOG failed: message" (warning), "LOG stopped: why" (info) or
// "LOG: internal error: what" (error). Must be called while an exception is being handled.
grpc::Status status_of_current_exception(const ExceptionPolicy& policy);

}  // namespace anacal::server
