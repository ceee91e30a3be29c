#ifndef SELM_CONJUGATE_GRADIENTS_H_
#define SELM_CONJUGATE_GRADIENTS_H_

#include "selm/portable/ConjugateGradientRule.h"
#include <array>
#include <cmath>
#include <string>

namespace SELM {

/** How a conjugate-gradient solve ended. */
struct ConjugateGradientResult {
    /** Pending: a device enqueued the iterations; the step's end reports how they ended. */
    enum class Status { Converged = SELM_CG_CONVERGED, NotFinite = SELM_CG_NOT_FINITE, NotConverged = SELM_CG_NOT_CONVERGED, Pending };
    Status status;
    int iterations;       ///< 0 when b = 0 (then x = 0)
    double residualNorm;  ///< |r| at the end
    double rhsNorm;       ///< |b|
};

/**
 * Preconditioned conjugate gradients for A x = b (A symmetric positive definite, preconditioner M) on the host's
 * vectors (ImpulseSolver); its decisions (selmConjugateGradientStatus) are shared with the device backend, which
 * runs the same passes as fused kernels and takes the decisions on the device. The Space holds x, the residual r,
 * z = M^-1 r, the direction d and q = A d, and supplies the iteration's passes over them, each fused with the dot
 * products it needs (which must come out the same for any number of threads, for bit-identical runs):
 *   std::array<double, 2> start()             x = 0, r = b, z = M^-1 r, d = z; returns {r.z, b.b} (when b.b is 0
 *                                             it may return at once: the iteration does not start)
 *   double applyOperator()                    q = A d; returns d.q
 *   std::array<double, 2> advance(alpha)      x += alpha d, r -= alpha q, z = M^-1 r; returns {r.r, r.z}
 *   void newDirection(beta)                   d = z + beta d
 * It stops when |r| <= tolerance |b|, when |r| is not finite, or after maxIterations; for b = 0 it returns
 * converged after 0 iterations. The caller reports a failure (conjugateGradientFailure).
 */
template <class Space>
ConjugateGradientResult conjugateGradients(Space& space, double tolerance, int maxIterations) {
    using Status = ConjugateGradientResult::Status;
    const std::array<double, 2> started = space.start();
    const double rhsNorm = std::sqrt(started[1]);
    if (rhsNorm == 0.0)
        return {Status::Converged, 0, 0.0, rhsNorm};
    double rz = started[0];
    for (int iteration = 1;; iteration++) {
        const double curvature = space.applyOperator();
        const double alpha = rz / curvature;
        const std::array<double, 2> norms = space.advance(alpha);
        const double residualNorm = std::sqrt(norms[0]);
        const int status = selmConjugateGradientStatus(residualNorm, rhsNorm, tolerance, iteration, maxIterations);
        if (status != SELM_CG_RUNNING)
            return {static_cast<Status>(status), iteration, residualNorm, rhsNorm};
        const double beta = norms[1] / rz;
        rz = norms[1];
        space.newDirection(beta);
    }
}

/**
 * What a failed solve of the drag exchange says (a non-finite residual, or no convergence in maxIterations), on
 * every platform.
 */
std::string conjugateGradientFailure(const ConjugateGradientResult& result, double tolerance);

} // namespace SELM

#endif
