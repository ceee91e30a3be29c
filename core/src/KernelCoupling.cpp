#include "selm/KernelCoupling.h"
#include "selm/StepProfile.h"
#include "selm/Vectorised.h"
#include <algorithm>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <openmm/OpenMMException.h>
#include <sstream>
#include <type_traits>
#include <utility>

namespace SELM {

using OpenMM::Vec3;

namespace {

// The separable sums over one component's W_x x W_y columns and the z points in each, with the widths known
// at compile time where they usually are (every point of a kernel away from the walls), so they unroll.
template <int WXY, int WZ>
__attribute__((always_inline)) inline double gather(const double* f, std::size_t rowStride, std::size_t columnStride, const int* ix, const double* wx, const int* iy, const double* wy,
              const double* wz, int nzPoints) {
    if constexpr (WZ > 0) {
        // Sum the z-runs of all columns with their xy weights first (a vector of WZ), then one dot with wz.
        double run[WXY][WZ] = {};
        for (int a = 0; a < WXY; a++) {
            const double* row = f + ix[a] * rowStride;
            for (int b = 0; b < WXY; b++) {
                const double* col = row + iy[b] * columnStride;
                const double wxy = wx[a] * wy[b];
                for (int m = 0; m < WZ; m++)
                    run[a][m] += wxy * col[m];
            }
        }
        double sum = 0.0;
        for (int m = 0; m < WZ; m++) {
            double total = 0.0;
            for (int a = 0; a < WXY; a++)
                total += run[a][m];
            sum += wz[m] * total;
        }
        return sum;
    } else {
        double sum = 0.0;
        for (int a = 0; a < WXY; a++) {
            const double* row = f + ix[a] * rowStride;
            double sumY = 0.0;
            for (int b = 0; b < WXY; b++) {
                const double* col = row + iy[b] * columnStride;
                double sumZ = 0.0;
                for (int m = 0; m < nzPoints; m++)
                    sumZ += wz[m] * col[m];
                sumY += wy[b] * sumZ;
            }
            sum += wx[a] * sumY;
        }
        return sum;
    }
}

// The x rows [rows.first, rows.last) that one spreading thread owns: it writes those and no others.
struct RowRange {
    int first, last;
    bool contains(int i) const { return i >= first && i < last; }
};

template <int WXY, int WZ>
__attribute__((always_inline)) inline void scatter(double* f, std::size_t rowStride, std::size_t columnStride, const int* ix, const double* wx, const int* iy, const double* wy,
             const double* wz, int nzPoints, double F, RowRange rows) {
    // The z weights in a local copy: the compiler then knows the grid stores cannot change them, and vectorises
    // each column's update into one load, multiply-add and store.
    double w[PeskinKernel::MaxWidth];
    const int n = (WZ > 0 ? WZ : nzPoints);
    for (int m = 0; m < n; m++)
        w[m] = F * wz[m];
    for (int a = 0; a < WXY; a++) {
        if (!rows.contains(ix[a]))
            continue;
        double* row = f + ix[a] * rowStride;
        for (int b = 0; b < WXY; b++) {
            double* col = row + iy[b] * columnStride;
            const double wxy = wx[a] * wy[b];
            for (int m = 0; m < n; m++)
                col[m] += wxy * w[m];
        }
    }
}

// The common case (the 4-point kernel on columns of at least four points): a column's four z points are one vector
// of four doubles (GCC vector extensions, unaligned access through memcpy).
// The helpers are always inlined into the clones (also without optimisation), so the ABI note GCC gives for vector
// returns does not apply.
#pragma GCC diagnostic ignored "-Wpsabi"
typedef double ZRun __attribute__((vector_size(4 * sizeof(double))));
__attribute__((always_inline)) inline ZRun loadRun(const double* p) {
    ZRun v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
__attribute__((always_inline)) inline void storeRun(double* p, ZRun v) { std::memcpy(p, &v, sizeof v); }

__attribute__((always_inline)) inline double gather444(const double* f, std::size_t rowStride, std::size_t columnStride, const int* ix,
                                                      const double* wx, const int* iy, const double* wy, const double* wz) {
    // One accumulator per x row: four independent chains of multiply-adds instead of one chain of sixteen.
    ZRun run[4] = {};
    for (int a = 0; a < 4; a++) {
        const double* row = f + ix[a] * rowStride;
        for (int b = 0; b < 4; b++)
            run[a] += (wx[a] * wy[b]) * loadRun(row + iy[b] * columnStride);
    }
    const ZRun total = ((run[0] + run[1]) + (run[2] + run[3])) * loadRun(wz);
    return (total[0] + total[1]) + (total[2] + total[3]);
}

// Owned: only the rows of the range (a spreading thread's); otherwise all four.
template <bool Owned>
__attribute__((always_inline)) inline void scatter444(double* f, std::size_t rowStride, std::size_t columnStride, const int* ix,
                                                     const double* wx, const int* iy, const double* wy, const double* wz, double F, RowRange rows) {
    const ZRun w = F * loadRun(wz);
    for (int a = 0; a < 4; a++) {
        if (Owned && !rows.contains(ix[a]))
            continue;
        double* row = f + ix[a] * rowStride;
        for (int b = 0; b < 4; b++) {
            double* col = row + iy[b] * columnStride;
            storeRun(col, loadRun(col) + (wx[a] * wy[b]) * w);
        }
    }
}

// A face field's components and strides. Value: double, or const double for the field interpolated.
template <class Value>
struct GridView {
    Value* comp[3];
    std::size_t rowStride[3], columnStride[3];
};

template <class Field, class Value = std::remove_reference_t<decltype(*std::declval<Field&>()[0].data())>>
GridView<Value> gridView(Field& f, const ChannelGrid& g) {
    GridView<Value> view;
    for (int c = 0; c < 3; c++) {
        view.comp[c] = f[c].data();
        view.columnStride[c] = g.columnLength(c);
        view.rowStride[c] = g.ny * view.columnStride[c];
    }
    return view;
}

// Whole runs of particles with the 4-point kernel, all three components each (SELM_VECTORISED: AVX2 and baseline
// variants). The stencils are in column order; the gather writes particle order[n]'s value and the scatter reads
// its force (or, without order, the n-th in column order); ranks, when given, pick which stencils the scatter spreads
// (a thread's), otherwise all.
SELM_VECTORISED void gatherRun444(const GridView<const double>& u, const KernelCoupling::ParticleStencil* stencils, const int* order,
                                  std::size_t begin, std::size_t end, Vec3* out) {
    for (std::size_t n = begin; n < end; n++) {
        const KernelCoupling::ParticleStencil& s = stencils[n];
        Vec3& result = out[order != nullptr ? order[n] : n];
        for (int c = 0; c < 3; c++) {
            const KernelCoupling::Axis &ax = KernelCoupling::xAxis(s, c), &ay = KernelCoupling::yAxis(s, c), &az = KernelCoupling::zAxis(s, c);
            result[c] = gather444(u.comp[c] + az.index[0], u.rowStride[c], u.columnStride[c], ax.index, ax.weight, ay.index, ay.weight, az.weight);
        }
    }
}

template <bool Owned>
__attribute__((always_inline)) inline void scatterRun444Body(const GridView<double>& f, const KernelCoupling::ParticleStencil* stencils, const int* order,
                                                            const int* ranks, std::size_t count, const Vec3* force, double invVolume, RowRange rows) {
    for (std::size_t i = 0; i < count; i++) {
        const std::size_t n = (Owned ? (std::size_t) ranks[i] : i);
        const KernelCoupling::ParticleStencil& s = stencils[n];
        const Vec3& F = force[order != nullptr ? order[n] : n];
        for (int c = 0; c < 3; c++) {
            const KernelCoupling::Axis &ax = KernelCoupling::xAxis(s, c), &ay = KernelCoupling::yAxis(s, c), &az = KernelCoupling::zAxis(s, c);
            scatter444<Owned>(f.comp[c] + az.index[0], f.rowStride[c], f.columnStride[c], ax.index, ax.weight, ay.index, ay.weight, az.weight,
                              F[c] * invVolume, rows);
        }
    }
}

// Ranks and rows given: the particles one thread spreads and the rows it owns; otherwise every particle, everywhere.
SELM_VECTORISED void scatterRun444(const GridView<double>& f, const KernelCoupling::ParticleStencil* stencils, const int* order,
                                   const int* ranks, std::size_t count, const Vec3* force, double invVolume, RowRange rows) {
    if (ranks != nullptr)
        scatterRun444Body<true>(f, stencils, order, ranks, count, force, invVolume, rows);
    else
        scatterRun444Body<false>(f, stencils, order, ranks, count, force, invVolume, rows);
}

template <int WXY>
double gatherAny(const double* f, std::size_t rowStride, std::size_t columnStride, const int* ix, const double* wx, const int* iy, const double* wy,
                 const double* wz, int nzPoints) {
    return nzPoints == WXY ? gather<WXY, WXY>(f, rowStride, columnStride, ix, wx, iy, wy, wz, nzPoints)
                           : gather<WXY, 0>(f, rowStride, columnStride, ix, wx, iy, wy, wz, nzPoints);
}

template <int WXY>
void scatterAny(double* f, std::size_t rowStride, std::size_t columnStride, const int* ix, const double* wx, const int* iy, const double* wy,
                const double* wz, int nzPoints, double F, RowRange rows) {
    if (nzPoints == WXY)
        scatter<WXY, WXY>(f, rowStride, columnStride, ix, wx, iy, wy, wz, nzPoints, F, rows);
    else
        scatter<WXY, 0>(f, rowStride, columnStride, ix, wx, iy, wy, wz, nzPoints, F, rows);
}

} // namespace

KernelCoupling::KernelCoupling(const ChannelGrid& grid, const PeskinKernel& kernel, const Parallel& parallel)
    : grid_(grid), kernel_(kernel), parallel_(parallel), unrolled_(kernel.width() == 4 && grid.nz - 1 >= 4) {
    // Spreading is split into equal blocks of x rows (contiguous in memory), one per thread; a block's spreading
    // writes only its own rows, so no two threads write the same face, and every face receives its particles'
    // shares in the serial order.
    const int owners = std::min(parallel.numThreads(), grid.nx);
    ownerFirstRow_.resize(owners + 1);
    for (int t = 0; t <= owners; t++)
        ownerFirstRow_[t] = grid.nx * t / owners;
    ownerParticles_.resize(owners);
}

void KernelCoupling::locateAxis(double coordinate, int n, bool periodic, int length, Axis& axis) const {
    int first;
    double w[W];
    kernel_.weights(coordinate, first, w);
    const int width = kernel_.width();
    if (periodic) {
        // Most stencils lie inside the box; the others wrap (the integer modulo is slow, so only for them).
        const bool inside = (first >= 0 && first + width <= n);
        for (int m = 0; m < width; m++) {
            const int k = first + m;
            axis.index[m] = (inside ? k : ((k % n) + n) % n);
            axis.weight[m] = w[m];
        }
        axis.count = width;
        return;
    }
    double sum = 0.0;
    axis.count = 0;
    for (int m = 0; m < width; m++) {
        const int k = first + m;
        if (k < 0 || k >= length || w[m] == 0.0)
            continue;
        axis.index[axis.count] = k;
        axis.weight[axis.count] = w[m];
        sum += w[m];
        axis.count++;
    }
    for (int m = 0; m < axis.count; m++)
        axis.weight[m] /= sum;
    // Where the column holds a whole kernel, widen a stencil cut by a wall back to the full width with zero
    // weights on points inside the column, so that every particle takes the unrolled path (0 * value adds
    // nothing, and the points written belong to the particle's own column).
    if (axis.count < width && length >= width) {
        const int first = axis.index[0], start = std::min(first, length - width);
        double kept[W];
        std::copy(axis.weight, axis.weight + axis.count, kept);
        for (int m = 0; m < width; m++) {
            const int k = start + m;
            axis.index[m] = k;
            axis.weight[m] = (k >= first && k < first + axis.count) ? kept[k - first] : 0.0;
        }
        axis.count = width;
    }
}

__attribute__((noinline, cold)) void KernelCoupling::refuseLocation(std::size_t p, const Vec3& r) const {
    std::ostringstream m;
    m << std::setprecision(17) << "SELM: the kernel cannot be located for coupled particle " << p << " at (" << r[0] << ", " << r[1] << ", " << r[2]
      << ") nm: x and y must be finite and z within [-h/4, Nz*h + h/4] = [" << -0.25 * grid_.h << ", " << (grid_.nz + 0.25) * grid_.h
      << "] nm (h = " << grid_.h << " nm), so that every stencil index lies on the grid";
    throw OpenMM::OpenMMException(m.str());
}

void KernelCoupling::locate(const std::vector<Vec3>& positions) {
    const Stopwatch watch(seconds_);
    try {
        locateStencils(positions);
    } catch (...) {
        // No stencil of a failed call may be used: the coupling is left empty until the next locate.
        located_.clear();
        stencils_.clear();
        order_.clear();
        rank_.clear();
        for (std::vector<int>& list : ownerParticles_)
            list.clear();
        throw;
    }
}

void KernelCoupling::locateStencils(const std::vector<Vec3>& positions) {
    const ChannelGrid& g = grid_;
    located_.resize(positions.size());
    squaredWeightSums_.resize(positions.size());
    parallel_.forRange(positions.size(), [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t p = begin; p < end; p++) {
            double x = positions[p][0] / g.h, y = positions[p][1] / g.h;
            x -= g.nx * std::floor(x / g.nx);
            y -= g.ny * std::floor(y / g.ny);
            const double z = positions[p][2] / g.h;
            // Every index below (stencil points, the column of the sort) comes from these three numbers: once they
            // are in range, so is every index (NaN fails every comparison). Within h/4 of the channel every kernel
            // (support radius >= 3/2) keeps a point of each column, so no axis is left empty.
            if (!(x >= 0.0 && x <= g.nx && y >= 0.0 && y <= g.ny && z >= -0.25 && z <= g.nz + 0.25))
                refuseLocation(p, positions[p]);
            ParticleStencil& s = located_[p];
            locateAxis(x, g.nx, true, g.nx, s.x[0]);
            locateAxis(x - 0.5, g.nx, true, g.nx, s.x[1]);
            locateAxis(y, g.ny, true, g.ny, s.y[0]);
            locateAxis(y - 0.5, g.ny, true, g.ny, s.y[1]);
            locateAxis(z - 1.0, 0, false, g.nz - 1, s.z[0]);  // w: interior z-faces at (k+1) h
            locateAxis(z - 0.5, 0, false, g.nz, s.z[1]);      // u, v: levels at (k+1/2) h
            for (int c = 0; c < 3; c++) {
                double product = 1.0;
                for (const Axis* axis : {&xAxis(s, c), &yAxis(s, c), &zAxis(s, c)}) {
                    double sq = 0.0;
                    for (int m = 0; m < axis->count; m++)
                        sq += axis->weight[m] * axis->weight[m];
                    product *= sq;
                }
                squaredWeightSums_[p][c] = product;
            }
        }
    });
    // Counting sort by the column (i, j) of each particle's x and y stencil.
    columnCounts_.assign(g.numColumns() + 1, 0);
    for (const ParticleStencil& s : located_)
        columnCounts_[s.x[0].index[1] * g.ny + s.y[0].index[1] + 1]++;
    for (std::size_t c = 1; c < columnCounts_.size(); c++)
        columnCounts_[c] += columnCounts_[c - 1];
    order_.resize(located_.size());
    for (std::size_t p = 0; p < located_.size(); p++)
        order_[columnCounts_[located_[p].x[0].index[1] * g.ny + located_[p].y[0].index[1]]++] = (int) p;
    // The stencils in that order too: the loops read them sequentially (they are several hundred bytes each, and
    // a dense scene's do not fit in the L2 cache).
    stencils_.resize(located_.size());
    rank_.resize(order_.size());
    parallel_.forRange(order_.size(), [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t n = begin; n < end; n++) {
            stencils_[n] = located_[order_[n]];
            rank_[order_[n]] = (int) n;
        }
    });
    if (parallel_.numThreads() > 1)
        inColumnOrder_.resize(order_.size());
    if (ownerParticles_.size() > 1) {
        // Each owner's list: the particles whose x stencils (of either offset) reach its rows, in column order.
        for (std::vector<int>& list : ownerParticles_)
            list.reserve(positions.size());  // once: a list never needs more, so later steps do not allocate
        parallel_.forRange(ownerParticles_.size(), [&](std::size_t begin, std::size_t end, int) {
            for (std::size_t t = begin; t < end; t++) {
                std::vector<int>& list = ownerParticles_[t];
                list.clear();
                const RowRange rows{ownerFirstRow_[t], ownerFirstRow_[t + 1]};
                for (std::size_t n = 0; n < stencils_.size(); n++) {
                    const ParticleStencil& s = stencils_[n];
                    bool reaches = false;
                    for (int m = 0; m < s.x[0].count; m++)
                        reaches = reaches || rows.contains(s.x[0].index[m]) || rows.contains(s.x[1].index[m]);
                    if (reaches)
                        list.push_back((int) n);
                }
            }
        });
    }
}

void KernelCoupling::interpolate(const FaceField& u, std::vector<Vec3>& out) const {
    const Stopwatch watch(seconds_);
    out.resize(stencils_.size());
    if (parallel_.numThreads() == 1) {
        gather(u, order_.data(), out.data());
        return;
    }
    // Threads write in column order, each to its own contiguous range, and read back by particle: written
    // straight to out[order[n]], neighbouring particles of different threads share cache lines.
    gather(u, nullptr, inColumnOrder_.data());
    parallel_.forRange(stencils_.size(), [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t p = begin; p < end; p++)
            out[p] = inColumnOrder_[rank_[p]];
    });
}

void KernelCoupling::interpolateInColumnOrder(const FaceField& u, std::vector<Vec3>& out) const {
    const Stopwatch watch(seconds_);
    out.resize(stencils_.size());
    gather(u, nullptr, out.data());
}

void KernelCoupling::gather(const FaceField& u, const int* order, Vec3* out) const {
    const ChannelGrid& g = grid_;
    const int width = kernel_.width();
    const auto view = gridView(u, g);
    parallel_.forRange(stencils_.size(), [&](std::size_t begin, std::size_t end, int) {
        if (unrolled_) {
            gatherRun444(view, stencils_.data(), order, begin, end, out);
            return;
        }
        for (std::size_t n = begin; n < end; n++) {
            const ParticleStencil& s = stencils_[n];
            Vec3& result = out[order != nullptr ? order[n] : n];
            for (int c = 0; c < 3; c++) {
                const Axis &ax = xAxis(s, c), &ay = yAxis(s, c), &az = zAxis(s, c);
                const std::size_t len = g.columnLength(c), rowStride = g.ny * len;
                const double* f = u[c].data() + az.index[0];
                if (width == 4)
                    result[c] = gatherAny<4>(f, rowStride, len, ax.index, ax.weight, ay.index, ay.weight, az.weight, az.count);
                else if (width == 3)
                    result[c] = gatherAny<3>(f, rowStride, len, ax.index, ax.weight, ay.index, ay.weight, az.weight, az.count);
                else
                    result[c] = gatherAny<6>(f, rowStride, len, ax.index, ax.weight, ay.index, ay.weight, az.weight, az.count);
            }
        }
    });
}

void KernelCoupling::spreadParticle(std::size_t n, const Vec3& force, FaceField& f, int firstRow, int lastRow) const {
    const ChannelGrid& g = grid_;
    const ParticleStencil& s = stencils_[n];
    const double invVolume = 1.0 / g.cellVolume();
    const int width = kernel_.width();
    const RowRange rows{firstRow, lastRow};
    for (int c = 0; c < 3; c++) {
        const Axis &ax = xAxis(s, c), &ay = yAxis(s, c), &az = zAxis(s, c);
        const std::size_t len = g.columnLength(c), rowStride = g.ny * len;
        double* out = f[c].data() + az.index[0];
        const double F = force[c] * invVolume;
        if (width == 4)
            scatterAny<4>(out, rowStride, len, ax.index, ax.weight, ay.index, ay.weight, az.weight, az.count, F, rows);
        else if (width == 3)
            scatterAny<3>(out, rowStride, len, ax.index, ax.weight, ay.index, ay.weight, az.weight, az.count, F, rows);
        else
            scatterAny<6>(out, rowStride, len, ax.index, ax.weight, ay.index, ay.weight, az.weight, az.count, F, rows);
    }
}

void KernelCoupling::spread(const std::vector<Vec3>& force, FaceField& f, Accumulate mode) const {
    const Stopwatch watch(seconds_);
    scatter(force.data(), order_.data(), f, mode);
}

void KernelCoupling::spreadInColumnOrder(const std::vector<Vec3>& force, FaceField& f, Accumulate mode) const {
    const Stopwatch watch(seconds_);
    scatter(force.data(), nullptr, f, mode);
}

void KernelCoupling::scatter(const Vec3* force, const int* order, FaceField& f, Accumulate mode) const {
    const double invVolume = 1.0 / grid_.cellVolume();
    const auto view = gridView(f, grid_);
    auto forceOf = [&](std::size_t n) -> const Vec3& { return force[order != nullptr ? order[n] : n]; };
    auto clearRows = [&](int first, int last) {
        if (mode == Accumulate::Overwrite)
            for (int c = 0; c < 3; c++)
                std::fill(view.comp[c] + first * view.rowStride[c], view.comp[c] + last * view.rowStride[c], 0.0);
    };
    if (ownerParticles_.size() < 2) {
        clearRows(0, grid_.nx);
        if (unrolled_) {
            scatterRun444(view, stencils_.data(), order, nullptr, order_.size(), force, invVolume, RowRange{0, grid_.nx});
            return;
        }
        for (std::size_t n = 0; n < order_.size(); n++)
            spreadParticle(n, forceOf(n), f, 0, grid_.nx);
        return;
    }
    // Each owner's rows are one chunk, taken by whichever thread is free.
    parallel_.forRange(ownerParticles_.size(), [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t t = begin; t < end; t++) {
            const std::vector<int>& ranks = ownerParticles_[t];
            const RowRange rows{ownerFirstRow_[t], ownerFirstRow_[t + 1]};
            clearRows(rows.first, rows.last);
            if (unrolled_)
                scatterRun444(view, stencils_.data(), order, ranks.data(), ranks.size(), force, invVolume, rows);
            else
                for (int n : ranks)
                    spreadParticle(n, forceOf(n), f, rows.first, rows.last);
        }
    });
}

double KernelCoupling::sumSquaredWeights(int p, int c) const { return squaredWeightSums_[p][c]; }

} // namespace SELM
