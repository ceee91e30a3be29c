#ifndef SELM_THERMAL_FORCING_H_
#define SELM_THERMAL_FORCING_H_

#include "selm/ChannelTransforms.h"
#include "selm/GridFields.h"
#include <memory>
#include <string>
#include <vector>

namespace SELM {

enum class ThermalForcingType {
    Spectral,         ///< "spectral": the paper's FFT / DST generator, one normal per face, O(N log N)
    StochasticStress  ///< "stochastic-stress": random stresses and the discrete divergence, about 3 normals per face, O(N)
};

/**
 * The fluid's thermal forcing g_thm of Eq. (46): a Gaussian face field whose covariance is EXACTLY
 * scale^2 (-Lf), wall rows included. With scale^2 = 2 kT mu / (h^3 dt) it is the discrete
 * fluctuation-dissipation forcing of one step. A generator is a linear map H of numNormals() standard
 * normals with H H^T = -Lf, which the tests multiply out.
 */
class ThermalForcing {
public:
    virtual ~ThermalForcing() = default;
    virtual std::size_t numNormals() const = 0;
    /** g <- scale * H normals. */
    virtual void generate(const double* normals, double scale, FaceField& g) = 0;
    /** Whether addModes is available: the generator can write g's xy spectra without forming g in real space. */
    virtual bool generatesModes() const { return false; }
    /**
     * spectra[c] += the xy spectra (unnormalised r2c of ChannelTransforms) of the same g, for solvers that work
     * mode by mode; only where generatesModes() (otherwise solvers add g in real space: transforming it here
     * would cost three extra xy transforms).
     */
    virtual void addModes(const double* normals, double scale, SpectralArray* spectra);

    static std::unique_ptr<ThermalForcing> create(ThermalForcingType type, const ChannelTransforms& transforms);
};

} // namespace SELM

#endif
