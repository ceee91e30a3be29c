#include "selm/DragExchange.h"
#include "selm/Error.h"
#include "selm/ImpulseSolver.h"
#include "selm/ParticleDrags.h"
#include <cmath>

namespace SELM {

std::unique_ptr<DragExchange> DragExchange::create(const ChannelParameters& p, const CoupledParticles& particles) {
    const double drag = ParticleDrags(p, particles).reference;
    if (p.exchangeScheme == ExchangeSchemeType::Explicit)
        return std::make_unique<ExplicitExchange>(p, drag);
    if (p.exchangeScheme == ExchangeSchemeType::BackwardEuler)
        return std::make_unique<BackwardEulerExchange>(p, drag);
    return std::make_unique<MidpointExchange>(p, drag);
}

ExplicitExchange::ExplicitExchange(const ChannelParameters& p, double drag)
    : x_(drag * p.timeStep), noiseAmplitude_(std::sqrt(2.0 * p.kT() * drag * p.timeStep)), inverseDensity_(1.0 / p.fluidDensity) {}

void ExplicitExchange::begin(StepBackend& b) { b.exchangeRightHandSide(x_, noiseAmplitude_); }

void ExplicitExchange::finish(StepBackend& b) {
    b.takeRightHandSideAsImpulse();
    b.applyImpulse(inverseDensity_);
}

ImplicitExchange::ImplicitExchange(const ChannelParameters& p, double c, double inverseDensity)
    : c_(c), tolerance_(p.exchangeTolerance), inverseDensity_(inverseDensity) {}

void ImplicitExchange::finish(StepBackend& b) {
    const ConjugateGradientResult result = b.solveImpulse(c_, tolerance_, ImpulseSolver::MaxIterations);
    solved_ = true;
    if (result.status == ConjugateGradientResult::Status::NotFinite || result.status == ConjugateGradientResult::Status::NotConverged)
        throw Error(conjugateGradientFailure(result, tolerance_));
    b.applyImpulse(inverseDensity_);
}

MidpointExchange::MidpointExchange(const ChannelParameters& p, double drag)
    : ImplicitExchange(p, 0.5 * (drag * p.timeStep), 1.0 / p.fluidDensity), x_(drag * p.timeStep), noiseAmplitude_(std::sqrt(2.0 * p.kT() * drag * p.timeStep)) {}

void MidpointExchange::begin(StepBackend& b) { b.exchangeRightHandSide(x_, noiseAmplitude_); }

BackwardEulerExchange::BackwardEulerExchange(const ChannelParameters& p, double drag)
    : ImplicitExchange(p, drag * p.timeStep, 1.0 / p.fluidDensity), x_(drag * p.timeStep), kT_(p.kT()),
      fluidAmplitude_(std::sqrt(kT_ / (p.fluidDensity * p.grid.cellVolume()))) {}

void BackwardEulerExchange::begin(StepBackend& b) {
    b.exchangeRightHandSide(x_, std::sqrt(2.0 * kT_ * x_));
    // The equilibrium slip's sample s (particle and fluid parts), which the backward-Euler update needs besides the impulse.
    if (kT_ > 0.0)
        b.addEquilibriumSlipSample(x_, kT_, fluidAmplitude_);
}

} // namespace SELM
