// Exact (Lyapunov) checks that the schemes keep the Gibbs-Boltzmann covariance: for a linear step
// x' = T x + B xi the stationary covariance C satisfies T C T^T + B B^T = C. Every map is built as a
// dense matrix from unit vectors on a small grid, so these hold to round-off, for any dt.
#include "LinearMaps.h"
#include "selm/DragExchange.h"
#include "selm/FluidScheme.h"
#include "selm/HostStepBackend.h"
#include "selm/SchemeNames.h"
#include "selm/SpectralThermalForcing.h"
#include "selm/StaggeredOperators.h"
#include "selm/StochasticStressForcing.h"
#include <cstdio>
#include <gtest/gtest.h>

using namespace SELM;
using namespace SELM::Test;
using OpenMM::Vec3;

namespace {

ChannelParameters waterChannel(const ChannelGrid& g, double dt) {
    ChannelParameters p;
    p.grid = g;
    p.timeStep = dt;
    p.temperature = 298.15;
    p.drag = 1e4;
    return p;
}

Eigen::MatrixXd projectionMatrix(const ChannelGrid& g, PressureProjection& projection) {
    return faceMatrix(g, [&](FaceField& f) { projection.project(f); });
}

struct FluidOnlyMaps {
    Eigen::MatrixXd T, B;
};

// The fluid scheme of p on the host backend, state u in, state u out; the forcing's normals are written where the
// backend's passes read them (as its draw would), with scale forcingScale (0: no forcing).
struct FluidAlone {
    explicit FluidAlone(const ChannelParameters& p) : particles(std::vector<double>()), backend(p, particles), scheme(FluidScheme::create(p)) {
        backend.configure(p);
    }
    void advance(FaceField& u, const double* normals, double forcingScale) {
        std::vector<double>& xi = backend.normals(StepNoise::FluidForcing);
        if (normals != nullptr)
            std::copy(normals, normals + xi.size(), xi.begin());
        backend.writeFluid(u);
        scheme->advance(backend, forcingScale);
        backend.readField(FieldRole::Fluid, u);
    }
    std::size_t numNormals() { return backend.normals(StepNoise::FluidForcing).size(); }
    CoupledParticles particles;
    HostStepBackend backend;
    std::unique_ptr<FluidScheme> scheme;
};

FluidOnlyMaps fluidMaps(const ChannelParameters& p, FluidAlone& fluid) {
    const ChannelGrid& g = p.grid;
    const int nf = (int) g.numFaces(), numNormals = (int) fluid.numNormals();
    const double scale = std::sqrt(2.0 * p.kT() * p.fluidViscosity / (g.cellVolume() * p.timeStep));
    FluidOnlyMaps m;
    m.T = faceMatrix(g, [&](FaceField& u) { fluid.advance(u, nullptr, 0.0); });
    m.B = matrixOf(numNormals, nf, [&](const double* xi, double* out) {
        FaceField u(g);
        fluid.advance(u, xi, scale);
        pack(u, out);
    });
    return m;
}

} // namespace

TEST(EquilibriumExactness, CrankNicolsonStokesKeepsTheFluidCovarianceAtEveryStep) {
    const ChannelGrid g(4, 5, 3, 1.0);
    ChannelTransforms transforms(g);
    PressureProjection projection(transforms);
    const Eigen::MatrixXd P = projectionMatrix(g, projection);
    // Both generators: the spectral one enters the mode-space solve directly, the stochastic stresses join the
    // right-hand side in real space; both paths must advance u by the same map T.
    for (ThermalForcingType type : {ThermalForcingType::Spectral, ThermalForcingType::StochasticStress}) {
        for (double nuDtOverH2 : {1e-3, 0.15, 10.0, 1e4}) {
            ChannelParameters p = waterChannel(g, nuDtOverH2 * g.h * g.h / (602.2 / 602.2));
            p.thermalForcing = type;
            FluidAlone fluid(p);
            const FluidOnlyMaps m = fluidMaps(p, fluid);
            const std::vector<double> zeros(fluid.numNormals(), 0.0);
            const Eigen::MatrixXd forcedT = faceMatrix(g, [&](FaceField& u) { fluid.advance(u, zeros.data(), 1.0); });
            EXPECT_LT(relativeError(forcedT, m.T), 1e-12) << thermalForcings().name(type);
            const Eigen::MatrixXd C = p.kT() / (p.fluidDensity * g.cellVolume()) * P;
            EXPECT_LT(relativeError(m.T * C * m.T.transpose() + m.B * m.B.transpose(), C), 1e-12)
                << thermalForcings().name(type) << ", nu dt/h^2 = " << nuDtOverH2;
            // Stable at every step: no amplification above 1 (the divergence-free part is a Cayley transform).
            Eigen::EigenSolver<Eigen::MatrixXd> eig(m.T * P);
            EXPECT_LT(eig.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
        }
    }
}

TEST(EquilibriumExactness, EulerMaruyamaStationaryCovarianceIsThePredictedOne) {
    // The explicit step is x' = (I - dt Lambda) x + noise on each eigenmode of -nu P Lf P, with noise
    // variance 2 c dt lambda; its stationary variance is c / (1 - dt lambda / 2), not c.
    const ChannelGrid g(4, 4, 3, 1.0);
    ChannelTransforms transforms(g);
    PressureProjection projection(transforms);
    const Eigen::MatrixXd P = projectionMatrix(g, projection);
    const Eigen::MatrixXd L = faceMatrix(g, [&](FaceField& f) {
        FaceField out(g);
        StaggeredOperators::applyFaceLaplacian(g, f, 1.0, out);
        f = out;
    });
    ChannelParameters p = waterChannel(g, 0.15);
    p.fluidScheme = FluidSchemeType::EulerMaruyama;
    FluidAlone fluid(p);
    const FluidOnlyMaps m = fluidMaps(p, fluid);
    const double c = p.kT() / (p.fluidDensity * g.cellVolume());
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(-p.kinematicViscosity() * P * L * P);
    Eigen::MatrixXd predicted = Eigen::MatrixXd::Zero(P.rows(), P.cols());
    for (int k = 0; k < eig.eigenvalues().size(); k++) {
        const Eigen::VectorXd q = eig.eigenvectors().col(k);
        if ((P * q).norm() > 0.5)  // a divergence-free eigenvector
            predicted += c / (1.0 - 0.5 * p.timeStep * eig.eigenvalues()[k]) * q * q.transpose();
    }
    EXPECT_LT(relativeError(m.T * predicted * m.T.transpose() + m.B * m.B.transpose(), predicted), 1e-12);
    // ... and it is not the Gibbs-Boltzmann covariance c P: this test could fail.
    const Eigen::MatrixXd C = c * P;
    EXPECT_GT(relativeError(m.T * C * m.T.transpose() + m.B * m.B.transpose(), C), 0.01);
}

namespace {

// The O sub-step of InertialSplitting at fixed positions: drag exchange, then the fluid. State (u, v),
// noise (particle impulse, slip sample particle part, slip sample fluid part, fluid forcing).
struct ExchangeCase {
    ChannelParameters params;
    std::vector<Vec3> positions;
    std::vector<double> masses;
};

struct LinearStep {
    Eigen::MatrixXd T, B, C;
};

LinearStep exchangeAndFluidMaps(const ExchangeCase& ec) {
    const ChannelParameters& p = ec.params;
    const ChannelGrid& g = p.grid;
    ChannelTransforms transforms(g);
    PressureProjection projection(transforms);
    // The host backend with its kernels held at the beads; the normals the exchange and the fluid read are written
    // where the draw passes would put them (zeros for the deterministic map).
    const CoupledParticles particles(ec.masses);
    HostStepBackend backend(p, particles);
    backend.configure(p);
    std::vector<Vec3> x = ec.positions, unused(ec.positions.size()), forces(ec.positions.size());
    backend.bind(x, unused, forces);
    backend.locateAtPositions(StepPoint::Start, 0);
    auto exchange = DragExchange::create(p, particles);
    auto fluid = FluidScheme::create(p);
    const int nf = (int) g.numFaces(), n3 = 3 * (int) ec.positions.size();
    const double scale = std::sqrt(2.0 * p.kT() * p.fluidViscosity / (g.cellVolume() * p.timeStep));
    auto setNormals = [&](StepNoise::Stream stream, const double* values) {
        std::vector<double>& xi = backend.normals(stream);
        for (std::size_t i = 0; i < xi.size(); i++)
            xi[i] = (values != nullptr ? values[i] : 0.0);
    };
    auto step = [&](const double* state, const double* noise, double* out) {
        FaceField u(g);
        unpack(state, u);
        backend.writeFluid(u);
        std::vector<Vec3>& v = backend.exchangeVelocities();
        v.resize(ec.positions.size());
        for (int i = 0; i < n3; i++)
            v[i / 3][i % 3] = state[nf + i];
        setNormals(StepNoise::ParticleImpulse, noise);
        if (exchange->drawsSlipSample()) {
            setNormals(StepNoise::SlipParticle, noise != nullptr ? noise + n3 : nullptr);
            setNormals(StepNoise::SlipFluid, noise != nullptr ? noise + 2 * n3 : nullptr);
        }
        setNormals(StepNoise::FluidForcing, noise != nullptr ? noise + 2 * n3 + nf : nullptr);
        exchange->begin(backend);
        exchange->finish(backend);
        fluid->advance(backend, scale);
        backend.readField(FieldRole::Fluid, u);
        pack(u, out);
        for (int i = 0; i < n3; i++)
            out[nf + i] = v[i / 3][i % 3];
    };
    LinearStep m;
    std::vector<double> zeroState(nf + n3, 0.0), zeroNoise(2 * n3 + 2 * nf, 0.0);
    m.T = matrixOf(nf + n3, nf + n3, [&](const double* x, double* out) { step(x, nullptr, out); });
    m.B = matrixOf(2 * n3 + 2 * nf, nf + n3, [&](const double* xi, double* out) { step(zeroState.data(), xi, out); });
    m.C = Eigen::MatrixXd::Zero(nf + n3, nf + n3);
    m.C.topLeftCorner(nf, nf) = p.kT() / (p.fluidDensity * g.cellVolume()) * projectionMatrix(g, projection);
    for (int i = 0; i < n3; i++)
        m.C(nf + i, nf + i) = p.kT() / ec.masses[i / 3];
    return m;
}

ExchangeCase overlappingBeads(double dragTimesDtOverMass, ExchangeSchemeType scheme) {
    ExchangeCase ec;
    ec.params = waterChannel(ChannelGrid(6, 6, 4, 1.0), 0.5);
    ec.params.exchangeScheme = scheme;
    ec.params.exchangeTolerance = 1e-14;
    // Three beads with overlapping kernels, one of them 0.1 h from the wall, of different masses.
    ec.positions = {Vec3(2.2, 2.9, 2.1), Vec3(2.9, 3.4, 2.6), Vec3(4.1, 1.3, 0.1)};
    ec.masses = {602.2, 6022.0, 200.0};
    ec.params.drag = dragTimesDtOverMass * 602.2 / ec.params.timeStep;
    return ec;
}

} // namespace

TEST(EquilibriumExactness, MidpointAndBackwardEulerExchangesKeepGibbsBoltzmannForAnyDrag) {
    for (ExchangeSchemeType scheme : {ExchangeSchemeType::Midpoint, ExchangeSchemeType::BackwardEuler})
        for (double x : {1e-3, 1.0, 100.0, 1e6}) {
            const LinearStep m = exchangeAndFluidMaps(overlappingBeads(x, scheme));
            EXPECT_LT(relativeError(m.T * m.C * m.T.transpose() + m.B * m.B.transpose(), m.C), 1e-10)
                << exchangeSchemes().name(scheme) << ", drag dt/m = " << x;
            Eigen::EigenSolver<Eigen::MatrixXd> eig(m.T);
            EXPECT_LT(eig.eigenvalues().cwiseAbs().maxCoeff(), 1.0 + 1e-9) << exchangeSchemes().name(scheme) << ", drag dt/m = " << x;
        }
}

TEST(EquilibriumExactness, ExplicitExchangeIsOffByAboutHalfTheCouplingNumber) {
    const double x = 0.1;
    const LinearStep m = exchangeAndFluidMaps(overlappingBeads(x, ExchangeSchemeType::Explicit));
    const Eigen::MatrixXd residual = m.T * m.C * m.T.transpose() + m.B * m.B.transpose() - m.C;
    // The particle block is off at first order in drag dt W, the scale of its temperature error.
    const int nf = (int) m.C.rows() - 9;
    const double particleError = residual.bottomRightCorner(9, 9).norm() / m.C.bottomRightCorner(9, 9).norm();
    EXPECT_GT(particleError, 0.1 * x * x);
    EXPECT_LT(particleError, 10 * x);
    (void) nf;
}

TEST(EquilibriumExactness, ImplicitExchangesTendToEulerMaruyamaAsDragVanishes) {
    // Same state: the implicit exchanges' deterministic maps differ from Euler-Maruyama's at second order in x.
    for (ExchangeSchemeType scheme : {ExchangeSchemeType::Midpoint, ExchangeSchemeType::BackwardEuler}) {
        double previous = 0.0;
        for (double x : {1e-2, 1e-3}) {
            const LinearStep a = exchangeAndFluidMaps(overlappingBeads(x, scheme));
            const LinearStep b = exchangeAndFluidMaps(overlappingBeads(x, ExchangeSchemeType::Explicit));
            const double diffT = (a.T - b.T).norm();
            if (previous > 0.0) {
                EXPECT_LT(diffT, previous / 50.0) << exchangeSchemes().name(scheme);  // a tenth of x: about a hundredth
            }
            previous = diffT;
        }
    }
}

namespace {

// The three beads of overlappingBeads with drags over six decades (drag 1e-3, 1 and 1e3 times drag dt/m = x per 602.2 Da).
ExchangeCase mixedBeads(double dragTimesDtOverMass, ExchangeSchemeType scheme) {
    ExchangeCase ec = overlappingBeads(dragTimesDtOverMass, scheme);
    ec.params.particleDrags = {1e-3 * ec.params.drag, ec.params.drag, 1e3 * ec.params.drag};
    return ec;
}

} // namespace

TEST(EquilibriumExactness, WithEachParticlesOwnDragTheImplicitExchangesKeepGibbsBoltzmann) {
    for (ExchangeSchemeType scheme : {ExchangeSchemeType::Midpoint, ExchangeSchemeType::BackwardEuler})
        for (double x : {1e-2, 1.0, 100.0}) {
            const LinearStep m = exchangeAndFluidMaps(mixedBeads(x, scheme));
            const double error = relativeError(m.T * m.C * m.T.transpose() + m.B * m.B.transpose(), m.C);
            EXPECT_LT(error, 1e-10) << exchangeSchemes().name(scheme) << ", drag dt/m = " << x << " (times 1e-3, 1, 1e3)";
            Eigen::EigenSolver<Eigen::MatrixXd> eig(m.T);
            EXPECT_LT(eig.eigenvalues().cwiseAbs().maxCoeff(), 1.0 + 1e-9) << exchangeSchemes().name(scheme) << ", drag dt/m = " << x;
            // The drags matter: the map is not that of the one drag.
            EXPECT_GT(relativeError(m.T, exchangeAndFluidMaps(overlappingBeads(x, scheme)).T), 1e-3) << exchangeSchemes().name(scheme);
            std::printf("%s, drag dt/m = %g x (1e-3, 1, 1e3): |T C T^T + B B^T - C| / |C| = %.1e\n", exchangeSchemes().name(scheme).c_str(), x, error);
        }
}

TEST(EquilibriumExactness, EachExchangeSolvesItsSystemWithEachParticlesOwnDrag) {
    // At zero temperature, fluid at rest and v = e_j: the impulse dp = M (v' - v) of each exchange against its
    // equation with X = diag(drag_i dt) and the dense W of the slip response: explicit dp = -X v, midpoint
    // (I + X W/2) dp = -X v, backward-Euler (I + X W) dp = -X v, to round-off, with drags over six decades.
    for (ExchangeSchemeType scheme : {ExchangeSchemeType::Explicit, ExchangeSchemeType::Midpoint, ExchangeSchemeType::BackwardEuler}) {
        ExchangeCase ec = mixedBeads(1.0, scheme);
        ChannelParameters& p = ec.params;
        p.temperature = 0.0;
        const CoupledParticles particles(ec.masses);
        HostStepBackend backend(p, particles);
        backend.configure(p);
        std::vector<Vec3> x = ec.positions, unused(3), forces(3);
        backend.bind(x, unused, forces);
        backend.locateAtPositions(StepPoint::Start, 0);
        const Eigen::MatrixXd W = matrixOf(9, 9, [&](const double* in, double* out) {
            std::vector<Vec3> q(3), Wq;
            for (int i = 0; i < 9; i++)
                q[i / 3][i % 3] = in[i];
            backend.applySlipResponse(q, Wq);
            for (int i = 0; i < 9; i++)
                out[i] = Wq[i / 3][i % 3];
        });
        Eigen::MatrixXd X = Eigen::MatrixXd::Zero(9, 9);
        for (int i = 0; i < 9; i++)
            X(i, i) = p.dragOf(i / 3) * p.timeStep;
        auto exchange = DragExchange::create(p, particles);
        const Eigen::MatrixXd dp = matrixOf(9, 9, [&](const double* v0, double* out) {
            backend.writeFluid(FaceField(p.grid));
            std::vector<Vec3>& v = backend.exchangeVelocities();
            v.assign(3, Vec3());
            for (int i = 0; i < 9; i++)
                v[i / 3][i % 3] = v0[i];
            exchange->begin(backend);
            exchange->finish(backend);
            for (int i = 0; i < 9; i++)
                out[i] = ec.masses[i / 3] * (v[i / 3][i % 3] - v0[i]);
        });
        const double c = scheme == ExchangeSchemeType::Explicit ? 0.0 : scheme == ExchangeSchemeType::Midpoint ? 0.5 : 1.0;
        const Eigen::MatrixXd residual = (Eigen::MatrixXd::Identity(9, 9) + c * X * W) * dp + X;
        EXPECT_LT(residual.norm() / X.norm(), 1e-11) << exchangeSchemes().name(scheme);
        std::printf("%s: |(I + c X W) dp + X v| / |X| = %.1e\n", exchangeSchemes().name(scheme).c_str(), residual.norm() / X.norm());
    }
}
