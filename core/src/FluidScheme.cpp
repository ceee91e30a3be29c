#include "selm/FluidScheme.h"
#include "selm/StaggeredOperators.h"
#include <limits>

namespace SELM {

std::unique_ptr<FluidScheme> FluidScheme::create(const ChannelParameters& p, const ChannelTransforms& transforms, PressureProjection& projection) {
    if (p.fluidScheme == FluidSchemeType::EulerMaruyama)
        return std::make_unique<EulerMaruyamaFluid>(p, projection);
    if (p.fluidScheme == FluidSchemeType::CrankNicolsonStokes)
        return std::make_unique<CrankNicolsonStokesFluid>(p, transforms);
    return nullptr;  // the quasi-steady scheme has no fluid state to advance
}

EulerMaruyamaFluid::EulerMaruyamaFluid(const ChannelParameters& p, PressureProjection& projection)
    : grid_(p.grid), dtOverRho_(p.timeStep / p.fluidDensity), viscosity_(p.fluidViscosity), projection_(projection), work_(p.grid) {}

void EulerMaruyamaFluid::advance(FaceField& u, const FaceField* forcing) {
    StaggeredOperators::applyFaceLaplacian(grid_, u, viscosity_, work_);
    if (forcing != nullptr)
        addScaled(work_, 1.0, *forcing);
    projection_.project(work_);
    addScaled(u, dtOverRho_, work_);
}

CrankNicolsonStokesFluid::CrankNicolsonStokesFluid(const ChannelParameters& p, const ChannelTransforms& transforms)
    : grid_(p.grid), rhoOverDt_(p.fluidDensity / p.timeStep), halfViscosity_(0.5 * p.fluidViscosity),
      solver_(transforms, rhoOverDt_, halfViscosity_), rhs_(p.grid) {}

double CrankNicolsonStokesFluid::stabilityLimit() const { return std::numeric_limits<double>::infinity(); }

void CrankNicolsonStokesFluid::advance(FaceField& u, const FaceField* forcing) {
    rhs_ = u;
    StaggeredOperators::applyFaceLaplacian(grid_, u, halfViscosity_, rhs_, rhoOverDt_);
    if (forcing != nullptr)
        addScaled(rhs_, 1.0, *forcing);
    solver_.solve(rhs_, u);
}

} // namespace SELM
