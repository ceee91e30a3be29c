#ifndef SELM_CHANNEL_PARAMETERS_H_
#define SELM_CHANNEL_PARAMETERS_H_

#include "selm/ChannelFlow.h"
#include "selm/ChannelGrid.h"
#include "selm/PeskinKernel.h"
#include "selm/ThermalForcing.h"
#include <string>
#include <vector>

namespace SELM {

/** How the fluid is advanced over one step (after the drag exchange); names and descriptions in SchemeNames.cpp. */
enum class FluidSchemeType {
    CrankNicolsonStokes,  ///< "crank-nicolson": exact per-mode Stokes solve; equilibrium covariance exact and stable at every dt
    EulerMaruyama,        ///< "euler-maruyama": the paper's explicit step with projection; stable for nu dt/h^2 <= 1/6
    SteadyStokes          ///< "steady-stokes": quasi-steady (overdamped) fluid; particles move with it (Brownian dynamics)
};

/** How the drag, the particle noise and its fluid share are exchanged over one step. */
enum class ExchangeSchemeType {
    Midpoint,       ///< "midpoint": implicit midpoint (Crank-Nicolson); equilibrium-exact and stable for any drag, exact steady drift
    BackwardEuler,  ///< "backward-euler": L-stable and equilibrium-exact for any drag; damps the slip in one step
    Explicit        ///< "explicit": the paper's Euler-Maruyama; stable for drag*dt*lambda_max(W) < 2
};

/**
 * Every physical and numerical parameter of the channel method, in OpenMM units (nm, ps, Da, K).
 * Defaults are water at room temperature; grid, step and drag have no sensible default and must be set.
 */
struct ChannelParameters {
    ChannelGrid grid;                                           ///< Nx x Ny x Nz cells of spacing h (nm)
    double timeStep = 0.0;                                      ///< dt (ps)
    double temperature = 298.15;                                ///< T (K)
    double fluidDensity = 602.2;                                ///< rho (Da/nm^3): water, 1000 kg/m^3
    double fluidViscosity = 602.2;                              ///< mu (Da/(nm ps)): water, 1 mPa s
    double drag = 0.0;                                          ///< Upsilon (Da/ps) of every coupled particle without one of its own
    std::vector<double> particleDrags;                          ///< by particle of the System, its own Upsilon_i (Da/ps), 0: `drag`; may end early
    FluidSchemeType fluidScheme = FluidSchemeType::CrankNicolsonStokes;
    ExchangeSchemeType exchangeScheme = ExchangeSchemeType::Midpoint;
    double exchangeTolerance = 1e-6;                            ///< relative residual of the implicit exchange solve (|dp - dp*| <= tol |b|)
    PeskinKernel::Type kernel = PeskinKernel::Type::FourPoint;
    ThermalForcingType thermalForcing = ThermalForcingType::Spectral;
    ChannelFlow flow;                                           ///< the body force and the walls' velocities (none: at rest)

    bool operator==(const ChannelParameters& o) const {
        return grid == o.grid && timeStep == o.timeStep && temperature == o.temperature && fluidDensity == o.fluidDensity &&
               fluidViscosity == o.fluidViscosity && drag == o.drag && fluidScheme == o.fluidScheme && exchangeScheme == o.exchangeScheme &&
               exchangeTolerance == o.exchangeTolerance && kernel == o.kernel && thermalForcing == o.thermalForcing && flow == o.flow &&
               particleDrags == o.particleDrags;
    }
    /** Upsilon_i of particle i of the System (Da/ps): its own, or `drag`. */
    double dragOf(std::size_t i) const { return i < particleDrags.size() && particleDrags[i] != 0.0 ? particleDrags[i] : drag; }
    /** kT in kJ/mol (= Da nm^2/ps^2). */
    double kT() const;
    /**
     * sqrt(2 kT mu / (h^3 dt)): the fluid's thermal forcing of one step has covariance its square times -Lf (Eq. 46);
     * 0 at zero temperature, where there is no forcing.
     */
    double thermalForcingScale() const;
    /** Kinematic viscosity nu = mu / rho (nm^2/ps). */
    double kinematicViscosity() const { return fluidViscosity / fluidDensity; }
    /** Throws Error naming the first parameter out of range, its value and the allowed range. */
    void validate() const;
};

/** Checks shared by the integrator's setters and validate(); each throws Error with name, value, unit and range. */
namespace ParameterChecks {
void positive(const std::string& name, double value, const std::string& unit);
void nonNegative(const std::string& name, double value, const std::string& unit);
/** Nx, Ny at least minXY (the kernel's support, 4 for the 4-point kernel), Nz >= 2, and at most INT_MAX faces. */
void gridSize(int nx, int ny, int nz, int minXY = 4);
/**
 * h in [MinGridSpacing, MaxGridSpacing] nm: a femtometre to a millimetre, beyond any use of a fluid continuum at
 * molecular scales, and a range in which h^3, 1/h^4 and the solvers' other powers of h stay normal doubles (within
 * 1e-24 to 1e24); validate() checks their products with the other parameters too.
 */
void gridSpacing(double h);
constexpr double MinGridSpacing = 1e-6, MaxGridSpacing = 1e6;
/**
 * Memory of the dynamics on a grid, estimated from the fields it allocates: about 45 doubles per cell (the fluid and
 * its work fields, the forcing normals, the transforms' buffers and the per-mode solvers; measured as the growth of
 * a process's resident memory at Context creation for 64^3 cells on every fluid scheme, 336-360 bytes per cell).
 */
constexpr double BytesPerCell = 360.0;
double estimatedBytes(const ChannelGrid& g);
/** Throws, naming gridSize, the estimate and the limit, when estimatedBytes exceeds what this process may use. */
void gridMemory(const ChannelGrid& g);
/** Every particle whose drag is set (particleDrags) is one of the System's numParticles, naming the first that is not. */
void particleDragIndices(const std::vector<double>& particleDrags, std::size_t numParticles);
} // namespace ParameterChecks

} // namespace SELM

#endif
