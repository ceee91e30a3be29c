#include "selm/ChannelParameters.h"
#include <cmath>
#include <openmm/OpenMMException.h>
#include <sstream>
#include <SimTKOpenMMRealType.h>

namespace SELM {

using OpenMM::OpenMMException;

namespace {
std::string joined(const std::vector<std::string>& names) {
    std::string s;
    for (std::size_t i = 0; i < names.size(); i++)
        s += (i ? ", '" : "'") + names[i] + "'";
    return s;
}
} // namespace

double ChannelParameters::kT() const { return BOLTZ * temperature; }

namespace ParameterChecks {

void positive(const std::string& name, double value, const std::string& unit) {
    if (!(value > 0.0) || !std::isfinite(value)) {
        std::ostringstream m;
        m << "SELMChannelIntegrator: " << name << " = " << value << " " << unit << " is not allowed; it must be a finite number > 0";
        throw OpenMMException(m.str());
    }
}

void nonNegative(const std::string& name, double value, const std::string& unit) {
    if (!(value >= 0.0) || !std::isfinite(value)) {
        std::ostringstream m;
        m << "SELMChannelIntegrator: " << name << " = " << value << " " << unit << " is not allowed; it must be a finite number >= 0";
        throw OpenMMException(m.str());
    }
}

void gridSize(int nx, int ny, int nz, int minXY) {
    if (nx < minXY || ny < minXY || nz < 2) {
        std::ostringstream m;
        m << "SELMChannelIntegrator: gridSize = (" << nx << ", " << ny << ", " << nz << ") is not allowed; it needs Nx >= " << minXY
          << " and Ny >= " << minXY << " (at least the kernel's support, so that no kernel wraps onto itself) and Nz >= 2 (one interior w level)";
        throw OpenMMException(m.str());
    }
}

} // namespace ParameterChecks

void ChannelParameters::validate() const {
    ParameterChecks::gridSize(grid.nx, grid.ny, grid.nz, PeskinKernel(kernel).width());
    ParameterChecks::positive("gridSpacing", grid.h, "nm");
    ParameterChecks::positive("stepSize", timeStep, "ps");
    ParameterChecks::nonNegative("temperature", temperature, "K");
    ParameterChecks::positive("fluidDensity", fluidDensity, "Da/nm^3");
    ParameterChecks::positive("fluidViscosity", fluidViscosity, "Da/(nm ps)");
    ParameterChecks::positive("drag", drag, "Da/ps");
    if (!(exchangeTolerance > 0.0 && exchangeTolerance < 1.0)) {
        std::ostringstream m;
        m << "SELMChannelIntegrator: exchangeTolerance = " << exchangeTolerance << " is not allowed; it must lie in (0, 1)";
        throw OpenMMException(m.str());
    }
}

std::string ChannelParameters::name(FluidSchemeType t) {
    return t == FluidSchemeType::CrankNicolsonStokes ? "crank-nicolson" : t == FluidSchemeType::EulerMaruyama ? "euler-maruyama" : "steady-stokes";
}
std::string ChannelParameters::name(ExchangeSchemeType t) {
    return t == ExchangeSchemeType::Midpoint ? "midpoint" : t == ExchangeSchemeType::BackwardEuler ? "backward-euler" : "explicit";
}
std::vector<std::string> ChannelParameters::fluidSchemeNames() { return {"crank-nicolson", "euler-maruyama", "steady-stokes"}; }
std::vector<std::string> ChannelParameters::exchangeSchemeNames() { return {"midpoint", "backward-euler", "explicit"}; }

FluidSchemeType ChannelParameters::parseFluidScheme(const std::string& s) {
    if (s == "crank-nicolson")
        return FluidSchemeType::CrankNicolsonStokes;
    if (s == "euler-maruyama")
        return FluidSchemeType::EulerMaruyama;
    if (s == "steady-stokes")
        return FluidSchemeType::SteadyStokes;
    throw OpenMMException("SELMChannelIntegrator: fluidScheme = '" + s + "' is unknown; the fluid schemes are " + joined(fluidSchemeNames()));
}

ExchangeSchemeType ChannelParameters::parseExchangeScheme(const std::string& s) {
    if (s == "midpoint")
        return ExchangeSchemeType::Midpoint;
    if (s == "backward-euler")
        return ExchangeSchemeType::BackwardEuler;
    if (s == "explicit")
        return ExchangeSchemeType::Explicit;
    throw OpenMMException("SELMChannelIntegrator: exchangeScheme = '" + s + "' is unknown; the exchange schemes are " + joined(exchangeSchemeNames()));
}

} // namespace SELM
