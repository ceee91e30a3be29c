#include "selm/KernelCoupling.h"
#include "selm/StepProfile.h"
#include <cmath>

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
        double run[WZ] = {};
        for (int a = 0; a < WXY; a++) {
            const double* row = f + ix[a] * rowStride;
            for (int b = 0; b < WXY; b++) {
                const double* col = row + iy[b] * columnStride;
                const double wxy = wx[a] * wy[b];
                for (int m = 0; m < WZ; m++)
                    run[m] += wxy * col[m];
            }
        }
        double sum = 0.0;
        for (int m = 0; m < WZ; m++)
            sum += wz[m] * run[m];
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
    for (int a = 0; a < WXY; a++) {
        double* row = f + ix[a] * rowStride;
        const double fx = F * wx[a];
        for (int b = 0; b < WXY; b++) {
            double* col = row + iy[b] * columnStride;
            const double fxy = fx * wy[b];
            const int n = (WZ > 0 ? WZ : nzPoints);
            for (int m = 0; m < n; m++)
                col[m] += fxy * wz[m];
        }
    }
}

// The common case (4-point kernel, all four z points in the channel), compiled for AVX2 and FMA as well as for
// the baseline and picked at load time (so results can differ in the last bits between machines with and without
// them; on one machine they do not change).
__attribute__((target_clones("arch=x86-64-v3", "default"))) double gather444(const double* f, std::size_t rowStride, std::size_t columnStride,
                                                                                  const int* ix, const double* wx, const int* iy, const double* wy,
                                                                                  const double* wz) {
    return gather<4, 4>(f, rowStride, columnStride, ix, wx, iy, wy, wz, 4);
}

__attribute__((target_clones("arch=x86-64-v3", "default"))) void scatter444(double* f, std::size_t rowStride, std::size_t columnStride,
                                                                                const int* ix, const double* wx, const int* iy, const double* wy,
                                                                                const double* wz, double F) {
    scatter<4, 4>(f, rowStride, columnStride, ix, wx, iy, wy, wz, 4, F);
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
    : grid_(grid), kernel_(kernel), parallel_(parallel) {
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
        for (int m = 0; m < width; m++) {
            axis.index[m] = ((first + m) % n + n) % n;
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
}

void KernelCoupling::locate(const std::vector<Vec3>& positions) {
    const Stopwatch watch(seconds_);
    const ChannelGrid& g = grid_;
    stencils_.resize(positions.size());
    parallel_.forRange(positions.size(), [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t p = begin; p < end; p++) {
            double x = positions[p][0] / g.h, y = positions[p][1] / g.h;
            x -= g.nx * std::floor(x / g.nx);
            y -= g.ny * std::floor(y / g.ny);
            const double z = positions[p][2] / g.h;
            ParticleStencil& s = stencils_[p];
            locateAxis(x, g.nx, true, g.nx, s.x[0]);
            locateAxis(x - 0.5, g.nx, true, g.nx, s.x[1]);
            locateAxis(y, g.ny, true, g.ny, s.y[0]);
            locateAxis(y - 0.5, g.ny, true, g.ny, s.y[1]);
            locateAxis(z - 1.0, 0, false, g.nz - 1, s.z[0]);  // w: interior z-faces at (k+1) h
            locateAxis(z - 0.5, 0, false, g.nz, s.z[1]);      // u, v: levels at (k+1/2) h
        }
    });
    // Counting sort by the column (i, j) of each particle's x and y stencil.
    columnCounts_.assign(g.numColumns() + 1, 0);
    for (const ParticleStencil& s : stencils_)
        columnCounts_[s.x[0].index[1] * g.ny + s.y[0].index[1] + 1]++;
    for (std::size_t c = 1; c < columnCounts_.size(); c++)
        columnCounts_[c] += columnCounts_[c - 1];
    order_.resize(stencils_.size());
    for (std::size_t p = 0; p < stencils_.size(); p++)
        order_[columnCounts_[stencils_[p].x[0].index[1] * g.ny + stencils_[p].y[0].index[1]]++] = (int) p;
    if (parallel_.numThreads() > 1 && numSlabs_ >= 2) {
        for (auto& list : slabParticles_)
            list.clear();
        for (int p : order_) {
            double x = positions[p][0] / g.h;
            x -= g.nx * std::floor(x / g.nx);
            slabParticles_[std::min(numSlabs_ - 1, (int) x / slabWidth_)].push_back(p);
        }
    }
}

void KernelCoupling::interpolate(const FaceField& u, std::vector<Vec3>& out) const {
    const Stopwatch watch(seconds_);
    const ChannelGrid& g = grid_;
    const int width = kernel_.width();
    out.resize(stencils_.size());
    parallel_.forRange(stencils_.size(), [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t n = begin; n < end; n++) {
            const int p = order_[n];
            const ParticleStencil& s = stencils_[p];
            for (int c = 0; c < 3; c++) {
                const Axis &ax = xAxis(s, c), &ay = yAxis(s, c), &az = zAxis(s, c);
                const std::size_t len = g.columnLength(c), rowStride = g.ny * len;
                const double* f = u[c].data() + az.index[0];
                double sum;
                if (width == 4 && az.count == 4)
                    sum = gather444(f, rowStride, len, ax.index, ax.weight, ay.index, ay.weight, az.weight);
                else if (width == 4)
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

void KernelCoupling::spreadParticle(std::size_t p, const Vec3& force, FaceField& f) const {
    const ChannelGrid& g = grid_;
    const ParticleStencil& s = stencils_[p];
    const double invVolume = 1.0 / g.cellVolume();
    const int width = kernel_.width();
    for (int c = 0; c < 3; c++) {
        const Axis &ax = xAxis(s, c), &ay = yAxis(s, c), &az = zAxis(s, c);
        const std::size_t len = g.columnLength(c), rowStride = g.ny * len;
        double* out = f[c].data() + az.index[0];
        const double F = force[c] * invVolume;
        if (width == 4 && az.count == 4)
            scatter444(out, rowStride, len, ax.index, ax.weight, ay.index, ay.weight, az.weight, F);
        else if (width == 4)
            scatterAny<4>(out, rowStride, len, ax.index, ax.weight, ay.index, ay.weight, az.weight, az.count, F);
        else if (width == 3)
            scatterAny<3>(out, rowStride, len, ax.index, ax.weight, ay.index, ay.weight, az.weight, az.count, F);
        else
            scatterAny<6>(out, rowStride, len, ax.index, ax.weight, ay.index, ay.weight, az.weight, az.count, F);
    }
}

void KernelCoupling::spread(const std::vector<Vec3>& force, FaceField& f) const {
    const Stopwatch watch(seconds_);
    if (parallel_.numThreads() == 1 || numSlabs_ < 2) {
        for (int p : order_)
            spreadParticle(p, force[p], f);
        return;
    }
    for (const std::vector<int>& slabs : colours_)
        parallel_.forEachItem(slabs.size(), [&](std::size_t item, int) {
            for (int p : slabParticles_[slabs[item]])
                spreadParticle(p, force[p], f);
        });
}

double KernelCoupling::sumSquaredWeights(int p, int c) const {
    const ParticleStencil& s = stencils_[p];
    double result = 1.0;
    for (const Axis* axis : {&xAxis(s, c), &yAxis(s, c), &zAxis(s, c)}) {
        double sq = 0.0;
        for (int m = 0; m < axis->count; m++)
            sq += axis->weight[m] * axis->weight[m];
        result *= sq;
    }
    return result;
}

} // namespace SELM
