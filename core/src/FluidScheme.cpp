#include "selm/FluidScheme.h"
#include <limits>

namespace SELM {

std::unique_ptr<FluidScheme> FluidScheme::create(const ChannelParameters& p) {
    if (p.fluidScheme == FluidSchemeType::EulerMaruyama)
        return std::make_unique<EulerMaruyamaFluid>(p);
    if (p.fluidScheme == FluidSchemeType::CrankNicolsonStokes)
        return std::make_unique<CrankNicolsonStokesFluid>(p);
    return nullptr;
}

EulerMaruyamaFluid::EulerMaruyamaFluid(const ChannelParameters& p) : dtOverRho_(p.timeStep / p.fluidDensity), viscosity_(p.fluidViscosity) {}

void EulerMaruyamaFluid::advance(StepBackend& b, double forcingScale) {
    b.applyFaceLaplacian(FieldRole::Fluid, viscosity_, FieldRole::FluidIncrement, 0.0, 1.0);
    if (forcingScale != 0.0) {
        b.generateThermalForcing(FieldRole::ThermalForcing, forcingScale);
        b.addScaled(FieldRole::FluidIncrement, 1.0, FieldRole::ThermalForcing);
    }
    b.project(FieldRole::FluidIncrement);
    // The mean column's change is dt/rho times the increment's (the projection leaves the mean mode of u, v alone).
    b.recordWallMoments(FieldRole::FluidIncrement, -1.0);
    b.addScaled(FieldRole::Fluid, dtOverRho_, FieldRole::FluidIncrement);
}

CrankNicolsonStokesFluid::CrankNicolsonStokesFluid(const ChannelParameters& p)
    : rhoOverDt_(p.fluidDensity / p.timeStep), halfViscosity_(0.5 * p.fluidViscosity) {}

double CrankNicolsonStokesFluid::stabilityLimit() const { return std::numeric_limits<double>::infinity(); }

void CrankNicolsonStokesFluid::advance(StepBackend& b, double forcingScale) {
    // The flow's forcing c joins the right-hand side in the mean mode; the wall moments are rho/dt (u - u').
    StepBackend::ModeRightHandSide rhs;
    rhs.flowScale = 1.0;
    rhs.momentsAfter = -rhoOverDt_;
    if (forcingScale != 0.0 && !b.forcingInModes()) {
        b.recordWallMoments(FieldRole::Fluid, rhoOverDt_);
        b.generateThermalForcing(FieldRole::RightHandSide, forcingScale);
        b.applyFaceLaplacian(FieldRole::Fluid, halfViscosity_, FieldRole::RightHandSide, 1.0, 0.0);
        b.addScaled(FieldRole::RightHandSide, rhoOverDt_, FieldRole::Fluid);
        b.toModes(StokesSolve::CrankNicolson, FieldRole::RightHandSide);
        b.solveInModes(StokesSolve::CrankNicolson, rhs, FieldRole::Fluid);
        return;
    }
    b.toModes(StokesSolve::CrankNicolson, FieldRole::Fluid);
    rhs.helmholtz = true;
    rhs.a = rhoOverDt_;
    rhs.b = halfViscosity_;
    rhs.forcingScale = forcingScale;
    rhs.momentsBefore = rhoOverDt_;
    b.solveInModes(StokesSolve::CrankNicolson, rhs, FieldRole::Fluid);
}

} // namespace SELM
