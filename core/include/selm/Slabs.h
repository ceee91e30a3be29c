#ifndef SELM_SLABS_H_
#define SELM_SLABS_H_

#include "selm/ChannelGrid.h"
#include <algorithm>

namespace SELM {

/** The x rows [first, last) of one slab. */
struct RowRange {
    int first, last;
    bool contains(int i) const { return i >= first && i < last; }
};

/**
 * A team's fixed shares of the grid: min(threads, Nx) slabs of consecutive x rows, and as many blocks of consecutive
 * ky of the xy spectra (ky < Ny/2 + 1), slab s and block s going to member s of the team. Spreading writes a slab's
 * rows from its own thread (ColumnOrder), and the projection's transforms work on a slab's rows, then on a block's
 * modes (ChannelTransforms), so that a member reads what it wrote itself wherever the data allow.
 */
class Slabs {
public:
    Slabs(const ChannelGrid& grid, int threads) : nx_(grid.nx), nyHalf_(grid.nyHalf()), count_(std::max(1, std::min(threads, grid.nx))) {}
    int count() const { return count_; }
    RowRange rows(int s) const { return RowRange{nx_ * s / count_, nx_ * (s + 1) / count_}; }
    /** The ky [first, last) of block s. */
    RowRange modes(int s) const { return RowRange{nyHalf_ * s / count_, nyHalf_ * (s + 1) / count_}; }

private:
    int nx_, nyHalf_, count_;
};

} // namespace SELM

#endif
