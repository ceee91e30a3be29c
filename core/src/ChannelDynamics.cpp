#include "selm/ChannelDynamics.h"
#include "selm/ChannelCheckpoint.h"
#include "selm/Error.h"
#include "selm/StabilityLimits.h"
#include "selm/StateChecks.h"
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace SELM {

using OpenMM::Vec3;

ChannelDynamics::ChannelDynamics(const ChannelParameters& parameters, const std::vector<double>& masses, std::uint64_t seed, const Execution& execution)
    : parallel_(execution.threads), params_(parameters), grid_(parameters.grid),
      transforms_((parameters.validate(), ParameterChecks::gridMemory(parameters.grid), parameters.grid), execution.planning, parallel_), projection_(transforms_, parallel_), particles_(masses),
      random_(seed), noise_(random_, parallel_), fluid_(parameters.grid), steady_(transforms_, parallel_, parameters.fluidViscosity), background_(execution, parallel_, fluid_) {
    buildSchemes();
    sampleFluidEquilibrium();
}

void ChannelDynamics::buildSchemes() {
    StabilityLimits::checkSchemes(params_, particles_, projection_);
    if (coupling_)
        retiredCouplingSeconds_ += coupling_->seconds();
    if (scheme_)
        retiredCouplingSeconds_ += scheme_->couplingSeconds();
    coupling_ = std::make_unique<KernelCoupling>(grid_, PeskinKernel(params_.kernel), parallel_);
    steady_.setViscosity(params_.fluidViscosity);
    if (params_.fluidScheme == FluidSchemeType::SteadyStokes && quasiSteadyFlow_[0].size() != grid_.numComponent(0))
        quasiSteadyFlow_ = FaceField(grid_);  // here, not in a step: a step allocates nothing
    scheme_ = TimeStepScheme::create(
        SchemeParts{params_, particles_, parallel_, transforms_, projection_, *coupling_, steady_, noise_, fluid_, quasiSteadyFlow_, background_});
    probe_ = std::make_unique<SteadyVelocityProbe>(params_, particles_, *coupling_, steady_);
}

void ChannelDynamics::setParameters(const ChannelParameters& p) {
    p.validate();
    if (p.grid != grid_)
        throw Error("gridSize and gridSpacing cannot change once a Context exists; create a new Context");
    if (p == params_)
        return;  // the kernel hands over the parameters every step; a running fluid step goes on
    finishFluidStep();
    // The inertial fluid needs a state of its own distribution (see ChannelDynamics.h).
    const bool redraw = showsQuasiSteadyFlow_ && p.fluidScheme != FluidSchemeType::SteadyStokes;
    const ChannelParameters previous = params_;
    params_ = p;
    try {
        buildSchemes();
    } catch (...) {
        // Refused (a stability limit): nothing was rebuilt, and the next step must see the change, and refuse it, again.
        params_ = previous;
        throw;
    }
    if (redraw)
        sampleFluidEquilibrium();
}

StepProfile ChannelDynamics::profile() const {
    finishFluidStep();
    const StepProfile& background = background_.background();
    StepProfile p = profile_;
    p.noise += background.noise;
    p.fluid += background.fluid;
    p.overlapped = background.noise + background.fluid;
    p.coupling = retiredCouplingSeconds_ + coupling_->seconds() + scheme_->couplingSeconds();
    return p;
}

void ChannelDynamics::step(std::vector<Vec3>& positions, std::vector<Vec3>& velocities, const std::vector<Vec3>& forces) {
    background_.stepStarts();
    const Stopwatch watch(profile_.total);
    profile_.steps++;
    for (int i : particles_.index)
        for (int c = 0; c < 3; c++) {
            if (!std::isfinite(positions[i][c]) || !std::isfinite(velocities[i][c]))
                StateChecks::particlesFinite(particles_, positions, velocities, stepCount_);
            if (!std::isfinite(forces[i][c]))
                StateChecks::forcesFinite(particles_, forces, "at step " + std::to_string(stepCount_) + " ");
        }
    averagedVelocities_.resize(positions.size());
    scheme_->step(stepCount_, positions, velocities, forces, averagedVelocities_, profile_);
    showsQuasiSteadyFlow_ = (params_.fluidScheme == FluidSchemeType::SteadyStokes);
    StateChecks::particlesFinite(particles_, positions, velocities, stepCount_);
    if (!background_.running())
        StateChecks::fluidFinite(visibleFluid(), stepCount_);
    for (int i : particles_.index)
        StateChecks::insideChannel(grid_, i, positions[i], "at the end of the step", stepCount_);
    stepCount_++;
    background_.stepEnds();
}

void ChannelDynamics::steadyVelocities(const std::vector<Vec3>& positions, const std::vector<Vec3>& forces, std::vector<Vec3>& velocities) {
    finishFluidStep();
    probe_->velocities(stepCount_, positions, forces, velocities);
}

void ChannelDynamics::setFluidVelocity(const FaceField& u) {
    finishFluidStep();
    for (int c = 0; c < 3; c++)
        if (u[c].size() != grid_.numComponent(c))
            throw Error("setFluidVelocity: component " + std::to_string(c) + " has " + std::to_string(u[c].size()) + " values, the grid needs " +
                        std::to_string(grid_.numComponent(c)));
    // A finite face can still overflow what is made of it: the kinetic energy (1/2) rho h^3 sum u^2 and the sums of the
    // projection. |u| <= bound keeps sum u^2 and rho h^3 sum u^2 below the largest double, and the projection's
    // intermediates (differences over h >= 1e-6, transforms over the grid, the mode solves) a hundred orders of
    // magnitude below it.
    const double bound = std::sqrt(std::numeric_limits<double>::max() /
                                   ((double) grid_.numFaces() * std::max(1.0, params_.fluidDensity * grid_.cellVolume())));
    for (int c = 0; c < 3; c++)
        for (std::size_t f = 0; f < u[c].size(); f++)
            if (!(std::abs(u[c][f]) <= bound)) {
                const std::size_t length = grid_.columnLength(c), column = f / length;
                std::ostringstream m;
                m << "setFluidVelocity: " << "uvw"[c] << " is " << (std::isfinite(u[c][f]) ? "too large" : "not finite") << " at face " << f << " = ["
                  << column / grid_.ny << ", " << column % grid_.ny << ", " << f % length << "] (i, j, k): " << u[c][f] << " nm/ps; ";
                if (std::isfinite(u[c][f]))
                    m << "on this grid every fluid velocity must lie in [-" << bound << ", " << bound
                      << "] nm/ps, beyond which the fluid's kinetic energy or its projection overflows a double";
                else
                    m << "every fluid velocity must be finite";
                throw Error(m.str());
            }
    fluid_ = u;
    projection_.project(fluid_);
    showsQuasiSteadyFlow_ = false;
}

void ChannelDynamics::sampleFluidEquilibrium() {
    finishFluidStep();
    showsQuasiSteadyFlow_ = false;
    const double kT = params_.kT();
    if (kT == 0.0) {
        fluid_.setZero();
        return;
    }
    std::vector<double> normals(grid_.numFaces());
    // Counted by the step: a redraw later in a run (leaving the quasi-steady scheme) is independent of the first.
    random_.fillNormals(stepCount_, StepNoise::InitialFluid, normals.size(), normals.data());
    unpack(normals.data(), fluid_);
    projection_.project(fluid_);
    const double amplitude = std::sqrt(kT / (params_.fluidDensity * grid_.cellVolume()));
    for (int c = 0; c < 3; c++)
        for (double& x : fluid_[c])
            x *= amplitude;
}

double ChannelDynamics::fluidKineticEnergy() const {
    finishFluidStep();
    return 0.5 * params_.fluidDensity * grid_.cellVolume() * dot(visibleFluid(), visibleFluid());
}

void ChannelDynamics::adoptState(const FaceField& fluid, std::uint64_t stepCount) {
    finishFluidStep();
    for (int c = 0; c < 3; c++)
        if (fluid[c].size() != grid_.numComponent(c))
            throw Error("adoptState: component " + std::to_string(c) + " has " + std::to_string(fluid[c].size()) + " values, the grid needs " +
                        std::to_string(grid_.numComponent(c)));
    fluid_ = fluid;
    stepCount_ = stepCount;
    showsQuasiSteadyFlow_ = false;
}

void ChannelDynamics::writeCheckpoint(std::ostream& out) const {
    finishFluidStep();
    ChannelCheckpoint::write(out, grid_, random_.seed(), stepCount_, fluid_);
}

void ChannelDynamics::readCheckpoint(std::istream& in) {
    finishFluidStep();
    ChannelCheckpoint checkpoint = ChannelCheckpoint::read(in, grid_);
    random_.setSeed(checkpoint.seed);
    stepCount_ = checkpoint.steps;
    fluid_ = checkpoint.fluid;  // into the same arrays: the fluid keeps its storage
    showsQuasiSteadyFlow_ = false;  // the fluid shown is the checkpoint's, not the last step's quasi-steady flow
}

} // namespace SELM
