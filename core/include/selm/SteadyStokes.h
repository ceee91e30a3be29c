#ifndef SELM_STEADY_STOKES_H_
#define SELM_STEADY_STOKES_H_

#include "selm/ModeStokesSolver.h"
#include <memory>

namespace SELM {

/**
 * The steady Stokes solver -mu Lf u + G p = f, D u = 0, built when first needed and rebuilt when the viscosity
 * changes: the quasi-steady scheme and the steady-velocity probe share it.
 */
class SteadyStokes {
public:
    SteadyStokes(const ChannelTransforms& transforms, const Parallel& parallel, double viscosity)
        : transforms_(transforms), parallel_(parallel), viscosity_(viscosity) {}
    void setViscosity(double viscosity) {
        if (viscosity != viscosity_)
            solver_.reset();
        viscosity_ = viscosity;
    }
    ChannelStokesSolver& solver() {
        if (!solver_)
            solver_ = std::make_unique<ChannelStokesSolver>(transforms_, 0.0, viscosity_, parallel_);
        return *solver_;
    }

private:
    const ChannelTransforms& transforms_;
    const Parallel& parallel_;
    double viscosity_;
    std::unique_ptr<ChannelStokesSolver> solver_;
};

} // namespace SELM

#endif
