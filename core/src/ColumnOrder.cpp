#include "selm/ColumnOrder.h"
#include <algorithm>

namespace SELM {

ColumnOrder::ColumnOrder(const ChannelGrid& grid, const Parallel& parallel) : grid_(grid), parallel_(parallel) {
    // Spreading is split into the team's slabs of x rows, one per thread.
    const Slabs slabs(grid, parallel.numThreads());
    const int owners = slabs.count();
    ownerFirstRow_.resize(owners + 1);
    for (int t = 0; t < owners; t++)
        ownerFirstRow_[t] = slabs.rows(t).first;
    ownerFirstRow_[owners] = grid.nx;
    ownerParticles_.resize(owners);
}

void ColumnOrder::sort(const std::vector<ParticleStencil>& located, std::vector<ParticleStencil>& sorted) {
    const ChannelGrid& g = grid_;
    // Counting sort by the column (i, j) of each particle's x and y stencil.
    columnCounts_.assign(g.numColumns() + 1, 0);
    for (const ParticleStencil& s : located)
        columnCounts_[s.x[0].index[1] * g.ny + s.y[0].index[1] + 1]++;
    for (std::size_t c = 1; c < columnCounts_.size(); c++)
        columnCounts_[c] += columnCounts_[c - 1];
    order_.resize(located.size());
    for (std::size_t p = 0; p < located.size(); p++)
        order_[columnCounts_[located[p].x[0].index[1] * g.ny + located[p].y[0].index[1]]++] = (int) p;
    // The stencils in that order too: the loops read them sequentially (they are several hundred bytes each, and
    // a dense scene's do not fit in the L2 cache).
    sorted.resize(located.size());
    rank_.resize(order_.size());
    parallel_.forRange(order_.size(), [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t n = begin; n < end; n++) {
            sorted[n] = located[order_[n]];
            rank_[order_[n]] = (int) n;
        }
    });
    if (ownerParticles_.size() > 1) {
        // Each owner's list: the particles whose x stencils (of either offset) reach its rows, in column order.
        for (std::vector<int>& list : ownerParticles_)
            list.reserve(located.size());  // once: a list never needs more, so later steps do not allocate
        parallel_.forRange(ownerParticles_.size(), [&](std::size_t begin, std::size_t end, int) {
            for (std::size_t t = begin; t < end; t++) {
                std::vector<int>& list = ownerParticles_[t];
                list.clear();
                const RowRange rows = ownerRows(t);
                for (std::size_t n = 0; n < sorted.size(); n++) {
                    const ParticleStencil& s = sorted[n];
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

void ColumnOrder::clear() {
    order_.clear();
    rank_.clear();
    for (std::vector<int>& list : ownerParticles_)
        list.clear();
}

} // namespace SELM
