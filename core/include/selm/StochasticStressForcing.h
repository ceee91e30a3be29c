#ifndef SELM_STOCHASTIC_STRESS_FORCING_H_
#define SELM_STOCHASTIC_STRESS_FORCING_H_

#include "selm/ThermalForcing.h"

namespace SELM {

/**
 * The O(N) generator: independent random stresses on the staggered stress locations and their discrete
 * divergence. For each velocity component the face Laplacian is a sum over directions of
 * -G_d^T G_d, with G_d the one-sided difference from that component's faces to the stress points
 * between them, so g = sum_d G_d^T xi_d has covariance exactly -Lf:
 *   x, y: periodic differences, one stress per face;
 *   z for u, v: Nz+1 stress levels, the two on the walls weighted sqrt(2) (the odd reflection makes the
 *     wall difference 2 u/h while the wall row of Lf only has 3 = 2 + 1 on its diagonal);
 *   z for w: Nz stress levels at the cell centres, w = 0 on the wall faces.
 */
class StochasticStressForcing : public ThermalForcing {
public:
    explicit StochasticStressForcing(const ChannelGrid& grid);
    std::size_t numNormals() const override { return numNormals_; }
    void generate(const double* normals, double scale, FaceField& g) override;

private:
    ChannelGrid grid_;
    std::size_t numNormals_;
};

} // namespace SELM

#endif
