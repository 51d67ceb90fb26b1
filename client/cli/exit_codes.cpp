#include "exit_codes.h"

namespace anacal::cli {

int exit_code_for(core::ErrorCode code) {
  using core::ErrorCode;
  switch (code) {
    case ErrorCode::kOk: return kExitOk;
    case ErrorCode::kAlreadyExists: return kExitUsage;
    case ErrorCode::kInvalidArgument:
    case ErrorCode::kNotFound:
    case ErrorCode::kPermissionDenied:
    case ErrorCode::kFailedPrecondition:
    case ErrorCode::kDataLoss: return kExitBadInput;
    case ErrorCode::kUnavailable: return kExitUnavailable;
    case ErrorCode::kResourceExhausted: return kExitResourceLimit;
    case ErrorCode::kCancelled: return kExitInterrupted;
    case ErrorCode::kDeadlineExceeded:
    case ErrorCode::kUnimplemented:
    case ErrorCode::kInternal: return kExitFailed;
  }
  return kExitFailed;
}

}  // namespace anacal::cli
