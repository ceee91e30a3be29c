#ifndef SELM_KERNEL_COUPLING_H_
#define SELM_KERNEL_COUPLING_H_

#include "selm/GridFields.h"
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
 * locate() computes the weights once per configuration; interpolate and spread reuse them.
 */
class KernelCoupling {
public:
    KernelCoupling(const ChannelGrid& grid, const PeskinKernel& kernel);
    const ChannelGrid& grid() const { return grid_; }
    const PeskinKernel& kernel() const { return kernel_; }

    /** Weights for particles at these positions (z strictly inside the channel; x, y taken periodically). */
    void locate(const std::vector<OpenMM::Vec3>& positions);
    std::size_t numParticles() const { return stencils_.size(); }

    /** out_p = Gamma u at particle p. */
    void interpolate(const FaceField& u, std::vector<OpenMM::Vec3>& out) const;
    /** f += Lambda F. */
    void spread(const std::vector<OpenMM::Vec3>& force, FaceField& f) const;
    /** sum_f w_pf^2 for particle p and component c: the diagonal of Gamma Gamma^T (without the projection). */
    double sumSquaredWeights(int p, int c) const;

private:
    struct ComponentStencil {
        int i[PeskinKernel::MaxWidth], j[PeskinKernel::MaxWidth], k[PeskinKernel::MaxWidth];
        double wx[PeskinKernel::MaxWidth], wy[PeskinKernel::MaxWidth], wz[PeskinKernel::MaxWidth];
        int numZ;
    };
    struct ParticleStencil {
        ComponentStencil comp[3];
    };
    void build(const OpenMM::Vec3& r, int c, ComponentStencil& s) const;

    ChannelGrid grid_;
    PeskinKernel kernel_;
    std::vector<ParticleStencil> stencils_;
};

} // namespace SELM

#endif
