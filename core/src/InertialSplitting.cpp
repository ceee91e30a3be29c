#include "selm/StabilityLimits.h"
#include "selm/TimeStepScheme.h"

namespace SELM {

InertialSplitting::InertialSplitting(const ChannelParameters& parameters, const CoupledParticles& particles)
    : parameters_(parameters), particles_(particles), numCoupled_(particles.size()), fluidScheme_(FluidScheme::create(parameters)),
      exchange_(DragExchange::create(parameters, particles)), forcingScale_(parameters.thermalForcingScale()) {}

void InertialSplitting::checkExplicitExchangeLimit(StepBackend& b, std::uint64_t step) {
    b.finishFluidStep();  // the eigenvalue search uses the projection
    if (parameters_.exchangeScheme != ExchangeSchemeType::Explicit || numCoupled_ == 0)
        return;
    b.locateAtPositions(StepPoint::BeforeFirstStep, step);
    StabilityLimits::checkExplicitExchange(parameters_, particles_, b);
    explicitLimitChecked_ = true;
}

void InertialSplitting::step(StepBackend& b, std::uint64_t step, StepProfile& profile) {
    const double dt = parameters_.timeStep;
    if (parameters_.exchangeScheme == ExchangeSchemeType::Explicit && !explicitLimitChecked_)
        checkExplicitExchangeLimit(b, step);
    // B, then A to the midpoint, where the kernels are located.
    b.kickToMidpoint(dt, step);
    // O: the exchange, then the fluid with its own forcing.
    const bool exchanges = numCoupled_ > 0;
    if (exchanges && parameters_.kT() > 0.0)
        b.drawExchangeNoise(step, exchange_->drawsSlipSample(), profile);
    b.finishFluidStep();  // the previous step's fluid, overlapped with the forces and the work above
    if (exchanges) {
        const Stopwatch exchangeWatch(profile.exchange);
        exchange_->begin(b);
    }
    backend_ = &b;
    for (;;) {
        if (exchanges) {
            const Stopwatch exchangeWatch(profile.exchange);
            exchange_->finish(b);
        }
        b.runFluidStep(*this, step, profile);
        // A to the end of the step.
        b.driftToEnd(dt);
        if (b.endStep(step, FieldRole::Fluid) == StepEnd::Done)
            break;
    }
}

void InertialSplitting::advanceFluid(std::uint64_t step, StepProfile& profile) {
    if (forcingScale_ != 0.0)
        backend_->drawFluidForcing(step, profile);
    const Stopwatch fluidWatch(profile.fluid);
    fluidScheme_->advance(*backend_, forcingScale_);
}

} // namespace SELM
