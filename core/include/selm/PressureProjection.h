#ifndef SELM_PRESSURE_PROJECTION_H_
#define SELM_PRESSURE_PROJECTION_H_

#include "selm/BandedLDLT.h"
#include "selm/ChannelTransforms.h"
#include "selm/GridFields.h"
#include "selm/Parallel.h"

namespace SELM {

/**
 * The exact discrete projection P = I - G Lc^+ D of Eq. (28) onto discretely divergence-free fields.
 * Lc = D G splits by the DFT in x, y into one tridiagonal Neumann problem in z per horizontal mode (Eq. 34 is
 * its diagonalisation by the DCT-II): kappa^2 + T, SPD except for the mean mode, whose only null vector is the
 * constant pressure (pinned at the first level, then the mean removed). Each mode is solved with its LDL^T
 * factor, made once: O(Nz) a mode, where the DCT pair costs O(Nz log Nz) and more in practice.
 * P is symmetric and idempotent to round-off.
 */
class PressureProjection {
public:
    explicit PressureProjection(const ChannelTransforms& transforms, const Parallel& parallel = Parallel::serial());
    /** u <- P u. */
    void project(FaceField& u);
    /**
     * The same as one member's part of forMembers (every member calls it, with its Member): the divergence, the y pass
     * of the transforms and, after the inverse, the gradient on the member's slabs of x rows, the x pass, the mode
     * solves and the inverse x pass on its blocks of ky, with a barrier wherever a member reads what another wrote; the last barrier is after
     * the gradient, so that u is the projected field everywhere when it returns. u's rows of the member's slabs, and
     * the row after each, must be written before it is called (a barrier after the writes).
     */
    void project(FaceField& u, const Parallel::Member& member);
    /** Whether project(u) runs as one forMembers region (a team of several threads): then project(u, member) pays. */
    bool runsOnMembers() const { return transforms_.hasSlabTransforms(); }
    /** The pressure with Lc p = rhs, mean zero, in place of rhs (which must have zero mean). */
    void solvePoisson(CellField& rhsInPressureOut);
    /**
     * Each horizontal mode's factor of Nx Ny (kappa^2 + T) (the transforms' normalisation folded in, so a solve returns
     * the normalised pressure), the mean mode pinned at its first level.
     */
    static std::vector<BandedLDLT> modeFactors(const ChannelGrid& grid);

private:
    static constexpr int Lanes = 4;  // modes solved side by side
    /** p <- (-Lc)^+ rhs, the positive operator's solve (the projection's sign is folded into its gradient). */
    void solveNegatedPoisson(CellField& rhsInPressureOut);
    /** The solves of the modes [first, last) in place in spectrum_, Lanes side by side where they are consecutive. */
    void solveModes(std::size_t first, std::size_t last);
    /** The solves of the modes (kx, ky), every kx, in the slab passes' spectrum (ChannelTransforms::slabModeOffset). */
    void solveSlabModes(int ky);
    /** The mean mode's solution made mean-free (the pressure is defined up to a constant; it starts both spectra). */
    void removeMeanPressure();

    const ChannelTransforms& transforms_;
    const Parallel& parallel_;
    std::vector<BandedLDLT> modes_;  // per horizontal mode: Nx Ny (kappa^2 + T), the mean mode pinned
    CellField pressure_;
    SpectralArray spectrum_;
};

} // namespace SELM

#endif
