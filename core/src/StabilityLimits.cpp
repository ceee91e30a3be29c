#include "selm/StabilityLimits.h"
#include "selm/Error.h"
#include "selm/KernelCoupling.h"
#include "selm/Lanczos.h"
#include "selm/ParticleDrags.h"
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
        // Configuration-independent part: x S W S has particle i's 3 x 3 block Upsilon_i dt W_ii, so by interlacing
        // lambda_max >= Upsilon_i dt (1/m_i + g) for every i, g the fluid part of W_ii at its smallest over positions
        // (the isolated particle's eigenvalue is 1/m + g). If even the largest of these is past the limit, every
        // configuration is, and the scheme is refused now. With equal drags that particle is the lightest, whatever g.
        const ParticleDrags drags(p, particles);
        const double fluidPart = drags.uniform ? 0.0 : backend.isolatedParticleSlipEigenvalue(p, 0.0);
        std::size_t worst = 0;
        for (std::size_t k = 0; k < particles.size(); k++)
            if (drags.scale[k] * drags.scale[k] * (particles.inverseMass[k] + fluidPart) >
                drags.scale[worst] * drags.scale[worst] * (particles.inverseMass[worst] + fluidPart))
                worst = k;
        const double inverseMass = particles.inverseMass[worst], drag = p.dragOf(particles.index[worst]);
        const double lambda = backend.isolatedParticleSlipEigenvalue(p, inverseMass);
        const double number = drag * p.timeStep * lambda;
        if (number >= 2.0) {
            std::ostringstream m;
            m << "exchange scheme 'explicit' is unstable at this drag and step for any configuration: "
              << "drag*dt*lambda_max(W) >= " << number << " must be < 2 (W = 1/m + Gamma P Gamma^T/(rho h^3), here for one particle ";
            if (drags.uniform)
                m << "of the smallest mass";
            else
                m << "alone, particle " << particles.index[worst] << " of mass " << particles.mass[worst] << " Da and drag " << drag << " Da/ps";
            m << "; stepSize must be < " << 2.0 / (drag * lambda) << " ps, i.e. drag*dt/m < " << 2.0 / (lambda / inverseMass)
              << ", and less where kernels overlap). Use the exchange scheme 'midpoint' (the default) or 'backward-euler', which are stable "
              << "for any drag.";
            throw Error(m.str());
        }
    }
}

void StabilityLimits::checkExplicitExchange(const ChannelParameters& p, const CoupledParticles& particles, StepBackend& backend) {
    // lambda_max(X W) = x lambda_max(S W S), the symmetric operator of DragExchange.h (S = I for equal drags).
    const ParticleDrags drags(p, particles);
    const ParticleOperator slipResponse = [&](const std::vector<Vec3>& q, std::vector<Vec3>& out) { backend.applySlipResponse(q, out); };
    std::vector<Vec3> scaled;
    const ParticleOperator scaledSlipResponse = [&](const std::vector<Vec3>& q, std::vector<Vec3>& out) {
        scaled.resize(q.size());
        for (std::size_t k = 0; k < q.size(); k++)
            scaled[k] = q[k] * drags.scale[k];
        backend.applySlipResponse(scaled, out);
        for (std::size_t k = 0; k < q.size(); k++)
            out[k] *= drags.scale[k];
    };
    const double lambda = lanczosLargestEigenvalue(drags.uniform ? slipResponse : scaledSlipResponse, particles.size());
    const double number = drags.reference * p.timeStep * lambda;
    if (number >= 2.0) {
        std::ostringstream m;
        m << "exchange scheme 'explicit' is unstable for this configuration: drag*dt*lambda_max(W) = " << number
          << " must be < 2 (W = 1/m + Gamma P Gamma^T/(rho h^3) with the kernels' overlaps";
        if (!drags.uniform)
            m << "; with each particle's own drag, drag*W is X W/dt, X = diag(drag_i dt), and its largest eigenvalue is that of "
              << drags.reference << " Da/ps times S W S, S = diag(sqrt(drag_i/" << drags.reference << "))";
        m << "; here stepSize < " << 2.0 / (drags.reference * lambda)
          << " ps). Use the exchange scheme 'midpoint' (the default) or 'backward-euler', which are stable for any drag.";
        throw Error(m.str());
    }
}

} // namespace SELM
