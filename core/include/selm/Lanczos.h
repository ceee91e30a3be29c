#ifndef SELM_LANCZOS_H_
#define SELM_LANCZOS_H_

#include <Eigen/Dense>
#include <functional>
#include <openmm/Vec3.h>
#include <vector>

namespace SELM {

/** out = A q for a symmetric operator A on particle vectors (3 components per particle). */
using ParticleOperator = std::function<void(const std::vector<OpenMM::Vec3>& q, std::vector<OpenMM::Vec3>& out)>;

/**
 * Ritz values (ascending) of A from at most `steps` Lanczos steps with full reorthogonalisation, started from
 * `start` (any non-zero vector). A few dozen products give the extreme eigenvalues to high accuracy; the
 * iteration stops early when the Krylov space is exhausted.
 */
Eigen::VectorXd lanczosRitzValues(const ParticleOperator& apply, std::vector<OpenMM::Vec3> start, int steps);

/** The largest Ritz value of A on n particles from a fixed start vector (the same on every platform); 0 for n = 0. */
double lanczosLargestEigenvalue(const ParticleOperator& apply, std::size_t n, int steps = 40);

} // namespace SELM

#endif
