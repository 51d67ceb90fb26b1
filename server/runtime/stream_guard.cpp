#include "stream_guard.h"

namespace anacal::server {

std::int64_t StreamStallGuard::now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

StreamStallGuard::StreamStallGuard(grpc::ServerContext* context, std::chrono::milliseconds limit,
                                   std::chrono::milliseconds poll)
    : limit_(limit) {
  if (!context || limit.count() <= 0) return;
  watcher_ = std::jthread([this, context, poll](std::stop_token own) {
    const std::int64_t limit_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(limit_).count();
    while (!own.stop_requested()) {
      const std::int64_t since = pending_since_.load();
      if (since != 0 && now_ns() - since > limit_ns) {
        stalled_.store(true);
        context->TryCancel();  // the pending Write returns false
        return;
      }
      std::this_thread::sleep_for(poll);
    }
  });
}

StreamStallGuard::~StreamStallGuard() {
  if (watcher_.joinable()) {
    watcher_.request_stop();
    watcher_.join();
  }
}

}  // namespace anacal::server
