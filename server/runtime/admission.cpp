#include "admission.h"

#include <algorithm>
#include <utility>
#include <string>

#include "anacal/core/clock.h"
#include "anacal/core/error.h"

namespace anacal::server {
using core::ErrorCode;

Admission::Slot::Slot(Slot&& other) noexcept
    : owner_(std::exchange(other.owner_, nullptr)), threads_(other.threads_), queued_seconds_(other.queued_seconds_) {}

Admission::Slot& Admission::Slot::operator=(Slot&& other) noexcept {
  if (this != &other) {
    if (owner_) owner_->release();
    owner_ = std::exchange(other.owner_, nullptr);
    threads_ = other.threads_;
    queued_seconds_ = other.queued_seconds_;
  }
  return *this;
}

Admission::Slot::~Slot() {
  if (owner_) owner_->release();
}

Admission::Admission(int slots, int max_queued, int cpus)
    : slots_(std::max(1, slots)), max_queued_(std::max(0, max_queued)), cpus_(std::max(1, cpus)) {}

Admission::Slot Admission::acquire(std::stop_token stop, Clock::time_point deadline) {
  const auto start = std::chrono::steady_clock::now();
  std::unique_lock lock(mutex_);
  if (draining_) core::fail(ErrorCode::kUnavailable, "the server is shutting down; retry on another server");
  if (Clock::now() >= deadline) core::fail(ErrorCode::kDeadlineExceeded, "the deadline passed before the work could start");
  if (running_ >= slots_) {
    if (queued_ >= max_queued_)
      core::fail(ErrorCode::kResourceExhausted, "the work queue is full (" + std::to_string(slots_) + " running, " +
                                                    std::to_string(queued_) + " waiting, limit max_queued=" +
                                                    std::to_string(max_queued_) + "); retry later");
    ++queued_;
    bool timed_out = false;
    while (running_ >= slots_ && !draining_ && !stop.stop_requested() && !timed_out) {
      // wait_until with a stop token wakes on stop requests; the deadline bounds the wait.
      const auto until = std::min(deadline, Clock::now() + std::chrono::seconds(1));
      changed_.wait_until(lock, stop, until, [&] { return running_ < slots_ || draining_; });
      timed_out = Clock::now() >= deadline;
    }
    --queued_;
    if (draining_) core::fail(ErrorCode::kUnavailable, "the server is shutting down; retry on another server");
    if (stop.stop_requested()) core::fail(ErrorCode::kCancelled, "cancelled while waiting for a worker");
    if (running_ >= slots_) core::fail(ErrorCode::kDeadlineExceeded, "the deadline passed while waiting for a worker");
  }
  ++running_;
  Slot slot;
  slot.owner_ = this;
  slot.threads_ = std::max(1, cpus_ / running_);
  slot.queued_seconds_ = core::seconds_since(start);
  return slot;
}

void Admission::release() {
  {
    std::lock_guard lock(mutex_);
    --running_;
  }
  changed_.notify_all();
}

void Admission::begin_drain() {
  {
    std::lock_guard lock(mutex_);
    draining_ = true;
  }
  changed_.notify_all();
}

bool Admission::draining() const {
  std::lock_guard lock(mutex_);
  return draining_;
}

int Admission::running() const {
  std::lock_guard lock(mutex_);
  return running_;
}

int Admission::queued() const {
  std::lock_guard lock(mutex_);
  return queued_;
}

}  // namespace anacal::server
