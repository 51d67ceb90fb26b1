#pragma once
// Thread budget: the CPUs this process may run on (sched_getaffinity), which under Slurm or
// cgroups can be far fewer than std::thread::hardware_concurrency().
namespace anacal::core {

int available_cpus();

// requested > 0 is taken as given; 0 means "all available CPUs".
int resolve_threads(int requested);

}  // namespace anacal::core
