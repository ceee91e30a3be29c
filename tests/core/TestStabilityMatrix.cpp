// The stable schemes at the extremes a user can push them to: drag 1e-6 to 1e12 Da/ps, steps 1e-3 to 1e3 times
// the explicit fluid limit h^2/(6 nu), masses 1 to 1e7 Da, temperatures 0 and 1e4 K, a bead 0.1 h from a wall,
// overlapping beads, 1000 beads in a 10^3 channel, grids as thin as Nz = 2 and as flat as 128 x 128 x 4, odd and
// even sizes. Each case runs 200 steps (an amplification above 1 by 1e-3 would grow 20%) and checks a finite
// state, D u = 0, and the temperature where it applies; at zero temperature, where the dynamics only dissipates,
// that the energy decays. The explicit schemes run at 0.9 times their limits and are refused at 1.1 times.
// (Particles that a step carries out of the channel stop with a clear error: not an instability, so the noisy
// cases hold their beads in traps, of width below 0.2 h, that keep them in.)
#include "selm/HostChannelDynamics.h"
#include "selm/Lanczos.h"
#include "selm/SchemeNames.h"
#include "selm/StaggeredOperators.h"
#include <SimTKOpenMMRealType.h>
#include <gtest/gtest.h>
#include "selm/Error.h"
#include <random>

using namespace SELM;
using OpenMM::Vec3;

namespace {

double fluidLimit(const ChannelParameters& p) { return p.grid.h * p.grid.h / (6.0 * p.kinematicViscosity()); }

double maxDivergence(const ChannelGrid& g, const FaceField& u) {
    CellField div;
    StaggeredOperators::divergence(g, u, div);
    double m = 0;
    for (double d : div)
        m = std::max(m, std::abs(d));
    return m;
}

void expectDivergenceFree(const ChannelGrid& g, const FaceField& u, const std::string& what) {
    EXPECT_LT(maxDivergence(g, u), 1e-10 * std::max(maxAbs(u), 1e-300) / g.h) << what;
}

// Beads with the hard ones first: two at wallDistance from the bottom and top walls, and a pair 0.3 h apart.
std::vector<Vec3> trickyBeads(const ChannelGrid& g, int n, double margin, double wallDistance) {
    std::vector<Vec3> x;
    const double lz = g.lengthZ();
    const Vec3 special[] = {Vec3(1.3, 1.7, wallDistance), Vec3(2.9, 0.4, lz - wallDistance), Vec3(2.0, 2.0, 0.5 * lz), Vec3(2.3, 2.1, 0.5 * lz + 0.1)};
    for (int i = 0; i < n && i < 4; i++)
        x.push_back(special[i]);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> uniform(0, 1);
    while ((int) x.size() < n)
        x.push_back(Vec3(g.lengthX() * uniform(rng), g.lengthY() * uniform(rng), margin + (lz - 2 * margin) * uniform(rng)));
    return x;
}

std::string describe(const ChannelParameters& p, double mass) {
    std::ostringstream s;
    s << p.grid.nx << "x" << p.grid.ny << "x" << p.grid.nz << " " << exchangeSchemes().name(p.exchangeScheme) << " drag " << p.drag
      << " dt " << p.timeStep / fluidLimit(p) << " h^2/(6 nu) m " << mass << " T " << p.temperature;
    return s.str();
}

// T = 0, beads at rest in traps at tricky places (0.1 h from the walls, overlapping), a weak flow to start from:
// the energy (fluid, particles, traps) may only decay.
void dissipativeCase(ExchangeSchemeType exchange, double drag, double stepInLimits, double mass) {
    ChannelParameters p;
    p.grid = ChannelGrid(8, 8, 6, 1.0);
    p.exchangeScheme = exchange;
    p.drag = drag;
    p.temperature = 0.0;
    p.timeStep = stepInLimits * fluidLimit(p);
    const int n = 6;
    HostChannelDynamics dynamics(p, std::vector<double>(n, mass), 7);
    // The weak flow: a thermal sample at 1e-12 K (its speed times dt stays far below h).
    ChannelParameters warm = p;
    warm.temperature = 1e-12;
    HostChannelDynamics sampler(warm, {}, 8);
    dynamics.setFluidVelocity(sampler.fluidVelocity());
    const double K = 0.25 * mass / (p.timeStep * p.timeStep);  // omega0 dt = 1/2
    const std::vector<Vec3> anchors = trickyBeads(p.grid, n, 0.5, 0.1 * p.grid.h);
    std::vector<Vec3> x = anchors, v(n), f(n);
    auto energy = [&]() {
        double e = dynamics.fluidKineticEnergy() + dynamics.particleKineticEnergy(v);
        for (int i = 0; i < n; i++)
            e += 0.5 * K * (x[i] - anchors[i]).dot(x[i] - anchors[i]);
        return e;
    };
    const double start = energy();
    double largest = start;
    for (int s = 0; s < 200; s++) {
        for (int i = 0; i < n; i++)
            f[i] = (anchors[i] - x[i]) * K;
        ASSERT_NO_THROW(dynamics.step(x, v, f)) << describe(p, mass) << " at step " << s;
        largest = std::max(largest, energy());
    }
    EXPECT_LT(largest, 1.5 * start) << describe(p, mass);
    EXPECT_LE(energy(), 1.001 * start) << describe(p, mass);
    expectDivergenceFree(p.grid, dynamics.fluidVelocity(), describe(p, mass));
}

// T > 0 with beads in traps: finite, divergence-free, and the fluid at kT/2 per mode (it starts from its
// equilibrium sample, so within 6 standard deviations of one sample, sqrt(2/modes), or 15% on small grids).
void noisyCase(ChannelParameters p, int n, double mass, double margin, int steps = 200) {
    HostChannelDynamics dynamics(p, std::vector<double>(n, mass), 9);
    const double kT = p.kT();
    // Traps as stiff as omega0 dt = 1.4 allows, up to a width of 0.05 h; the beads near the walls sit 6 widths
    // away from them.
    const double K = std::min(2.0 * mass / (p.timeStep * p.timeStep), kT / std::pow(0.05 * p.grid.h, 2));
    const double width = std::sqrt(kT / K);
    if (n > 0) {
        ASSERT_LE(width, 0.15 * p.grid.h) << "this case cannot hold its beads: " << describe(p, mass);
    }
    const std::vector<Vec3> anchors = trickyBeads(p.grid, n, margin, 6 * width);
    std::vector<Vec3> x = anchors, v(n), f(n);
    for (int s = 0; s < steps; s++) {
        for (int i = 0; i < n; i++)
            f[i] = (anchors[i] - x[i]) * K;
        ASSERT_NO_THROW(dynamics.step(x, v, f)) << describe(p, mass) << " at step " << s;
    }
    expectDivergenceFree(p.grid, dynamics.fluidVelocity(), describe(p, mass));
    const double perMode = dynamics.fluidKineticEnergy() / (0.5 * kT * p.grid.numDivergenceFreeModes());
    EXPECT_NEAR(perMode, 1.0, std::max(0.15, 6 * std::sqrt(2.0 / p.grid.numDivergenceFreeModes()))) << describe(p, mass);
}

} // namespace

TEST(StabilityMatrix, ZeroTemperatureEnergyDecaysForEveryDragStepAndMass) {
    for (ExchangeSchemeType exchange : {ExchangeSchemeType::Midpoint, ExchangeSchemeType::BackwardEuler})
        for (double drag : {1e-6, 1.0, 1e4, 1e8, 1e12})
            for (double step : {1e-3, 1.0, 1e3})
                for (double mass : {1.0, 1e7})
                    dissipativeCase(exchange, drag, step, mass);
}

TEST(StabilityMatrix, FluidAloneAtTenThousandKelvinForEveryStep) {
    for (double step : {1e-3, 1.0, 1e3}) {
        ChannelParameters p;
        p.grid = ChannelGrid(8, 8, 6, 1.0);
        p.temperature = 1e4;
        p.drag = 1.0;
        p.timeStep = step * fluidLimit(p);
        noisyCase(p, 0, 1.0, 1.0);
    }
}

TEST(StabilityMatrix, NoisyBeadsAtExtremeDragAndMass) {
    for (ExchangeSchemeType exchange : {ExchangeSchemeType::Midpoint, ExchangeSchemeType::BackwardEuler})
        for (double drag : {1e-6, 1e12}) {
            ChannelParameters p;
            p.grid = ChannelGrid(8, 8, 6, 1.0);
            p.exchangeScheme = exchange;
            p.temperature = 1e4;
            p.drag = drag;
            p.timeStep = 1e-3 * fluidLimit(p);  // the light beads' traps need a short step
            noisyCase(p, 6, 1.0, 1.5);
            p.timeStep = 10.0 * fluidLimit(p);
            noisyCase(p, 6, 1e7, 1.5);
        }
}

TEST(StabilityMatrix, CrowdedThinFlatAndOddGrids) {
    ChannelParameters p;
    p.drag = 5e4;
    p.temperature = 298.15;
    // 1000 beads in a 10^3 channel: more bead degrees of freedom than divergence-free fluid modes.
    p.grid = ChannelGrid(10, 10, 10, 1.0);
    p.timeStep = 10.0 * fluidLimit(p);
    noisyCase(p, 1000, 1000.0, 0.5, 30);
    p.exchangeScheme = ExchangeSchemeType::BackwardEuler;
    noisyCase(p, 1000, 1e7, 0.5, 10);
    p.exchangeScheme = ExchangeSchemeType::Midpoint;
    p.grid = ChannelGrid(9, 8, 2, 1.0);  // Nz = 2: a single interior w level
    p.timeStep = 100.0 * fluidLimit(p);
    noisyCase(p, 4, 2e4, 0.7);
    p.grid = ChannelGrid(128, 128, 4, 1.0);
    p.timeStep = 30.0 * fluidLimit(p);
    noisyCase(p, 20, 2e4, 1.0, 20);
    p.grid = ChannelGrid(7, 9, 5, 1.1);
    p.exchangeScheme = ExchangeSchemeType::BackwardEuler;
    p.timeStep = 1e3 * fluidLimit(p);
    noisyCase(p, 4, 1e7, 1.5);
}

TEST(StabilityMatrix, ExplicitSchemesRunAtNineTenthsOfTheirLimitsAndAreRefusedAboveThem) {
    // The Euler-Maruyama fluid: nu dt/h^2 = 0.9/6 runs (200 steps, no growth), 1.1/6 is refused.
    ChannelParameters p;
    p.grid = ChannelGrid(8, 8, 6, 1.0);
    p.fluidScheme = FluidSchemeType::EulerMaruyama;
    p.drag = 1.0;
    p.timeStep = 0.9 * fluidLimit(p);
    HostChannelDynamics fluid(p, {}, 1);
    std::vector<Vec3> none;
    for (int s = 0; s < 200; s++)
        fluid.step(none, none, none);
    expectDivergenceFree(p.grid, fluid.fluidVelocity(), "Euler-Maruyama at 0.9 of its limit");
    EXPECT_LT(fluid.fluidKineticEnergy(), 20 * 0.5 * p.kT() * p.grid.numDivergenceFreeModes());
    p.timeStep = 1.1 * fluidLimit(p);
    EXPECT_THROW(HostChannelDynamics(p, {}, 1), SELM::Error);

    // The explicit exchange: its limit for these beads is dt < 2 / (drag lambda_max(W)).
    p = ChannelParameters();
    p.grid = ChannelGrid(8, 8, 6, 1.0);
    p.exchangeScheme = ExchangeSchemeType::Explicit;
    p.drag = 2e4;
    const std::vector<Vec3> beads = trickyBeads(p.grid, 6, 1.0, 0.1 * p.grid.h);
    const std::vector<double> masses(6, 300.0);
    double limit = 0;
    {
        ChannelTransforms transforms(p.grid);
        PressureProjection projection(transforms);
        KernelCoupling coupling(p.grid, PeskinKernel());
        coupling.locate(beads);
        SlipResponse response(coupling, projection, p.fluidDensity);
        const std::vector<double> inverseMass(6, 1.0 / 300.0);
        FaceField share(p.grid);
        limit = 2.0 / (p.drag * lanczosLargestEigenvalue([&](const std::vector<Vec3>& q, std::vector<Vec3>& out) { response.apply(inverseMass, q, out, share); }, 6));
    }
    p.timeStep = 0.9 * limit;
    HostChannelDynamics stable(p, masses, 3);
    std::vector<Vec3> x = beads, v(6), f(6);
    for (int s = 0; s < 200; s++)
        stable.step(x, v, f);
    EXPECT_LT(stable.particleKineticEnergy(v), 100 * 6 * 1.5 * p.kT());
    // Refused when the Context is made (where even one isolated particle is past the limit) or before the first step.
    p.timeStep = 1.1 * limit;
    EXPECT_THROW(
        {
            HostChannelDynamics refused(p, masses, 3);
            x = beads;
            refused.step(x, v, f);
        },
        SELM::Error);
}

TEST(StabilityMatrix, TheExplicitExchangeWithEachParticlesOwnDragRunsBelowItsLimitAndIsRefusedAbove) {
    // Its limit is lambda_max(X W) < 2, X = diag(drag_i dt): from the dense X W (similar to the symmetric
    // X^1/2 W X^1/2), dt* = 2 / lambda_max(diag(drag_i) W). Drags over six decades on beads of 3 to 3000 Da, the
    // lightest with the smallest drags, so that one drag for all, the largest or the smallest, would put the limit
    // a hundred times off either way. At zero temperature from a small velocity: at 0.99 dt* 200 steps dissipate the
    // energy; at 1.01 dt* the step is refused (before the first step: each bead alone is within its own limit there).
    ChannelParameters p;
    p.grid = ChannelGrid(8, 8, 6, 1.0);
    p.exchangeScheme = ExchangeSchemeType::Explicit;
    p.temperature = 0.0;
    p.drag = 2e4;
    const std::vector<Vec3> beads = trickyBeads(p.grid, 6, 1.0, 0.1 * p.grid.h);
    const std::vector<double> masses = {3000.0, 3000.0, 300.0, 300.0, 30.0, 3.0};
    p.particleDrags = {2e4, 2e4, 2e2, 2e3, 2e1, 2e-2};
    double limit = 0;
    {
        ChannelTransforms transforms(p.grid);
        PressureProjection projection(transforms);
        KernelCoupling coupling(p.grid, PeskinKernel());
        coupling.locate(beads);
        SlipResponse response(coupling, projection, p.fluidDensity);
        std::vector<double> inverseMass;
        for (double m : masses)
            inverseMass.push_back(1.0 / m);
        FaceField share(p.grid);
        Eigen::MatrixXd W(18, 18);
        for (int j = 0; j < 18; j++) {
            std::vector<Vec3> q(6), out;
            q[j / 3][j % 3] = 1.0;
            response.apply(inverseMass, q, out, share);
            for (int i = 0; i < 18; i++)
                W(i, j) = out[i / 3][i % 3];
        }
        Eigen::MatrixXd dragW = W;
        for (int i = 0; i < 18; i++)
            dragW.row(i) *= p.dragOf(i / 3);
        limit = 2.0 / Eigen::EigenSolver<Eigen::MatrixXd>(dragW).eigenvalues().real().maxCoeff();
        const double lambdaW = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(0.5 * (W + W.transpose())).eigenvalues().maxCoeff();
        EXPECT_LT(2.0 / (2e4 * lambdaW), 0.01 * limit);
        EXPECT_GT(2.0 / (2e-2 * lambdaW), 100 * limit);
    }
    p.timeStep = 0.99 * limit;
    HostChannelDynamics stable(p, masses, 3);
    std::vector<Vec3> x = beads, v(6), f(6);
    for (int i = 0; i < 6; i++)
        v[i] = Vec3(1e-3 * std::sin(i + 1.0), 1e-3 * std::cos(i + 2.0), 1e-3 * std::sin(3.0 * i));
    const double start = stable.particleKineticEnergy(v) + stable.fluidKineticEnergy();
    for (int s = 0; s < 200; s++)
        stable.step(x, v, f);
    EXPECT_LT(stable.particleKineticEnergy(v) + stable.fluidKineticEnergy(), start);
    p.timeStep = 1.01 * limit;
    HostChannelDynamics refused(p, masses, 3);
    x = beads;
    try {
        refused.step(x, v, f);
        ADD_FAILURE() << "a step past the limit ran";
    } catch (const SELM::Error& e) {
        EXPECT_NE(std::string(e.what()).find("unstable for this configuration"), std::string::npos) << e.what();
    }
    // Past the limit of the bead with the largest drag dt/m alone: refused at once, naming it.
    p.timeStep = 1.2 * 2.0 * masses[0] / 2e4;
    try {
        HostChannelDynamics alone(p, masses, 3);
        ADD_FAILURE() << "a step past one bead's own limit was accepted";
    } catch (const SELM::Error& e) {
        EXPECT_NE(std::string(e.what()).find("for any configuration"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("particle 0 of mass 3000 Da and drag 20000 Da/ps"), std::string::npos) << e.what();
    }
}

TEST(StabilityMatrix, QuasiSteadyStokesAtExtremeSteps) {
    for (double step : {1e-3, 1.0, 30.0}) {
        ChannelParameters p;
        p.grid = ChannelGrid(8, 8, 8, 1.0);
        p.fluidScheme = FluidSchemeType::SteadyStokes;
        p.drag = 1.0;
        p.timeStep = step * fluidLimit(p);
        HostChannelDynamics dynamics(p, std::vector<double>(6, 1.0), 2);
        std::vector<Vec3> anchors = trickyBeads(p.grid, 6, 1.5, 1.0), x = anchors, v(6), f(6);
        for (int s = 0; s < 200; s++) {
            for (int i = 0; i < 6; i++)
                f[i] = (anchors[i] - x[i]) * 20.0;
            ASSERT_NO_THROW(dynamics.step(x, v, f)) << "dt = " << step << " h^2/(6 nu), step " << s;
        }
        expectDivergenceFree(p.grid, dynamics.fluidVelocity(), "steady Stokes");
    }
}
