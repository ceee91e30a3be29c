#ifndef SELM_COLUMN_ORDER_H_
#define SELM_COLUMN_ORDER_H_

#include "selm/ChannelGrid.h"
#include "selm/KernelStencil.h"
#include "selm/Parallel.h"
#include "selm/Slabs.h"
#include <vector>

namespace SELM {

/**
 * The particles sorted by the grid column (i, j) they sit in (a counting sort), so that interpolation and spreading
 * walk the grid and the stencils in order, and the threads' shares of spreading: each owner thread has a block of x
 * rows (contiguous in memory) and the column-order ranks of the particles that reach it. A block's spreading writes
 * only its own rows, so no two threads write the same face, and every face receives its particles' shares in the
 * serial order: the results do not depend on the number of threads, bit for bit.
 */
class ColumnOrder {
public:
    ColumnOrder(const ChannelGrid& grid, const Parallel& parallel);
    /** Sorts the stencils (by particle index) into sorted (in column order) and lists each owner's particles. */
    void sort(const std::vector<ParticleStencil>& located, std::vector<ParticleStencil>& sorted);
    /** No particle in order (after a failed locate): every owner's list is empty. */
    void clear();

    /** order()[n] is the particle of rank n. */
    const std::vector<int>& order() const { return order_; }
    /** rank()[p] is particle p's rank. */
    const std::vector<int>& rank() const { return rank_; }
    /** The spreading owners (1: serial spreading over every row). */
    std::size_t numOwners() const { return ownerParticles_.size(); }
    RowRange ownerRows(std::size_t t) const { return RowRange{ownerFirstRow_[t], ownerFirstRow_[t + 1]}; }
    /** With several owners: the column-order ranks of the particles whose x stencils reach owner t's rows. */
    const std::vector<int>& ownerParticles(std::size_t t) const { return ownerParticles_[t]; }

private:
    ChannelGrid grid_;
    const Parallel& parallel_;
    std::vector<int> order_;  // particles sorted by the grid column they sit in: neighbours in memory share cache lines
    std::vector<int> rank_;   // each particle's rank in that order
    std::vector<int> columnCounts_;
    std::vector<int> ownerFirstRow_;                // spreading thread t writes the x rows [first[t], first[t + 1])
    std::vector<std::vector<int>> ownerParticles_;  // with threads: column-order ranks of the particles reaching each one's rows
};

} // namespace SELM

#endif
