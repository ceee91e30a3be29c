#ifndef SELM_COUPLING_LOOPS_H_
#define SELM_COUPLING_LOOPS_H_

#include "selm/ChannelGrid.h"
#include "selm/ColumnOrder.h"
#include "selm/KernelStencil.h"
#include <cstddef>
#include <openmm/Vec3.h>
#include <type_traits>
#include <utility>

namespace SELM {

/**
 * Which loops interpolate and spread, chosen once for a kernel and grid: the vectorised runs of the 4-point kernel
 * on columns that hold a whole kernel (each z run is one vector of four doubles, SELM_VECTORISED), or the generic
 * loops with the kernel's width known at compile time.
 */
enum class CouplingPath { Vectorised444, Width3, Width4, Width6 };
CouplingPath couplingPath(const ChannelGrid& grid, const PeskinKernel& kernel);

/** A face field's components and strides. Value: double, or const double for the field interpolated. */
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

/** out[order[n]] (or out[n] without order) = Gamma u at the stencils n in [begin, end), which are in column order. */
void gatherStencils(CouplingPath path, const GridView<const double>& u, const ParticleStencil* stencils, const int* order, std::size_t begin,
                    std::size_t end, OpenMM::Vec3* out);

/**
 * f += Lambda F on the rows of the range, for the stencils n = ranks[i], i < count (a spreading thread's), or
 * n = i without ranks; the force of stencil n is force[order[n]] (or force[n] without order). invVolume: 1/h^3.
 */
void scatterStencils(CouplingPath path, const GridView<double>& f, const ParticleStencil* stencils, const int* order, const int* ranks,
                     std::size_t count, const OpenMM::Vec3* force, double invVolume, RowRange rows);

} // namespace SELM

#endif
