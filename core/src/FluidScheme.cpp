#include "selm/FluidScheme.h"
#include "selm/StaggeredOperators.h"
#include <limits>

namespace SELM {

std::unique_ptr<FluidScheme> FluidScheme::create(const ChannelParameters& p, const ChannelTransforms& transforms, PressureProjection& projection,
                                                 const Parallel& parallel) {
    if (p.fluidScheme == FluidSchemeType::EulerMaruyama)
        return std::make_unique<EulerMaruyamaFluid>(p, projection, parallel);
    if (p.fluidScheme == FluidSchemeType::CrankNicolsonStokes)
        return std::make_unique<CrankNicolsonStokesFluid>(p, transforms, parallel);
    return nullptr;  // the quasi-steady scheme has no fluid state to advance
}

EulerMaruyamaFluid::EulerMaruyamaFluid(const ChannelParameters& p, PressureProjection& projection, const Parallel& parallel)
    : grid_(p.grid), dtOverRho_(p.timeStep / p.fluidDensity), viscosity_(p.fluidViscosity), projection_(projection), parallel_(parallel),
      work_(p.grid) {}

void EulerMaruyamaFluid::advance(FaceField& u, const ForcingRequest* forcing) {
    StaggeredOperators::applyFaceLaplacian(grid_, u, viscosity_, work_, 0.0, parallel_);
    if (forcing != nullptr) {
        forcing->generator->generate(forcing->normals, forcing->scale, forcing_);
        addScaled(work_, 1.0, forcing_);
    }
    projection_.project(work_);
    addScaled(u, dtOverRho_, work_);
}

CrankNicolsonStokesFluid::CrankNicolsonStokesFluid(const ChannelParameters& p, const ChannelTransforms& transforms, const Parallel& parallel)
    : grid_(p.grid), parallel_(parallel), rhoOverDt_(p.fluidDensity / p.timeStep), halfViscosity_(0.5 * p.fluidViscosity),
      solver_(transforms, rhoOverDt_, halfViscosity_, parallel), scratch_(p.grid) {}

double CrankNicolsonStokesFluid::stabilityLimit() const { return std::numeric_limits<double>::infinity(); }

void CrankNicolsonStokesFluid::advance(FaceField& u, const ForcingRequest* forcing) {
    if (forcing != nullptr && !forcing->generator->generatesModes()) {
        // A real-space generator: the right-hand side (rho/dt + mu/2 Lf) u + g in real space (O(N)), then one
        // xy transform of it.
        forcing->generator->generate(forcing->normals, forcing->scale, scratch_);
        StaggeredOperators::applyFaceLaplacian(grid_, u, halfViscosity_, scratch_, 1.0, parallel_);
        addScaled(scratch_, rhoOverDt_, u);
        solver_.solve(scratch_, u);
        return;
    }
    // Otherwise mode by mode: one xy transform of u, and the forcing generated straight in mode space.
    solver_.toModes(u);
    SpectralArray* modes = solver_.modes();
    solver_.modeSolver().applyHelmholtz(rhoOverDt_, halfViscosity_, modes[0], modes[1], modes[2]);
    if (forcing != nullptr)
        forcing->generator->addModes(forcing->normals, forcing->scale, modes);
    solver_.solveModesInto(u);
}

} // namespace SELM
