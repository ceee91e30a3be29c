// Leaving the quasi-steady scheme ("steady-stokes") for an inertial one mid-run, or loading a quasi-steady checkpoint
// into an inertial Context, starts the fluid from its equilibrium distribution: kT/2 per divergence-free mode. The
// quasi-steady flow, whose energy per mode is far from kT/2 (several times it over this grid's modes), is not a state
// of the inertial fluid and never becomes one. At the switch the particles' velocities are drawn from Maxwell-Boltzmann
// too: the quasi-steady (X^{n+1} - X^n)/dt they carried is far hotter than kT/m.
#include "SELMTestSystems.h"
#include <SimTKOpenMMRealType.h>
#include <cmath>
#include <cstdlib>
#include <gtest/gtest.h>
#include <sstream>

using namespace SELM;
using namespace SELM::Test;
using OpenMM::Vec3;

namespace {

const Channel channel{8, 8, 6, 1.0};
const double temperature = 298.15, kT = BOLTZ * temperature;
const int samples = 48;

// At dt = 0.01 ps the quasi-steady flow has tens of times kT/2 per mode (its covariance is 2 kT (-Lf)^-1/(mu h^3 dt)).
// A light bead: its quasi-steady velocity (X^{n+1} - X^n)/dt has m <v^2> = 2 kT m M/dt, about 0.05 kT per component
// here, so the velocity it keeps takes a negligible energy from the fluid (< 0.5% of the fluid's, below one standard
// error of the mean below).
std::unique_ptr<OpenMM::System> system() { return trappedParticles(channel, {Vec3(4.2, 3.7, 2.9)}, 100.0, 300.0); }

std::unique_ptr<SELMChannelIntegrator> integrator(const std::string& fluid, double dt, int seed) {
    auto i = waterIntegrator(channel, dt, 2e4, temperature);
    i->setFluidScheme(fluid);
    i->setRandomNumberSeed(seed);
    i->setDeterministicTransforms(true);  // many schemes and Contexts: no timed FFTW planning for each
    return i;
}

// The fluid's kinetic energy over its equilibrium mean D kT/2; each sample of a fluid in equilibrium is a mean of D
// independent chi-square(1) variables over D, with standard deviation sqrt(2/D).
double energyRatio(SELMChannelIntegrator& i) { return i.getFluidKineticEnergy() / (0.5 * kT * i.getFluidDegreesOfFreedom()); }

void expectEquipartition(const std::vector<double>& ratios, long long modes, const std::string& what) {
    double mean = 0.0, var = 0.0;
    for (double r : ratios)
        mean += r / ratios.size();
    for (double r : ratios)
        var += (r - mean) * (r - mean) / (ratios.size() - 1);
    const double se = std::sqrt(2.0 / (double) modes / ratios.size());
    std::cout << what << ": <KE>/(D kT/2) = " << mean << " +- " << se << " (SE from the chi-square law; from the samples "
              << std::sqrt(var / ratios.size()) << "), " << ratios.size() << " samples of D = " << modes << " modes" << std::endl;
    EXPECT_NEAR(mean, 1.0, 4.0 * se) << what;
}

class LeavingQuasiSteady : public ::testing::TestWithParam<std::string> {
protected:
    void SetUp() override {
        loadPlugins();
    }
    OpenMM::Platform& platform() { return OpenMM::Platform::getPlatformByName(GetParam()); }
};

} // namespace

TEST_P(LeavingQuasiSteady, SwitchingToAnInertialSchemeStartsTheFluidAtEquilibrium) {
    // dt = 0.01 ps: nu dt/h^2 = 0.01, where one euler-maruyama step from equilibrium changes the energy by ~(nu dt lambda)^2.
    for (const std::string inertial : {"crank-nicolson", "euler-maruyama"}) {
        auto s = system();
        auto i = integrator("steady-stokes", 0.01, 11);
        OpenMM::Context context(*s, *i, platform());
        context.setPositions({Vec3(4.2, 3.7, 2.9)});
        std::vector<double> ratios, quasiSteady;
        for (int n = 0; n < samples; n++) {
            i->setFluidScheme("steady-stokes");
            i->step(3);
            quasiSteady.push_back(energyRatio(*i));
            i->setFluidScheme(inertial);
            i->step(1);
            ratios.push_back(energyRatio(*i));
        }
        expectEquipartition(ratios, i->getFluidDegreesOfFreedom(), GetParam() + " steady-stokes -> " + inertial);
        double quasiSteadyMean = 0.0;
        for (double r : quasiSteady)
            quasiSteadyMean += r / quasiSteady.size();
        EXPECT_GT(quasiSteadyMean, 2.0) << "the quasi-steady flow is what the inertial fluid must not start from";
        EXPECT_EQ(context.getState(0).getStepCount(), 4 * samples);
    }
}

TEST_P(LeavingQuasiSteady, AQuasiSteadyCheckpointGivesAnInertialContextAnEquilibriumFluid) {
    std::vector<double> ratios;
    long long modes = 0;
    for (int n = 0; n < samples; n++) {
        auto s = system();
        auto steady = integrator("steady-stokes", 0.01, 100 + n);
        OpenMM::Context steadyContext(*s, *steady, platform());
        steadyContext.setPositions({Vec3(4.2, 3.7, 2.9)});
        steady->step(3);
        std::stringstream checkpoint;
        steadyContext.createCheckpoint(checkpoint);
        auto inertial = integrator("crank-nicolson", 0.01, 1);
        OpenMM::Context inertialContext(*s, *inertial, platform());
        inertialContext.loadCheckpoint(checkpoint);
        EXPECT_EQ(inertialContext.getState(OpenMM::State::Positions).getPositions(), steadyContext.getState(OpenMM::State::Positions).getPositions());
        inertial->step(1);
        ratios.push_back(energyRatio(*inertial));
        modes = inertial->getFluidDegreesOfFreedom();
    }
    expectEquipartition(ratios, modes, GetParam() + " steady-stokes checkpoint -> crank-nicolson");
}

TEST_P(LeavingQuasiSteady, SwitchingToAnInertialSchemeDrawsTheParticlesVelocitiesFromMaxwellBoltzmann) {
    // 216 free beads of 1e5 Da on a lattice; in the quasi-steady scheme their velocities (X^{n+1} - X^n)/dt have
    // m <v^2>/kT = 2 m M/dt, hundreds here. The switch takes effect at the next step, whose exchange (midpoint, exact
    // for the Gibbs-Boltzmann distribution) keeps Maxwell-Boltzmann velocities in it: after that step m v^2/kT over
    // the 3 x 216 components has mean 1 and standard error sqrt(2/648) = 0.056 (the components are independent
    // normals up to the exchange's weak correlation of overlapping beads).
    const double mass = 1e5;
    std::vector<Vec3> lattice;
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < 6; j++)
            for (int k = 0; k < 6; k++)
                lattice.push_back(Vec3(0.6 + 1.3 * i, 0.6 + 1.3 * j, 0.7 + 0.9 * k));
    for (const std::string inertial : {"crank-nicolson", "euler-maruyama"}) {
        auto s = trappedParticles(channel, lattice, mass, 0.0);
        auto i = integrator("steady-stokes", 0.01, 23);
        OpenMM::Context context(*s, *i, platform());
        context.setPositions(lattice);
        i->step(4);
        auto energy = [&](const std::vector<Vec3>& v) {
            double e = 0.0;
            for (const Vec3& x : v)
                e += mass * x.dot(x) / kT;
            return e / (3.0 * v.size());
        };
        const double hot = energy(context.getState(OpenMM::State::Velocities).getVelocities());
        i->setFluidScheme(inertial);
        i->step(1);
        const std::vector<Vec3> v = context.getState(OpenMM::State::Velocities).getVelocities();
        const double se = std::sqrt(2.0 / (3.0 * v.size()));
        std::cout << GetParam() << " steady-stokes -> " << inertial << ": m<v^2>/kT " << hot << " before the switch, " << energy(v) << " +- " << se
                  << " after its first step" << std::endl;
        EXPECT_GT(hot, 5.0) << "the quasi-steady velocities are what the inertial step must not start from";
        EXPECT_NEAR(energy(v), 1.0, 4.0 * se) << GetParam() << " " << inertial;
    }
}

INSTANTIATE_TEST_SUITE_P(Platforms, LeavingQuasiSteady, ::testing::ValuesIn(platformNames()));
