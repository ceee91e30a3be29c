#include "selm/ChannelTransforms.h"
#include <cmath>
#include "selm/Error.h"
#include <fftw3.h>
#include <algorithm>
#include <array>
#include <chrono>
#include <mutex>

namespace SELM {

namespace {
// FFTW's planner is not thread-safe; contexts may be created from several threads.
std::mutex& plannerMutex() {
    static std::mutex m;
    return m;
}
fftw_plan asPlan(void* p) { return static_cast<fftw_plan>(p); }
fftw_complex* asFftw(Complex* c) { return reinterpret_cast<fftw_complex*>(c); }

// The team of the transforms executing on this thread. FFTW's callback is global to the process; the team is
// the executing object's, so each Context's transforms run on its own threads.
thread_local const Parallel* executingTeam = nullptr;

struct ExecutingOn {
    explicit ExecutingOn(const Parallel& team) : previous(executingTeam) { executingTeam = &team; }
    ~ExecutingOn() { executingTeam = previous; }
    const Parallel* previous;
};

void teamLoop(void* (*work)(char*), char* jobData, std::size_t jobSize, int numJobs, void*) {
    const Parallel* team = executingTeam;
    if (team == nullptr || team->numThreads() == 1) {
        for (int j = 0; j < numJobs; j++)
            work(jobData + j * jobSize);
        return;
    }
    team->forEachItem((std::size_t) numJobs, [&](std::size_t j, int) { work(jobData + j * jobSize); });
}
} // namespace

namespace {
// Every plan the channel needs, in the order of ChannelTransforms::Kind, made with FFTW's current thread count.
std::array<void*, ChannelTransforms::NumKinds> makePlans(const ChannelGrid& grid, unsigned xyFlags, unsigned flags) {
    std::array<void*, ChannelTransforms::NumKinds> plans{};
    const int n2[2] = {grid.nx, grid.ny};
    const int howmanyColumns = (int) grid.numColumns();
    for (int s = 0; s < 2; s++) {
        const int len = (s == 0 ? grid.nz : grid.nz - 1);
        GridArray real(grid.numColumns() * len);
        SpectralArray spec(grid.numModes() * len);
        plans[s == 0 ? ChannelTransforms::ForwardXY : ChannelTransforms::ForwardXYw] =
            fftw_plan_many_dft_r2c(2, n2, len, real.data(), nullptr, len, 1, asFftw(spec.data()), nullptr, len, 1, xyFlags);
        plans[s == 0 ? ChannelTransforms::InverseXY : ChannelTransforms::InverseXYw] =
            fftw_plan_many_dft_c2r(2, n2, len, asFftw(spec.data()), nullptr, len, 1, real.data(), nullptr, len, 1, xyFlags);
    }
    GridArray cols(grid.numCells());
    const int nz = grid.nz, nw = grid.nz - 1;
    const fftw_r2r_kind rodft01 = FFTW_RODFT01, rodft00 = FFTW_RODFT00;
    plans[ChannelTransforms::SineIII] = fftw_plan_many_r2r(1, &nz, howmanyColumns, cols.data(), nullptr, 1, nz, cols.data(), nullptr, 1, nz, &rodft01, flags);
    plans[ChannelTransforms::SineI] = fftw_plan_many_r2r(1, &nw, howmanyColumns, cols.data(), nullptr, 1, nw, cols.data(), nullptr, 1, nw, &rodft00, flags);
    // Spectra split into real columns (the real and the imaginary parts of each mode's levels, one after the other),
    // so that the z transforms run on contiguous columns: FFTW's strided r2r algorithms allocate a buffer at every
    // execution, which a step must not do.
    for (int s = 0; s < 2; s++) {
        const int len = (s == 0 ? nz : nw);
        GridArray split(2 * grid.numModes() * len);
        const fftw_r2r_kind kind = (s == 0 ? rodft01 : rodft00);
        plans[s == 0 ? ChannelTransforms::SineIIIModes : ChannelTransforms::SineIModes] =
            fftw_plan_many_r2r(1, &len, 2 * (int) grid.numModes(), split.data(), nullptr, 1, len, split.data(), nullptr, 1, len, &kind, flags);
    }
    if (std::find(plans.begin(), plans.end(), nullptr) != plans.end()) {
        for (void* p : plans)
            if (p != nullptr)
                fftw_destroy_plan(asPlan(p));
        throw Error("FFTW could not create a plan for this grid");
    }
    return plans;
}

// The passes of the Nz-long xy transforms by slab (ChannelTransforms::forwardRows and the others), planned on arrays of
// the pressure's and its spectrum's sizes at the offsets where they execute, so that the arrays they execute on have
// the alignment FFTW planned for.
std::vector<std::array<void*, 4>> makeSlabPlans(const ChannelGrid& grid, const Slabs& slabs, unsigned flags) {
    const int len = grid.nz;
    GridArray real(grid.numColumns() * len);
    SpectralArray spec(grid.numModes() * len);
    std::vector<std::array<void*, 4>> plans(slabs.count(), std::array<void*, 4>{});
    bool failed = false;
    for (int s = 0; s < slabs.count(); s++) {
        const RowRange rows = slabs.rows(s), modes = slabs.modes(s);
        // The spectrum is ky-major (ChannelTransforms::slabModeOffset): ky stride Nx len, kx stride len.
        const int kyStride = grid.nx * len;
        if (rows.last > rows.first) {
            double* in = real.data() + (std::size_t) rows.first * grid.ny * len;
            fftw_complex* out = asFftw(spec.data() + (std::size_t) rows.first * len);
            const fftw_iodim forwardY{grid.ny, len, kyStride}, inverseY{grid.ny, kyStride, len};
            const fftw_iodim forward[2] = {{rows.last - rows.first, grid.ny * len, len}, {len, 1, 1}};
            const fftw_iodim inverse[2] = {{rows.last - rows.first, len, grid.ny * len}, {len, 1, 1}};
            plans[s][0] = fftw_plan_guru_dft_r2c(1, &forwardY, 2, forward, in, out, flags);
            plans[s][3] = fftw_plan_guru_dft_c2r(1, &inverseY, 2, inverse, out, in, flags);
            failed = failed || plans[s][0] == nullptr || plans[s][3] == nullptr;
        }
        if (modes.last > modes.first) {
            fftw_complex* block = asFftw(spec.data() + (std::size_t) modes.first * kyStride);
            const fftw_iodim x{grid.nx, len, len};
            const fftw_iodim loops[2] = {{modes.last - modes.first, kyStride, kyStride}, {len, 1, 1}};
            plans[s][1] = fftw_plan_guru_dft(1, &x, 2, loops, block, block, FFTW_FORWARD, flags);
            plans[s][2] = fftw_plan_guru_dft(1, &x, 2, loops, block, block, FFTW_BACKWARD, flags);
            failed = failed || plans[s][1] == nullptr || plans[s][2] == nullptr;
        }
    }
    if (failed) {
        for (auto& slab : plans)
            for (void* p : slab)
                if (p != nullptr)
                    fftw_destroy_plan(asPlan(p));
        throw Error("FFTW could not create a plan of the slab transforms for this grid");
    }
    return plans;
}

// Scratch arrays the size of the largest transform of each kind, for timing plans (executed on them directly, so the
// execution counts do not change).
struct Scratch {
    explicit Scratch(const ChannelGrid& g) : real(g.numCells()), split(2 * g.numModes() * g.nz), spectrum(g.numModes() * g.nz) {}
    GridArray real, split;
    SpectralArray spectrum;
};

void execute(int kind, void* plan, Scratch& a) {
    switch (kind) {
    case ChannelTransforms::ForwardXY:
    case ChannelTransforms::ForwardXYw: fftw_execute_dft_r2c(asPlan(plan), a.real.data(), asFftw(a.spectrum.data())); break;
    case ChannelTransforms::InverseXY:
    case ChannelTransforms::InverseXYw: fftw_execute_dft_c2r(asPlan(plan), asFftw(a.spectrum.data()), a.real.data()); break;
    case ChannelTransforms::SineIII:
    case ChannelTransforms::SineI: fftw_execute_r2r(asPlan(plan), a.real.data(), a.real.data()); break;
    default: fftw_execute_r2r(asPlan(plan), a.split.data(), a.split.data()); break;
    }
}

// The fastest of `repeats` executions of a plan, in seconds.
double bestTime(int kind, void* plan, Scratch& a, int repeats) {
    double best = 1e300;
    for (int r = 0; r < repeats; r++) {
        std::fill(a.real.begin(), a.real.end(), 0.0);
        std::fill(a.split.begin(), a.split.end(), 0.0);
        std::fill(a.spectrum.begin(), a.spectrum.end(), Complex());
        const auto start = std::chrono::steady_clock::now();
        execute(kind, plan, a);
        best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    return best;
}
} // namespace

ChannelTransforms::ChannelTransforms(const ChannelGrid& grid, Planning planning, const Parallel& parallel)
    : grid_(grid), parallel_(parallel), slabs_(grid, parallel.numThreads()) {
    const unsigned flags = (planning == Planning::Deterministic ? FFTW_ESTIMATE : FFTW_MEASURE);
    // Patience pays for the serial xy transforms (bench/results/design_choices.md); for the z transforms it finds
    // nothing faster, and for threaded plans, which it times with every split of the work, it takes far longer.
    const unsigned serialXYFlags = (planning == Planning::Patient ? FFTW_PATIENT : flags);
    static_assert(sizeof(Complex) == sizeof(fftw_complex), "std::complex<double> must match fftw_complex");
    std::lock_guard<std::mutex> lock(plannerMutex());
    static const bool threadsReady = [] {
        if (fftw_init_threads() == 0)
            return false;
        fftw_threads_set_callback(teamLoop, nullptr);
        return true;
    }();
    const bool threaded = threadsReady && parallel.numThreads() > 1;
    const ExecutingOn team(parallel);  // measured planning times the plans on the team
    fftw_plan_with_nthreads(threaded ? parallel.numThreads() : 1);
    plans_ = makePlans(grid, threaded ? flags : serialXYFlags, flags);
    if (parallel.numThreads() > 1) {
        // Each member executes its slab's plans serially: planned like the serial xy transforms.
        fftw_plan_with_nthreads(1);
        try {
            slabPlans_ = makeSlabPlans(grid, slabs_, serialXYFlags);
        } catch (...) {
            for (void* p : plans_)
                fftw_destroy_plan(asPlan(p));
            throw;
        }
        fftw_plan_with_nthreads(threaded ? parallel.numThreads() : 1);
    }
    if (threaded && planning != Planning::Deterministic) {
        // A threaded plan that the planner timed while the host was busy can be several times slower than a serial
        // one. Time both, in turns, and keep the faster for each transform.
        fftw_plan_with_nthreads(1);
        std::array<void*, NumKinds> serialPlans;
        try {
            serialPlans = makePlans(grid, serialXYFlags, flags);
        } catch (...) {
            for (void* p : plans_)
                fftw_destroy_plan(asPlan(p));  // the destructor does not run for a constructor that throws
            throw;
        }
        Scratch scratch(grid);
        for (int kind = 0; kind < NumKinds; kind++) {
            double threadedTime = 1e300, serialTime = 1e300;
            for (int round = 0; round < 3; round++) {
                threadedTime = std::min(threadedTime, bestTime(kind, plans_[kind], scratch, 5));
                serialTime = std::min(serialTime, bestTime(kind, serialPlans[kind], scratch, 5));
            }
            if (serialTime < threadedTime)
                std::swap(plans_[kind], serialPlans[kind]);
        }
        for (void* p : serialPlans)
            fftw_destroy_plan(asPlan(p));
    }
}

ChannelTransforms::~ChannelTransforms() {
    std::lock_guard<std::mutex> lock(plannerMutex());
    for (void* p : plans_)
        if (p != nullptr)
            fftw_destroy_plan(asPlan(p));
    for (auto& slab : slabPlans_)
        for (void* p : slab)
            if (p != nullptr)
                fftw_destroy_plan(asPlan(p));
}

int ChannelTransforms::slot(int columnLength) const { return columnLength == grid_.nz ? 0 : 1; }

SpectralArray ChannelTransforms::makeSpectrum(int columnLength) const { return SpectralArray(grid_.numModes() * columnLength); }

void ChannelTransforms::forwardXY(int columnLength, const double* in, Complex* out) const {
    counts_[slot(columnLength) == 0 ? ForwardXY : ForwardXYw]++;
    const ExecutingOn team(parallel_);
    fftw_execute_dft_r2c(asPlan(plans_[slot(columnLength) == 0 ? ForwardXY : ForwardXYw]), const_cast<double*>(in), asFftw(out));
}

void ChannelTransforms::inverseXY(int columnLength, Complex* in, double* out) const {
    counts_[slot(columnLength) == 0 ? InverseXY : InverseXYw]++;
    const ExecutingOn team(parallel_);
    fftw_execute_dft_c2r(asPlan(plans_[slot(columnLength) == 0 ? InverseXY : InverseXYw]), asFftw(in), out);
}

void ChannelTransforms::forwardRows(int slab, const double* in, Complex* out) const {
    if (slab == 0)
        counts_[ForwardXY]++;
    if (void* plan = slabPlans_[slab][0]) {
        const std::size_t offset = (std::size_t) slabs_.rows(slab).first * grid_.nz;
        fftw_execute_dft_r2c(asPlan(plan), const_cast<double*>(in) + offset * grid_.ny, asFftw(out + offset));
    }
}

void ChannelTransforms::forwardModes(int slab, Complex* spectrum) const {
    if (void* plan = slabPlans_[slab][1]) {
        fftw_complex* block = asFftw(spectrum + slabModeOffset(0, slabs_.modes(slab).first));
        fftw_execute_dft(asPlan(plan), block, block);
    }
}

void ChannelTransforms::inverseModes(int slab, Complex* spectrum) const {
    if (void* plan = slabPlans_[slab][2]) {
        fftw_complex* block = asFftw(spectrum + slabModeOffset(0, slabs_.modes(slab).first));
        fftw_execute_dft(asPlan(plan), block, block);
    }
}

void ChannelTransforms::inverseRows(int slab, Complex* in, double* out) const {
    if (slab == 0)
        counts_[InverseXY]++;
    if (void* plan = slabPlans_[slab][3]) {
        const std::size_t offset = (std::size_t) slabs_.rows(slab).first * grid_.nz;
        fftw_execute_dft_c2r(asPlan(plan), asFftw(in + offset), out + offset * grid_.ny);
    }
}

void ChannelTransforms::sineSynthesisZ(int component, double* data) const {
    counts_[component == 2 ? SineI : SineIII]++;
    const ExecutingOn team(parallel_);
    fftw_execute_r2r(asPlan(plans_[component == 2 ? SineI : SineIII]), data, data);
}

void ChannelTransforms::sineSynthesisZModes(int component, double* splitModes) const {
    counts_[component == 2 ? SineIModes : SineIIIModes]++;
    const ExecutingOn team(parallel_);
    fftw_execute_r2r(asPlan(plans_[component == 2 ? SineIModes : SineIIIModes]), splitModes, splitModes);
}

std::array<double, ChannelTransforms::NumKinds> ChannelTransforms::timePerExecution(int repeats) const {
    const ExecutingOn team(parallel_);
    Scratch scratch(grid_);
    std::array<double, NumKinds> seconds{};
    for (int kind = 0; kind < NumKinds; kind++)
        seconds[kind] = bestTime(kind, plans_[kind], scratch, repeats);
    return seconds;
}

std::vector<double> ChannelTransforms::sineSynthesisMatrix(const ChannelGrid& grid, int component) {
    const int len = grid.columnLength(component);
    std::vector<double> s((std::size_t) len * len);
    for (int k = 0; k < len; k++)
        for (int j = 0; j < len; j++) {
            if (component == 2)
                s[(std::size_t) k * len + j] = 2.0 * std::sin(M_PI * (j + 1) * (k + 1) / (len + 1));
            else
                s[(std::size_t) k * len + j] = (j == len - 1 ? ((k % 2) ? -1.0 : 1.0) : 2.0 * std::sin(M_PI * (j + 1) * (2 * k + 1) / (2.0 * len)));
        }
    return s;
}

} // namespace SELM
