#include "anacal/core/threads.h"

#include <sched.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

namespace anacal::core {
namespace {

std::optional<std::string> read_line(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  if (!in || !std::getline(in, line)) return std::nullopt;
  return line;
}

std::optional<long long> parse_integer(std::string_view s) {
  long long v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

int affinity_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) == 0) {
    const int n = CPU_COUNT(&set);
    if (n > 0) return n;
  }
  const unsigned hw = std::thread::hardware_concurrency();
  return hw > 0 ? static_cast<int>(hw) : 1;
}

// The tightest CPU quota on this process's cgroup and its ancestors (v2), or the v1 quota.
std::optional<int> quota_cpus() {
  std::optional<int> best;
  const auto take = [&best](std::optional<int> n) {
    if (n && (!best || *n < *best)) best = n;
  };
  // cgroup v2: "0::/some/path" in /proc/self/cgroup; its cpu.max and those above it.
  if (std::ifstream cg("/proc/self/cgroup"); cg) {
    std::string line;
    while (std::getline(cg, line)) {
      if (line.rfind("0::", 0) != 0) continue;
      std::string path = line.substr(3);
      while (true) {
        if (auto text = read_line("/sys/fs/cgroup" + (path == "/" ? std::string() : path) + "/cpu.max"))
          take(cpus_from_cpu_max(*text));
        if (path.empty() || path == "/") break;
        const auto slash = path.find_last_of('/');
        path = slash == 0 || slash == std::string::npos ? "/" : path.substr(0, slash);
      }
    }
  }
  // cgroup v1 (the container's own view).
  const auto q = read_line("/sys/fs/cgroup/cpu/cpu.cfs_quota_us"), p = read_line("/sys/fs/cgroup/cpu/cpu.cfs_period_us");
  if (q && p) {
    const auto quota = parse_integer(*q), period = parse_integer(*p);
    if (quota && period && *quota > 0 && *period > 0)
      take(std::max(1, static_cast<int>(std::ceil(static_cast<double>(*quota) / static_cast<double>(*period)))));
  }
  return best;
}

}  // namespace

std::optional<int> cpus_from_cpu_max(std::string_view cpu_max) {
  while (!cpu_max.empty() && (cpu_max.back() == '\n' || cpu_max.back() == ' ')) cpu_max.remove_suffix(1);
  const auto space = cpu_max.find(' ');
  if (space == std::string_view::npos) return std::nullopt;
  const std::string_view quota_text = cpu_max.substr(0, space), period_text = cpu_max.substr(space + 1);
  const auto period = parse_integer(period_text);
  if (!period || *period <= 0 || quota_text == "max") return std::nullopt;
  const auto quota = parse_integer(quota_text);
  if (!quota || *quota <= 0) return std::nullopt;
  return std::max(1, static_cast<int>(std::ceil(static_cast<double>(*quota) / static_cast<double>(*period))));
}

// Read at each call (a few small files, once per operation): an operator may change either.
int available_cpus() {
  const int affinity = affinity_cpus();
  const std::optional<int> quota = quota_cpus();
  return quota ? std::min(affinity, *quota) : affinity;
}

int resolve_threads(int requested) { return requested > 0 ? requested : available_cpus(); }

}  // namespace anacal::core
