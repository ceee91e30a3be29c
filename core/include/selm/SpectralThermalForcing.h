#ifndef SELM_SPECTRAL_THERMAL_FORCING_H_
#define SELM_SPECTRAL_THERMAL_FORCING_H_

#include "selm/ThermalForcing.h"

namespace SELM {

/**
 * The paper's generator (Sec. 3.3) of the thermal forcing, "spectral": Lf is diagonal in the basis DFT(x) DFT(y) DST-II(z) for u, v and
 * DFT(x) DFT(y) DST-I(z) for w, so g = F^H S^T sqrt(Lambda) eta with eta a complex Gaussian that is
 * Hermitian-symmetric (eta_{-k} = conj eta_k, Eqs. 57-59: real and imaginary parts independent with
 * variance 1/2, self-conjugate modes real with variance 1). Exactly numNormals() = number of faces real
 * normals are consumed, so the generator is a square linear map of them (tests multiply it out).
 */
class SpectralThermalForcing : public ThermalForcing {
public:
    explicit SpectralThermalForcing(const ChannelTransforms& transforms);
    std::size_t numNormals() const override { return transforms_.grid().numFaces(); }
    void generate(const double* normals, double scale, FaceField& g) override;
    /** Straight into the mode space: the z synthesis of the Hermitian coefficients, no xy transform at all. */
    bool generatesModes() const override { return true; }
    void addModes(const double* normals, double scale, SpectralArray* spectra) override;
    /**
     * Where a mode's coefficients come from: the normals from `first` on (one per level for a real mode, a pair per
     * level otherwise), scaled by the amplitudes of mode `source` (itself, or for the conjugate half of a
     * self-conjugate plane, the mode whose conjugate it is).
     */
    enum class ModeKind { Real = 0, Pair = 1, Conjugate = 2 };
    struct ModeNormals {
        int source, first;
        ModeKind kind;
    };
    /** For component c, by mode (kx (Ny/2+1) + ky): the normals of its coefficients (normals of u, then v, then w). */
    static std::vector<ModeNormals> normalLayout(const ChannelGrid& grid, int c);
    /** sqrt(symbol) times the transforms' normalisations for component c, by (mode, level). */
    static GridArray amplitudes(const ChannelGrid& grid, int c);

private:
    /** spectrum_ for component c <- the c2r input of g's xy synthesis, level by level (sine coefficients along z). */
    void fillCoefficients(int c, const double* normals, double scale);
    const ChannelTransforms& transforms_;
    std::array<std::vector<ModeNormals>, 3> layout_;
    std::array<GridArray, 3> amplitude_;  // sqrt(symbol) and transform normalisations, per (mode, level)
    SpectralArray spectrum_[2];           // column lengths Nz and Nz-1
    GridArray splitModes_[2];             // the same, split into real and imaginary columns for the z synthesis
};

} // namespace SELM

#endif
