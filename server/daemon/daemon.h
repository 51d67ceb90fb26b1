#pragma once
// The anacald life cycle: validate settings and prepare the PSF, open the listeners, serve until
// SIGTERM/SIGINT, then drain (Triton pattern: NOT_SERVING, Shutdown(now + exit_timeout), stop the
// work still running at the deadline, join).
#include "daemon_config.h"

namespace anacal::server {

// Exit codes of anacald.
inline constexpr int kExitOk = 0;
inline constexpr int kExitStartupFailed = 1;  // settings, PSF, TLS, tokens, directories, listening
inline constexpr int kExitUsage = 2;          // flags, environment or YAML config invalid

// SIGTERM, SIGINT must be blocked in every thread before this is called (main() does it first).
int run_daemon(const DaemonConfig& config);

// Blocks SIGTERM, SIGINT and SIGHUP in the calling thread (and the threads it creates later).
void block_shutdown_signals();

}  // namespace anacal::server
