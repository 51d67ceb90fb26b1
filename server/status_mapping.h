#pragma once
// The one place where core errors become gRPC status codes (service.md §3).
#include <grpcpp/support/status.h>

#include "anacal/core/error.h"

namespace anacal::server {

inline constexpr std::size_t kMaxStatusMessageBytes = 1024;  // full text goes to the server log

grpc::StatusCode to_grpc_code(core::ErrorCode code);
grpc::Status to_grpc_status(const core::Status& status);
grpc::Status to_grpc_status(const core::Error& error);

}  // namespace anacal::server
