#ifndef SELM_PRESSURE_PROJECTION_H_
#define SELM_PRESSURE_PROJECTION_H_

#include "selm/ChannelTransforms.h"
#include "selm/GridFields.h"
#include "selm/Parallel.h"

namespace SELM {

/**
 * The exact discrete projection P = I - G Lc^+ D of Eq. (28) onto discretely divergence-free fields.
 * Lc = D G is diagonalised by the DFT in x, y and the DCT-II in z (Neumann walls, Eq. 34), so Lc^+ is
 * a division in that basis; the constant pressure (the only null mode) is dropped. P is symmetric and
 * idempotent to round-off.
 */
class PressureProjection {
public:
    explicit PressureProjection(const ChannelTransforms& transforms, const Parallel& parallel = Parallel::serial());
    /** u <- P u. */
    void project(FaceField& u);
    /** The pressure with Lc p = rhs, mean zero, in place of rhs (which must have zero mean). */
    void solvePoisson(CellField& rhsInPressureOut);

private:
    const ChannelTransforms& transforms_;
    const Parallel& parallel_;
    GridArray inverseSymbol_;  // 1/(Lc symbol * transform normalisation), per (mode, level)
    CellField pressure_;
    SpectralArray spectrum_;
};

} // namespace SELM

#endif
