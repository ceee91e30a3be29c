#ifndef SELM_KERNEL_STENCIL_H_
#define SELM_KERNEL_STENCIL_H_

#include "selm/ChannelGrid.h"
#include "selm/Parallel.h"
#include "selm/PeskinKernel.h"
#include <openmm/Vec3.h>
#include <vector>

namespace SELM {

/** 1D weights and indices along one direction, at one of the two staggered offsets. */
struct StencilAxis {
    static constexpr int W = PeskinKernel::MaxWidth;
    int index[W];
    double weight[W];
    int count;  // W for x and y; along z the points from index[0] on (W unless the column is shorter than the kernel)
};

/**
 * Every weight one particle needs: six 1D weight sets (the x, y and z points of the three components sit at two
 * offsets per direction), shared by the components.
 */
struct ParticleStencil {
    StencilAxis x[2], y[2], z[2];  // [0]: points at integer positions, [1]: at half-integer ones (in units of h)

    // The axes component c uses: u at (i, j+1/2, k+1/2), v at (i+1/2, j, k+1/2), w at (i+1/2, j+1/2, k+1).
    const StencilAxis& xAxis(int c) const { return x[c == 0 ? 0 : 1]; }
    const StencilAxis& yAxis(int c) const { return y[c == 1 ? 0 : 1]; }
    const StencilAxis& zAxis(int c) const { return z[c == 2 ? 0 : 1]; }
};

/**
 * The kernel's stencils on the staggered grid: periodic in x and y; near a wall the z-points outside the channel
 * (and the wall faces of w, where w = 0 is not a degree of freedom) are dropped and the remaining z weights
 * renormalised to sum 1, the paper's rule (Sec. 2). A z stencil cut by a wall is padded back to the kernel's
 * width with zero weights on points of the same column (where the column is long enough), so that every particle
 * of the 4-point kernel takes the vectorised loops.
 */
class StencilBuilder {
public:
    StencilBuilder(const ChannelGrid& grid, const PeskinKernel& kernel) : grid_(grid), kernel_(kernel) {}
    /**
     * The stencils of particles at these positions (z strictly inside the channel; x, y taken periodically), and
     * for each particle and component sum_f w_pf^2. Throws Error for a non-finite x or y or a z beyond h/4 outside
     * the channel: no input makes an index leave the grid.
     */
    void build(const std::vector<OpenMM::Vec3>& positions, std::vector<ParticleStencil>& stencils, std::vector<OpenMM::Vec3>& squaredWeightSums,
               const Parallel& parallel) const;

private:
    [[noreturn]] void refuseLocation(std::size_t p, const OpenMM::Vec3& r) const;
    void locateAxis(double coordinate, int n, bool periodic, int length, StencilAxis& axis) const;

    ChannelGrid grid_;
    PeskinKernel kernel_;
};

} // namespace SELM

#endif
