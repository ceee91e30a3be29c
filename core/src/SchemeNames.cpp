#include "selm/SchemeNames.h"

namespace SELM {

const SchemeTable<FluidSchemeType>& fluidSchemes() {
    static const SchemeTable<FluidSchemeType> table(
        "fluidScheme", "the fluid schemes",
        {{FluidSchemeType::CrankNicolsonStokes, "crank-nicolson", "Crank-Nicolson with an exact Stokes solve; equilibrium-exact and stable at every step"},
         {FluidSchemeType::EulerMaruyama, "euler-maruyama", "the paper's explicit step with exact projection; stable for nu dt/h^2 <= 1/6"},
         {FluidSchemeType::SteadyStokes, "steady-stokes", "quasi-steady (overdamped) Stokes: particles move with the steady flow (Brownian dynamics)"}});
    return table;
}

const SchemeTable<ExchangeSchemeType>& exchangeSchemes() {
    static const SchemeTable<ExchangeSchemeType> table(
        "exchangeScheme", "the exchange schemes",
        {{ExchangeSchemeType::Midpoint, "midpoint", "implicit midpoint; equilibrium-exact and stable for any drag, exact steady drift"},
         {ExchangeSchemeType::BackwardEuler, "backward-euler", "L-stable and equilibrium-exact for any drag; damps the slip in one step"},
         {ExchangeSchemeType::Explicit, "explicit", "the paper's Euler-Maruyama; stable for drag dt lambda_max(W) < 2"}});
    return table;
}

const SchemeTable<PeskinKernel::Type>& kernels() {
    static const SchemeTable<PeskinKernel::Type> table(
        "kernel", "the kernels",
        {{PeskinKernel::Type::ThreePoint, "peskin3", "Peskin's 3-point kernel (Roma, Peskin & Berger 1999)"},
         {PeskinKernel::Type::FourPoint, "peskin4", "Peskin's 4-point kernel (Peskin 2002)"},
         {PeskinKernel::Type::SixPoint, "peskin6", "the C^3 6-point kernel (Bao, Kaye & Peskin 2016)"}});
    return table;
}

const SchemeTable<ThermalForcingType>& thermalForcings() {
    static const SchemeTable<ThermalForcingType> table(
        "thermalForcing", "the generators",
        {{ThermalForcingType::Spectral, "spectral", "by FFT and DST, one normal per face (the paper's)"},
         {ThermalForcingType::StochasticStress, "stochastic-stress", "the divergence of random stresses, O(N), about three normals per face"}});
    return table;
}

const SchemeTable<FluidOverlap>& fluidStepOverlaps() {
    static const SchemeTable<FluidOverlap> table(
        "fluidStepOverlap", "the choices",
        {{FluidOverlap::WhenItPays, "auto", "beside the next step's forces on two threads when those take long enough for it to pay"},
         {FluidOverlap::Never, "never", "the fluid step always runs in turn"},
         {FluidOverlap::Always, "always", "beside the next step's forces whenever there are threads to run it"}});
    return table;
}

namespace {
template <class Type>
std::vector<std::pair<std::string, std::string>> optionsOf(const SchemeTable<Type>& table) {
    std::vector<std::pair<std::string, std::string>> all;
    for (const SchemeName<Type>& o : table.options())
        all.emplace_back(o.name, o.description);
    return all;
}
} // namespace

std::vector<std::pair<std::string, std::string>> schemeOptions(const std::string& setting) {
    if (setting == fluidSchemes().setting())
        return optionsOf(fluidSchemes());
    if (setting == exchangeSchemes().setting())
        return optionsOf(exchangeSchemes());
    if (setting == kernels().setting())
        return optionsOf(kernels());
    if (setting == thermalForcings().setting())
        return optionsOf(thermalForcings());
    if (setting == fluidStepOverlaps().setting())
        return optionsOf(fluidStepOverlaps());
    throw Error("no setting is called '" + setting + "'; the named settings are 'fluidScheme', 'exchangeScheme', 'kernel', 'thermalForcing', 'fluidStepOverlap'");
}

} // namespace SELM
