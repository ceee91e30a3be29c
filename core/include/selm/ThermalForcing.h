#ifndef SELM_THERMAL_FORCING_H_
#define SELM_THERMAL_FORCING_H_

#include "selm/ChannelTransforms.h"
#include "selm/GridFields.h"

namespace SELM {

/**
 * The fluid's thermal forcing g_thm of Eq. (46): a Gaussian face field whose covariance is EXACTLY
 * scale^2 (-Lf), wall rows included. Used with scale^2 = 2 kT mu / (h^3 dt) it is the discrete
 * fluctuation-dissipation forcing of one time step.
 *
 * Generated as in Sec. 3.3: Lf is diagonal in the basis DFT(x) DFT(y) DST-II(z) for u, v and
 * DFT(x) DFT(y) DST-I(z) for w, so g = F^H S^T sqrt(Lambda) eta with eta a complex Gaussian that is
 * Hermitian-symmetric (eta_{-k} = conj eta_k, Eqs. 57-59: real and imaginary parts independent with
 * variance 1/2, self-conjugate modes real with variance 1). Exactly numNormals() = number of faces real
 * normals are consumed, so the generator is a square linear map of them (tests multiply it out).
 */
class ThermalForcing {
public:
    explicit ThermalForcing(const ChannelTransforms& transforms);
    std::size_t numNormals() const { return transforms_.grid().numFaces(); }
    /** g <- scale * H normals, with H H^T = -Lf. */
    void generate(const double* normals, double scale, FaceField& g);

private:
    const ChannelTransforms& transforms_;
    std::array<GridArray, 3> amplitude_;  // sqrt(symbol) and transform normalisations, per (mode, level)
    SpectralArray spectrum_[2];           // column lengths Nz and Nz-1
};

} // namespace SELM

#endif
