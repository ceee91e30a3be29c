#include "selm/KernelCoupling.h"
#include "selm/StepProfile.h"
#include "selm/Vectorised.h"
#include <algorithm>
#include <cmath>
#include <cstring>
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

template <int WXY, int WZ>
__attribute__((always_inline)) inline void scatter(double* f, std::size_t rowStride, std::size_t columnStride, const int* ix, const double* wx, const int* iy, const double* wy,
             const double* wz, int nzPoints, double F) {
    // The z weights in a local copy: the compiler then knows the grid stores cannot change them, and vectorises
    // each column's update into one load, multiply-add and store.
    double w[PeskinKernel::MaxWidth];
    const int n = (WZ > 0 ? WZ : nzPoints);
    for (int m = 0; m < n; m++)
        w[m] = F * wz[m];
    for (int a = 0; a < WXY; a++) {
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

__attribute__((always_inline)) inline void scatter444(double* f, std::size_t rowStride, std::size_t columnStride, const int* ix,
                                                     const double* wx, const int* iy, const double* wy, const double* wz, double F) {
    const ZRun w = F * loadRun(wz);
    for (int a = 0; a < 4; a++) {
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
// variants). The stencils are in column order; the gather writes particle order[n]'s value (or, without order, the
// n-th in column order); ranks, when given, pick which stencils the scatter spreads (a slab's), otherwise all.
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

SELM_VECTORISED void scatterRun444(const GridView<double>& f, const KernelCoupling::ParticleStencil* stencils, const int* order,
                                   const int* ranks, std::size_t count, const Vec3* force, double invVolume) {
    for (std::size_t i = 0; i < count; i++) {
        const std::size_t n = (ranks != nullptr ? (std::size_t) ranks[i] : i);
        const KernelCoupling::ParticleStencil& s = stencils[n];
        const Vec3& F = force[order[n]];
        for (int c = 0; c < 3; c++) {
            const KernelCoupling::Axis &ax = KernelCoupling::xAxis(s, c), &ay = KernelCoupling::yAxis(s, c), &az = KernelCoupling::zAxis(s, c);
            scatter444(f.comp[c] + az.index[0], f.rowStride[c], f.columnStride[c], ax.index, ax.weight, ay.index, ay.weight, az.weight, F[c] * invVolume);
        }
    }
}

template <int WXY>
double gatherAny(const double* f, std::size_t rowStride, std::size_t columnStride, const int* ix, const double* wx, const int* iy, const double* wy,
                 const double* wz, int nzPoints) {
    return nzPoints == WXY ? gather<WXY, WXY>(f, rowStride, columnStride, ix, wx, iy, wy, wz, nzPoints)
                           : gather<WXY, 0>(f, rowStride, columnStride, ix, wx, iy, wy, wz, nzPoints);
}

template <int WXY>
void scatterAny(double* f, std::size_t rowStride, std::size_t columnStride, const int* ix, const double* wx, const int* iy, const double* wy,
                const double* wz, int nzPoints, double F) {
    if (nzPoints == WXY)
        scatter<WXY, WXY>(f, rowStride, columnStride, ix, wx, iy, wy, wz, nzPoints, F);
    else
        scatter<WXY, 0>(f, rowStride, columnStride, ix, wx, iy, wy, wz, nzPoints, F);
}

} // namespace

KernelCoupling::KernelCoupling(const ChannelGrid& grid, const PeskinKernel& kernel, const Parallel& parallel)
    : grid_(grid), kernel_(kernel), parallel_(parallel), unrolled_(kernel.width() == 4 && grid.nz - 1 >= 4) {
    // Slabs at least one kernel wide: a kernel centred in slab s reaches at most into s-1 and s+1, so slabs
    // two apart never share a face.
    slabWidth_ = kernel.width();
    numSlabs_ = grid.nx / slabWidth_;
    slabParticles_.resize(numSlabs_);
    // Colours: even slabs, odd slabs, and, when the number of slabs is odd, the last slab (it borders slab 0).
    const bool oddCount = (numSlabs_ % 2 == 1);
    colours_.resize(oddCount ? 3 : 2);
    for (int s = 0; s < numSlabs_; s++)
        colours_[(oddCount && s == numSlabs_ - 1) ? 2 : s % 2].push_back(s);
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

void KernelCoupling::locate(const std::vector<Vec3>& positions) {
    const Stopwatch watch(seconds_);
    const ChannelGrid& g = grid_;
    located_.resize(positions.size());
    squaredWeightSums_.resize(positions.size());
    parallel_.forRange(positions.size(), [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t p = begin; p < end; p++) {
            double x = positions[p][0] / g.h, y = positions[p][1] / g.h;
            x -= g.nx * std::floor(x / g.nx);
            y -= g.ny * std::floor(y / g.ny);
            const double z = positions[p][2] / g.h;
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
    for (std::size_t n = 0; n < order_.size(); n++)
        stencils_[n] = located_[order_[n]];
    if (parallel_.numThreads() > 1) {
        rank_.resize(order_.size());
        for (std::size_t n = 0; n < order_.size(); n++)
            rank_[order_[n]] = (int) n;
        inColumnOrder_.resize(order_.size());
    }
    if (parallel_.numThreads() > 1 && numSlabs_ >= 2) {
        for (auto& list : slabParticles_) {
            list.clear();
            list.reserve(positions.size());  // once: a slab never needs more, so later steps do not allocate
        }
        for (std::size_t n = 0; n < order_.size(); n++) {
            double x = positions[order_[n]][0] / g.h;
            x -= g.nx * std::floor(x / g.nx);
            slabParticles_[std::min(numSlabs_ - 1, (int) x / slabWidth_)].push_back((int) n);
        }
    }
}

void KernelCoupling::interpolate(const FaceField& u, std::vector<Vec3>& out) const {
    const Stopwatch watch(seconds_);
    const ChannelGrid& g = grid_;
    const int width = kernel_.width();
    out.resize(stencils_.size());
    if (unrolled_) {
        const auto view = gridView(u, g);
        if (parallel_.numThreads() == 1) {
            gatherRun444(view, stencils_.data(), order_.data(), 0, stencils_.size(), out.data());
            return;
        }
        // Threads write in column order, each to its own contiguous range, and read back by particle: written
        // straight to out[order[n]], neighbouring particles of different threads share cache lines.
        parallel_.forRange(stencils_.size(), [&](std::size_t begin, std::size_t end, int) {
            gatherRun444(view, stencils_.data(), nullptr, begin, end, inColumnOrder_.data());
        });
        parallel_.forRange(stencils_.size(), [&](std::size_t begin, std::size_t end, int) {
            for (std::size_t p = begin; p < end; p++)
                out[p] = inColumnOrder_[rank_[p]];
        });
        return;
    }
    parallel_.forRange(stencils_.size(), [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t n = begin; n < end; n++) {
            const int p = order_[n];
            const ParticleStencil& s = stencils_[n];
            for (int c = 0; c < 3; c++) {
                const Axis &ax = xAxis(s, c), &ay = yAxis(s, c), &az = zAxis(s, c);
                const std::size_t len = g.columnLength(c), rowStride = g.ny * len;
                const double* f = u[c].data() + az.index[0];
                double sum;
                if (width == 4)
                    sum = gatherAny<4>(f, rowStride, len, ax.index, ax.weight, ay.index, ay.weight, az.weight, az.count);
                else if (width == 3)
                    sum = gatherAny<3>(f, rowStride, len, ax.index, ax.weight, ay.index, ay.weight, az.weight, az.count);
                else
                    sum = gatherAny<6>(f, rowStride, len, ax.index, ax.weight, ay.index, ay.weight, az.weight, az.count);
                out[p][c] = sum;
            }
        }
    });
}

void KernelCoupling::spreadParticle(std::size_t n, const Vec3& force, FaceField& f) const {
    const ChannelGrid& g = grid_;
    const ParticleStencil& s = stencils_[n];
    const double invVolume = 1.0 / g.cellVolume();
    const int width = kernel_.width();
    for (int c = 0; c < 3; c++) {
        const Axis &ax = xAxis(s, c), &ay = yAxis(s, c), &az = zAxis(s, c);
        const std::size_t len = g.columnLength(c), rowStride = g.ny * len;
        double* out = f[c].data() + az.index[0];
        const double F = force[c] * invVolume;
        if (width == 4)
            scatterAny<4>(out, rowStride, len, ax.index, ax.weight, ay.index, ay.weight, az.weight, az.count, F);
        else if (width == 3)
            scatterAny<3>(out, rowStride, len, ax.index, ax.weight, ay.index, ay.weight, az.weight, az.count, F);
        else
            scatterAny<6>(out, rowStride, len, ax.index, ax.weight, ay.index, ay.weight, az.weight, az.count, F);
    }
}

void KernelCoupling::spread(const std::vector<Vec3>& force, FaceField& f) const {
    const Stopwatch watch(seconds_);
    const double invVolume = 1.0 / grid_.cellVolume();
    const auto view = gridView(f, grid_);
    if (parallel_.numThreads() == 1 || numSlabs_ < 2) {
        if (unrolled_) {
            scatterRun444(view, stencils_.data(), order_.data(), nullptr, order_.size(), force.data(), invVolume);
            return;
        }
        for (std::size_t n = 0; n < order_.size(); n++)
            spreadParticle(n, force[order_[n]], f);
        return;
    }
    for (const std::vector<int>& slabs : colours_)
        parallel_.forEachItem(slabs.size(), [&](std::size_t item, int) {
            const std::vector<int>& ranks = slabParticles_[slabs[item]];
            if (unrolled_) {
                scatterRun444(view, stencils_.data(), order_.data(), ranks.data(), ranks.size(), force.data(), invVolume);
                return;
            }
            for (int n : ranks)
                spreadParticle(n, force[order_[n]], f);
        });
}

double KernelCoupling::sumSquaredWeights(int p, int c) const { return squaredWeightSums_[p][c]; }

} // namespace SELM
