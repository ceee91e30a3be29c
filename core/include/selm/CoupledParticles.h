#ifndef SELM_COUPLED_PARTICLES_H_
#define SELM_COUPLED_PARTICLES_H_

#include <openmm/Vec3.h>
#include <vector>

namespace SELM {

/**
 * The particles of the System that exchange momentum with the fluid: those of mass > 0 (a particle of mass 0 is
 * fixed, neither coupled nor moved). The schemes' per-particle arrays run over these, p = 0 .. size()-1, and
 * index[p] is the particle's index in the System.
 */
struct CoupledParticles {
    /** Throws Error for a negative or non-finite mass (Da). */
    explicit CoupledParticles(const std::vector<double>& masses);
    std::size_t size() const { return index.size(); }
    bool empty() const { return index.empty(); }
    /** sum over coupled particles of m v^2 / 2 (kJ/mol), for velocities of every particle of the System. */
    double kineticEnergy(const std::vector<OpenMM::Vec3>& velocities) const;

    std::vector<int> index;
    std::vector<double> mass, inverseMass;
};

} // namespace SELM

#endif
