#pragma once
// The daemon's resource limits (docs/design/service.md §4): reported by GetServerInfo, enforced by the
// services before work starts, so a breach is a clear RESOURCE_EXHAUSTED instead of an OOM.
// These defaults are also the daemon's (DaemonConfig takes them from here).
#include <cstdint>

#include "anacal/core/limits.h"
#include "anacal/wire_limits.h"

namespace anacal::server {

struct ServerLimits {
  std::int64_t max_pixels = core::kMaxPixels;          // 4 x 5000^2
  std::int64_t max_upload_bytes = 2LL << 30;           // one upload
  std::int64_t max_spool_bytes = 8LL << 30;            // all uploads held at once
  std::int64_t max_spool_bytes_per_client = 4LL << 30; // one client's uploads (client_identity())
  int max_concurrent_jobs = 0;                         // worker slots; 0 = CPUs (resolved at start)
  int max_queued_jobs = 64;                            // waiting for a slot
  int max_message_bytes = wire::kMaxMessageBytes;      // gRPC receive and send
  int chunk_bytes = wire::kChunkBytes;                 // upload chunks and output batches
  std::int64_t max_request_bytes = 0;                  // a measurement's estimated peak memory;
                                                       // 0 = physical memory / worker slots (at start)
  double upload_ttl_s = 3600;
  double result_ttl_s = 86400;
  double exit_timeout_s = 60;                          // drain after SIGTERM
  double stream_stall_s = 60;                          // a streamed reply whose client stops reading
                                                       // this long is cancelled (0 = never)
};

}  // namespace anacal::server
