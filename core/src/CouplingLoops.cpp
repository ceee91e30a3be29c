#include "selm/CouplingLoops.h"
#include "selm/Vectorised.h"
#include <cstring>
#include <type_traits>

namespace SELM {

using OpenMM::Vec3;

CouplingPath couplingPath(const ChannelGrid& grid, const PeskinKernel& kernel) {
    if (kernel.width() == 4 && grid.nz - 1 >= 4)
        return CouplingPath::Vectorised444;  // the 4-point kernel, and every column holds a whole one (stencils padded at walls)
    return kernel.width() == 3 ? CouplingPath::Width3 : kernel.width() == 4 ? CouplingPath::Width4 : CouplingPath::Width6;
}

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

// Whole runs of particles with the 4-point kernel, all three components each (SELM_VECTORISED: AVX2 and baseline
// variants). The stencils are in column order; the gather writes particle order[n]'s value and the scatter reads
// its force (or, without order, the n-th in column order); ranks, when given, pick which stencils the scatter spreads
// (a thread's), otherwise all.
SELM_VECTORISED void gatherRun444(const GridView<const double>& u, const ParticleStencil* stencils, const int* order,
                                  std::size_t begin, std::size_t end, Vec3* out) {
    for (std::size_t n = begin; n < end; n++) {
        const ParticleStencil& s = stencils[n];
        Vec3& result = out[order != nullptr ? order[n] : n];
        for (int c = 0; c < 3; c++) {
            const StencilAxis &ax = s.xAxis(c), &ay = s.yAxis(c), &az = s.zAxis(c);
            result[c] = gather444(u.comp[c] + az.index[0], u.rowStride[c], u.columnStride[c], ax.index, ax.weight, ay.index, ay.weight, az.weight);
        }
    }
}

template <bool Owned>
__attribute__((always_inline)) inline void scatterRun444Body(const GridView<double>& f, const ParticleStencil* stencils, const int* order,
                                                            const int* ranks, std::size_t count, const Vec3* force, double invVolume, RowRange rows) {
    for (std::size_t i = 0; i < count; i++) {
        const std::size_t n = (Owned ? (std::size_t) ranks[i] : i);
        const ParticleStencil& s = stencils[n];
        const Vec3& F = force[order != nullptr ? order[n] : n];
        for (int c = 0; c < 3; c++) {
            const StencilAxis &ax = s.xAxis(c), &ay = s.yAxis(c), &az = s.zAxis(c);
            scatter444<Owned>(f.comp[c] + az.index[0], f.rowStride[c], f.columnStride[c], ax.index, ax.weight, ay.index, ay.weight, az.weight,
                              F[c] * invVolume, rows);
        }
    }
}

// Ranks and rows given: the particles one thread spreads and the rows it owns; otherwise every particle, everywhere.
SELM_VECTORISED void scatterRun444(const GridView<double>& f, const ParticleStencil* stencils, const int* order,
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

// The generic loops: one particle at a time, the z run unrolled where it has the kernel's width.
template <int WXY>
void gatherGeneric(const GridView<const double>& u, const ParticleStencil* stencils, const int* order, std::size_t begin, std::size_t end, Vec3* out) {
    for (std::size_t n = begin; n < end; n++) {
        const ParticleStencil& s = stencils[n];
        Vec3& result = out[order != nullptr ? order[n] : n];
        for (int c = 0; c < 3; c++) {
            const StencilAxis &ax = s.xAxis(c), &ay = s.yAxis(c), &az = s.zAxis(c);
            result[c] = gatherAny<WXY>(u.comp[c] + az.index[0], u.rowStride[c], u.columnStride[c], ax.index, ax.weight, ay.index, ay.weight, az.weight,
                                       az.count);
        }
    }
}

template <int WXY>
void scatterGeneric(const GridView<double>& f, const ParticleStencil* stencils, const int* order, const int* ranks, std::size_t count, const Vec3* force,
                    double invVolume, RowRange rows) {
    for (std::size_t i = 0; i < count; i++) {
        const std::size_t n = (ranks != nullptr ? (std::size_t) ranks[i] : i);
        const ParticleStencil& s = stencils[n];
        const Vec3& F = force[order != nullptr ? order[n] : n];
        for (int c = 0; c < 3; c++) {
            const StencilAxis &ax = s.xAxis(c), &ay = s.yAxis(c), &az = s.zAxis(c);
            scatterAny<WXY>(f.comp[c] + az.index[0], f.rowStride[c], f.columnStride[c], ax.index, ax.weight, ay.index, ay.weight, az.weight, az.count,
                            F[c] * invVolume, rows);
        }
    }
}

// The one place where the path picks the loops: body(Width<0>()) for the vectorised runs, body(Width<w>()) for the
// generic loops of width w.
template <int W>
using Width = std::integral_constant<int, W>;

template <class Body>
void withPath(CouplingPath path, const Body& body) {
    switch (path) {
    case CouplingPath::Vectorised444:
        body(Width<0>());
        return;
    case CouplingPath::Width3:
        body(Width<3>());
        return;
    case CouplingPath::Width4:
        body(Width<4>());
        return;
    case CouplingPath::Width6:
        body(Width<6>());
        return;
    }
}

} // namespace

void gatherStencils(CouplingPath path, const GridView<const double>& u, const ParticleStencil* stencils, const int* order, std::size_t begin,
                    std::size_t end, Vec3* out) {
    withPath(path, [&](auto width) {
        if constexpr (decltype(width)::value == 0)
            gatherRun444(u, stencils, order, begin, end, out);
        else
            gatherGeneric<decltype(width)::value>(u, stencils, order, begin, end, out);
    });
}

void scatterStencils(CouplingPath path, const GridView<double>& f, const ParticleStencil* stencils, const int* order, const int* ranks,
                     std::size_t count, const Vec3* force, double invVolume, RowRange rows) {
    withPath(path, [&](auto width) {
        if constexpr (decltype(width)::value == 0)
            scatterRun444(f, stencils, order, ranks, count, force, invVolume, rows);
        else
            scatterGeneric<decltype(width)::value>(f, stencils, order, ranks, count, force, invVolume, rows);
    });
}

} // namespace SELM
