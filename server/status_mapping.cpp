#include "status_mapping.h"

#include <exception>
#include <new>

namespace anacal::server {

grpc::StatusCode to_grpc_code(core::ErrorCode code) {
  using core::ErrorCode;
  switch (code) {
    case ErrorCode::kOk: return grpc::StatusCode::OK;
    case ErrorCode::kInvalidArgument: return grpc::StatusCode::INVALID_ARGUMENT;
    case ErrorCode::kNotFound: return grpc::StatusCode::NOT_FOUND;
    case ErrorCode::kAlreadyExists: return grpc::StatusCode::ALREADY_EXISTS;
    case ErrorCode::kPermissionDenied: return grpc::StatusCode::PERMISSION_DENIED;
    case ErrorCode::kFailedPrecondition: return grpc::StatusCode::FAILED_PRECONDITION;
    case ErrorCode::kResourceExhausted: return grpc::StatusCode::RESOURCE_EXHAUSTED;
    case ErrorCode::kDataLoss: return grpc::StatusCode::DATA_LOSS;
    case ErrorCode::kCancelled: return grpc::StatusCode::CANCELLED;
    case ErrorCode::kDeadlineExceeded: return grpc::StatusCode::DEADLINE_EXCEEDED;
    case ErrorCode::kUnimplemented: return grpc::StatusCode::UNIMPLEMENTED;
    case ErrorCode::kUnavailable: return grpc::StatusCode::UNAVAILABLE;
    case ErrorCode::kInternal: return grpc::StatusCode::INTERNAL;
  }
  return grpc::StatusCode::UNKNOWN;
}

grpc::Status to_grpc_status(const core::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  std::string message = status.message;
  if (message.size() > kMaxStatusMessageBytes) {
    message.resize(kMaxStatusMessageBytes - 3);
    message += "...";
  }
  return grpc::Status(to_grpc_code(status.code), message);
}

grpc::Status to_grpc_status(const core::Error& error) { return to_grpc_status(core::Status::FromError(error)); }

grpc::Status status_of_current_exception(const ExceptionPolicy& p) {
  const std::string& log_what = p.log_what.empty() ? p.call : p.log_what;
  const auto status = [&](core::ErrorCode code, std::string message) {
    return to_grpc_status(core::Status{code, p.scrub ? p.scrub(std::move(message)) : std::move(message)});
  };
  if (p.stopped) {
    // Cancel, deadline and shutdown explain whatever error they made the work throw.
    if (p.logger) p.logger->info("{} stopped: {}", log_what, p.stopped->what());
    return to_grpc_status(*p.stopped);
  }
  try {
    throw;
  } catch (const core::Error& e) {
    if (p.logger) p.logger->warn("{} failed: {}", log_what, e.what());
    return status(e.code(), e.what());
  } catch (const std::bad_alloc& e) {
    if (p.logger) p.logger->error("{}: internal error: out of memory", log_what);
    if (p.bad_alloc_is_resource_exhausted) return status(core::ErrorCode::kResourceExhausted, p.call + ": out of memory");
    return status(core::ErrorCode::kInternal, p.call + ": " + e.what());
  } catch (const std::exception& e) {
    if (p.logger) p.logger->error("{}: internal error: {}", log_what, e.what());
    return status(core::ErrorCode::kInternal, p.call + ": " + e.what());
  } catch (...) {
    if (p.logger) p.logger->error("{}: internal error: an exception of unknown type", log_what);
    return status(core::ErrorCode::kInternal, p.call + ": an exception of unknown type");
  }
}

}  // namespace anacal::server
