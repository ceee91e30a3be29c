#ifndef SELM_AVAILABLE_CPUS_H_
#define SELM_AVAILABLE_CPUS_H_

#include <string>

namespace SELM {

/**
 * The number of CPUs this process may use: the CPUs of its affinity mask (sched_getaffinity: taskset, a batch
 * system's cpuset), bounded by the CPU quota of its cgroup and of the cgroups above it (v2 cpu.max, v1
 * cpu.cfs_quota_us / cpu.cfs_period_us; a quota of 1.5 CPUs counts as 2). At least 1. A host or container often shows
 * a process more cores than it may run on (std::thread::hardware_concurrency and OpenMM's default Threads count them
 * all), and a spinning team of more threads than CPUs runs many times slower than one of as many.
 */
int availableCpus();

/** The CPUs a cgroup v2 cpu.max line ("QUOTA PERIOD" or "max PERIOD") allows, rounded up; 0: no limit (or unreadable). */
int cpusOfCpuMax(const std::string& cpuMax);

/** The CPUs a cgroup v1 quota and period (cpu.cfs_quota_us, cpu.cfs_period_us) allow, rounded up; 0: no limit (-1). */
int cpusOfCfsQuota(const std::string& quota, const std::string& period);

} // namespace SELM

#endif
