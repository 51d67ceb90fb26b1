#include "anacal/core/chunk_worker.h"

#include <algorithm>

namespace anacal::core {

ChunkWorker::ChunkWorker(Consume consume, std::size_t max_queued)
    : consume_(std::move(consume)), max_queued_(std::max<std::size_t>(1, max_queued)) {
  thread_ = std::thread([this] { run(); });
}

ChunkWorker::~ChunkWorker() {
  {
    std::lock_guard lock(mutex_);
    closing_ = true;
    queue_.clear();
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void ChunkWorker::push(std::string chunk) {
  std::unique_lock lock(mutex_);
  cv_.wait(lock, [&] { return queue_.size() < max_queued_ || error_; });
  if (error_) std::rethrow_exception(error_);
  queue_.push_back(std::move(chunk));
  lock.unlock();
  cv_.notify_all();
}

std::string ChunkWorker::recycled() {
  std::lock_guard lock(mutex_);
  if (spare_.empty()) return {};
  std::string s = std::move(spare_.back());
  spare_.pop_back();
  s.clear();
  return s;
}

void ChunkWorker::finish() {
  {
    std::unique_lock lock(mutex_);
    cv_.wait(lock, [&] { return (queue_.empty() && !busy_) || error_; });
    closing_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  if (error_) std::rethrow_exception(error_);
}

void ChunkWorker::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    cv_.wait(lock, [&] { return !queue_.empty() || closing_; });
    if (queue_.empty()) return;  // closing and drained
    std::string chunk = std::move(queue_.front());
    queue_.pop_front();
    busy_ = true;
    lock.unlock();
    cv_.notify_all();
    std::exception_ptr error;
    try {
      consume_(chunk);
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    busy_ = false;
    if (spare_.size() < max_queued_) spare_.push_back(std::move(chunk));
    if (error) {
      error_ = error;
      queue_.clear();
      cv_.notify_all();
      return;
    }
    cv_.notify_all();
  }
}

}  // namespace anacal::core
