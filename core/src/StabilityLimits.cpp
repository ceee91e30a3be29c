#include "selm/StabilityLimits.h"
#include "selm/Error.h"
#include "selm/KernelCoupling.h"
#include "selm/Lanczos.h"
#include "selm/SlipResponse.h"
#include <algorithm>
#include <cmath>
#include <sstream>

namespace SELM {

using OpenMM::Vec3;

double StabilityLimits::isolatedParticleSlipEigenvalue(const ChannelParameters& p, PressureProjection& projection, double inverseMass) {
    const ChannelGrid& grid = p.grid;
    double lambda = 1e300;
    KernelCoupling single(grid, PeskinKernel(p.kernel));
    SlipResponse response(single, projection, p.fluidDensity);
    const std::vector<double> inverseMasses = {inverseMass};
    FaceField scratch(grid);
    for (double a : {0.0, 0.25, 0.5})
        for (double b : {0.0, 0.25, 0.5})
            for (double c : {0.0, 0.25, 0.5}) {
                single.locate({Vec3((2 + a) * grid.h, (2 + b) * grid.h, (std::floor(0.5 * grid.nz) + c) * grid.h)});
                lambda = std::min(lambda, lanczosLargestEigenvalue(
                                              [&](const std::vector<Vec3>& q, std::vector<Vec3>& out) { response.apply(inverseMasses, q, out, scratch); }, 1));
            }
    return lambda;
}

void StabilityLimits::checkSchemes(const ChannelParameters& p, const CoupledParticles& particles, StepBackend& backend) {
    const ChannelGrid& grid = p.grid;
    if (p.fluidScheme == FluidSchemeType::EulerMaruyama) {
        const double limit = 1.0 / 6.0;
        const double number = p.kinematicViscosity() * p.timeStep / (grid.h * grid.h);
        if (number > limit) {
            std::ostringstream m;
            m << "fluid scheme 'euler-maruyama' is unstable at this step: nu*dt/h^2 = " << number
              << " exceeds its limit 1/6 (stepSize <= h^2/(6 nu) = " << limit * grid.h * grid.h / p.kinematicViscosity()
              << " ps). Use the fluid scheme 'crank-nicolson', which is stable at every step.";
            throw Error(m.str());
        }
    }
    if (p.exchangeScheme == ExchangeSchemeType::Explicit && !particles.empty()) {
        // Configuration-independent part: if even one isolated particle of the smallest mass is past the limit,
        // every configuration is, and the scheme is refused now.
        double maxInverseMass = 0.0;
        for (double im : particles.inverseMass)
            maxInverseMass = std::max(maxInverseMass, im);
        const double lambda = backend.isolatedParticleSlipEigenvalue(p, maxInverseMass);
        const double number = p.drag * p.timeStep * lambda;
        if (number >= 2.0) {
            std::ostringstream m;
            m << "exchange scheme 'explicit' is unstable at this drag and step for any configuration: "
              << "drag*dt*lambda_max(W) >= " << number << " must be < 2 (W = 1/m + Gamma P Gamma^T/(rho h^3), here for one particle "
              << "of the smallest mass; stepSize must be < " << 2.0 / (p.drag * lambda) << " ps, i.e. drag*dt/m < " << 2.0 / (lambda / maxInverseMass)
              << ", and less where kernels overlap). Use the exchange scheme 'midpoint' (the default) or 'backward-euler', which are stable "
              << "for any drag.";
            throw Error(m.str());
        }
    }
}

void StabilityLimits::checkExplicitExchange(const ChannelParameters& p, StepBackend& backend, std::size_t numCoupled) {
    const double lambda = lanczosLargestEigenvalue([&](const std::vector<Vec3>& q, std::vector<Vec3>& out) { backend.applySlipResponse(q, out); }, numCoupled);
    const double number = p.drag * p.timeStep * lambda;
    if (number >= 2.0) {
        std::ostringstream m;
        m << "exchange scheme 'explicit' is unstable for this configuration: drag*dt*lambda_max(W) = " << number
          << " must be < 2 (W = 1/m + Gamma P Gamma^T/(rho h^3) with the kernels' overlaps; here stepSize < " << 2.0 / (p.drag * lambda)
          << " ps). Use the exchange scheme 'midpoint' (the default) or 'backward-euler', which are stable for any drag.";
        throw Error(m.str());
    }
}

} // namespace SELM
