#ifndef OPENMM_SELM_CHANNEL_INTEGRATOR_H_
#define OPENMM_SELM_CHANNEL_INTEGRATOR_H_

#include "openmm/Integrator.h"
#include "openmm/Kernel.h"
#include "openmm/Vec3.h"
#include <map>
#include <string>
#include <vector>

namespace SELM {

/**
 * Fluctuating hydrodynamics of particles in a slit channel: the Stochastic Eulerian-Lagrangian Method of
 * Wang, Lei & Atzberger (2018). The particles of the System exchange momentum with an incompressible
 * fluctuating fluid on a staggered grid of Nx x Ny x Nz cells of spacing h, periodic in x and y with no-slip
 * walls at z = 0 and z = Nz*h, through a Stokes drag and a Peskin kernel. Every conservative force comes
 * from the System's Forces; the particle mass is the excess mass over the displaced fluid; a particle of
 * mass 0 is fixed and not coupled.
 *
 * The System's periodic box must be Nx*h by Ny*h in x and y; the channel is 0 < z < Nz*h (the box may be
 * taller so that nonbonded forces do not reach across the walls).
 *
 * Units are OpenMM's: nm, ps, Da, K. The defaults of the schemes are stable at any step and drag and keep the
 * Gibbs-Boltzmann distribution exactly: the fluid by Crank-Nicolson with an exact Stokes solve
 * ("crank-nicolson"), the drag by the implicit-midpoint exchange ("midpoint"). The paper's explicit schemes are
 * "euler-maruyama" and "explicit"; "steady-stokes" is the quasi-steady (overdamped) alternative.
 */
class SELMChannelIntegrator : public OpenMM::Integrator {
public:
    /**
     * @param stepSize       the step dt (ps)
     * @param temperature    T (K)
     * @param gridSize       (Nx, Ny, Nz), the number of cells along x, y, z
     * @param gridSpacing    h (nm)
     * @param fluidDensity   rho (Da/nm^3); water is 602.2
     * @param fluidViscosity mu (Da/(nm ps)); water is 602.2
     * @param drag           the Stokes drag Upsilon of every coupled particle (Da/ps)
     */
    SELMChannelIntegrator(double stepSize, double temperature, const std::vector<int>& gridSize, double gridSpacing, double fluidDensity,
                          double fluidViscosity, double drag);

    void setStepSize(double size) override;
    /** Temperature T (K). */
    double getTemperature() const { return temperature; }
    void setTemperature(double temperature);
    /** Number of cells (Nx, Ny, Nz). The grid cannot change once the integrator is bound to a Context. */
    std::vector<int> getGridSize() const { return gridSize; }
    void setGridSize(const std::vector<int>& gridSize);
    /** Grid spacing h (nm). */
    double getGridSpacing() const { return gridSpacing; }
    void setGridSpacing(double spacing);
    /** Fluid density rho (Da/nm^3). */
    double getFluidDensity() const { return fluidDensity; }
    void setFluidDensity(double density);
    /** Fluid (dynamic) viscosity mu (Da/(nm ps)). */
    double getFluidViscosity() const { return fluidViscosity; }
    void setFluidViscosity(double viscosity);
    /** Stokes drag Upsilon between each coupled particle and the fluid (Da/ps): the default of getParticleDrag. */
    double getDrag() const { return drag; }
    void setDrag(double drag);
    /**
     * A particle's own Stokes drag Upsilon_i (Da/ps), in place of getDrag() for it: a mixture of bead sizes. Every use
     * of the drag takes each particle's own: the exchange (X = diag(Upsilon_i dt)) and its noise, its stability
     * limit, and the steady probe (M F + F_i/Upsilon_i); "steady-stokes" has no drag (it is infinite for every
     * particle). index is the particle's index in the System (refused beyond it when bound to a Context, and at
     * Context creation); it may change between steps. Serialized and checkpointed (loading a checkpoint sets them).
     */
    void setParticleDrag(int index, double drag);
    /** Particle index's drag (Da/ps): its own (setParticleDrag), or getDrag(). */
    double getParticleDrag(int index) const;
    /** The particles that have a drag of their own, by index, and their drags (Da/ps). */
    const std::map<int, double>& getParticleDrags() const { return particleDrags; }
    /**
     * The fluid scheme: "crank-nicolson" (default), "euler-maruyama" (the paper's), or "steady-stokes" (quasi-steady:
     * no fluid or particle inertia, infinite drag; particles move with the steady Stokes flow, Brownian dynamics).
     */
    const std::string& getFluidScheme() const { return fluidScheme; }
    void setFluidScheme(const std::string& scheme);
    /** The drag exchange: "midpoint" (default), "backward-euler" or "explicit" (the paper's). */
    const std::string& getExchangeScheme() const { return exchangeScheme; }
    void setExchangeScheme(const std::string& scheme);
    /** The Peskin kernel: "peskin3", "peskin4" (default) or "peskin6". */
    const std::string& getKernel() const { return kernelName; }
    void setKernel(const std::string& kernel);
    /** The fluid's thermal forcing generator: "spectral" (default, FFT/DST) or "stochastic-stress" (O(N)); both exact. */
    const std::string& getThermalForcing() const { return thermalForcing; }
    void setThermalForcing(const std::string& generator);
    /**
     * Relative residual at which the implicit exchange's conjugate-gradient solve stops (default 1e-6). The matrix is
     * I + c W with W positive definite, so the impulse's error is at most this fraction of the step's drag-and-noise
     * impulse, however ill-conditioned the solve. With particles' own drags the same holds for S^-1 dp, S the diagonal
     * of sqrt(drag_i / largest drag_i), the symmetric form I + c S W S of the solve.
     */
    double getExchangeTolerance() const { return exchangeTolerance; }
    void setExchangeTolerance(double tolerance);
    /**
     * Whether the CPU platform runs a step's fluid step beside OpenMM's forces of the next step: "auto" (default: on
     * two threads, when the forces take long enough for it to pay), "never" or "always". The positions do not depend
     * on the fluid step, so the results are bit-identical either way. Read when a Context is created.
     */
    const std::string& getFluidStepOverlap() const { return fluidStepOverlap; }
    void setFluidStepOverlap(const std::string& overlap);
    /**
     * Whether FFTW's plans are chosen without timing them (default false). The CPU platform's timed plans are faster,
     * but the planner may pick other algorithms in another process, and the last bits of a trajectory then differ;
     * true gives the same bits in every process for the same seed and threads (the Reference platform's plans always
     * are deterministic). Read when a Context is created.
     */
    bool getDeterministicTransforms() const { return deterministicTransforms; }
    void setDeterministicTransforms(bool deterministic) { deterministicTransforms = deterministic; }
    /**
     * The names a setting takes, in the order of its table, and a line on each: setting is "fluidScheme",
     * "exchangeScheme", "kernel", "thermalForcing" or "fluidStepOverlap".
     */
    static std::vector<std::string> getSchemeNames(const std::string& setting);
    static std::string getSchemeDescription(const std::string& setting, const std::string& name);
    /**
     * A uniform force per volume on the fluid (kJ/mol/nm^4), a mean pressure gradient -grad p, along x and y (default 0):
     * it drives a pressure-driven (Poiseuille) flow, whose steady profile is the discrete parabola f z (H - z)/(2 mu)
     * + f h^2/(8 mu). It acts on the fluid only. A z component is refused (the walls take it up as pressure). May change
     * between steps; serialized and checkpointed.
     */
    OpenMM::Vec3 getFluidBodyForce() const { return fluidBodyForce; }
    void setFluidBodyForce(const OpenMM::Vec3& force);
    /**
     * The tangential velocities (nm/ps) of the walls at z = 0 and z = Nz h (default at rest): unequal, they drive a
     * wall-driven (Couette) flow, whose steady profile is linear. A z component is refused. May change between steps;
     * serialized and checkpointed.
     */
    void getWallVelocities(OpenMM::Vec3& lower, OpenMM::Vec3& upper) const {
        lower = lowerWallVelocity;
        upper = upperWallVelocity;
    }
    void setWallVelocities(const OpenMM::Vec3& lower, const OpenMM::Vec3& upper);
    /**
     * The tangential force per area (kJ/mol/nm^3) the fluid exerted on the lower (z = 0) and the upper wall over the last
     * step (z components 0): the discrete momentum flux through the wall faces, viscous and thermal. Its mean is
     * f H/2 on each wall in Poiseuille flow and +-mu (U_upper - U_lower)/H in Couette flow; the body force on the fluid,
     * the System's forces on the particles and these forces on the walls balance the total momentum to round-off at
     * every step (docs/validation.md). Zero before the first step (and after loadCheckpoint until a step). Requires a
     * Context.
     */
    void getWallShearStress(OpenMM::Vec3& lower, OpenMM::Vec3& upper) const;
    /** Random number seed; 0 (the default) picks a new seed for every Context. */
    int getRandomNumberSeed() const { return randomNumberSeed; }
    void setRandomNumberSeed(int seed) { randomNumberSeed = seed; }

    /**
     * Advances the simulation by steps steps. A step that a check refuses (a particle outside the channel, a non-finite
     * or too large force, an unstable state) throws, naming the step and the particle, and leaves the state of its
     * start: positions, velocities, step-averaged velocities and the fluid, so that the run can go on.
     */
    void step(int steps) override;

    /**
     * The fluid velocity (nm/ps) on the faces, as three flat arrays in C order [i][j][k] (k fastest):
     * u and v have Nx*Ny*Nz values, w has Nx*Ny*(Nz-1) (the interior z-faces; w = 0 on the walls).
     * Requires a Context.
     */
    void getFluidVelocity(std::vector<double>& u, std::vector<double>& v, std::vector<double>& w) const;
    /**
     * Sets the fluid velocity (same layout); the field is projected onto the discretely divergence-free fields. A NaN,
     * an infinity or a value beyond sqrt(DBL_MAX / (faces max(1, rho h^3))) nm/ps (past it the kinetic energy or the
     * projection overflows) is refused, naming the component, the first such face and the bound.
     */
    void setFluidVelocity(const std::vector<double>& u, const std::vector<double>& v, const std::vector<double>& w);
    /** Kinetic energy of the fluid, sum over faces of rho h^3 u^2 / 2 (kJ/mol). */
    double getFluidKineticEnergy() const;
    /** Number of degrees of freedom of the fluid (the dimension of the divergence-free fields): each carries kT/2 at equilibrium. */
    long long getFluidDegreesOfFreedom() const;
    /** Conjugate-gradient iterations of the last implicit exchange (0 for the explicit one). */
    int getLastExchangeIterations() const;
    /**
     * Where the time of the steps so far went, in seconds per step: "forces" (OpenMM's forces), "step" (the rest
     * of the step), and inside it "noise" (random numbers), "exchange" (the drag exchange), "fluid" (the fluid step
     * with its thermal forcing), "coupling" (kernel weights, interpolation and spreading, within the former);
     * "overlapped" is the part of "noise" and "fluid" that ran in the background, beside OpenMM's forces of the next
     * step, and so in "step" only for the stretch the next step waited for it (the CPU platform on two threads runs
     * the fluid step so when that pays); "transforms" is the lower bound: the FFTW
     * transforms one step executed, timed alone with the same plans; "steps" is the number of steps profiled;
     * "threads" is the size of the thread team the step runs on (1 on Reference; on CPU the platform's Threads, at most
     * the CPUs the process may use).
     */
    std::map<std::string, double> getStepProfile() const;
    /**
     * For every particle, the velocity its position moved with over the last step, (X^{n+1} - X^n)/dt (nm/ps),
     * computed without the cancellation of differencing positions. The State's velocities are the ones after the
     * drag exchange; at steady state under a force it is this average, not those, that equals the grand mobility
     * times the force (see computeSteadyVelocities). Zero before the first step.
     */
    void getStepAveragedVelocities(std::vector<OpenMM::Vec3>& velocities) const;
    /**
     * The direct deterministic mobility probe: for forces on every particle (kJ/mol/nm) at the Context's current
     * positions, the velocities (nm/ps) the particles reach at steady state, from one steady Stokes solve:
     * the grand mobility times the forces, M F + F_i/drag_i with each particle's own drag (getParticleDrag; M F alone for
     * "steady-stokes"). Fixed particles get 0. It takes the parameters of the last step (a change, such as setDrag or
     * setParticleDrag, takes effect at the next step). The simulation state is not changed. A non-finite force on a
     * coupled particle is refused, naming it.
     */
    void computeSteadyVelocities(const std::vector<OpenMM::Vec3>& forces, std::vector<OpenMM::Vec3>& velocities) const;

protected:
    void initialize(OpenMM::ContextImpl& context) override;
    void cleanup() override;
    std::vector<std::string> getKernelNames() override;
    double computeKineticEnergy() override;
    bool kineticEnergyRequiresForce() const override { return false; }
    /** The kept velocity is the one after the exchange, half a step behind the positions (as LangevinMiddleIntegrator). */
    double getVelocityTimeOffset() const override { return getStepSize() / 2; }
    void createCheckpoint(std::ostream& stream) const override;
    void loadCheckpoint(std::istream& stream) override;

private:
    void requireContext(const char* method) const;
    [[noreturn]] void refuseGridChangeWhenBound(const std::string& what) const;
    /** Throws for an index that cannot be a particle's (negative, or past the bound System's); method names the caller. */
    void checkParticleIndex(const char* method, int index) const;
    double temperature, gridSpacing = 0.0, fluidDensity, fluidViscosity, drag, exchangeTolerance;
    std::map<int, double> particleDrags;
    std::vector<int> gridSize;
    std::string fluidScheme, exchangeScheme, kernelName, thermalForcing, fluidStepOverlap;
    OpenMM::Vec3 fluidBodyForce, lowerWallVelocity, upperWallVelocity;
    bool deterministicTransforms;
    int randomNumberSeed;
    double forceSeconds = 0.0;
    OpenMM::Kernel kernel;
};

} // namespace SELM

#endif
