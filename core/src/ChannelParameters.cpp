#include "selm/ChannelParameters.h"
#include "selm/Error.h"
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <unistd.h>
#include <SimTKOpenMMRealType.h>

namespace SELM {

double ChannelParameters::kT() const { return BOLTZ * temperature; }

double ChannelParameters::thermalForcingScale() const {
    const double kTValue = kT();
    return kTValue == 0.0 ? 0.0 : std::sqrt(2.0 * kTValue * fluidViscosity / (grid.cellVolume() * timeStep));
}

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

namespace {
std::string gigabytes(double bytes) {
    std::ostringstream m;
    m << std::setprecision(3) << bytes / 1e9 << " GB";
    return m.str();
}

// What the machine lets this process have: its physical memory, or less under a cgroup (v2) memory limit.
double memoryLimitBytes() {
    double limit = (double) sysconf(_SC_PHYS_PAGES) * (double) sysconf(_SC_PAGESIZE);
    std::ifstream cgroup("/proc/self/cgroup");
    std::string line;
    while (std::getline(cgroup, line))
        if (line.compare(0, 3, "0::") == 0) {
            std::ifstream max("/sys/fs/cgroup" + line.substr(3) + "/memory.max");
            double bytes;
            if (max >> bytes && bytes > 0.0)
                limit = std::min(limit, bytes);  // "max" (no limit) does not parse as a number
        }
    return limit;
}
} // namespace

double estimatedBytes(const ChannelGrid& g) { return BytesPerCell * (double) g.nx * (double) g.ny * (double) g.nz; }

void gridSize(int nx, int ny, int nz, int minXY) {
    if (nx < minXY || ny < minXY || nz < 2) {
        std::ostringstream m;
        m << "gridSize = (" << nx << ", " << ny << ", " << nz << ") is not allowed; it needs Nx >= " << minXY
          << " and Ny >= " << minXY << " (at least the kernel's support, so that no kernel wraps onto itself) and Nz >= 2 (one interior w level)";
        throw Error(m.str());
    }
    // Counted in double: the product of three ints can overflow even std::size_t.
    const double faces = (double) nx * ny * (3.0 * nz - 1.0);
    if (faces > (double) std::numeric_limits<int>::max()) {
        std::ostringstream m;
        m << "gridSize = (" << nx << ", " << ny << ", " << nz << ") is not allowed: its " << faces
          << " faces (estimated memory " << gigabytes(estimatedBytes(ChannelGrid(nx, ny, nz, 1.0))) << ") exceed the limit of "
          << std::numeric_limits<int>::max() << " faces (FFTW's plan interface counts the transformed values in int)";
        throw Error(m.str());
    }
}

void gridMemory(const ChannelGrid& g) {
    const double bytes = estimatedBytes(g), limit = memoryLimitBytes();
    if (bytes > limit) {
        std::ostringstream m;
        m << "gridSize = (" << g.nx << ", " << g.ny << ", " << g.nz << ") needs an estimated " << gigabytes(bytes) << " ("
          << BytesPerCell << " bytes per cell), more than the " << gigabytes(limit)
          << " of memory this process may use (physical memory or its cgroup limit); use a smaller grid";
        throw Error(m.str());
    }
}

void gridSpacing(double h) {
    if (!(h >= MinGridSpacing && h <= MaxGridSpacing)) {
        std::ostringstream m;
        m << "gridSpacing = " << h << " nm is not allowed; it must lie in [" << MinGridSpacing << ", " << MaxGridSpacing
          << "] nm (a femtometre to a millimetre)";
        throw Error(m.str());
    }
}

void particleDragIndices(const std::vector<double>& particleDrags, std::size_t numParticles) {
    for (std::size_t i = numParticles; i < particleDrags.size(); i++)
        if (particleDrags[i] != 0.0) {
            std::ostringstream m;
            m << "setParticleDrag: particle index " << i << " is out of range; the System has " << numParticles << " particles (indices 0 to "
              << (long long) numParticles - 1 << ")";
            throw Error(m.str());
        }
}

} // namespace ParameterChecks

void ChannelParameters::validate() const {
    ParameterChecks::gridSize(grid.nx, grid.ny, grid.nz, PeskinKernel(kernel).width());
    ParameterChecks::gridSpacing(grid.h);
    ParameterChecks::positive("stepSize", timeStep, "ps");
    ParameterChecks::nonNegative("temperature", temperature, "K");
    ParameterChecks::positive("fluidDensity", fluidDensity, "Da/nm^3");
    ParameterChecks::positive("fluidViscosity", fluidViscosity, "Da/(nm ps)");
    ParameterChecks::positive("drag", drag, "Da/ps");
    for (std::size_t i = 0; i < particleDrags.size(); i++)
        if (particleDrags[i] != 0.0)
            ParameterChecks::positive("particleDrag(" + std::to_string(i) + ")", particleDrags[i], "Da/ps");
    if (!(exchangeTolerance > 0.0 && exchangeTolerance < 1.0)) {
        std::ostringstream m;
        m << "exchangeTolerance = " << exchangeTolerance << " is not allowed; it must lie in (0, 1)";
        throw Error(m.str());
    }
    flow.validate();
    // Each parameter may be fine alone while a product that the solvers form is not a normal double (an overflow, an
    // underflow to zero or a denormal, which breaks the factorisations and the noise amplitudes).
    const double h = grid.h, cellMass = fluidDensity * h * h * h;
    const struct {
        const char* name;
        double value;
    } products[] = {{"fluidDensity*gridSpacing^3 (a cell's fluid mass)", cellMass},
                    {"1/(fluidDensity*gridSpacing^3)", 1.0 / cellMass},
                    {"fluidDensity/stepSize", fluidDensity / timeStep},
                    {"fluidViscosity/gridSpacing^2", fluidViscosity / (h * h)},
                    {"fluidViscosity/gridSpacing^4 (the steady Stokes band)", fluidViscosity / (h * h) / (h * h)},
                    {"nu*stepSize/gridSpacing^2 (nu = fluidViscosity/fluidDensity)", kinematicViscosity() * timeStep / (h * h)},
                    {"drag*stepSize/(fluidDensity*gridSpacing^3)", drag * timeStep / cellMass}};
    for (const auto& p : products)
        if (!std::isnormal(p.value)) {
            std::ostringstream m;
            m << "" << p.name << " = " << p.value << " is not a normal double (it must lie in [" << std::numeric_limits<double>::min()
              << ", " << std::numeric_limits<double>::max() << "]); gridSpacing = " << h << " nm, stepSize = " << timeStep
              << " ps, fluidDensity = " << fluidDensity << " Da/nm^3, fluidViscosity = " << fluidViscosity << " Da/(nm ps), drag = " << drag
              << " Da/ps are too far apart";
            throw Error(m.str());
        }
    for (std::size_t i = 0; i < particleDrags.size(); i++)
        if (particleDrags[i] != 0.0 && !std::isnormal(particleDrags[i] * timeStep / cellMass)) {
            std::ostringstream m;
            m << "particleDrag(" << i << ")*stepSize/(fluidDensity*gridSpacing^3) = " << particleDrags[i] * timeStep / cellMass
              << " is not a normal double (it must lie in [" << std::numeric_limits<double>::min() << ", " << std::numeric_limits<double>::max()
              << "]); particleDrag(" << i << ") = " << particleDrags[i] << " Da/ps, stepSize = " << timeStep << " ps, gridSpacing = " << h
              << " nm, fluidDensity = " << fluidDensity << " Da/nm^3 are too far apart";
            throw Error(m.str());
        }
}

} // namespace SELM
