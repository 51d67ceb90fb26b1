#pragma once
// Progress of a long computation: its workers count items, whoever reports it (anacald's progress
// events, a terminal bar) reads a snapshot from another thread. One relaxed atomic add per item.
#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>

namespace anacal::core {

class Progress {
 public:
  struct Snapshot {
    std::string stage;        // empty before the first stage
    std::int64_t done = 0;
    std::int64_t total = 0;   // 0 = unknown
    int stages_begun = 0;
  };

  void begin(std::string stage, std::int64_t total) {
    std::lock_guard lock(mutex_);
    stage_ = std::move(stage);
    done_.store(0, std::memory_order_relaxed);
    total_.store(total, std::memory_order_relaxed);
    ++stages_;
  }
  void advance(std::int64_t n = 1) { done_.fetch_add(n, std::memory_order_relaxed); }
  Snapshot snapshot() const {
    std::lock_guard lock(mutex_);
    return {stage_, done_.load(std::memory_order_relaxed), total_.load(std::memory_order_relaxed), stages_};
  }

 private:
  mutable std::mutex mutex_;
  std::string stage_;
  std::atomic<std::int64_t> done_{0}, total_{0};
  int stages_ = 0;
};

}  // namespace anacal::core
