#include "selm/ChannelDynamics.h"
#include "selm/ChannelCheckpoint.h"
#include "selm/Error.h"
#include "selm/StabilityLimits.h"
#include "selm/SteadyVelocityProbe.h"
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace SELM {

using OpenMM::Vec3;

ChannelDynamics::ChannelDynamics(const ChannelParameters& parameters, const std::vector<double>& masses, std::uint64_t seed,
                                 const StepBackendFactory& makeBackend)
    : params_((parameters.validate(), ParameterChecks::particleDragIndices(parameters.particleDrags, masses.size()), parameters)), particles_(masses),
      numParticles_(masses.size()), seed_(seed), backend_(makeBackend(params_, particles_)) {
    backend_->setSeed(seed_);
    buildSchemes();
    sampleFluidEquilibrium();
}

void ChannelDynamics::buildSchemes() {
    StabilityLimits::checkSchemes(params_, particles_, *backend_);
    backend_->configure(params_);
    backend_->setFlow(params_);
    scheme_ = TimeStepScheme::create(params_, particles_);
}

void ChannelDynamics::setParameters(const ChannelParameters& p) {
    p.validate();
    ParameterChecks::particleDragIndices(p.particleDrags, numParticles_);
    if (p.grid != params_.grid)
        throw Error("gridSize and gridSpacing cannot change once a Context exists; create a new Context");
    if (p == params_)
        return;  // the kernel hands over the parameters every step; a running fluid step goes on
    finishFluidStep();
    ChannelParameters sameFlow = p;
    sameFlow.flow = params_.flow;
    if (sameFlow == params_) {
        // Only the flow: a forcing the schemes take as it is (no solver or stability limit depends on it).
        params_.flow = p.flow;
        backend_->setFlow(params_);
        return;
    }
    // The inertial fluid and particles need states of their own distributions (see ChannelDynamics.h).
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
    if (redraw) {
        sampleFluidEquilibrium();
        backend_->drawEquilibriumVelocities(stepCount_, params_.kT());
    }
}

StepProfile ChannelDynamics::profile() const {
    finishFluidStep();
    StepProfile p = profile_;
    backend_->completeProfile(p);
    return p;
}

void ChannelDynamics::step() {
    const Stopwatch watch(profile_.total);
    profile_.steps++;
    try {
        backend_->beginStep(stepCount_);
        scheme_->step(*backend_, stepCount_, profile_);
    } catch (...) {
        backend_->abandonStep();
        throw;
    }
    showsQuasiSteadyFlow_ = (scheme_->shownFluid() == FieldRole::QuasiSteadyFlow);
    stressParameters_ = params_;
    stressShown_ = true;
    stepCount_++;
}

void ChannelDynamics::wallShearStress(Vec3& lower, Vec3& upper) const {
    finishFluidStep();
    if (!stressShown_) {
        lower = upper = Vec3();
        return;
    }
    WallShearStress::assemble(stressParameters_, backend_->wallMoments(), seed_, stepCount_ - 1, lower, upper);
}

void ChannelDynamics::steadyVelocities(const std::vector<Vec3>& forces, std::vector<Vec3>& velocities) {
    finishFluidStep();
    SteadyVelocityProbe::velocities(params_, particles_, *backend_, stepCount_, forces, velocities);
}

FaceField ChannelDynamics::fluidVelocity() const {
    finishFluidStep();
    FaceField u(params_.grid);
    backend_->readField(shownField(), u);
    return u;
}

void ChannelDynamics::setFluidVelocity(const FaceField& u) {
    finishFluidStep();
    const ChannelGrid& grid = params_.grid;
    for (int c = 0; c < 3; c++)
        if (u[c].size() != grid.numComponent(c))
            throw Error("setFluidVelocity: component " + std::to_string(c) + " has " + std::to_string(u[c].size()) + " values, the grid needs " +
                        std::to_string(grid.numComponent(c)));
    // A finite face can still overflow what is made of it: the kinetic energy (1/2) rho h^3 sum u^2 and the sums of the
    // projection. |u| <= bound keeps sum u^2 and rho h^3 sum u^2 below the largest double, and the projection's
    // intermediates (differences over h >= 1e-6, transforms over the grid, the mode solves) a hundred orders of
    // magnitude below it.
    const double bound = std::sqrt(std::numeric_limits<double>::max() / ((double) grid.numFaces() * std::max(1.0, params_.fluidDensity * grid.cellVolume())));
    for (int c = 0; c < 3; c++)
        for (std::size_t f = 0; f < u[c].size(); f++)
            if (!(std::abs(u[c][f]) <= bound)) {
                const std::size_t length = grid.columnLength(c), column = f / length;
                std::ostringstream m;
                m << "setFluidVelocity: " << "uvw"[c] << " is " << (std::isfinite(u[c][f]) ? "too large" : "not finite") << " at face " << f << " = ["
                  << column / grid.ny << ", " << column % grid.ny << ", " << f % length << "] (i, j, k): " << u[c][f] << " nm/ps; ";
                if (std::isfinite(u[c][f]))
                    m << "on this grid every fluid velocity must lie in [-" << bound << ", " << bound
                      << "] nm/ps, beyond which the fluid's kinetic energy or its projection overflows a double";
                else
                    m << "every fluid velocity must be finite";
                throw Error(m.str());
            }
    backend_->writeFluid(u);
    backend_->project(FieldRole::Fluid);
    showsQuasiSteadyFlow_ = false;
}

void ChannelDynamics::sampleFluidEquilibrium() {
    finishFluidStep();
    showsQuasiSteadyFlow_ = false;
    const double kT = params_.kT();
    // Counted by the step: a redraw later in a run (leaving the quasi-steady scheme) is independent of the first.
    backend_->drawEquilibriumFluid(stepCount_, kT == 0.0 ? 0.0 : std::sqrt(kT / (params_.fluidDensity * params_.grid.cellVolume())));
}

double ChannelDynamics::fluidKineticEnergy() const {
    finishFluidStep();
    return 0.5 * params_.fluidDensity * params_.grid.cellVolume() * backend_->squaredNorm(shownField());
}

void ChannelDynamics::writeCheckpoint(std::ostream& out) const {
    finishFluidStep();
    FaceField fluid(params_.grid);
    backend_->readField(FieldRole::Fluid, fluid);
    ChannelCheckpoint::write(out, params_.grid, seed_, stepCount_, fluid, params_.flow, params_.particleDrags);
}

void ChannelDynamics::readCheckpoint(std::istream& in) {
    finishFluidStep();
    const ChannelCheckpoint checkpoint = ChannelCheckpoint::read(in, params_.grid);
    // The particles' drags are the checkpoint's (adopted first: a refusal, such as the explicit exchange's limit, leaves the state as it was).
    ChannelParameters p = params_;
    p.particleDrags = checkpoint.particleDrags;
    setParameters(p);
    seed_ = checkpoint.seed;
    backend_->setSeed(seed_);
    stepCount_ = checkpoint.steps;
    backend_->writeFluid(checkpoint.fluid);
    params_.flow = checkpoint.flow;
    backend_->setFlow(params_);
    showsQuasiSteadyFlow_ = false;  // the fluid shown is the checkpoint's, not the last step's quasi-steady flow
    stressShown_ = false;           // the last step was another process's
}

} // namespace SELM
