#include "selm/ChannelFlow.h"
#include "selm/Error.h"
#include <cmath>
#include <sstream>

namespace SELM {

std::vector<double> ChannelFlow::forcingColumn(const ChannelGrid& g, double viscosity) const {
    const int nz = g.nz;
    const double wall = 2.0 * viscosity / (g.h * g.h);
    std::vector<double> column(2 * (std::size_t) nz);
    for (int c = 0; c < 2; c++) {
        for (int k = 0; k < nz; k++)
            column[c * nz + k] = bodyForce[c];
        column[c * nz] += wall * lowerWall[c];
        column[c * nz + nz - 1] += wall * upperWall[c];
    }
    return column;
}

void ChannelFlow::validate() const {
    const struct {
        const char* name;
        const std::array<double, 2>& value;
        const char* unit;
    } entries[] = {{"fluidBodyForce", bodyForce, "kJ/mol/nm^4"}, {"lowerWallVelocity", lowerWall, "nm/ps"}, {"upperWallVelocity", upperWall, "nm/ps"}};
    for (const auto& e : entries)
        for (int c = 0; c < 2; c++)
            if (!std::isfinite(e.value[c])) {
                std::ostringstream m;
                m << e.name << " = (" << e.value[0] << ", " << e.value[1] << ", 0) " << e.unit << " is not allowed; its " << "xy"[c]
                  << " component must be a finite number";
                throw Error(m.str());
            }
}

} // namespace SELM
