#include "selm/CoupledParticles.h"
#include "selm/Error.h"
#include <cmath>
#include <sstream>

namespace SELM {

CoupledParticles::CoupledParticles(const std::vector<double>& masses) {
    for (std::size_t i = 0; i < masses.size(); i++) {
        if (masses[i] < 0.0 || !std::isfinite(masses[i])) {
            std::ostringstream m;
            m << "particle " << i << " has mass " << masses[i] << " Da; masses must be >= 0 (0 marks a fixed particle)";
            throw Error(m.str());
        }
        if (masses[i] > 0.0) {
            index.push_back((int) i);
            mass.push_back(masses[i]);
            inverseMass.push_back(1.0 / masses[i]);
        }
    }
}

double CoupledParticles::kineticEnergy(const std::vector<OpenMM::Vec3>& velocities) const {
    double sum = 0.0;
    for (std::size_t p = 0; p < index.size(); p++)
        sum += 0.5 * mass[p] * velocities[index[p]].dot(velocities[index[p]]);
    return sum;
}

} // namespace SELM
