#pragma once
// Runs a consumer (hashing, writing) over byte chunks on its own thread, so the thread that reads
// them from the network or a file never waits for it. At most `max_queued` chunks wait; consumed
// buffers are handed back through recycled() so steady streaming allocates nothing.
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace anacal::core {

class ChunkWorker {
 public:
  using Consume = std::function<void(const std::string& chunk)>;  // may throw

  explicit ChunkWorker(Consume consume, std::size_t max_queued = 8);
  ~ChunkWorker();  // drops what is still queued and joins
  ChunkWorker(const ChunkWorker&) = delete;
  ChunkWorker& operator=(const ChunkWorker&) = delete;

  void push(std::string chunk);  // blocks while the queue is full; rethrows the consumer's error
  std::string recycled();        // an empty string keeping a consumed chunk's capacity, if any
  void finish();                 // returns once every chunk is consumed; rethrows its error

 private:
  void run();

  Consume consume_;
  std::size_t max_queued_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::string> queue_;
  std::vector<std::string> spare_;
  bool busy_ = false, closing_ = false;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace anacal::core
