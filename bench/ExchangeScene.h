#ifndef SELM_BENCH_EXCHANGE_SCENE_H_
#define SELM_BENCH_EXCHANGE_SCENE_H_

#include "RandomTrimers.h"
#include "selm/ChannelTransforms.h"
#include "selm/DragExchange.h"
#include <cmath>
#include <vector>

// The implicit exchange's system (I + c W) dp = b as the benchmarks study it: random trimers in the paper's
// 60 x 30 x 20 channel with Sec. 5.5's beads and drag, water, dt 0.1 ps, and the midpoint exchange's c = x/2.
struct ExchangeScene {
    static constexpr double density = 602.2, mass = 19200.0, drag = 6 * M_PI * 602.2 * 5.0, dt = 0.1, c = 0.5 * drag * dt;
    SELM::ChannelGrid grid{60, 30, 20, 1.0};
    SELM::ChannelTransforms transforms{grid};
    SELM::PressureProjection projection{transforms};
    SELM::KernelCoupling coupling{grid, SELM::PeskinKernel()};
    SELM::SlipResponse response{coupling, projection, density};
    std::vector<double> inverseMass;

    explicit ExchangeScene(int numTrimers) {
        coupling.locate(randomTrimers(numTrimers));
        inverseMass.assign(coupling.numParticles(), 1.0 / mass);
    }
    int numBeads() const { return (int) coupling.numParticles(); }
    /** The ImpulseSolver's Jacobi diagonal for bead p, component k. */
    double jacobi(int p, int k) const {
        return SELM::ImpulseSolver::jacobiDiagonal(c, 1.0 / mass, coupling.sumSquaredWeights(p, k), density, grid.cellVolume());
    }
};

#endif
