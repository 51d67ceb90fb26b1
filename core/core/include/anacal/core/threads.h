#pragma once
// Thread budget: the CPUs this process may use. That is the CPUs it may run on
// (sched_getaffinity, which Slurm and cpusets set), and no more than its CPU quota (cgroup v2
// cpu.max, or v1 cpu.cfs_quota_us / cfs_period_us, which `docker run --cpus` and Kubernetes CPU
// limits set), rounded up. Both can be far fewer than std::thread::hardware_concurrency().
#include <optional>
#include <string_view>

namespace anacal::core {

int available_cpus();

// requested > 0 is taken as given; 0 means "all available CPUs".
int resolve_threads(int requested);

// The CPUs a cgroup v2 cpu.max line ("QUOTA PERIOD", or "max PERIOD") allows: ceil(QUOTA/PERIOD),
// at least 1; nullopt for "max" (no quota) or text that is not such a line.
std::optional<int> cpus_from_cpu_max(std::string_view cpu_max);

}  // namespace anacal::core
