#pragma once
// The seconds the summaries and timings report: steady-clock time from a stage's start to now.
#include <chrono>

namespace anacal::core {

inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace anacal::core
