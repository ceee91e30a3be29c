#ifndef SELM_SLIP_RESPONSE_H_
#define SELM_SLIP_RESPONSE_H_

#include "selm/KernelCoupling.h"
#include "selm/PressureProjection.h"
#include <vector>

namespace SELM {

/**
 * The operator W = M^-1 + (rho h^3)^-1 Gamma P Gamma^T = M^-1 + rho^-1 Gamma P Lambda (3N x 3N, SPD).
 * An impulse dp on the particles, with its equal and opposite share -P Lambda dp given to the fluid,
 * changes the slip r = v - Gamma u by exactly W dp. Products cost one spread, one projection and one
 * interpolation; nothing 3N x 3N is ever formed.
 */
class SlipResponse {
public:
    SlipResponse(const KernelCoupling& coupling, PressureProjection& projection, double fluidDensity);
    /**
     * out = W q. If fluidShare is given it receives P Lambda q, the (projected) force density that the
     * impulse q takes out of the fluid: the fluid velocity changes by -fluidShare / rho.
     */
    void apply(const std::vector<double>& inverseMass, const std::vector<OpenMM::Vec3>& q, std::vector<OpenMM::Vec3>& out, FaceField& fluidShare);
    /** The same with inverseMass, q and out indexed by rank in the coupling's column order. */
    void applyInColumnOrder(const std::vector<double>& inverseMass, const std::vector<OpenMM::Vec3>& q, std::vector<OpenMM::Vec3>& out,
                            FaceField& fluidShare);

private:
    void product(const std::vector<double>& inverseMass, const std::vector<OpenMM::Vec3>& q, std::vector<OpenMM::Vec3>& out, FaceField& fluidShare,
                 bool inColumnOrder);
    void productOnMembers(const std::vector<double>& inverseMass, const std::vector<OpenMM::Vec3>& q, std::vector<OpenMM::Vec3>& out,
                          FaceField& fluidShare);
    const KernelCoupling& coupling_;
    PressureProjection& projection_;
    double inverseDensity_;
    std::vector<OpenMM::Vec3> interpolated_;
    FaceField scratch_;
};

} // namespace SELM

#endif
