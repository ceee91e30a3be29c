#ifndef SELM_KERNEL_COUPLING_H_
#define SELM_KERNEL_COUPLING_H_

#include "selm/GridFields.h"
#include "selm/Parallel.h"
#include "selm/PeskinKernel.h"
#include <openmm/Vec3.h>
#include <vector>

namespace SELM {

/**
 * The immersed-boundary coupling operators of Eqs. (9)-(10) on the staggered grid:
 *   interpolation  (Gamma u)_p = sum_f w_pf u_f,
 *   spreading      (Lambda F)_f = sum_p w_pf F_p / h^3   (a force density),
 * with separable tensor-product Peskin weights w_pf = phi_x phi_y phi_z for each velocity component on
 * its own staggered points. Lambda = Gamma^T in the finite-volume inner product <a, b> = h^3 sum_f a_f b_f.
 * Near a wall the z-points outside the channel (and the wall faces of w, where w = 0 is not a degree of
 * freedom) are dropped and the remaining z weights renormalised to sum 1, the paper's rule (Sec. 2).
 *
 * locate() computes the weights once per configuration: six 1D weight sets per particle (the x, y and z
 * points of the three components sit at two offsets per direction), shared by the components, and sorts the
 * particles by grid column (a counting sort), keeping the stencils in that order, so that interpolation and
 * spreading walk the grid and the stencils in order. A z stencil cut by a wall is padded back to the kernel's
 * width with zero weights on points of the same column (where the column is long enough), so every particle of
 * the 4-point kernel takes the vectorised path (SELM_VECTORISED). With a
 * Parallel of several threads, interpolation runs over particles, and each spreading thread owns a block of
 * x rows and adds to it the shares of every particle that reaches it, in column order: each face gets the same
 * sum in the same order as without threads, so the results do not depend on the number of threads, bit for bit.
 */
class KernelCoupling {
public:
    KernelCoupling(const ChannelGrid& grid, const PeskinKernel& kernel, const Parallel& parallel = Parallel::serial());
    const ChannelGrid& grid() const { return grid_; }
    const PeskinKernel& kernel() const { return kernel_; }

    /**
     * Weights for particles at these positions (z strictly inside the channel; x, y taken periodically). Throws
     * OpenMMException, and leaves no particle located, for a non-finite x or y or a z beyond h/4 outside the
     * channel: no input makes an index leave the grid.
     */
    void locate(const std::vector<OpenMM::Vec3>& positions);
    std::size_t numParticles() const { return stencils_.size(); }

    /** out_p = Gamma u at particle p. With threads it uses a buffer of the coupling's: one call at a time. */
    void interpolate(const FaceField& u, std::vector<OpenMM::Vec3>& out) const;
    /** f += Lambda F, or with Overwrite f = Lambda F (each block of rows is cleared by the thread that spreads into it). */
    enum class Accumulate { Add, Overwrite };
    void spread(const std::vector<OpenMM::Vec3>& force, FaceField& f, Accumulate mode = Accumulate::Add) const;
    /**
     * The same two operators on vectors indexed by the particles' rank in column order (particle columnOrder()[n]
     * at n). With threads, a thread then reads and writes contiguous stretches of these vectors instead of
     * particles scattered over them, whose cache lines the other thread holds (BenchCore's
     * InterpolateAndSpreadBeads against ...InColumnOrder, bench/results/design_choices.md); the
     * conjugate-gradient exchange keeps its vectors in this order for that reason.
     */
    void interpolateInColumnOrder(const FaceField& u, std::vector<OpenMM::Vec3>& out) const;
    void spreadInColumnOrder(const std::vector<OpenMM::Vec3>& force, FaceField& f, Accumulate mode = Accumulate::Add) const;
    const Parallel& parallel() const { return parallel_; }
    /** The particles by column: columnOrder()[n] is the particle of rank n (set by locate). */
    const std::vector<int>& columnOrder() const { return order_; }
    /** sum_f w_pf^2 for particle p and component c: the diagonal of Gamma Gamma^T (without the projection). */
    double sumSquaredWeights(int p, int c) const;
    /** Wall-clock seconds spent in locate, interpolate and spread so far (for the step profile). */
    double seconds() const { return seconds_; }

    static constexpr int W = PeskinKernel::MaxWidth;
    /** 1D weights and indices along one direction, at one of the two staggered offsets. */
    struct Axis {
        int index[W];
        double weight[W];
        int count;  // W for x and y; along z the points from index[0] on (W unless the column is shorter than the kernel)
    };
    /** Every weight one particle needs. */
    struct ParticleStencil {
        Axis x[2], y[2], z[2];  // [0]: points at integer positions, [1]: at half-integer ones (in units of h)
    };
    // The axes component c uses: u at (i, j+1/2, k+1/2), v at (i+1/2, j, k+1/2), w at (i+1/2, j+1/2, k+1).
    static const Axis& xAxis(const ParticleStencil& s, int c) { return s.x[c == 0 ? 0 : 1]; }
    static const Axis& yAxis(const ParticleStencil& s, int c) { return s.y[c == 1 ? 0 : 1]; }
    static const Axis& zAxis(const ParticleStencil& s, int c) { return s.z[c == 2 ? 0 : 1]; }

private:
    void locateStencils(const std::vector<OpenMM::Vec3>& positions);
    [[noreturn]] void refuseLocation(std::size_t p, const OpenMM::Vec3& r) const;
    void locateAxis(double coordinate, int n, bool periodic, int length, Axis& axis) const;
    // out[order[n]] (or out[n] without order) = Gamma u at the particle of rank n.
    void gather(const FaceField& u, const int* order, OpenMM::Vec3* out) const;
    // f += Lambda F with F of rank n at force[order[n]] (or force[n] without order).
    void scatter(const OpenMM::Vec3* force, const int* order, FaceField& f, Accumulate mode) const;
    // n: the particle's rank in the column order; only the x rows [firstRow, lastRow) are written.
    void spreadParticle(std::size_t n, const OpenMM::Vec3& force, FaceField& f, int firstRow, int lastRow) const;

    ChannelGrid grid_;
    PeskinKernel kernel_;
    const Parallel& parallel_;
    std::vector<ParticleStencil> located_;   // by particle index, as locate computes them
    std::vector<ParticleStencil> stencils_;  // in column order: stencils_[n] belongs to particle order_[n]
    std::vector<int> order_;  // particles sorted by the grid column they sit in: neighbours in memory share cache lines
    std::vector<int> rank_;  // each particle's rank in that order
    mutable std::vector<OpenMM::Vec3> inColumnOrder_;  // with threads: interpolated values in that order
    std::vector<OpenMM::Vec3> squaredWeightSums_;  // sumSquaredWeights by particle and component
    std::vector<int> columnCounts_;
    bool unrolled_;  // the 4-point kernel, and every column holds a whole one: the vectorised runs apply
    std::vector<int> ownerFirstRow_;                 // spreading thread t writes the x rows [first[t], first[t + 1])
    std::vector<std::vector<int>> ownerParticles_;   // with threads: column-order ranks of the particles reaching each one's rows
    mutable double seconds_ = 0.0;
};

} // namespace SELM

#endif
