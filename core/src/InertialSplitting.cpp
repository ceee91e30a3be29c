#include "selm/StabilityLimits.h"
#include "selm/StateChecks.h"
#include "selm/TimeStepScheme.h"

namespace SELM {

using OpenMM::Vec3;

InertialSplitting::InertialSplitting(const SchemeParts& parts)
    : parts_(parts), fluidScheme_(FluidScheme::create(parts.parameters, parts.transforms, parts.projection, parts.parallel)),
      exchange_(DragExchange::create(parts.parameters, parts.coupling, parts.projection)), fluidForcing_(parts.parameters, parts.transforms, parts.noise),
      impulseNormals_(3 * parts.particles.size()), slipParticleNormals_(3 * parts.particles.size()), slipFluidNormals_(parts.parameters.grid.numFaces()) {}

void InertialSplitting::checkExplicitExchangeLimit(std::uint64_t step, const std::vector<Vec3>& positions) {
    parts_.background.finish();  // the eigenvalue search uses the projection
    const CoupledParticles& particles = parts_.particles;
    if (parts_.parameters.exchangeScheme != ExchangeSchemeType::Explicit || particles.empty())
        return;
    std::vector<Vec3> coupledPositions(particles.size());
    for (std::size_t p = 0; p < particles.size(); p++) {
        coupledPositions[p] = positions[particles.index[p]];
        StateChecks::insideChannel(parts_.parameters.grid, particles.index[p], coupledPositions[p], "before the first step", step);
    }
    parts_.coupling.locate(coupledPositions);
    StabilityLimits::checkExplicitExchange(parts_.parameters, parts_.coupling, parts_.projection, particles.inverseMass);
    explicitLimitChecked_ = true;
}

void InertialSplitting::step(std::uint64_t step, std::vector<Vec3>& positions, std::vector<Vec3>& velocities, const std::vector<Vec3>& forces,
                             std::vector<Vec3>& averagedVelocities, StepProfile& profile) {
    const ChannelParameters& params = parts_.parameters;
    const CoupledParticles& particles = parts_.particles;
    const ChannelGrid& grid = params.grid;
    const double dt = params.timeStep, kT = params.kT();
    const std::size_t n = particles.size();
    if (params.exchangeScheme == ExchangeSchemeType::Explicit && !explicitLimitChecked_)
        checkExplicitExchangeLimit(step, positions);
    // B, then A to the midpoint.
    midpoints_.resize(n);
    velocities_.resize(n);
    for (std::size_t p = 0; p < n; p++) {
        const int i = particles.index[p];
        StateChecks::insideChannel(grid, i, positions[i], "at the start of the step", step);
        velocities_[p] = velocities[i] + forces[i] * (dt * particles.inverseMass[p]);
        averagedVelocities[i] = velocities_[p] * 0.5;
        midpoints_[p] = positions[i] + velocities_[p] * (0.5 * dt);
        StateChecks::insideChannel(grid, i, midpoints_[p], "at the midpoint of the step", step);
    }
    parts_.coupling.locate(midpoints_);
    // O: the exchange, then the fluid with its own forcing.
    ExchangeNoise noise;
    if (kT > 0.0) {
        parts_.noise.fill(step, StepNoise::ParticleImpulse, impulseNormals_, profile.noise);
        noise.particle = impulseNormals_.data();
        if (params.exchangeScheme == ExchangeSchemeType::BackwardEuler) {
            parts_.noise.fill(step, StepNoise::SlipParticle, slipParticleNormals_, profile.noise);
            parts_.noise.fill(step, StepNoise::SlipFluid, slipFluidNormals_, profile.noise);
            noise.slipParticle = slipParticleNormals_.data();
            noise.slipFluid = slipFluidNormals_.data();
        }
    }
    parts_.background.finish();  // the previous step's fluid, overlapped with the forces and the work above
    {
        const Stopwatch exchangeWatch(profile.exchange);
        exchange_->apply(particles.inverseMass, velocities_, parts_.fluid, noise);
    }
    parts_.background.run(*this, step, profile);
    // A to the end of the step.
    for (std::size_t p = 0; p < n; p++) {
        const int i = particles.index[p];
        velocities[i] = velocities_[p];
        averagedVelocities[i] += velocities_[p] * 0.5;
        positions[i] = midpoints_[p] + velocities_[p] * (0.5 * dt);
    }
}

void InertialSplitting::advanceFluid(std::uint64_t step, StepProfile& profile) {
    const ForcingRequest* forcing = fluidForcing_.draw(step, profile.noise);
    const Stopwatch fluidWatch(profile.fluid);
    fluidScheme_->advance(parts_.fluid, forcing);
}

} // namespace SELM
