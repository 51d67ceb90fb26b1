#pragma once
// Admission control of the synchronous server (docs/design/service.md §2.3): a fixed number of worker slots
// (the CPUs the process may use by default) and a bounded number of callers waiting for one. A
// full queue is kResourceExhausted at once; a caller cancelled or past its deadline while waiting
// leaves the queue (kCancelled / kDeadlineExceeded); a draining server refuses (kUnavailable).
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <stop_token>

namespace anacal::server {

class Admission {
 public:
  using Clock = std::chrono::system_clock;  // gRPC deadlines are system_clock

  class Slot {
   public:
    Slot() = default;
    Slot(Slot&& other) noexcept;
    Slot& operator=(Slot&& other) noexcept;
    Slot(const Slot&) = delete;
    Slot& operator=(const Slot&) = delete;
    ~Slot();
    explicit operator bool() const { return owner_ != nullptr; }
    // Core threads for this work: the CPU budget shared by the slots running when it started.
    int threads() const { return threads_; }
    double queued_seconds() const { return queued_seconds_; }

   private:
    friend class Admission;
    Admission* owner_ = nullptr;
    int threads_ = 1;
    double queued_seconds_ = 0;
  };

  // slots >= 1 concurrent jobs, max_queued >= 0 waiters, cpus >= 1 the thread budget.
  Admission(int slots, int max_queued, int cpus);

  Slot acquire(std::stop_token stop, Clock::time_point deadline = Clock::time_point::max());

  void begin_drain();  // new and waiting callers get kUnavailable
  bool draining() const;
  int running() const;
  int queued() const;
  int slots() const { return slots_; }
  int max_queued() const { return max_queued_; }
  int cpus() const { return cpus_; }

 private:
  void release();
  const int slots_, max_queued_, cpus_;
  mutable std::mutex mutex_;
  std::condition_variable_any changed_;
  int running_ = 0, queued_ = 0;
  bool draining_ = false;
};

}  // namespace anacal::server
