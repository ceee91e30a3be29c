// selm-gpu-bench: the C++ driver of the GPU bundle (bench/gpu_bundle.sh builds the bundle, its run.sh calls this). C++
// because the machines it travels to have no Python that can import Debian's OpenMM. It reads the scenes from the
// bundle's XML (bench/gpu_bundle_scenes.py writes them), loads OpenMM's and SELM's plugins from the bundle's own folders
// (found from this executable's path), and counts what each step asks of the OpenCL device through libselmclcount.
//
//   selm-gpu-bench devices [LIBRARY]
//       the OpenCL platforms and devices the ICD loader offers, and whether OpenMM has its OpenCL platform; where
//       there are none, why the ICD file's LIBRARY gives none
//   selm-gpu-bench essentials SCENE --rows FILE [--steps N] [--opencl-seed S]
//       Reference against OpenCL in double: the default schemes and steady-stokes, at 0 K and at the scene's
//       temperature with its seed, N steps (default 100); every quantity to 1e-9 relative; exits 1 on a failure.
//       --opencl-seed gives the OpenCL runs another seed: the runs with noise must then fail (a check of the check)
//   selm-gpu-bench time SCENE CONFIG --seconds S --rows FILE [--timed T]
//       one configuration ("SELM OpenCL double|mixed|single", "Langevin OpenCL double|mixed|single" or
//       "SELM CPU N threads") on one scene in at most about S seconds, set-up included, of which at most T (default
//       10) timed: ms per step (best block, median) and the launches and host synchronisations per step
//   selm-gpu-bench table FILE
//       the rows of FILE as one Markdown table
//
// A row is one line of tab-separated key=value fields; run.sh adds rows of its own (parts not run, failures).
#include "CLCount.h"
#include "SELMChannelIntegrator.h"
#include "openmm/Context.h"
#include "openmm/LangevinIntegrator.h"
#include "openmm/OpenMMException.h"
#include "openmm/Platform.h"
#include "openmm/State.h"
#include "openmm/System.h"
#include "openmm/serialization/XmlSerializer.h"
#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <dlfcn.h>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sched.h>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <unistd.h>
#include <vector>
#include <zlib.h>

using OpenMM::Vec3;
using Clock = std::chrono::steady_clock;

namespace {

[[noreturn]] void fail(const std::string& message) { throw std::runtime_error(message); }

double secondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// ---- the bundle's files -----------------------------------------------------------------------------------------

std::string bundleRoot() {
    char path[PATH_MAX];
    const ssize_t n = readlink("/proc/self/exe", path, sizeof path - 1);
    if (n <= 0)
        fail("cannot read /proc/self/exe to find the bundle's folder");
    std::string exe(path, n);
    const std::string bin = exe.substr(0, exe.rfind('/'));
    return bin.substr(0, bin.rfind('/'));
}

bool exists(const std::string& path) { return access(path.c_str(), R_OK) == 0; }

// The file's text, from path or, where only path.gz exists, decompressed from it.
std::string readText(const std::string& path) {
    if (exists(path)) {
        std::ifstream in(path);
        std::ostringstream text;
        text << in.rdbuf();
        return text.str();
    }
    const std::string gz = path + ".gz";
    gzFile f = gzopen(gz.c_str(), "rb");
    if (!f)
        fail("neither " + path + " nor " + gz + " can be read");
    std::string text;
    char buffer[1 << 16];
    int n;
    while ((n = gzread(f, buffer, sizeof buffer)) > 0)
        text.append(buffer, n);
    const bool bad = n < 0;
    gzclose(f);
    if (bad)
        fail(gz + " is not a readable gzip file");
    return text;
}

template <typename T> std::unique_ptr<T> readXml(const std::string& path) {
    std::istringstream in(readText(path));
    return std::unique_ptr<T>(OpenMM::XmlSerializer::deserialize<T>(in));
}

std::map<std::string, std::string> readKeyValues(const std::string& path) {
    std::map<std::string, std::string> values;
    std::istringstream in(readText(path));
    std::string line;
    while (std::getline(in, line)) {
        const std::size_t eq = line.find('=');
        if (eq != std::string::npos)
            values[line.substr(0, eq)] = line.substr(eq + 1);
    }
    return values;
}

void loadPlugins() {
    static bool loaded = false;
    if (loaded)
        return;
    const std::string root = bundleRoot();
    // OpenMM's platforms first: SELM's plugins register their kernels on the platforms that exist when they load.
    OpenMM::Platform::loadPluginsFromDirectory(root + "/lib/plugins/openmm");
    OpenMM::Platform::loadPluginsFromDirectory(root + "/lib/plugins/selm");
    for (const std::string& failure : OpenMM::Platform::getPluginLoadFailures())
        std::cerr << "selm-gpu-bench: a plugin did not load: " << failure << std::endl;
    loaded = true;
}

bool hasPlatform(const std::string& name) {
    try {
        OpenMM::Platform::getPlatformByName(name);
        return true;
    } catch (const OpenMM::OpenMMException&) {
        return false;
    }
}

// ---- rows ---------------------------------------------------------------------------------------------------------

using Row = std::map<std::string, std::string>;

std::string clean(std::string text) {
    std::replace(text.begin(), text.end(), '\t', ' ');
    std::replace(text.begin(), text.end(), '\n', ' ');
    return text;
}

void appendRow(const std::string& file, const Row& row) {
    std::ofstream out(file, std::ios::app);
    bool first = true;
    for (const auto& [key, value] : row) {
        out << (first ? "" : "\t") << key << '=' << clean(value);
        first = false;
    }
    out << '\n';
    if (!out)
        fail("cannot append to " + file);
}

std::vector<Row> readRows(const std::string& file) {
    std::vector<Row> rows;
    std::ifstream in(file);
    if (!in)
        fail("cannot read " + file);
    std::string line;
    while (std::getline(in, line)) {
        Row row;
        std::istringstream fields(line);
        std::string field;
        while (std::getline(fields, field, '\t')) {
            const std::size_t eq = field.find('=');
            if (eq != std::string::npos)
                row[field.substr(0, eq)] = field.substr(eq + 1);
        }
        if (!row.empty())
            rows.push_back(row);
    }
    return rows;
}

std::string format(double value, int digits = 3) {
    std::ostringstream out;
    out << std::setprecision(digits) << value;
    return out.str();
}

// ---- devices ------------------------------------------------------------------------------------------------------

// The loader's view, without OpenMM: which ICD loaded and what it offers (the first thing to know on a new machine).
int listDevices(const std::string& icdLibrary) {
    void* cl = dlopen("libOpenCL.so.1", RTLD_NOW);
    if (!cl) {
        std::cout << "the OpenCL ICD loader libOpenCL.so.1 does not load: " << dlerror() << std::endl;
        return 1;
    }
    using GetPlatforms = int (*)(unsigned, void**, unsigned*);
    using GetPlatformInfo = int (*)(void*, unsigned, std::size_t, void*, std::size_t*);
    using GetDevices = int (*)(void*, unsigned long, unsigned, void**, unsigned*);
    using GetDeviceInfo = int (*)(void*, unsigned, std::size_t, void*, std::size_t*);
    auto getPlatforms = (GetPlatforms) dlsym(cl, "clGetPlatformIDs");
    auto getPlatformInfo = (GetPlatformInfo) dlsym(cl, "clGetPlatformInfo");
    auto getDevices = (GetDevices) dlsym(cl, "clGetDeviceIDs");
    auto getDeviceInfo = (GetDeviceInfo) dlsym(cl, "clGetDeviceInfo");
    unsigned numPlatforms = 0;
    const int status = getPlatforms(0, nullptr, &numPlatforms);
    if (status != 0 || numPlatforms == 0) {
        std::cout << "the OpenCL ICD loader finds no platform (clGetPlatformIDs: " << status << ")";
        if (!icdLibrary.empty()) {
            // Why: the driver library itself does not load (what it needs is missing), or it loads and offers nothing.
            void* driver = dlopen(icdLibrary.c_str(), RTLD_NOW | RTLD_LOCAL);
            if (driver)
                std::cout << ": " << icdLibrary << " loads, but offers no platform (no device it can drive, or no access to it)";
            else
                std::cout << ": " << icdLibrary << " does not load: " << dlerror();
        }
        std::cout << std::endl;
        return 1;
    }
    std::vector<void*> platforms(numPlatforms);
    getPlatforms(numPlatforms, platforms.data(), nullptr);
    int devices = 0;
    for (void* p : platforms) {
        char name[256] = {0}, version[256] = {0};
        getPlatformInfo(p, 0x0902 /* CL_PLATFORM_NAME */, sizeof name - 1, name, nullptr);
        getPlatformInfo(p, 0x0901 /* CL_PLATFORM_VERSION */, sizeof version - 1, version, nullptr);
        unsigned n = 0;
        getDevices(p, 0xFFFFFFFF /* CL_DEVICE_TYPE_ALL */, 0, nullptr, &n);
        std::vector<void*> ids(n);
        if (n > 0)
            getDevices(p, 0xFFFFFFFF, n, ids.data(), nullptr);
        for (void* d : ids) {
            char device[256] = {0}, driver[256] = {0};
            getDeviceInfo(d, 0x102B /* CL_DEVICE_NAME */, sizeof device - 1, device, nullptr);
            getDeviceInfo(d, 0x102D /* CL_DRIVER_VERSION */, sizeof driver - 1, driver, nullptr);
            std::cout << "OpenCL device: " << device << " (platform " << name << ", " << version << "; driver " << driver << ")" << std::endl;
            devices++;
        }
    }
    loadPlugins();
    std::cout << "OpenMM's OpenCL platform: " << (hasPlatform("OpenCL") ? "present" : "ABSENT") << std::endl;
    return devices > 0 && hasPlatform("OpenCL") ? 0 : 1;
}

// ---- essentials: Reference against OpenCL ---------------------------------------------------------------------------

struct Trajectory {
    std::vector<double> positions, velocities, averaged, u, v, w;
    int iterations = 0;
};

std::vector<double> flat(const std::vector<Vec3>& a) {
    std::vector<double> x;
    for (const Vec3& r : a)
        for (int c = 0; c < 3; c++)
            x.push_back(r[c]);
    return x;
}

double relativeDifference(const std::vector<double>& a, const std::vector<double>& b) {
    if (a.size() != b.size())
        return INFINITY;
    double diff = 0, scale = 0;
    for (std::size_t i = 0; i < a.size(); i++) {
        diff = std::max(diff, std::abs(a[i] - b[i]));
        scale = std::max(scale, std::abs(b[i]));
    }
    return scale > 0 ? diff / scale : diff;
}

// seed: the integrator's random number seed, or 0 for the one in the XML.
Trajectory runTrajectory(const std::string& scene, const std::string& platformName, const std::string& fluidScheme, bool cold, int steps, int seed) {
    std::unique_ptr<OpenMM::System> system = readXml<OpenMM::System>(scene + "/system.xml");
    std::unique_ptr<OpenMM::Integrator> read = readXml<OpenMM::Integrator>(scene + "/selm.xml");
    auto* integrator = dynamic_cast<SELM::SELMChannelIntegrator*>(read.get());
    if (!integrator)
        fail(scene + "/selm.xml does not hold a SELMChannelIntegrator");
    integrator->setFluidScheme(fluidScheme);
    if (cold)
        integrator->setTemperature(0.0);
    if (seed != 0)
        integrator->setRandomNumberSeed(seed);
    std::map<std::string, std::string> properties;
    if (platformName == "OpenCL")
        properties["Precision"] = "double";
    OpenMM::Context context(*system, *integrator, OpenMM::Platform::getPlatformByName(platformName), properties);
    std::unique_ptr<OpenMM::State> state = readXml<OpenMM::State>(scene + "/state.xml");
    context.setPositions(state->getPositions());
    context.setVelocities(state->getVelocities());
    integrator->step(steps);
    Trajectory t;
    const OpenMM::State s = context.getState(OpenMM::State::Positions | OpenMM::State::Velocities);
    t.positions = flat(s.getPositions());
    t.velocities = flat(s.getVelocities());
    std::vector<Vec3> averaged;
    integrator->getStepAveragedVelocities(averaged);
    t.averaged = flat(averaged);
    integrator->getFluidVelocity(t.u, t.v, t.w);
    t.iterations = integrator->getLastExchangeIterations();
    return t;
}

// openclSeed: 0, or another seed for the OpenCL runs than the XML's, whose trajectories with noise must then fail.
int essentials(const std::string& scene, const std::string& rows, int steps, int openclSeed) {
    loadPlugins();
    const std::map<std::string, std::string> info = readKeyValues(scene + "/scene.txt");
    if (!hasPlatform("OpenCL"))
        fail("OpenMM has no OpenCL platform (no OpenCL device: see `run.sh --devices`)");
    const double limit = 1e-9;
    std::string noise;
    {
        std::unique_ptr<OpenMM::Integrator> read = readXml<OpenMM::Integrator>(scene + "/selm.xml");
        const auto* integrator = dynamic_cast<const SELM::SELMChannelIntegrator*>(read.get());
        if (!integrator)
            fail(scene + "/selm.xml does not hold a SELMChannelIntegrator");
        noise = ", " + format(integrator->getTemperature(), 6) + " K, seed " + std::to_string(integrator->getRandomNumberSeed()) +
                (openclSeed != 0 ? " (on OpenCL seed " + std::to_string(openclSeed) + ")" : "");
    }
    int failures = 0;
    for (const std::string scheme : {"crank-nicolson", "steady-stokes"}) {
        for (const bool cold : {true, false}) {
            const std::string config = (scheme == "crank-nicolson" ? std::string("default schemes") : "steady-stokes") + (cold ? ", 0 K" : noise);
            Row row{{"kind", "check"}, {"part", info.at("name")}, {"config", config}};
            try {
                const Trajectory r = runTrajectory(scene, "Reference", scheme, cold, steps, 0), o = runTrajectory(scene, "OpenCL", scheme, cold, steps, openclSeed);
                const std::map<std::string, double> differences = {
                    {"positions", relativeDifference(o.positions, r.positions)}, {"velocities", relativeDifference(o.velocities, r.velocities)},
                    {"step-averaged velocities", relativeDifference(o.averaged, r.averaged)}, {"fluid u", relativeDifference(o.u, r.u)},
                    {"fluid v", relativeDifference(o.v, r.v)}, {"fluid w", relativeDifference(o.w, r.w)}};
                double worst = 0;
                std::string worstName;
                for (const auto& [name, d] : differences)
                    if (!(d <= worst)) {
                        worst = d;
                        worstName = name;
                    }
                const bool passed = worst < limit && o.iterations == r.iterations;
                std::ostringstream result;
                result << (passed ? "passed" : "FAILED") << ": Reference against OpenCL double over " << steps << " steps, largest relative difference "
                       << format(worst, 2) << " (" << (worstName.empty() ? "none" : worstName) << "; limit " << format(limit) << "), last CG iterations "
                       << o.iterations << (o.iterations == r.iterations ? " on both" : " against " + std::to_string(r.iterations) + " on Reference");
                row["result"] = result.str();
                row["passed"] = passed ? "1" : "0";
                failures += passed ? 0 : 1;
            } catch (const std::exception& e) {
                row["result"] = std::string("FAILED: ") + e.what();
                row["passed"] = "0";
                failures++;
            }
            std::cout << config << ": " << row["result"] << std::endl;
            appendRow(rows, row);
        }
    }
    return failures == 0 ? 0 : 1;
}

// ---- timing -------------------------------------------------------------------------------------------------------

struct Config {
    std::string integrator;  // "SELM" or "Langevin"
    std::string platform;    // "OpenCL" or "CPU"
    std::string precision;   // OpenCL's Precision
    int threads = 0;         // CPU's Threads
};

Config parseConfig(const std::string& text) {
    std::istringstream in(text);
    std::vector<std::string> words;
    for (std::string w; in >> w;)
        words.push_back(w);
    Config c;
    if (words.size() == 3 && (words[0] == "SELM" || words[0] == "Langevin") && words[1] == "OpenCL" &&
        (words[2] == "double" || words[2] == "mixed" || words[2] == "single")) {
        c.integrator = words[0];
        c.platform = "OpenCL";
        c.precision = words[2];
        return c;
    }
    if (words.size() == 4 && words[0] == "SELM" && words[1] == "CPU" && (words[3] == "threads" || words[3] == "thread")) {
        char* end = nullptr;
        const long n = std::strtol(words[2].c_str(), &end, 10);
        if (*end == 0 && n >= 1 && n <= 1024) {
            c.integrator = "SELM";
            c.platform = "CPU";
            c.threads = (int) n;
            return c;
        }
    }
    fail("unknown configuration '" + text + "' (valid: 'SELM OpenCL P' or 'Langevin OpenCL P' with P double, mixed or single; 'SELM CPU N threads' with N from 1 to 1024)");
}

SelmClCounts counts() {
    SelmClCounts c;
    selmClCountsRead(&c);
    return c;
}

int timeConfig(const std::string& scene, const std::string& configText, double seconds, double timed, const std::string& rows) {
    const Clock::time_point start = Clock::now();
    const Config config = parseConfig(configText);
    loadPlugins();
    const std::map<std::string, std::string> info = readKeyValues(scene + "/scene.txt");
    std::unique_ptr<OpenMM::System> system = readXml<OpenMM::System>(scene + "/system.xml");
    std::unique_ptr<OpenMM::Integrator> integrator = readXml<OpenMM::Integrator>(scene + (config.integrator == "SELM" ? "/selm.xml" : "/langevin.xml"));
    auto* selm = dynamic_cast<SELM::SELMChannelIntegrator*>(integrator.get());
    if (config.integrator == "SELM" && !selm)
        fail(scene + "/selm.xml does not hold a SELMChannelIntegrator");
    std::map<std::string, std::string> properties;
    if (config.platform == "OpenCL")
        properties["Precision"] = config.precision;
    else
        properties["Threads"] = std::to_string(config.threads);
    OpenMM::Platform& platform = OpenMM::Platform::getPlatformByName(config.platform);
    std::unique_ptr<OpenMM::State> state = readXml<OpenMM::State>(scene + "/state.xml");
    const double reading = secondsSince(start);
    OpenMM::Context context(*system, *integrator, platform, properties);
    context.setPositions(state->getPositions());
    context.setVelocities(state->getVelocities());
    state.reset();
    const double creating = secondsSince(start) - reading;
    // The host waits for the device at the end of a block: a block's time is the device's.
    const auto finish = [&] { context.getState(OpenMM::State::Positions); };
    integrator->step(2);  // programs, plans and neighbour lists built
    finish();
    const double setup = secondsSince(start), firstSteps = setup - reading - creating;
    Clock::time_point t = Clock::now();
    integrator->step(1);
    finish();
    const double estimate = std::max(secondsSince(t), 1e-6);
    // What is left of the share, up to the timed seconds asked for, goes to the blocks: five when there is time for
    // them, at least one step.
    const int maxSteps = 10000;
    const double left = std::min(seconds - secondsSince(start), timed);
    int blocks = 5, perBlock = (int) std::floor(0.9 * left / (blocks * estimate));
    if (perBlock < 1) {
        blocks = std::max(1, std::min(5, (int) std::floor(0.9 * left / estimate)));
        perBlock = 1;
    }
    perBlock = std::min(perBlock, maxSteps / blocks);
    std::vector<double> times;
    SelmClCounts total{};
    for (int b = 0; b < blocks; b++) {
        const SelmClCounts before = counts();
        t = Clock::now();
        integrator->step(perBlock);
        const SelmClCounts after = counts();
        finish();
        times.push_back(secondsSince(t) / perBlock);
        total.launches += after.launches - before.launches;
        total.readsBlocking += after.readsBlocking - before.readsBlocking;
        total.writesBlocking += after.writesBlocking - before.writesBlocking;
        total.mapsBlocking += after.mapsBlocking - before.mapsBlocking;
        total.finishes += after.finishes - before.finishes;
        total.waits += after.waits - before.waits;
    }
    std::vector<double> sorted = times;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted.size() % 2 ? sorted[sorted.size() / 2] : 0.5 * (sorted[sorted.size() / 2 - 1] + sorted[sorted.size() / 2]);
    const double steps = (double) blocks * perBlock;
    Row row{{"kind", "time"}, {"part", info.at("name")}, {"config", configText}, {"beads", info.at("beads")}, {"cells", info.at("cells")},
            {"ms", format(1e3 * sorted[0], 6)}, {"msMedian", format(1e3 * median, 6)}, {"steps", std::to_string(blocks * perBlock)},
            {"blocks", std::to_string(blocks)}, {"setup", format(setup, 3)},
            {"setupParts", format(reading, 2) + " s reading the XML, " + format(creating, 2) + " s creating the Context, " + format(firstSteps, 2) + " s the first 2 steps"}};
    if (config.platform == "OpenCL") {
        row["launches"] = format(total.launches / steps, 4);
        row["syncs"] = format(selmClSynchronisations(total) / steps, 4);
        row["device"] = platform.getPropertyValue(context, "DeviceName") + " (" + platform.getPropertyValue(context, "OpenCLPlatformName") + ")";
    }
    if (selm) {
        row["cg"] = std::to_string(selm->getLastExchangeIterations());
        const std::map<std::string, double> profile = selm->getStepProfile();
        if (profile.count("synchronisations"))
            row["ownSyncs"] = format(profile.at("synchronisations"), 4);
    }
    appendRow(rows, row);
    std::cout << info.at("name") << ", " << configText << ": " << row["ms"] << " ms/step (best of " << blocks << " blocks of " << perBlock << " steps; median "
              << row["msMedian"] << ")" << (row.count("launches") ? ", " + row["launches"] + " launches and " + row["syncs"] + " synchronisations per step" : "")
              << "; set-up " << row["setupParts"] << std::endl;
    return 0;
}

// ---- the table ----------------------------------------------------------------------------------------------------

const Row* find(const std::vector<Row>& rows, const std::string& part, const std::string& config) {
    for (const Row& r : rows)
        if (r.count("kind") && r.at("kind") == "time" && r.at("part") == part && r.at("config") == config)
            return &r;
    return nullptr;
}

// The part's CPU-kernel rows, most threads first.
std::vector<const Row*> cpuRows(const std::vector<Row>& rows, const std::string& part) {
    std::vector<const Row*> found;
    for (const Row& r : rows)
        if (r.count("kind") && r.at("kind") == "time" && r.at("part") == part && r.at("config").rfind("SELM CPU ", 0) == 0)
            found.push_back(&r);
    std::sort(found.begin(), found.end(), [](const Row* a, const Row* b) { return std::atoi(a->at("config").c_str() + 9) > std::atoi(b->at("config").c_str() + 9); });
    return found;
}

std::string get(const Row& r, const std::string& key) { return r.count(key) ? r.at(key) : ""; }

// Where a configuration goes among its scene's rows: Langevin before SELM, double, mixed, single, then the CPU kernel
// by threads, most first.
int configRank(const std::string& config) {
    const std::vector<std::string> order = {"Langevin OpenCL double", "SELM OpenCL double", "Langevin OpenCL mixed", "SELM OpenCL mixed",
                                            "Langevin OpenCL single", "SELM OpenCL single"};
    const auto at = std::find(order.begin(), order.end(), config);
    if (at != order.end())
        return (int) (at - order.begin());
    return config.rfind("SELM CPU ", 0) == 0 ? 100000 - std::atoi(config.c_str() + 9) : 200000;
}

int printTable(const std::string& file) {
    std::vector<Row> rows = readRows(file);
    // The checks first, then each scene in the order it first appears, its configurations in configRank's order.
    std::vector<std::string> parts;
    for (const Row& r : rows)
        if (std::find(parts.begin(), parts.end(), get(r, "part")) == parts.end())
            parts.push_back(get(r, "part"));
    std::stable_sort(rows.begin(), rows.end(), [&](const Row& a, const Row& b) {
        const auto rank = [&](const Row& r) {
            const bool check = get(r, "kind") == "check";
            return std::make_tuple(check ? 0 : 1, (int) (std::find(parts.begin(), parts.end(), get(r, "part")) - parts.begin()), check ? 0 : configRank(get(r, "config")));
        };
        return rank(a) < rank(b);
    });
    std::cout << "| part | configuration | ms/step (best block; median) | steps/s | / Langevin OpenCL, same precision | SELM CPU kernel / this | "
                 "launches/step | host syncs/step | notes |\n|---|---|---|---|---|---|---|---|---|\n";
    for (const Row& r : rows) {
        const std::string kind = get(r, "kind"), part = get(r, "part"), config = get(r, "config");
        if (kind == "check" || kind == "skipped" || kind == "failed") {
            std::cout << "| " << part << " | " << config << " | | | | | | | " << (kind == "skipped" ? "not run: " : kind == "failed" ? "FAILED: " : "")
                      << get(r, "result") << " |\n";
            continue;
        }
        if (kind != "time")
            continue;
        const double ms = std::atof(get(r, "ms").c_str());
        std::string langevin, cpu, notes;
        const Config c = parseConfig(config);
        if (c.integrator == "SELM" && c.platform == "OpenCL") {
            if (const Row* l = find(rows, part, "Langevin OpenCL " + c.precision))
                langevin = format(ms / std::atof(get(*l, "ms").c_str()), 3) + "x (" + format(std::atof(get(*l, "ms").c_str()), 3) + " ms)";
            for (const Row* k : cpuRows(rows, part))
                cpu += (cpu.empty() ? "" : "; ") + format(std::atof(get(*k, "ms").c_str()) / ms, 3) + "x (" + get(*k, "config").substr(9) + ")";
        }
        if (!get(r, "cg").empty())
            notes += "CG iterations " + get(r, "cg") + "; ";
        if (!get(r, "ownSyncs").empty())
            notes += "integrator's own count " + get(r, "ownSyncs") + " syncs/step; ";
        if (!get(r, "device").empty())
            notes += get(r, "device") + "; ";
        notes += get(r, "steps") + " steps in " + get(r, "blocks") + " blocks; set-up " + get(r, "setup") + " s (" + get(r, "setupParts") + ")";
        const std::string beads = get(r, "beads"), cells = get(r, "cells");
        std::cout << "| " << part << " | " << config << " | " << format(ms, 3) << "; " << format(std::atof(get(r, "msMedian").c_str()), 3) << " | "
                  << format(1e3 / ms, 3) << " | " << langevin << " | " << cpu << " | " << get(r, "launches") << " | " << get(r, "syncs") << " | " << notes
                  << " |\n";
    }
    return 0;
}

double parseSeconds(const std::string& text) {
    char* end = nullptr;
    const double s = std::strtod(text.c_str(), &end);
    if (text.empty() || *end != 0 || !(s > 0 && s < 1e6))
        fail("--seconds and --timed must be a number of seconds in (0, 1e6), not '" + text + "'");
    return s;
}

int usage() {
    std::cerr << "usage: selm-gpu-bench devices [LIBRARY] | essentials SCENE --rows FILE [--steps N] [--opencl-seed S] | time SCENE CONFIG --seconds S --rows FILE [--timed T] | table FILE"
              << std::endl;
    return 2;
}

} // namespace

int main(int argc, char** argv) {
    std::vector<std::string> args(argv + 1, argv + argc);
    const auto option = [&](const std::string& name, const std::string& fallback) {
        for (std::size_t i = 0; i + 1 < args.size(); i++)
            if (args[i] == name)
                return args[i + 1];
        if (fallback.empty())
            fail("missing " + name);
        return fallback;
    };
    try {
        if ((args.size() == 1 || args.size() == 2) && args[0] == "devices")
            return listDevices(args.size() == 2 ? args[1] : "");
        if (args.size() >= 4 && args[0] == "essentials") {
            const std::string steps = option("--steps", "100");
            char* end = nullptr;
            const long n = std::strtol(steps.c_str(), &end, 10);
            if (steps.empty() || *end != 0 || n < 1 || n > 100000)
                fail("--steps must be a whole number from 1 to 100000, not '" + steps + "'");
            const std::string seed = option("--opencl-seed", "0");
            const long openclSeed = std::strtol(seed.c_str(), &end, 10);
            if (seed.empty() || *end != 0 || openclSeed < 0 || openclSeed > INT_MAX)
                fail("--opencl-seed must be a whole number from 0 to " + std::to_string(INT_MAX) + ", not '" + seed + "'");
            return essentials(args[1], option("--rows", ""), (int) n, (int) openclSeed);
        }
        if (args.size() >= 7 && args[0] == "time")
            return timeConfig(args[1], args[2], parseSeconds(option("--seconds", "")), parseSeconds(option("--timed", "10")), option("--rows", ""));
        if (args.size() == 2 && args[0] == "table")
            return printTable(args[1]);
        return usage();
    } catch (const std::exception& e) {
        std::cerr << "selm-gpu-bench: " << e.what() << std::endl;
        return 1;
    }
}
