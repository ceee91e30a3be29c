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
    b.applyFaceLaplacian(FieldRole::Fluid, viscosity_, FieldRole::FluidIncrement, 0.0);
    if (forcingScale != 0.0) {
        b.generateThermalForcing(FieldRole::ThermalForcing, forcingScale);
        b.addScaled(FieldRole::FluidIncrement, 1.0, FieldRole::ThermalForcing);
    }
    b.project(FieldRole::FluidIncrement);
    b.addScaled(FieldRole::Fluid, dtOverRho_, FieldRole::FluidIncrement);
}

CrankNicolsonStokesFluid::CrankNicolsonStokesFluid(const ChannelParameters& p)
    : rhoOverDt_(p.fluidDensity / p.timeStep), halfViscosity_(0.5 * p.fluidViscosity) {}

double CrankNicolsonStokesFluid::stabilityLimit() const { return std::numeric_limits<double>::infinity(); }

void CrankNicolsonStokesFluid::advance(StepBackend& b, double forcingScale) {
    if (forcingScale != 0.0 && !b.forcingInModes()) {
        b.generateThermalForcing(FieldRole::RightHandSide, forcingScale);
        b.applyFaceLaplacian(FieldRole::Fluid, halfViscosity_, FieldRole::RightHandSide, 1.0);
        b.addScaled(FieldRole::RightHandSide, rhoOverDt_, FieldRole::Fluid);
        b.solveStokes(StokesSolve::CrankNicolson, FieldRole::RightHandSide, FieldRole::Fluid);
        return;
    }
    b.toModes(StokesSolve::CrankNicolson, FieldRole::Fluid);
    StepBackend::ModeRightHandSide rhs;
    rhs.helmholtz = true;
    rhs.a = rhoOverDt_;
    rhs.b = halfViscosity_;
    rhs.forcingScale = forcingScale;
    b.solveInModes(StokesSolve::CrankNicolson, rhs, FieldRole::Fluid);
}

} // namespace SELM
