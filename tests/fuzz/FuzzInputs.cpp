// Fuzzing of the two inputs a user hands the plugin as bytes: the integrator's XML and a Context checkpoint. Each
// mutation (attribute values replaced by garbage, numbers and huge values, attributes deleted, bytes flipped, the
// text truncated) runs in a child process of its own (fork), which deserializes or loads it and, when that is
// accepted, takes a few steps on the Reference platform. A clean exception is fine; a crash (a signal, a sanitizer's
// report) or a hang (a child past its time) fails the run, naming the mutation. The seed is fixed.
//
//   FuzzInputs [--xml N] [--checkpoint N] [--seed S] [--timeout SECONDS] [--verbose] [--only K]
#include "../reference/SELMTestSystems.h"
#include "openmm/serialization/XmlSerializer.h"
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <random>
#include <signal.h>
#include <sstream>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

using namespace SELM;
using namespace SELM::Test;
using OpenMM::Vec3;

namespace {

bool verbose = false;  // --verbose: every mutation with what its child wrote (the refusal's message)

// The child's exit status when its input was accepted and stepped, and when it was refused with an exception.
const int Accepted = 0, Refused = 10;

struct Mutation {
    std::string description, data;
};

const std::vector<std::string> Garbage = {"abc", "", "1.5x", "nan", "NaN", "inf", "-inf", "1e999", "-1e999", "-1", "0", "-0", "1e-320",
                                          "4.9e-324", "1e308", "-1e308", "99999999999", "2147483647", "2147483648", "-2147483649", "0x10",
                                          " 1", "1 ", "1e", "+", "--1", "1,5", "\xff\xfe", "&amp;", "1e-9", "3", "4", "64", "100000",
                                          "crank-nicolson", "peskin6", "steady-stokes", "1e-400", "-2.2250738585072009e-308", "Infinity", "0x1p4", "1e+"};

// The name="value" attributes of the XML's first element named tag: (offset of the value, its length).
std::vector<std::pair<std::size_t, std::size_t>> attributeValues(const std::string& xml, const std::string& tag) {
    std::vector<std::pair<std::size_t, std::size_t>> values;
    const std::size_t begin = xml.find("<" + tag), end = xml.find('>', begin);
    for (std::size_t at = xml.find("=\"", begin); at < end; at = xml.find("=\"", at + 1)) {
        const std::size_t close = xml.find('"', at + 2);
        values.emplace_back(at + 2, close - at - 2);
    }
    return values;
}

std::string randomBytes(std::mt19937_64& rng, int n) {
    std::string s;
    for (int i = 0; i < n; i++)
        s += (char) std::uniform_int_distribution<int>(1, 255)(rng);
    return s;
}

std::vector<Mutation> xmlMutations(const std::string& xml, int count, std::mt19937_64& rng) {
    const auto values = attributeValues(xml, "Integrator");
    std::vector<Mutation> out;
    for (int i = 0; i < count; i++) {
        std::string x = xml;
        std::ostringstream what;
        auto pick = [&](std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng); };
        // Kinds 0-1: garbage, 2-3: a number of any magnitude, 4-5: a small integer (a grid size, a seed), 6: random
        // digits, signs and exponents, 7: the attribute deleted, 8: the element cut before it, 9: random bytes in the value.
        const int kind = (int) pick(10);
        const auto [at, length] = values[pick(values.size())];
        const std::size_t nameStart = x.rfind(' ', at) + 1;
        const std::string name = x.substr(nameStart, at - 2 - nameStart);
        std::string value;
        if (kind <= 1) {
            value = Garbage[pick(Garbage.size())];
        } else if (kind <= 3) {
            char number[64];
            const double magnitude = std::pow(10.0, std::uniform_real_distribution<double>(-330, 310)(rng));
            std::snprintf(number, sizeof(number), "%.17g", pick(2) ? magnitude : -magnitude);
            value = number;
        } else if (kind <= 5) {
            value = std::to_string((int) pick(75) - 5);
        } else if (kind == 6) {
            for (std::size_t n = 1 + pick(24); n > 0; n--)
                value += "0123456789.-+eE"[pick(15)];
        }
        if (kind <= 6) {
            x.replace(at, length, value);
            what << name << "=\"" << value << "\"";
        } else if (kind == 7) {
            x.erase(nameStart - 1, at + length + 1 - (nameStart - 1));
            what << name << " deleted";
        } else if (kind == 8) {
            // Cut between two attributes of the integrator's element and close it there: the proxy then misses the
            // attributes after the cut. (A cut anywhere else is not the plugin's input: OpenMM 7.7's XML reader,
            // irrXML, reads past the end of a document cut inside a tag before the proxy sees it, an out-of-bounds
            // read AddressSanitizer reports in libOpenMM; openmmselm.tools.run checks a file's well-formedness first.)
            const std::size_t cut = x.rfind(' ', nameStart - 1);
            x = x.substr(0, cut) + "/>\n";
            what << "truncated before " << name;
        } else {
            value = randomBytes(rng, 1 + (int) pick(4));
            x.replace(at, std::min(length, value.size()), value);
            what << name << " value's first bytes replaced by " << value.size() << " random bytes";
        }
        out.push_back({"xml " + std::to_string(i) + ": " + what.str(), x});
    }
    return out;
}

// ranges: the byte ranges of OpenMM's part of the checkpoint that the plugin reads (positions, velocities, box). The
// rest of OpenMM's part is OpenMM's framing (string lengths, counts): OpenMM's own parser hangs or runs out of memory
// on some flips there, which no plugin can prevent.
std::vector<Mutation> checkpointMutations(const std::string& checkpoint, const std::vector<std::pair<std::size_t, std::size_t>>& ranges,
                                          int count, std::mt19937_64& rng) {
    // Half of the mutations land in the plugin's block, half in those ranges (accepted, they make the steps start
    // from odd states).
    const std::size_t block = checkpoint.find("SELMCKP");
    std::size_t rangeBytes = 0;
    for (const auto& r : ranges)
        rangeBytes += r.second - r.first;
    std::vector<Mutation> out;
    for (int i = 0; i < count; i++) {
        std::string c = checkpoint;
        std::ostringstream what;
        auto position = [&]() {
            if (i % 2 == 0 || rangeBytes == 0)
                return std::uniform_int_distribution<std::size_t>(block, c.size() - 1)(rng);
            std::size_t k = std::uniform_int_distribution<std::size_t>(0, rangeBytes - 1)(rng);
            for (const auto& r : ranges) {
                if (k < r.second - r.first)
                    return r.first + k;
                k -= r.second - r.first;
            }
            return block;
        };
        if (i % 4 == 3) {
            const std::size_t length = position();
            c.resize(length);
            what << "truncated to " << length << " of " << checkpoint.size() << " bytes";
        } else {
            const int flips = 1 + (int) std::uniform_int_distribution<int>(0, 3)(rng);
            what << "bytes flipped at";
            for (int f = 0; f < flips; f++) {
                const std::size_t at = position();
                c[at] ^= (char) std::uniform_int_distribution<int>(1, 255)(rng);
                what << " " << at;
            }
        }
        what << " (integrator block from " << block << ")";
        out.push_back({"checkpoint " + std::to_string(i) + ": " + what.str(), c});
    }
    return out;
}

// A Reference Context of the integrator with two trapped beads, in a box that matches its grid.
struct Scene {
    explicit Scene(SELMChannelIntegrator* selm) : integrator(selm) {
        const std::vector<int> n = selm->getGridSize();
        const double h = selm->getGridSpacing();
        const Channel c{n[0], n[1], n[2], h};
        const std::vector<Vec3> centres = {Vec3(0.3 * c.lx(), 0.4 * c.ly(), 0.5 * c.lz()), Vec3(0.7 * c.lx(), 0.6 * c.ly(), 0.3 * c.lz())};
        system = trappedParticles(c, centres, 2000.0, 300.0 / (h * h));
        context = std::make_unique<OpenMM::Context>(*system, *integrator, OpenMM::Platform::getPlatformByName("Reference"));
        context->setPositions(centres);
    }
    std::unique_ptr<OpenMM::Integrator> integrator;
    std::unique_ptr<OpenMM::System> system;
    std::unique_ptr<OpenMM::Context> context;
};

void runXml(const std::string& xml) {
    std::istringstream in(xml);
    OpenMM::Integrator* deserialized = OpenMM::XmlSerializer::deserialize<OpenMM::Integrator>(in);
    SELMChannelIntegrator* selm = dynamic_cast<SELMChannelIntegrator*>(deserialized);
    if (selm == nullptr) {
        delete deserialized;
        throw std::runtime_error("not an SELMChannelIntegrator");
    }
    const std::vector<int> n = selm->getGridSize();
    if ((long long) n[0] * n[1] * n[2] > 4096) {  // accepted; too large a grid to step here (grid limits are the setters')
        delete selm;
        return;
    }
    Scene scene(selm);
    selm->step(3);
}

void runCheckpoint(OpenMM::Context& context, SELMChannelIntegrator& integrator, const std::string& checkpoint) {
    std::istringstream in(checkpoint);
    context.loadCheckpoint(in);
    integrator.step(3);
}

struct Outcome {
    int accepted = 0, refused = 0;
    std::vector<std::string> failures;
};

// Runs work in a child process; returns "" when it exited Accepted or Refused, otherwise what went wrong; written is
// what the child wrote to stderr (the refusal's message, a sanitizer's report).
template <class Work>
std::string inChild(const Work& work, double timeout, int& status, std::string& written) {
    std::FILE* log = std::tmpfile();
    std::cout.flush();
    std::cerr.flush();
    const pid_t pid = fork();
    if (pid < 0)
        return "fork failed";
    if (pid == 0) {
        dup2(fileno(log), 2);
        int code = Accepted;
        try {
            work();
        } catch (const std::exception& e) {
            std::fprintf(stderr, "%s\n", e.what());
            code = Refused;
        }
        std::fflush(stderr);
        _exit(code);  // no atexit handlers and static destructors of the parent's objects
    }
    const auto start = std::chrono::steady_clock::now();
    int result = 0;
    std::string problem;
    for (;;) {
        const pid_t done = waitpid(pid, &result, WNOHANG);
        if (done == pid)
            break;
        if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > timeout) {
            kill(pid, SIGKILL);
            waitpid(pid, &result, 0);
            problem = "hang: still running after " + std::to_string((int) timeout) + " s";
            break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    if (problem.empty()) {
        if (WIFSIGNALED(result))
            problem = "crash: signal " + std::to_string(WTERMSIG(result)) + " (" + strsignal(WTERMSIG(result)) + ")";
        else if (WEXITSTATUS(result) != Accepted && WEXITSTATUS(result) != Refused)
            problem = "crash: exit status " + std::to_string(WEXITSTATUS(result));
    }
    status = WIFEXITED(result) ? WEXITSTATUS(result) : -1;
    std::rewind(log);
    char buffer[4096];
    written.clear();
    for (std::size_t n; (n = std::fread(buffer, 1, sizeof(buffer), log)) > 0 && written.size() < 20000;)
        written.append(buffer, n);
    std::fclose(log);
    return problem;
}

template <class Work>
void runAll(const std::vector<Mutation>& mutations, const Work& work, double timeout, Outcome& outcome) {
    for (const Mutation& m : mutations) {
        int status = 0;
        std::string written;
        const std::string problem = inChild([&] { work(m.data); }, timeout, status, written);
        if (!problem.empty()) {
            outcome.failures.push_back(m.description + ": " + problem);
            std::cout << "FAILED " << m.description << ": " << problem << "\n" << written << std::endl;
        } else if (status == Accepted) {
            outcome.accepted++;
            if (verbose)
                std::cout << "accepted " << m.description << std::endl;
        } else {
            outcome.refused++;
            if (verbose)
                std::cout << "refused " << m.description << ": " << written;
        }
    }
}

} // namespace

int main(int argc, char** argv) {
    int numXml = 300, numCheckpoints = 300;
    unsigned long seed = 21;
    double timeout = 30;
    int only = -1;
    for (int i = 1; i < argc; i++)
        verbose = verbose || std::string(argv[i]) == "--verbose";
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string option = argv[i];
        if (option == "--xml")
            numXml = std::stoi(argv[i + 1]);
        else if (option == "--checkpoint")
            numCheckpoints = std::stoi(argv[i + 1]);
        else if (option == "--seed")
            seed = std::stoul(argv[i + 1]);
        else if (option == "--only")
            only = std::stoi(argv[i + 1]);
        else if (option == "--timeout")
            timeout = std::stod(argv[i + 1]);
    }
    loadPlugins();
    std::mt19937_64 rng(seed);

    // The valid inputs: the XML of an integrator with non-default options, and a checkpoint after a few steps.
    const Channel channel{8, 8, 4, 1.0};
    auto integrator = waterIntegrator(channel, 0.5, 2e4);
    integrator->setRandomNumberSeed(77);
    integrator->setKernel("peskin6");
    std::ostringstream xml;
    OpenMM::XmlSerializer::serialize<OpenMM::Integrator>(integrator.get(), "Integrator", xml);
    auto system = trappedParticles(channel, {Vec3(2.1, 3.2, 2.5), Vec3(6.0, 6.1, 1.2)}, 2000.0, 300.0);
    OpenMM::Context context(*system, *integrator, OpenMM::Platform::getPlatformByName("Reference"));
    context.setPositions({Vec3(2.1, 3.2, 2.5), Vec3(6.0, 6.1, 1.2)});
    integrator->step(4);
    std::ostringstream checkpoint;
    context.createCheckpoint(checkpoint);
    const OpenMM::State state = context.getState(OpenMM::State::Positions | OpenMM::State::Velocities);
    std::vector<std::pair<std::size_t, std::size_t>> ranges;
    auto addRange = [&](const void* data, std::size_t size) {
        const std::size_t at = checkpoint.str().find(std::string((const char*) data, size));
        if (at != std::string::npos)
            ranges.emplace_back(at, at + size);
    };
    addRange(state.getPositions().data(), sizeof(Vec3) * state.getPositions().size());
    addRange(state.getVelocities().data(), sizeof(Vec3) * state.getVelocities().size());
    Vec3 box[3];
    state.getPeriodicBoxVectors(box[0], box[1], box[2]);
    addRange(box, sizeof(box));
    if (ranges.size() != 3) {
        std::cout << "FAILED: the positions, velocities and box were not found in the checkpoint" << std::endl;
        return 1;
    }

    Outcome xmlOutcome, checkpointOutcome;
    const auto began = std::chrono::steady_clock::now();
    // The unmutated inputs must be accepted, or the mutations test nothing.
    int status = 0;
    std::string written;
    std::string problem = inChild([&] { runXml(xml.str()); }, timeout, status, written);
    if (!problem.empty() || status != Accepted) {
        std::cout << "FAILED: the valid XML is not accepted (" << status << ") " << problem << "\n" << written << std::endl;
        return 1;
    }
    problem = inChild([&] { runCheckpoint(context, *integrator, checkpoint.str()); }, timeout, status, written);
    if (!problem.empty() || status != Accepted) {
        std::cout << "FAILED: the valid checkpoint is not accepted (" << status << ") " << problem << "\n" << written << std::endl;
        return 1;
    }
    const std::vector<Mutation> xmls = xmlMutations(xml.str(), numXml, rng), checkpoints = checkpointMutations(checkpoint.str(), ranges, numCheckpoints, rng);
    if (only >= 0) {  // --only K: mutation K (of the XML ones, then the checkpoint ones) in this process, for a debugger
        const bool isXml = only < numXml;
        const Mutation& m = isXml ? xmls[only] : checkpoints[only - numXml];
        std::cout << m.description << std::endl;
        if (isXml)
            runXml(m.data);
        else
            runCheckpoint(context, *integrator, m.data);
        std::cout << "accepted" << std::endl;
        return 0;
    }
    runAll(xmls, runXml, timeout, xmlOutcome);
    runAll(checkpoints, [&](const std::string& c) { runCheckpoint(context, *integrator, c); }, timeout, checkpointOutcome);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
    std::cout << "XML: " << numXml << " mutations, " << xmlOutcome.accepted << " accepted and stepped, " << xmlOutcome.refused
              << " refused, " << xmlOutcome.failures.size() << " crashed or hung\n"
              << "checkpoint: " << numCheckpoints << " mutations, " << checkpointOutcome.accepted << " accepted and stepped, "
              << checkpointOutcome.refused << " refused, " << checkpointOutcome.failures.size() << " crashed or hung\n"
              << "seed " << seed << ", " << seconds << " s" << std::endl;
    return xmlOutcome.failures.empty() && checkpointOutcome.failures.empty() ? 0 : 1;
}
