#include "selm/KernelCoupling.h"
#include "selm/StepProfile.h"
#include <algorithm>

namespace SELM {

using OpenMM::Vec3;

KernelCoupling::KernelCoupling(const ChannelGrid& grid, const PeskinKernel& kernel, const Parallel& parallel)
    : grid_(grid), kernel_(kernel), parallel_(parallel), builder_(grid, kernel), path_(couplingPath(grid, kernel)), columns_(grid, parallel) {}

void KernelCoupling::locate(const std::vector<Vec3>& positions) {
    const Stopwatch watch(seconds_);
    try {
        builder_.build(positions, located_, squaredWeightSums_, parallel_);
    } catch (...) {
        // No stencil of a failed call may be used: the coupling is left empty until the next locate.
        located_.clear();
        stencils_.clear();
        columns_.clear();
        throw;
    }
    columns_.sort(located_, stencils_);
    if (parallel_.numThreads() > 1)
        inColumnOrder_.resize(stencils_.size());
}

void KernelCoupling::interpolate(const FaceField& u, std::vector<Vec3>& out) const {
    const Stopwatch watch(seconds_);
    out.resize(stencils_.size());
    if (parallel_.numThreads() == 1) {
        gather(u, columns_.order().data(), out.data());
        return;
    }
    // Threads write in column order, each to its own contiguous range, and read back by particle: written
    // straight to out[order[n]], neighbouring particles of different threads share cache lines.
    gather(u, nullptr, inColumnOrder_.data());
    const std::vector<int>& rank = columns_.rank();
    parallel_.forRange(stencils_.size(), [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t p = begin; p < end; p++)
            out[p] = inColumnOrder_[rank[p]];
    });
}

void KernelCoupling::interpolateInColumnOrder(const FaceField& u, std::vector<Vec3>& out) const {
    const Stopwatch watch(seconds_);
    out.resize(stencils_.size());
    gather(u, nullptr, out.data());
}

void KernelCoupling::gather(const FaceField& u, const int* order, Vec3* out) const {
    const auto view = gridView(u, grid_);
    parallel_.forRange(stencils_.size(), [&](std::size_t begin, std::size_t end, int) { gatherStencils(path_, view, stencils_.data(), order, begin, end, out); });
}

void KernelCoupling::spread(const std::vector<Vec3>& force, FaceField& f, Accumulate mode) const {
    const Stopwatch watch(seconds_);
    scatter(force.data(), columns_.order().data(), f, mode);
}

void KernelCoupling::spreadInColumnOrder(const std::vector<Vec3>& force, FaceField& f, Accumulate mode) const {
    const Stopwatch watch(seconds_);
    scatter(force.data(), nullptr, f, mode);
}

void KernelCoupling::scatter(const Vec3* force, const int* order, FaceField& f, Accumulate mode) const {
    const double invVolume = 1.0 / grid_.cellVolume();
    const auto view = gridView(f, grid_);
    auto clearRows = [&](int first, int last) {
        if (mode == Accumulate::Overwrite)
            for (int c = 0; c < 3; c++)
                std::fill(view.comp[c] + first * view.rowStride[c], view.comp[c] + last * view.rowStride[c], 0.0);
    };
    if (columns_.numOwners() < 2) {
        clearRows(0, grid_.nx);
        scatterStencils(path_, view, stencils_.data(), order, nullptr, stencils_.size(), force, invVolume, RowRange{0, grid_.nx});
        return;
    }
    // Each owner's rows are one chunk, taken by whichever thread is free.
    parallel_.forRange(columns_.numOwners(), [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t t = begin; t < end; t++)
            scatterOwner(t, force, order, f, mode);
    });
}

void KernelCoupling::scatterOwner(std::size_t t, const Vec3* force, const int* order, FaceField& f, Accumulate mode) const {
    const auto view = gridView(f, grid_);
    const std::vector<int>& ranks = columns_.ownerParticles(t);
    const RowRange rows = columns_.ownerRows(t);
    if (mode == Accumulate::Overwrite)
        for (int c = 0; c < 3; c++)
            std::fill(view.comp[c] + rows.first * view.rowStride[c], view.comp[c] + rows.last * view.rowStride[c], 0.0);
    scatterStencils(path_, view, stencils_.data(), order, ranks.data(), ranks.size(), force, 1.0 / grid_.cellVolume(), rows);
}

void KernelCoupling::spreadSlabInColumnOrder(std::size_t s, const std::vector<Vec3>& force, FaceField& f, Accumulate mode) const {
    if (columns_.numOwners() < 2) {
        scatter(force.data(), nullptr, f, mode);
        return;
    }
    scatterOwner(s, force.data(), nullptr, f, mode);
}

void KernelCoupling::interpolateRanksInColumnOrder(const FaceField& u, std::size_t begin, std::size_t end, std::vector<Vec3>& out) const {
    gatherStencils(path_, gridView(u, grid_), stencils_.data(), nullptr, begin, end, out.data());
}

double KernelCoupling::sumSquaredWeights(int p, int c) const { return squaredWeightSums_[p][c]; }

} // namespace SELM
