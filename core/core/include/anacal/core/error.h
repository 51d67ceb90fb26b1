#pragma once
// Typed errors of the core. Every core failure is an anacal::core::Error carrying an ErrorCode;
// the server maps codes to gRPC status codes and the CLI maps them to exit codes, each in one
// function (server/status_mapping, client/cli exit_codes).
#include <stdexcept>
#include <string>
#include <string_view>

namespace anacal::core {

// The codes follow the gRPC canonical codes the service spec uses (docs/design/service.md §3).
enum class ErrorCode {
  kOk = 0,
  kInvalidArgument,     // bad values, inconsistent sizes, unknown keys
  kNotFound,            // a file or id that does not exist
  kAlreadyExists,       // output exists and overwriting was not asked for
  kPermissionDenied,    // a path outside the allowed roots, unreadable file
  kFailedPrecondition,  // right type of input in the wrong state (e.g. not a 2-D image)
  kResourceExhausted,   // configured limits (pixels, memory, FFT size)
  kDataLoss,            // corrupt or truncated data, checksum mismatch
  kCancelled,
  kDeadlineExceeded,
  kUnimplemented,
  kUnavailable,
  kInternal,
};

std::string_view to_string(ErrorCode code);

class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ErrorCode code() const noexcept { return code_; }

 private:
  ErrorCode code_;
};

// A non-throwing result for boundaries that prefer values to exceptions (the RPC layer).
struct Status {
  ErrorCode code = ErrorCode::kOk;
  std::string message;

  bool ok() const noexcept { return code == ErrorCode::kOk; }
  static Status Ok() { return {}; }
  static Status FromError(const Error& e) { return {e.code(), e.what()}; }
};

[[noreturn]] inline void fail(ErrorCode code, const std::string& message) { throw Error(code, message); }

}  // namespace anacal::core
