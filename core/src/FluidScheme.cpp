#include "selm/FluidScheme.h"
#include "selm/StaggeredOperators.h"
#include <limits>

namespace SELM {

std::unique_ptr<FluidScheme> FluidScheme::create(const ChannelParameters& p, const ChannelTransforms& transforms, PressureProjection& projection) {
    if (p.fluidScheme == FluidSchemeType::EulerMaruyama)
        return std::make_unique<EulerMaruyamaFluid>(p, projection);
    return std::make_unique<CrankNicolsonStokesFluid>(p, transforms);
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
    : transforms_(transforms), rhoOverDt_(p.fluidDensity / p.timeStep), halfViscosity_(0.5 * p.fluidViscosity), solver_(p.grid), rhs_(p.grid) {
    solver_.configure(rhoOverDt_, halfViscosity_);
    for (int c = 0; c < 3; c++)
        spectrum_[c] = transforms.makeSpectrum(p.grid.columnLength(c));
}

double CrankNicolsonStokesFluid::stabilityLimit() const { return std::numeric_limits<double>::infinity(); }

void CrankNicolsonStokesFluid::advance(FaceField& u, const FaceField* forcing) {
    const ChannelGrid& g = transforms_.grid();
    rhs_ = u;
    StaggeredOperators::applyFaceLaplacian(g, u, halfViscosity_, rhs_, rhoOverDt_);
    if (forcing != nullptr)
        addScaled(rhs_, 1.0, *forcing);
    for (int c = 0; c < 3; c++)
        transforms_.forwardXY(g.columnLength(c), rhs_[c].data(), spectrum_[c].data());
    solver_.solve(spectrum_[0], spectrum_[1], spectrum_[2]);
    const double norm = 1.0 / ((double) g.nx * g.ny);
    for (int c = 0; c < 3; c++) {
        transforms_.inverseXY(g.columnLength(c), spectrum_[c].data(), u[c].data());
        for (double& x : u[c])
            x *= norm;
    }
}

} // namespace SELM
