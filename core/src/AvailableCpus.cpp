#include "selm/AvailableCpus.h"
#include <algorithm>
#include <fstream>
#include <sched.h>
#include <sstream>
#include <thread>
#include <vector>

namespace SELM {

namespace {
std::string fileText(const std::string& path) {
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return in ? text.str() : std::string();
}

int cpusOfQuota(long long quota, long long period) {
    if (quota <= 0 || period <= 0)
        return 0;
    return (int) std::min<long long>((quota + period - 1) / period, 1 << 20);
}

// The cgroup directories whose quota bounds this process: its own and every one above it, for the v2 hierarchy
// ("0::/path" in /proc/self/cgroup) or the v1 cpu controller. Inside a container the paths may not exist under
// /sys/fs/cgroup (there the container's own cgroup is the root), so the root is always among them.
std::vector<std::string> cgroupDirectories(bool v2) {
    std::ifstream in("/proc/self/cgroup");
    std::string line, path;
    while (std::getline(in, line)) {
        const std::size_t first = line.find(':'), second = line.find(':', first + 1);
        if (first == std::string::npos || second == std::string::npos)
            continue;
        const std::string controllers = "," + line.substr(first + 1, second - first - 1) + ",";
        if (v2 ? line.compare(0, first + 2, "0::") == 0 : controllers.find(",cpu,") != std::string::npos) {
            path = line.substr(second + 1);
            break;
        }
    }
    const std::string root = v2 ? "/sys/fs/cgroup" : "/sys/fs/cgroup/cpu";
    std::vector<std::string> directories;
    while (!path.empty() && path != "/") {
        directories.push_back(root + path);
        path = path.substr(0, path.rfind('/'));
    }
    directories.push_back(root);
    return directories;
}

int cgroupCpus() {
    int cpus = 0;
    auto bound = [&](int limit) {
        if (limit > 0)
            cpus = (cpus == 0 ? limit : std::min(cpus, limit));
    };
    for (const std::string& d : cgroupDirectories(true))
        bound(cpusOfCpuMax(fileText(d + "/cpu.max")));
    for (const std::string& d : cgroupDirectories(false))
        bound(cpusOfCfsQuota(fileText(d + "/cpu.cfs_quota_us"), fileText(d + "/cpu.cfs_period_us")));
    return cpus;
}
} // namespace

int cpusOfCpuMax(const std::string& cpuMax) {
    std::istringstream in(cpuMax);
    std::string quota;
    long long period = 0;
    if (!(in >> quota >> period) || quota == "max")
        return 0;
    try {
        std::size_t used = 0;
        const long long q = std::stoll(quota, &used);
        return used == quota.size() ? cpusOfQuota(q, period) : 0;
    } catch (const std::exception&) {
        return 0;
    }
}

int cpusOfCfsQuota(const std::string& quota, const std::string& period) {
    long long q = 0, p = 0;
    std::istringstream qs(quota), ps(period);
    if (!(qs >> q) || !(ps >> p))
        return 0;
    return cpusOfQuota(q, p);
}

int availableCpus() {
    int cpus = 0;
    cpu_set_t mask;
    if (sched_getaffinity(0, sizeof(mask), &mask) == 0)
        cpus = CPU_COUNT(&mask);
    if (cpus <= 0)
        cpus = (int) std::thread::hardware_concurrency();
    const int quota = cgroupCpus();
    if (quota > 0)
        cpus = std::min(cpus, quota);
    return std::max(cpus, 1);
}

} // namespace SELM
