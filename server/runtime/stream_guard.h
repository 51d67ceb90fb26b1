#pragma once
// A server-streaming handler blocked in Writer::Write() by a client that stopped reading holds its
// thread and memory until the call's deadline (possibly never). The guard cancels the call when
// one Write has been pending longer than `limit`, so the Write returns false and the handler ends.
#include <atomic>
#include <chrono>
#include <thread>

#include <grpcpp/server_context.h>

namespace anacal::server {

class StreamStallGuard {
 public:
  // `context` may be null (no call: the guard does nothing); limit <= 0 disables it.
  StreamStallGuard(grpc::ServerContext* context, std::chrono::milliseconds limit,
                   std::chrono::milliseconds poll = std::chrono::milliseconds(50));
  ~StreamStallGuard();
  StreamStallGuard(const StreamStallGuard&) = delete;
  StreamStallGuard& operator=(const StreamStallGuard&) = delete;

  // Runs `write` (a Writer::Write call) under the watch; returns its result.
  template <class Write>
  bool write(Write&& write) {
    pending_since_.store(now_ns());
    const bool ok = write();
    pending_since_.store(0);
    return ok;
  }
  bool stalled() const { return stalled_.load(); }
  std::chrono::milliseconds limit() const { return limit_; }

 private:
  static std::int64_t now_ns();
  std::chrono::milliseconds limit_;
  std::atomic<std::int64_t> pending_since_{0};  // steady_clock ns of the pending Write; 0 = none
  std::atomic<bool> stalled_{false};
  std::jthread watcher_;
};

}  // namespace anacal::server
