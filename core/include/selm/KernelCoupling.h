#ifndef SELM_KERNEL_COUPLING_H_
#define SELM_KERNEL_COUPLING_H_

#include "selm/ColumnOrder.h"
#include "selm/CouplingLoops.h"
#include "selm/GridFields.h"
#include "selm/KernelStencil.h"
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
 *
 * locate() computes the weights once per configuration (StencilBuilder, with the walls' renormalisation) and
 * sorts the particles by grid column (ColumnOrder), keeping the stencils in that order, so that interpolation and
 * spreading walk the grid and the stencils in order; the loops themselves are CouplingLoops', chosen once for
 * the kernel and grid (CouplingPath). With a Parallel of several threads, interpolation runs over particles, and
 * each spreading thread owns a block of x rows and adds to it the shares of every particle that reaches it, in
 * column order: each face gets the same sum in the same order as without threads, so the results do not depend
 * on the number of threads, bit for bit.
 */
class KernelCoupling {
public:
    KernelCoupling(const ChannelGrid& grid, const PeskinKernel& kernel, const Parallel& parallel = Parallel::serial());
    const ChannelGrid& grid() const { return grid_; }
    const PeskinKernel& kernel() const { return kernel_; }

    /**
     * Weights for particles at these positions (z strictly inside the channel; x, y taken periodically). Throws
     * Error, and leaves no particle located, for a non-finite x or y or a z beyond h/4 outside the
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
    /**
     * The two in column order by slabs of x rows (the team's Slabs, one per spreading thread), for a product run as
     * one forMembers region: spreadSlabInColumnOrder(s) writes the rows of slab s only, adding the shares of every
     * particle that reaches them in column order (with Overwrite, clearing them first), so the slabs together give
     * spreadInColumnOrder's field bit for bit; interpolateRanksInColumnOrder writes out[n] (out already sized) for the
     * ranks [begin, end), any share of them. Neither is timed: the caller adds its own time with addSeconds, once for
     * all members.
     */
    std::size_t numSlabs() const { return columns_.numOwners(); }
    void spreadSlabInColumnOrder(std::size_t s, const std::vector<OpenMM::Vec3>& force, FaceField& f, Accumulate mode) const;
    void interpolateRanksInColumnOrder(const FaceField& u, std::size_t begin, std::size_t end, std::vector<OpenMM::Vec3>& out) const;
    void addSeconds(double seconds) const { seconds_ += seconds; }
    /** The particles by column: columnOrder()[n] is the particle of rank n (set by locate). */
    const std::vector<int>& columnOrder() const { return columns_.order(); }
    /** sum_f w_pf^2 for particle p and component c: the diagonal of Gamma Gamma^T (without the projection). */
    double sumSquaredWeights(int p, int c) const;
    /** Wall-clock seconds spent in locate, interpolate and spread so far (for the step profile). */
    double seconds() const { return seconds_; }

private:
    // out[order[n]] (or out[n] without order) = Gamma u at the particle of rank n.
    void gather(const FaceField& u, const int* order, OpenMM::Vec3* out) const;
    // f += Lambda F with F of rank n at force[order[n]] (or force[n] without order).
    void scatter(const OpenMM::Vec3* force, const int* order, FaceField& f, Accumulate mode) const;
    // The same on the rows of owner t only.
    void scatterOwner(std::size_t t, const OpenMM::Vec3* force, const int* order, FaceField& f, Accumulate mode) const;

    ChannelGrid grid_;
    PeskinKernel kernel_;
    const Parallel& parallel_;
    StencilBuilder builder_;
    CouplingPath path_;
    ColumnOrder columns_;
    std::vector<ParticleStencil> located_;   // by particle index, as locate computes them
    std::vector<ParticleStencil> stencils_;  // in column order: stencils_[n] belongs to particle columnOrder()[n]
    mutable std::vector<OpenMM::Vec3> inColumnOrder_;  // with threads: interpolated values in that order
    std::vector<OpenMM::Vec3> squaredWeightSums_;  // sumSquaredWeights by particle and component
    mutable double seconds_ = 0.0;
};

} // namespace SELM

#endif
