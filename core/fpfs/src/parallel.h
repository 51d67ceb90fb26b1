#pragma once
// Internal: a small fork-join loop over independent items on std::jthread workers.
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <stop_token>
#include <string>
#include <thread>
#include <vector>

#include "anacal/core/error.h"
#include "anacal/core/progress.h"

namespace anacal::fpfs::detail {

// Calls fn(item, worker) for every item in [0, count), worker in [0, workers), handing items out in
// increasing order. Each item must write only its own output slot, so results do not depend on the
// number of workers. `stop` is checked before every item: a requested stop ends the loop and
// throws core::Error(kCancelled) naming `stage`. The first exception thrown by fn stops the other
// workers and is rethrown here. `progress` (optional) begins `stage` and counts finished items.
template <typename Fn>
void parallel_for(std::size_t count, int workers, const std::stop_token& stop, const std::string& stage,
                  core::Progress* progress, Fn&& fn) {
  if (progress) progress->begin(stage, static_cast<std::int64_t>(count));
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&](int worker) {
    for (;;) {
      if (failed.load(std::memory_order_relaxed) || stop.stop_requested()) return;
      const std::size_t item = next.fetch_add(1);
      if (item >= count) return;
      try {
        fn(item, worker);
        if (progress) progress->advance();
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        failed = true;
        return;
      }
    }
  };
  const int n = static_cast<int>(std::min<std::size_t>(std::max(workers, 1), std::max<std::size_t>(count, 1)));
  {
    std::vector<std::jthread> pool;
    pool.reserve(n - 1);
    for (int w = 1; w < n; ++w) pool.emplace_back(work, w);
    work(0);
  }  // joins
  if (error) std::rethrow_exception(error);
  if (stop.stop_requested()) core::fail(core::ErrorCode::kCancelled, "FPFS " + stage + " cancelled");
}

template <typename Fn>
void parallel_for(std::size_t count, int workers, const std::stop_token& stop, const std::string& stage, Fn&& fn) {
  parallel_for(count, workers, stop, stage, nullptr, std::forward<Fn>(fn));
}

}  // namespace anacal::fpfs::detail
