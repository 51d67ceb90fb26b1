#pragma once
// anacal-cli exit codes (docs/cli.md). They map one-to-one from the core error codes here and
// from gRPC status codes (through their core codes, remote/remote.h), so Slurm retries are scriptable.
#include "anacal/core/error.h"

namespace anacal::cli {

enum ExitCode : int {
  kExitOk = 0,
  kExitFailed = 1,         // the work itself failed (internal error, deadline, unimplemented)
  kExitUsage = 2,          // command-line usage error; output exists without --overwrite
  kExitBadInput = 3,       // input missing, unreadable, corrupt, or with invalid values
  kExitUnavailable = 4,    // server unavailable or unauthenticated
  kExitResourceLimit = 5,  // a configured limit (pixels, memory, FFT size, queue) was hit
  kExitInterrupted = 130,  // cancelled (Ctrl-C)
};

int exit_code_for(core::ErrorCode code);

}  // namespace anacal::cli
