#include "selm/ChannelParameters.h"
#include "selm/Error.h"
#include <cmath>
#include <sstream>
#include <SimTKOpenMMRealType.h>

namespace SELM {

double ChannelParameters::kT() const { return BOLTZ * temperature; }

namespace ParameterChecks {

void positive(const std::string& name, double value, const std::string& unit) {
    if (!(value > 0.0) || !std::isfinite(value)) {
        std::ostringstream m;
        m << name << " = " << value << " " << unit << " is not allowed; it must be a finite number > 0";
        throw Error(m.str());
    }
}

void nonNegative(const std::string& name, double value, const std::string& unit) {
    if (!(value >= 0.0) || !std::isfinite(value)) {
        std::ostringstream m;
        m << name << " = " << value << " " << unit << " is not allowed; it must be a finite number >= 0";
        throw Error(m.str());
    }
}

void gridSize(int nx, int ny, int nz, int minXY) {
    if (nx < minXY || ny < minXY || nz < 2) {
        std::ostringstream m;
        m << "gridSize = (" << nx << ", " << ny << ", " << nz << ") is not allowed; it needs Nx >= " << minXY
          << " and Ny >= " << minXY << " (at least the kernel's support, so that no kernel wraps onto itself) and Nz >= 2 (one interior w level)";
        throw Error(m.str());
    }
}

} // namespace ParameterChecks

void ChannelParameters::validate() const {
    ParameterChecks::gridSize(grid.nx, grid.ny, grid.nz, PeskinKernel(kernel).width());
    ParameterChecks::positive("gridSpacing", grid.h, "nm");
    ParameterChecks::positive("stepSize", timeStep, "ps");
    ParameterChecks::nonNegative("temperature", temperature, "K");
    ParameterChecks::positive("fluidDensity", fluidDensity, "Da/nm^3");
    ParameterChecks::positive("fluidViscosity", fluidViscosity, "Da/(nm ps)");
    ParameterChecks::positive("drag", drag, "Da/ps");
    if (!(exchangeTolerance > 0.0 && exchangeTolerance < 1.0)) {
        std::ostringstream m;
        m << "exchangeTolerance = " << exchangeTolerance << " is not allowed; it must lie in (0, 1)";
        throw Error(m.str());
    }
}

} // namespace SELM
