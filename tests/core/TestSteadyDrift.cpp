// Dynamics at steady state: under a constant force and no noise, the step-averaged particle velocity (which
// the two half drifts integrate into the positions) against the direct steady Stokes probe M F + F/drag, with one
// drag and with each particle's own; and the probe itself against M F (the quasi-steady scheme's) + F_i/drag_i.
#include "selm/HostChannelDynamics.h"
#include <cstdio>
#include <gtest/gtest.h>

using namespace SELM;
using OpenMM::Vec3;

namespace {

struct Drift {
    std::vector<Vec3> averaged, kept, probe;
};

// The kick and the O sub-step of InertialSplitting with the kernels held at fixed positions, to steady state.
Drift steadyDrift(ExchangeSchemeType scheme, const std::vector<double>& particleDrags = {}) {
    ChannelParameters p;
    p.grid = ChannelGrid(8, 8, 6, 1.0);
    p.timeStep = 2.0;
    p.temperature = 0.0;
    p.drag = 2000.0;
    p.exchangeScheme = scheme;
    p.exchangeTolerance = 1e-14;
    p.particleDrags = particleDrags;
    const std::vector<Vec3> X = {Vec3(2.2, 3.1, 1.4), Vec3(3.0, 3.3, 1.9), Vec3(5.5, 6.0, 4.2)};
    const std::vector<Vec3> F = {Vec3(1.0, 0.5, -0.3), Vec3(-0.2, 0.7, 0.4), Vec3(0.0, 0.0, 1.0)};
    const std::vector<double> masses = {1000.0, 3000.0, 500.0};
    const CoupledParticles particles(masses);
    HostStepBackend backend(p, particles);
    backend.configure(p);
    std::vector<Vec3> x = X, unused(3), f = F;
    backend.bind(x, unused, f);
    backend.locateAtPositions(StepPoint::Start, 0);
    auto exchange = DragExchange::create(p, particles);
    auto fluid = FluidScheme::create(p);
    std::vector<Vec3>& v = backend.exchangeVelocities();
    v.assign(3, Vec3());
    std::vector<Vec3> v1(3);
    Drift d;
    d.averaged.resize(3);
    for (int step = 0; step < 3000; step++) {
        for (int i = 0; i < 3; i++)
            v1[i] = v[i] + F[i] * (p.timeStep * particles.inverseMass[i]);
        v = v1;
        exchange->begin(backend);
        exchange->finish(backend);
        for (int i = 0; i < 3; i++)
            d.averaged[i] = (v1[i] + v[i]) * 0.5;
        fluid->advance(backend, 0.0);
    }
    d.kept = v;
    HostChannelDynamics dynamics(p, masses, 1);
    std::vector<Vec3> positions = X;
    dynamics.steadyVelocities(positions, F, d.probe);
    return d;
}

double maxRelativeDifference(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
    double scale = 0, diff = 0;
    for (std::size_t i = 0; i < a.size(); i++) {
        scale = std::max(scale, std::sqrt(b[i].dot(b[i])));
        diff = std::max(diff, std::sqrt((a[i] - b[i]).dot(a[i] - b[i])));
    }
    return diff / scale;
}

} // namespace

TEST(SteadyDrift, MidpointExchangeDriftsWithExactlyTheSteadyStokesVelocity) {
    const Drift d = steadyDrift(ExchangeSchemeType::Midpoint);
    // The average fluid velocity over the exchange, u + dt P Lambda F / (2 rho), solves the steady Stokes
    // problem exactly, and the average slip is F/drag: the positions move with M F + F/drag.
    EXPECT_LT(maxRelativeDifference(d.averaged, d.probe), 1e-9);
    // The kept (end of exchange) velocity is ahead of it by O(dt): positions, not velocities, measure mobility.
    EXPECT_GT(maxRelativeDifference(d.kept, d.probe), 1e-3);
}

TEST(SteadyDrift, BackwardEulerExchangeDriftsTooFastByHalfAStepOfW) {
    const Drift d = steadyDrift(ExchangeSchemeType::BackwardEuler);
    // The drag acts on the end-of-step slip, so the step-averaged slip is F/drag + dt W F / 2.
    EXPECT_GT(maxRelativeDifference(d.averaged, d.probe), 0.01);
}

TEST(SteadyDrift, WithEachParticlesOwnDragTheMidpointExchangeDriftsWithTheSteadyVelocity) {
    // Drags over three decades (drag dt/m = 4, 0.13 and 80): the average slip of each particle is F_i/drag_i.
    const std::vector<double> drags = {2000.0, 200.0, 20000.0};
    const Drift d = steadyDrift(ExchangeSchemeType::Midpoint, drags);
    EXPECT_LT(maxRelativeDifference(d.averaged, d.probe), 1e-9);
    std::printf("drags 2e3, 2e2, 2e4 Da/ps: step-averaged velocity against the probe %.1e\n", maxRelativeDifference(d.averaged, d.probe));
    // ... and each particle's own drag enters: the one-drag probe is far from it.
    EXPECT_GT(maxRelativeDifference(d.averaged, steadyDrift(ExchangeSchemeType::Midpoint).probe), 0.1);
}

TEST(SteadyDrift, TheProbeAddsEachParticlesOwnSlipToTheGrandMobility) {
    // M F from the quasi-steady scheme's probe (no slip), and F_i/drag_i: to round-off, with drags over six decades.
    ChannelParameters p;
    p.grid = ChannelGrid(8, 8, 6, 1.0);
    p.timeStep = 0.5;
    p.drag = 2000.0;
    p.particleDrags = {2.0, 0.0, 2e6, 0.0, 5e3};  // particle 1 and 3 keep the drag (3 is fixed), 5 is past the list
    const std::vector<Vec3> X = {Vec3(2.2, 3.1, 1.4), Vec3(3.0, 3.3, 1.9), Vec3(5.5, 6.0, 4.2), Vec3(1.0, 1.0, 1.0), Vec3(6.1, 2.2, 0.4),
                                 Vec3(4.4, 4.0, 3.1)};
    const std::vector<Vec3> F = {Vec3(1.0, 0.5, -0.3), Vec3(-0.2, 0.7, 0.4), Vec3(0.0, 0.0, 1.0), Vec3(3.0, 3.0, 3.0), Vec3(0.3, -0.9, 0.1),
                                 Vec3(-1.0, 0.2, 0.6)};
    const std::vector<double> masses = {1000.0, 3000.0, 500.0, 0.0, 800.0, 2000.0};
    ChannelParameters quasiSteady = p;
    quasiSteady.fluidScheme = FluidSchemeType::SteadyStokes;
    HostChannelDynamics dynamics(p, masses, 1), reference(quasiSteady, masses, 1);
    std::vector<Vec3> positions = X, withSlip, mobility;
    dynamics.steadyVelocities(positions, F, withSlip);
    reference.steadyVelocities(positions, F, mobility);
    double largest = 0.0, error = 0.0;
    for (std::size_t i = 0; i < X.size(); i++) {
        const Vec3 expected = masses[i] == 0.0 ? Vec3() : mobility[i] + F[i] / p.dragOf(i);
        largest = std::max(largest, std::sqrt(expected.dot(expected)));
        error = std::max(error, std::sqrt((withSlip[i] - expected).dot(withSlip[i] - expected)));
    }
    EXPECT_EQ(withSlip[3], Vec3()) << "the fixed particle";
    EXPECT_LT(error, 1e-14 * largest);
    std::printf("probe - (M F + F_i/drag_i): %.2e of the largest velocity\n", error / largest);
}
