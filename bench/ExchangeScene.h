#ifndef SELM_BENCH_EXCHANGE_SCENE_H_
#define SELM_BENCH_EXCHANGE_SCENE_H_

#include "RandomTrimers.h"
#include "selm/ChannelTransforms.h"
#include "selm/ImpulseSolver.h"
#include "selm/KernelCoupling.h"
#include "selm/PressureProjection.h"
#include "selm/SlipResponse.h"
#include <Eigen/Dense>
#include <cmath>
#include <vector>

inline Eigen::VectorXd flatten(const std::vector<OpenMM::Vec3>& v) {
    Eigen::VectorXd x(3 * v.size());
    for (std::size_t p = 0; p < v.size(); p++)
        for (int k = 0; k < 3; k++)
            x[3 * p + k] = v[p][k];
    return x;
}

inline std::vector<OpenMM::Vec3> unflatten(const Eigen::VectorXd& x) {
    std::vector<OpenMM::Vec3> v(x.size() / 3);
    for (std::size_t p = 0; p < v.size(); p++)
        v[p] = OpenMM::Vec3(x[3 * p], x[3 * p + 1], x[3 * p + 2]);
    return v;
}

// The implicit exchange's system (I + c W) dp = b as the benchmarks study it: random trimers in the paper's
// 60 x 30 x 20 channel with Sec. 5.5's beads and drag, water, dt 0.1 ps, and the midpoint exchange's c = x/2.
struct ExchangeScene {
    static constexpr double density = 602.2, mass = 19200.0, drag = 6 * M_PI * 602.2 * 5.0, dt = 0.1, c = 0.5 * drag * dt;
    SELM::ChannelGrid grid{60, 30, 20, 1.0};
    SELM::ChannelTransforms transforms{grid};
    SELM::PressureProjection projection{transforms};
    SELM::KernelCoupling coupling{grid, SELM::PeskinKernel()};
    SELM::SlipResponse response{coupling, projection, density};
    std::vector<OpenMM::Vec3> positions;
    std::vector<double> inverseMass;

    explicit ExchangeScene(int numTrimers) : positions(randomTrimers(numTrimers)) {
        coupling.locate(positions);
        inverseMass.assign(coupling.numParticles(), 1.0 / mass);
    }
    int numBeads() const { return (int) coupling.numParticles(); }
    /** The ImpulseSolver's Jacobi diagonal for bead p, component k. */
    double jacobi(int p, int k) const {
        return SELM::ImpulseSolver::jacobiDiagonal(c, 1.0 / mass, coupling.sumSquaredWeights(p, k), density, grid.cellVolume());
    }
    /** The whole matrix A = I + c W, column by column (3N products with W; 8 (3N)^2 bytes), row 3p + k for bead p, component k. */
    Eigen::MatrixXd matrix() {
        const int n = 3 * numBeads();
        Eigen::MatrixXd A(n, n);
        SELM::FaceField share(grid);
        std::vector<OpenMM::Vec3> unit, product;
        for (int j = 0; j < n; j++) {
            unit.assign(numBeads(), OpenMM::Vec3());
            unit[j / 3][j % 3] = 1.0;
            response.apply(inverseMass, unit, product, share);
            A.col(j) = flatten(product) * c;
            A(j, j) += 1.0;
        }
        return A;
    }
};

#endif
