#pragma once
// The memory the daemon may use: physical memory, or the cgroup's limit when the process runs
// in a memory-limited cgroup (containers, systemd MemoryMax=, Slurm) and that is lower. The
// per-request default (max_request_bytes = 0) is this budget over the worker slots.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace anacal::server {

// Where the cgroup files are; tests point these at a fake tree.
struct CgroupFiles {
  std::filesystem::path self_cgroup = "/proc/self/cgroup";
  std::filesystem::path mount = "/sys/fs/cgroup";  // v2 unified tree; v1 has memory/ below it
};

struct MemoryLimit {
  std::int64_t bytes = 0;
  std::string source;  // the file it came from
};

// The lowest memory limit of the process' cgroup and its ancestors: v2 `memory.max` below
// `mount` along the "0::" path of self_cgroup, else v1 `memory/<path>/memory.limit_in_bytes`
// (and the v1 mount's own file, which is what a container sees). "max", v1's "no limit"
// (page-rounded INT64_MAX) and unreadable files are no limit: nullopt.
std::optional<MemoryLimit> cgroup_memory_limit(const CgroupFiles& files = {});

struct MemoryBudget {
  std::int64_t bytes = 0;  // 0 when nothing is known
  std::string source;      // "physical memory" or the cgroup file
};

// min(physical, the cgroup limit); `physical_bytes` <= 0 = unknown.
MemoryBudget memory_budget(std::int64_t physical_bytes, const CgroupFiles& files = {});

// sysconf(_SC_PHYS_PAGES) * page size, 0 if unknown.
std::int64_t physical_memory_bytes();

}  // namespace anacal::server
