#include "selm/HostStepBackend.h"
#include "selm/Error.h"
#include "selm/ParticleDrags.h"
#include "selm/StabilityLimits.h"
#include "selm/StaggeredOperators.h"
#include "selm/StateChecks.h"
#include <cmath>

namespace SELM {

using OpenMM::Vec3;

namespace {
Vec3 normal3(const std::vector<double>& xi, std::size_t p) { return Vec3(xi[3 * p], xi[3 * p + 1], xi[3 * p + 2]); }
} // namespace

HostStepBackend::HostStepBackend(const ChannelParameters& parameters, const CoupledParticles& particles, const Execution& execution)
    : parallel_(execution.threads), params_(parameters), grid_((parameters.validate(), ParameterChecks::gridMemory(parameters.grid), parameters.grid)),
      particles_(particles), transforms_(grid_, execution.planning, parallel_), projection_(transforms_, parallel_), noise_(random_, parallel_),
      fluid_{FaceField(grid_), FaceField(grid_)}, steady_(transforms_, parallel_, parameters.fluidViscosity), background_(execution, parallel_) {}

HostStepBackend::~HostStepBackend() = default;

void HostStepBackend::bind(std::vector<Vec3>& positions, std::vector<Vec3>& velocities, const std::vector<Vec3>& forces) {
    positions_ = &positions;
    velocities_ = &velocities;
    forces_ = &forces;
}

void HostStepBackend::renewCoupling(std::unique_ptr<KernelCoupling>& coupling) {
    if (coupling && coupling->kernel().type() == params_.kernel)
        return;
    if (coupling)
        retiredCouplingSeconds_ += coupling->seconds();
    coupling = std::make_unique<KernelCoupling>(grid_, PeskinKernel(params_.kernel), parallel_);
}

void HostStepBackend::configure(const ChannelParameters& p) {
    params_ = p;
    momentsStale_ = {{true, true}};
    const std::size_t n = particles_.size();
    const ParticleDrags drags(p, particles_);
    dragScale_ = drags.uniform ? std::vector<double>() : drags.scale;
    inverseDrag_ = drags.inverse;
    // Every buffer a step of these schemes uses is sized here, not in a step: a step allocates nothing.
    renewCoupling(coupling_);
    steady_.setViscosity(p.fluidViscosity);
    if (!forcing_ || (p.thermalForcing == ThermalForcingType::Spectral) != forcing_->generatesModes()) {
        forcing_ = ThermalForcing::create(p.thermalForcing, transforms_);
        forcingNormals_.assign(forcing_->numNormals(), 0.0);
    }
    auto sized = [&](FaceField& f) {
        if (f[0].size() != grid_.numComponent(0))
            f.resize(grid_);
    };
    if (p.fluidScheme == FluidSchemeType::SteadyStokes) {
        renewCoupling(couplingPlus_);
        renewCoupling(couplingMinus_);
        for (FaceField* f : {&quasiSteadyFlow_[0], &quasiSteadyFlow_[1], &forceDensity_, &thermalForcing_, &driftFlow_})
            sized(*f);
        driftNormals_.resize(3 * n);
        return;
    }
    if (p.fluidScheme == FluidSchemeType::CrankNicolsonStokes) {
        crankNicolson_ = std::make_unique<ChannelStokesSolver>(transforms_, p.fluidDensity / p.timeStep, 0.5 * p.fluidViscosity, parallel_);
        sized(rightHandSide_);
    } else {
        sized(fluidIncrement_);
        sized(thermalForcing_);
    }
    sized(fluidShare_);
    if (p.exchangeScheme == ExchangeSchemeType::Explicit)
        impulseSolver_.reset();
    else
        impulseSolver_ = std::make_unique<ImpulseSolver>(p, *coupling_, projection_);
    impulseNormals_.resize(3 * n);
    if (p.exchangeScheme == ExchangeSchemeType::BackwardEuler) {
        slipParticleNormals_.resize(3 * n);
        slipFluidNormals_.resize(grid_.numFaces());
        sized(whiteFluid_);
    }
}

void HostStepBackend::setFlow(const ChannelParameters& p) {
    params_.flow = p.flow;
    if (p.flow.atRest())
        flowColumn_.clear();
    else
        flowColumn_ = p.flow.forcingColumn(grid_, p.fluidViscosity);
}

void HostStepBackend::targetWallMoments() {
    momentsTarget_ = 1 - momentsCommitted_;
    momentsTargeted_ = true;
    if (momentsStale_[momentsTarget_]) {
        wallMoments_[momentsTarget_] = {};
        momentsStale_[momentsTarget_] = false;
    }
}

WallMoments HostStepBackend::wallMoments() {
    WallMoments sum;
    for (const WallMoments& m : wallMoments_[momentsCommitted_])
        sum += m;
    return sum;
}

void HostStepBackend::recordWallMoments(FieldRole f, double scale) {
    wallMoments_[momentsTarget_][0] = WallShearStress::fieldMoments(grid_, field(f), scale, parallel_);
}

FaceField& HostStepBackend::field(FieldRole role) {
    switch (role) {
    case FieldRole::Fluid:
        return fluid_[current_];
    case FieldRole::QuasiSteadyFlow:
        if (!inStep_)
            return quasiSteadyFlow_[quasiCommitted_];
        quasiWritten_ = true;  // a step writes the whole flow before it reads it
        return quasiSteadyFlow_[1 - quasiCommitted_];
    case FieldRole::FluidIncrement:
        return fluidIncrement_;
    case FieldRole::RightHandSide:
        return rightHandSide_;
    case FieldRole::ThermalForcing:
        return thermalForcing_;
    case FieldRole::ForceDensity:
        return forceDensity_;
    case FieldRole::DriftFlow:
        return driftFlow_;
    case FieldRole::ProbeFlow:
        return probeFlow_;
    }
    throw Error("unknown field role");
}

std::vector<double>& HostStepBackend::normals(StepNoise::Stream stream) {
    switch (stream) {
    case StepNoise::FluidForcing:
        return forcingNormals_;
    case StepNoise::ParticleImpulse:
        return impulseNormals_;
    case StepNoise::SlipParticle:
        return slipParticleNormals_;
    case StepNoise::SlipFluid:
        return slipFluidNormals_;
    case StepNoise::DriftDirection:
        return driftNormals_;
    default:
        throw Error("the host backend keeps no normals of stream " + std::to_string((int) stream));
    }
}

ChannelStokesSolver& HostStepBackend::solver(StokesSolve solve) { return solve == StokesSolve::Steady ? steady_.solver() : *crankNicolson_; }

// ---- state ----------------------------------------------------------------------------------------------------

void HostStepBackend::readField(FieldRole role, FaceField& out) { out = field(role); }

void HostStepBackend::writeFluid(const FaceField& u) { fluid_[current_] = u; }  // into the same arrays: the fluid keeps its storage

double HostStepBackend::squaredNorm(FieldRole role) {
    const FaceField& f = field(role);
    return dot(f, f);
}

void HostStepBackend::drawEquilibriumFluid(std::uint64_t step, double amplitude) {
    FaceField& fluid = fluid_[current_];
    if (amplitude == 0.0) {
        fluid.setZero();
        return;
    }
    std::vector<double> normals(grid_.numFaces());
    random_.fillNormals(step, StepNoise::InitialFluid, normals.size(), normals.data());
    unpack(normals.data(), fluid);
    projection_.project(fluid);
    for (int c = 0; c < 3; c++)
        for (double& x : fluid[c])
            x *= amplitude;
}

void HostStepBackend::completeProfile(StepProfile& p) {
    const StepProfile& background = background_.background();
    p.noise += background.noise;
    p.fluid += background.fluid;
    p.overlapped = background.noise + background.fluid;
    p.coupling = retiredCouplingSeconds_;
    for (const auto* c : {&coupling_, &couplingPlus_, &couplingMinus_})
        if (*c)
            p.coupling += (*c)->seconds();
}

// ---- particles ------------------------------------------------------------------------------------------------

double HostStepBackend::particleKineticEnergy() { return particles_.kineticEnergy(*velocities_); }

void HostStepBackend::stepAveragedVelocities(std::vector<Vec3>& out) { out = averaged_; }

void HostStepBackend::drawEquilibriumVelocities(std::uint64_t step, double kT) {
    const std::size_t n = particles_.size();
    std::vector<double> normals(3 * n);
    random_.fillNormals(step, StepNoise::InitialVelocities, normals.size(), normals.data());
    for (std::size_t p = 0; p < n; p++)
        (*velocities_)[particles_.index[p]] = normal3(normals, p) * std::sqrt(kT * particles_.inverseMass[p]);
}

// ---- a step's frame -------------------------------------------------------------------------------------------

void HostStepBackend::beginStep(std::uint64_t step) {
    background_.stepStarts();
    step_ = step;
    inStep_ = true;
    quasiWritten_ = false;
    const std::vector<Vec3>&positions = *positions_, &velocities = *velocities_, &forces = *forces_;
    for (int i : particles_.index)
        for (int c = 0; c < 3; c++) {
            if (!std::isfinite(positions[i][c]) || !std::isfinite(velocities[i][c]))
                StateChecks::particlesFinite(particles_, positions, velocities, step);
            if (!std::isfinite(forces[i][c]))
                StateChecks::forcesFinite(particles_, forces, "at step " + std::to_string(step) + " ");
        }
    averaged_.resize(positions.size());
    stepAveraged_.resize(positions.size());
}

StepEnd HostStepBackend::endStep(std::uint64_t step, FieldRole fluid) {
    StateChecks::particlesFinite(particles_, *positions_, *velocities_, step);
    if (!background_.running())
        StateChecks::fluidFinite(field(fluid), step);
    for (int i : particles_.index)
        StateChecks::insideChannel(grid_, i, (*positions_)[i], describe(StepPoint::End), step);
    // Committed: the step's fluid (a fluid step still running in the background writes it) and averages are the state.
    committed_ = current_;
    if (quasiWritten_)
        quasiCommitted_ = 1 - quasiCommitted_;
    averaged_.swap(stepAveraged_);
    if (momentsTargeted_)
        momentsCommitted_ = momentsTarget_;
    momentsTargeted_ = false;
    startSaved_ = false;
    inStep_ = false;
    background_.stepEnds();
    return StepEnd::Done;
}

void HostStepBackend::saveStart() {
    const std::size_t n = particles_.size();
    startPositions_.resize(n);
    startVelocities_.resize(n);
    for (std::size_t p = 0; p < n; p++) {
        startPositions_[p] = (*positions_)[particles_.index[p]];
        startVelocities_[p] = (*velocities_)[particles_.index[p]];
    }
    startSaved_ = true;
}

void HostStepBackend::abandonStep() {
    try {
        background_.finish();  // this step's own fluid step, should a later check have refused the step: its fluid is dropped
    } catch (const Error&) {
    }
    if (startSaved_)
        for (std::size_t p = 0; p < particles_.size(); p++) {
            const int i = particles_.index[p];
            (*positions_)[i] = startPositions_[p];
            (*velocities_)[i] = startVelocities_[p];
        }
    startSaved_ = false;
    current_ = committed_;
    momentsTargeted_ = false;
    inStep_ = false;
}

void HostStepBackend::runFluidStep(FluidStep& fluidStep, std::uint64_t step, StepProfile& profile) {
    if (current_ == committed_) {
        // No exchange wrote the step's fluid (no coupled particles): the fluid step starts from a copy.
        stepFluid() = fluid_[committed_];
        current_ = 1 - committed_;
    }
    targetWallMoments();
    background_.run(fluidStep, step, profile, fluid_[current_]);
}

// ---- coupling -------------------------------------------------------------------------------------------------

void HostStepBackend::locateAtPositions(StepPoint point, std::uint64_t step) {
    const std::size_t n = particles_.size();
    located_.resize(n);
    for (std::size_t p = 0; p < n; p++) {
        const int i = particles_.index[p];
        StateChecks::insideChannel(grid_, i, (*positions_)[i], describe(point), step);
        located_[p] = (*positions_)[i];
    }
    coupling_->locate(located_);
}

void HostStepBackend::applySlipResponse(const std::vector<Vec3>& q, std::vector<Vec3>& out) {
    SlipResponse response(*coupling_, projection_, params_.fluidDensity);
    FaceField share(grid_);
    response.apply(particles_.inverseMass, q, out, share);
}

double HostStepBackend::isolatedParticleSlipEigenvalue(const ChannelParameters& parameters, double inverseMass) {
    return StabilityLimits::isolatedParticleSlipEigenvalue(parameters, projection_, inverseMass);
}

// ---- the inertial splitting -----------------------------------------------------------------------------------

void HostStepBackend::kickToMidpoint(double dt, std::uint64_t step) {
    const std::size_t n = particles_.size();
    const std::vector<Vec3>&positions = *positions_, &velocities = *velocities_, &forces = *forces_;
    located_.resize(n);
    kicked_.resize(n);
    saveStart();
    for (std::size_t p = 0; p < n; p++) {
        const int i = particles_.index[p];
        StateChecks::insideChannel(grid_, i, positions[i], describe(StepPoint::Start), step);
        kicked_[p] = velocities[i] + forces[i] * (dt * particles_.inverseMass[p]);
        stepAveraged_[i] = kicked_[p] * 0.5;
        located_[p] = positions[i] + kicked_[p] * (0.5 * dt);
        StateChecks::insideChannel(grid_, i, located_[p], describe(StepPoint::Midpoint), step);
    }
    coupling_->locate(located_);
}

void HostStepBackend::driftToEnd(double dt) {
    std::vector<Vec3>&positions = *positions_, &velocities = *velocities_;
    for (std::size_t p = 0; p < particles_.size(); p++) {
        const int i = particles_.index[p];
        velocities[i] = kicked_[p];
        stepAveraged_[i] += kicked_[p] * 0.5;
        positions[i] = located_[p] + kicked_[p] * (0.5 * dt);
    }
}

void HostStepBackend::drawExchangeNoise(std::uint64_t step, bool slipSample, StepProfile& profile) {
    noise_.fill(step, StepNoise::ParticleImpulse, impulseNormals_, profile.noise);
    if (slipSample) {
        noise_.fill(step, StepNoise::SlipParticle, slipParticleNormals_, profile.noise);
        noise_.fill(step, StepNoise::SlipFluid, slipFluidNormals_, profile.noise);
    }
}

void HostStepBackend::exchangeRightHandSide(double x, double amplitude) {
    const std::size_t n = particles_.size();
    coupling_->interpolate(fluid_[current_], interpolated_);
    rhs_.resize(n);
    const double limit = StateChecks::spreadLimit(n);
    bool inRange = true;
    const bool scaled = !dragScale_.empty();
    for (std::size_t p = 0; p < n; p++) {
        rhs_[p] = (kicked_[p] - interpolated_[p]) * (scaled ? -x * dragScale_[p] : -x);
        if (amplitude != 0.0)
            rhs_[p] += normal3(impulseNormals_, p) * amplitude;
        inRange &= std::abs(rhs_[p][0]) <= limit && std::abs(rhs_[p][1]) <= limit && std::abs(rhs_[p][2]) <= limit;
    }
    if (!inRange)
        StateChecks::impulsesInRange(particles_, rhs_, *forces_, kicked_, step_);
}

void HostStepBackend::addEquilibriumSlipSample(double x, double kT, double fluidAmplitude) {
    unpack(slipFluidNormals_.data(), whiteFluid_);
    projection_.project(whiteFluid_);
    coupling_->interpolate(whiteFluid_, interpolated_);
    for (std::size_t p = 0; p < particles_.size(); p++) {
        const Vec3 s = normal3(slipParticleNormals_, p) * std::sqrt(kT * particles_.inverseMass[p]) + interpolated_[p] * fluidAmplitude;
        rhs_[p] += s * (dragScale_.empty() ? x : x * dragScale_[p]);
    }
}

void HostStepBackend::takeRightHandSideAsImpulse() {
    impulse_ = rhs_;
    if (!dragScale_.empty())
        for (std::size_t p = 0; p < particles_.size(); p++)
            impulse_[p] *= dragScale_[p];
    fluidShare_.setZero();
    coupling_->spread(impulse_, fluidShare_);
    projection_.project(fluidShare_);
}

ConjugateGradientResult HostStepBackend::solveImpulse(double c, double tolerance, int maxIterations) {
    const ConjugateGradientResult result = impulseSolver_->solve(particles_.inverseMass, dragScale_, c, rhs_, impulse_, fluidShare_, tolerance, maxIterations);
    if (result.status == ConjugateGradientResult::Status::Converged)
        lastIterations_ = result.iterations;
    return result;
}

void HostStepBackend::applyImpulse(double inverseDensity) {
    for (std::size_t p = 0; p < particles_.size(); p++)
        kicked_[p] += impulse_[p] * particles_.inverseMass[p];
    if (current_ == committed_) {
        // The step's first change of the fluid: written to the step's buffer, the committed fluid kept.
        addScaledInto(fluid_[committed_], -inverseDensity, fluidShare_, stepFluid());
        current_ = 1 - committed_;
    } else {
        SELM::addScaled(fluid_[current_], -inverseDensity, fluidShare_);
    }
}

// ---- fields and solves ----------------------------------------------------------------------------------------

void HostStepBackend::drawFluidForcing(std::uint64_t step, StepProfile& profile) { noise_.fill(step, StepNoise::FluidForcing, forcingNormals_, profile.noise); }

void HostStepBackend::generateThermalForcing(FieldRole out, double scale) { forcing_->generate(forcingNormals_.data(), scale, field(out)); }

void HostStepBackend::applyFaceLaplacian(FieldRole in, double b, FieldRole out, double a, double flowScale) {
    FaceField& result = field(out);
    StaggeredOperators::applyFaceLaplacian(grid_, field(in), b, result, a, parallel_);
    if (flowScale != 0.0 && !flowColumn_.empty()) {
        const int nz = grid_.nz;
        for (int c = 0; c < 2; c++) {
            double* x = result[c].data();
            const double* column = &flowColumn_[(std::size_t) c * nz];
            parallel_.forRange(grid_.numColumns(), [&](std::size_t begin, std::size_t end, int) {
                for (std::size_t col = begin; col < end; col++)
                    for (int k = 0; k < nz; k++)
                        x[col * nz + k] += flowScale * column[k];
            });
        }
    }
}

void HostStepBackend::addScaled(FieldRole self, double a, FieldRole x) { SELM::addScaled(field(self), a, field(x)); }

void HostStepBackend::project(FieldRole f) { projection_.project(field(f)); }

void HostStepBackend::solveStokes(StokesSolve solve, FieldRole in, FieldRole out) { solver(solve).solve(field(in), field(out)); }

void HostStepBackend::toModes(StokesSolve solve, FieldRole f) { solver(solve).toModes(field(f)); }

void HostStepBackend::solveInModes(StokesSolve solve, const ModeRightHandSide& rhs, FieldRole out) {
    ChannelStokesSolver& s = solver(solve);
    SpectralArray* modes = s.modes();
    if (rhs.momentsBefore != 0.0)
        wallMoments_[momentsTarget_][1] = WallShearStress::modeMoments(grid_, modes, rhs.momentsBefore);
    if (rhs.helmholtz)
        s.modeSolver().applyHelmholtz(rhs.a, rhs.b, modes[0], modes[1], modes[2]);
    if (rhs.forcingScale != 0.0)
        forcing_->addModes(forcingNormals_.data(), rhs.forcingScale, modes);
    if (rhs.flowScale != 0.0 && !flowColumn_.empty()) {
        // The mean mode of unnormalised spectra: Nx Ny times the column.
        const double scale = rhs.flowScale * (double) grid_.numColumns();
        for (int c = 0; c < 2; c++)
            for (int k = 0; k < grid_.nz; k++)
                modes[c][k] += scale * flowColumn_[(std::size_t) c * grid_.nz + k];
    }
    s.solveModes();
    if (rhs.momentsAfter != 0.0)
        wallMoments_[momentsTarget_][2] = WallShearStress::modeMoments(grid_, modes, rhs.momentsAfter);
    s.modesInto(field(out));
}

// ---- the overdamped step --------------------------------------------------------------------------------------

void HostStepBackend::locateAtStart(std::uint64_t step) {
    targetWallMoments();
    const std::size_t n = particles_.size();
    located_.resize(n);
    startForces_.resize(n);
    saveStart();
    for (std::size_t p = 0; p < n; p++) {
        const int i = particles_.index[p];
        StateChecks::insideChannel(grid_, i, (*positions_)[i], describe(StepPoint::Start), step);
        located_[p] = (*positions_)[i];
        startForces_[p] = (*forces_)[i];
    }
    coupling_->locate(located_);
}

void HostStepBackend::spreadForces() {
    forceDensity_.setZero();
    coupling_->spread(startForces_, forceDensity_);
}

void HostStepBackend::locateDriftPairAndSpread(std::uint64_t step, double delta, double scale, StepProfile& profile) {
    const std::size_t n = particles_.size();
    noise_.fill(step, StepNoise::DriftDirection, driftNormals_, profile.noise);
    driftDirection_.resize(n);
    for (std::size_t p = 0; p < n; p++)
        driftDirection_[p] = normal3(driftNormals_, p);
    shifted_.resize(n);
    for (std::size_t p = 0; p < n; p++)
        shifted_[p] = located_[p] + driftDirection_[p] * (0.5 * delta);
    couplingPlus_->locate(shifted_);
    for (std::size_t p = 0; p < n; p++)
        shifted_[p] = located_[p] - driftDirection_[p] * (0.5 * delta);
    couplingMinus_->locate(shifted_);
    driftForces_.resize(n);
    for (std::size_t p = 0; p < n; p++)
        driftForces_[p] = driftDirection_[p] * scale;
    couplingPlus_->spread(driftForces_, forceDensity_);
    for (std::size_t p = 0; p < n; p++)
        driftForces_[p] = -driftForces_[p];
    couplingMinus_->spread(driftForces_, forceDensity_);
}

void HostStepBackend::interpolateQuasiSteadyFlow() {
    coupling_->interpolate(field(FieldRole::QuasiSteadyFlow), interpolated_);
    steadyVelocities_ = interpolated_;
}

void HostStepBackend::spreadDriftDirection() {
    driftFlow_.setZero();
    coupling_->spread(driftDirection_, driftFlow_);
}

void HostStepBackend::addDriftDifference(double scale) {
    const std::size_t n = particles_.size();
    couplingPlus_->interpolate(driftFlow_, interpolated_);
    for (std::size_t p = 0; p < n; p++)
        steadyVelocities_[p] += interpolated_[p] * scale;
    couplingMinus_->interpolate(driftFlow_, interpolated_);
    for (std::size_t p = 0; p < n; p++)
        steadyVelocities_[p] -= interpolated_[p] * scale;
}

void HostStepBackend::moveWithVelocities(double dt) {
    for (std::size_t p = 0; p < particles_.size(); p++) {
        const int i = particles_.index[p];
        (*velocities_)[i] = stepAveraged_[i] = steadyVelocities_[p];
        (*positions_)[i] = located_[p] + steadyVelocities_[p] * dt;
    }
}

// ---- the steady-velocity probe --------------------------------------------------------------------------------

void HostStepBackend::spreadForces(const std::vector<Vec3>& forces) {
    const std::size_t n = particles_.size();
    probeForces_.resize(n);
    for (std::size_t p = 0; p < n; p++)
        probeForces_[p] = forces[particles_.index[p]];
    if (probeFlow_[0].empty())
        probeFlow_ = FaceField(grid_);
    probeFlow_.setZero();
    coupling_->spread(probeForces_, probeFlow_);
}

void HostStepBackend::interpolateProbe(const std::vector<Vec3>& forces, double slip, std::vector<Vec3>& out) {
    coupling_->interpolate(probeFlow_, interpolated_);
    out.assign(forces.size(), Vec3());
    for (std::size_t p = 0; p < particles_.size(); p++) {
        const int i = particles_.index[p];
        out[i] = interpolated_[p] + forces[i] * (slip * inverseDrag_[p]);
    }
}

} // namespace SELM
