#include "selm/TimeStepScheme.h"

namespace SELM {

OverdampedStokesStep::OverdampedStokesStep(const ChannelParameters& parameters, const CoupledParticles& particles, ThermalDrift drift)
    : parameters_(parameters), numCoupled_(particles.size()), drift_(drift), forcingScale_(parameters.thermalForcingScale()) {}

void OverdampedStokesStep::step(StepBackend& b, std::uint64_t step, StepProfile& profile) {
    const double kT = parameters_.kT();
    b.locateAtStart(step);
    b.spreadForces();
    if (forcingScale_ != 0.0)
        b.drawFluidForcing(step, profile);
    const bool drift = drift_ == ThermalDrift::RandomFiniteDifference && kT > 0.0 && numCoupled_ > 0;
    const double delta = 1e-4 * parameters_.grid.h;
    // The second term of kT div M rides in the main solve: +-(kT/delta) W spread at the shifted positions.
    if (drift)
        b.locateDriftPairAndSpread(step, delta, kT / delta, profile);
    solveSteadyWithForcing(b);
    b.interpolateQuasiSteadyFlow();
    // The first term: the steady flow of W spread at X, interpolated at the shifted positions.
    if (drift) {
        b.spreadDriftDirection();
        b.solveStokes(StokesSolve::Steady, FieldRole::DriftFlow, FieldRole::DriftFlow);
        b.addDriftDifference(kT / delta);
    }
    b.moveWithVelocities(parameters_.timeStep);
    b.endStep(step, FieldRole::QuasiSteadyFlow);
}

void OverdampedStokesStep::solveSteadyWithForcing(StepBackend& b) {
    // The flow's forcing c joins in the mean mode; the wall moments are those of the spread forces (no inertia).
    StepBackend::ModeRightHandSide rhs;
    rhs.flowScale = 1.0;
    if (forcingScale_ != 0.0 && b.forcingInModes()) {
        // The forcing straight into the solver's mode buffers: no real-space field, no extra xy transforms.
        rhs.forcingScale = forcingScale_;
    } else if (forcingScale_ != 0.0) {
        b.recordWallMoments(FieldRole::ForceDensity, 1.0);
        b.generateThermalForcing(FieldRole::ThermalForcing, forcingScale_);
        b.addScaled(FieldRole::ForceDensity, 1.0, FieldRole::ThermalForcing);
    }
    if (rhs.forcingScale != 0.0 || forcingScale_ == 0.0)
        rhs.momentsBefore = 1.0;
    b.toModes(StokesSolve::Steady, FieldRole::ForceDensity);
    b.solveInModes(StokesSolve::Steady, rhs, FieldRole::QuasiSteadyFlow);
}

} // namespace SELM
