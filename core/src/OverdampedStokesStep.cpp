#include "selm/StateChecks.h"
#include "selm/TimeStepScheme.h"

namespace SELM {

using OpenMM::Vec3;

OverdampedStokesStep::OverdampedStokesStep(const SchemeParts& parts, ThermalDrift drift)
    : parts_(parts), drift_(drift), fluidForcing_(parts.parameters, parts.transforms, parts.noise),
      couplingPlus_(parts.parameters.grid, PeskinKernel(parts.parameters.kernel), parts.parallel),
      couplingMinus_(parts.parameters.grid, PeskinKernel(parts.parameters.kernel), parts.parallel), forceDensity_(parts.parameters.grid),
      thermalForcing_(parts.parameters.grid), driftFlow_(parts.parameters.grid), driftNormals_(3 * parts.particles.size()) {}

void OverdampedStokesStep::step(std::uint64_t step, std::vector<Vec3>& positions, std::vector<Vec3>& velocities, const std::vector<Vec3>& forces,
                                std::vector<Vec3>& averagedVelocities, StepProfile& profile) {
    const ChannelParameters& params = parts_.parameters;
    const CoupledParticles& particles = parts_.particles;
    KernelCoupling& coupling = parts_.coupling;
    const double dt = params.timeStep, kT = params.kT();
    const std::size_t n = particles.size();
    startPositions_.resize(n);
    forces_.resize(n);
    for (std::size_t p = 0; p < n; p++) {
        const int i = particles.index[p];
        StateChecks::insideChannel(params.grid, i, positions[i], "at the start of the step", step);
        startPositions_[p] = positions[i];
        forces_[p] = forces[i];
    }
    coupling.locate(startPositions_);
    forceDensity_.setZero();
    coupling.spread(forces_, forceDensity_);
    const ForcingRequest* g = fluidForcing_.draw(step, profile.noise);
    const bool drift = drift_ == ThermalDrift::RandomFiniteDifference && kT > 0.0 && n > 0;
    const double delta = 1e-4 * params.grid.h;
    if (drift) {
        parts_.noise.fill(step, StepNoise::DriftDirection, driftNormals_, profile.noise);
        driftDirection_.resize(n);
        for (std::size_t p = 0; p < n; p++)
            driftDirection_[p] = Vec3(driftNormals_[3 * p], driftNormals_[3 * p + 1], driftNormals_[3 * p + 2]);
        shiftedPositions_.resize(n);
        for (std::size_t p = 0; p < n; p++)
            shiftedPositions_[p] = startPositions_[p] + driftDirection_[p] * (0.5 * delta);
        couplingPlus_.locate(shiftedPositions_);
        for (std::size_t p = 0; p < n; p++)
            shiftedPositions_[p] = startPositions_[p] - driftDirection_[p] * (0.5 * delta);
        couplingMinus_.locate(shiftedPositions_);
        // The second term of kT div M: +-(kT/delta) W spread at the shifted positions, in the main solve.
        driftForces_.resize(n);
        for (std::size_t p = 0; p < n; p++)
            driftForces_[p] = driftDirection_[p] * (kT / delta);
        couplingPlus_.spread(driftForces_, forceDensity_);
        for (std::size_t p = 0; p < n; p++)
            driftForces_[p] = -driftForces_[p];
        couplingMinus_.spread(driftForces_, forceDensity_);
    }
    solveSteadyWithForcing(g);
    coupling.interpolate(parts_.quasiSteadyFlow, interpolated_);
    velocities_ = interpolated_;
    if (drift) {
        // The first term: the steady flow of W spread at X, interpolated at the shifted positions.
        driftFlow_.setZero();
        coupling.spread(driftDirection_, driftFlow_);
        parts_.steady.solver().solve(driftFlow_, driftFlow_);
        couplingPlus_.interpolate(driftFlow_, interpolated_);
        for (std::size_t p = 0; p < n; p++)
            velocities_[p] += interpolated_[p] * (kT / delta);
        couplingMinus_.interpolate(driftFlow_, interpolated_);
        for (std::size_t p = 0; p < n; p++)
            velocities_[p] -= interpolated_[p] * (kT / delta);
    }
    for (std::size_t p = 0; p < n; p++) {
        const int i = particles.index[p];
        velocities[i] = averagedVelocities[i] = velocities_[p];
        positions[i] = startPositions_[p] + velocities_[p] * dt;
    }
}

void OverdampedStokesStep::solveSteadyWithForcing(const ForcingRequest* g) {
    ChannelStokesSolver& solver = parts_.steady.solver();
    if (g != nullptr && g->generator->generatesModes()) {
        // The forcing straight into the solver's mode buffers: no real-space field, no extra xy transforms.
        solver.toModes(forceDensity_);
        g->generator->addModes(g->normals, g->scale, solver.modes());
        solver.solveModesInto(parts_.quasiSteadyFlow);
        return;
    }
    if (g != nullptr) {
        g->generator->generate(g->normals, g->scale, thermalForcing_);
        addScaled(forceDensity_, 1.0, thermalForcing_);
    }
    solver.solve(forceDensity_, parts_.quasiSteadyFlow);
}

} // namespace SELM
