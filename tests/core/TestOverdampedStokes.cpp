// The quasi-steady (overdamped) Stokes scheme: exact Brownian covariance, and the thermal drift kT div M
// that keeps a free particle's height distribution uniform across the channel.
#include "LinearMaps.h"
#include "selm/HostChannelDynamics.h"
#include "selm/KernelCoupling.h"
#include "selm/SpectralThermalForcing.h"
#include "selm/TimeStepScheme.h"
#include <SimTKOpenMMRealType.h>
#include <gtest/gtest.h>
#include <random>

using namespace SELM;
using namespace SELM::Test;
using OpenMM::Vec3;

TEST(OverdampedStokes, ThermalDisplacementHasCovarianceTwoKTMdt) {
    // dX = dt Gamma S g with S the steady Stokes solution operator and g the one-step forcing of covariance
    // 2 kT mu (-Lf)/(h^3 dt): Cov(dX) = 2 kT dt Gamma S Gamma^T / h^3 = 2 kT dt M, to round-off.
    const ChannelGrid g(6, 5, 4, 1.0);
    const double mu = 602.2, dt = 3.0, kT = 2.5;
    ChannelTransforms transforms(g);
    SpectralThermalForcing forcing(transforms);
    ChannelStokesSolver steady(transforms, 0.0, mu);
    KernelCoupling coupling(g, PeskinKernel());
    const std::vector<Vec3> X = {Vec3(1.2, 2.3, 0.4), Vec3(1.9, 2.5, 1.1), Vec3(4.0, 1.0, 2.9)};
    coupling.locate(X);
    const int n3 = 9, nf = (int) g.numFaces();
    const double scale = std::sqrt(2.0 * kT * mu / (g.cellVolume() * dt));
    auto velocityOf = [&](const FaceField& f, double* out) {
        FaceField u(g);
        steady.solve(f, u);
        std::vector<Vec3> v;
        coupling.interpolate(u, v);
        for (int i = 0; i < n3; i++)
            out[i] = v[i / 3][i % 3];
    };
    const Eigen::MatrixXd B = matrixOf(nf, n3, [&](const double* xi, double* out) {
        FaceField f(g);
        forcing.generate(xi, scale, f);
        velocityOf(f, out);
        for (int i = 0; i < n3; i++)
            out[i] *= dt;
    });
    const Eigen::MatrixXd M = matrixOf(n3, n3, [&](const double* F, double* out) {
        FaceField f(g);
        std::vector<Vec3> force(3);
        for (int i = 0; i < n3; i++)
            force[i / 3][i % 3] = F[i];
        coupling.spread(force, f);
        velocityOf(f, out);
    });
    EXPECT_LT(relativeError(M, M.transpose()), 1e-12);  // the grand mobility is symmetric (Lambda = Gamma^T)
    EXPECT_LT(relativeError(B * B.transpose(), 2.0 * kT * dt * M), 1e-12);
}

namespace {

// Soft harmonic walls keep the particles off z < 1.2 and z > Lz - 1.2 (29 kT at the wall); elsewhere they are free.
struct SoftWalls {
    double stiffness, inner, lz;
    double energy(double z) const {
        const double below = std::max(0.0, inner - z), above = std::max(0.0, z - (lz - inner));
        return 0.5 * stiffness * (below * below + above * above);
    }
    double force(double z) const { return stiffness * (std::max(0.0, inner - z) - std::max(0.0, z - (lz - inner))); }
};

struct NearWallFraction {
    double measured, standardError, boltzmann;
};

// The fraction of time particles spend within 2.5 h of either wall, against the Boltzmann distribution
// of the soft walls (uniform in between).
// The overdamped scheme over a host backend of its own, as ChannelDynamics runs it: the seam through which this
// test switches the thermal drift off.
struct OverdampedScheme {
    OverdampedScheme(const ChannelParameters& p, int n, std::uint64_t seed, OverdampedStokesStep::ThermalDrift drift)
        : particles(std::vector<double>(n, 1.0)), backend(p, particles), scheme(p, particles, drift) {
        backend.configure(p);
        backend.setSeed(seed);
    }
    void step(std::vector<Vec3>& X, std::vector<Vec3>& V, const std::vector<Vec3>& F) {
        backend.bind(X, V, F);
        backend.beginStep(steps);
        scheme.step(backend, steps++, profile);
    }
    CoupledParticles particles;
    HostStepBackend backend;
    OverdampedStokesStep scheme;
    std::uint64_t steps = 0;
    StepProfile profile;
};

NearWallFraction nearWallFraction(bool thermalDrift) {
    ChannelParameters p;
    p.grid = ChannelGrid(8, 8, 8, 1.0);
    p.fluidScheme = FluidSchemeType::SteadyStokes;
    p.temperature = 298.15;
    p.timeStep = 80.0;  // Brownian steps of about 0.17 h; heights decorrelate in about 500 steps, a third of a batch
    p.drag = 1.0;
    const double kT = p.kT(), lz = p.grid.lengthZ();
    const SoftWalls walls{100.0, 1.2, lz};
    const int n = 48;
    OverdampedScheme dynamics(p, n, 17, thermalDrift ? OverdampedStokesStep::ThermalDrift::RandomFiniteDifference : OverdampedStokesStep::ThermalDrift::Omitted);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    std::vector<Vec3> X(n), V(n), F(n);
    for (Vec3& r : X)
        r = Vec3(8 * uniform(rng), 8 * uniform(rng), 1.2 + (lz - 2.4) * uniform(rng));
    const int equilibration = 2000, batches = 20, perBatch = 1500;
    auto force = [&]() {
        for (int i = 0; i < n; i++)
            F[i] = Vec3(0, 0, walls.force(X[i][2]));
    };
    for (int s = 0; s < equilibration; s++) {
        force();
        dynamics.step(X, V, F);
    }
    std::vector<double> means(batches, 0.0);
    for (int b = 0; b < batches; b++)
        for (int s = 0; s < perBatch; s++) {
            force();
            dynamics.step(X, V, F);
            for (const Vec3& r : X)
                means[b] += (r[2] < 2.5 || r[2] > lz - 2.5) / double(n * perBatch);
        }
    double mean = 0, var = 0;
    for (double m : means)
        mean += m / batches;
    for (double m : means)
        var += (m - mean) * (m - mean) / (batches - 1);
    double inside = 0, all = 0;
    for (double z = 0.0005; z < lz; z += 0.001) {
        const double w = std::exp(-walls.energy(z) / kT);
        all += w;
        inside += (z < 2.5 || z > lz - 2.5) ? w : 0.0;
    }
    return {mean, std::sqrt(var / batches), inside / all};
}

} // namespace

TEST(OverdampedStokes, FreeParticleHeightStaysUniformAndPlainEulerFailsWithoutTheDrift) {
    const NearWallFraction withDrift = nearWallFraction(true);
    std::printf("near-wall fraction with the thermal drift %.4f +- %.4f, Boltzmann %.4f\n", withDrift.measured, withDrift.standardError,
                withDrift.boltzmann);
    EXPECT_LT(withDrift.standardError, 0.01);
    EXPECT_NEAR(withDrift.measured, withDrift.boltzmann, 4 * withDrift.standardError);
    // Without kT div M the particles pile up where the mobility is small, next to the walls.
    const NearWallFraction plainEuler = nearWallFraction(false);
    std::printf("near-wall fraction of a plain Euler step %.4f +- %.4f\n", plainEuler.measured, plainEuler.standardError);
    EXPECT_GT(plainEuler.measured, withDrift.boltzmann + 4 * plainEuler.standardError);
}
