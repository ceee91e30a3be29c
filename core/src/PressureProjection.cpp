#include "selm/PressureProjection.h"
#include "selm/LaplacianSymbols.h"
#include "selm/StaggeredOperators.h"
#include <algorithm>
#include <cmath>

namespace SELM {

std::vector<BandedLDLT> PressureProjection::modeFactors(const ChannelGrid& g) {
    std::vector<BandedLDLT> modes(g.numModes());
    const int nz = g.nz;
    // The factors carry the xy transforms' normalisation Nx Ny, so a solve returns the normalised pressure.
    const double ih2 = 1.0 / (g.h * g.h), normalisation = (double) g.nx * g.ny;
    for (std::size_t mode = 0; mode < modes.size(); mode++) {
        const int kx = (int) (mode / g.nyHalf()), ky = (int) (mode % g.nyHalf());
        const double kappa2 = LaplacianSymbols::horizontal(g, kx, ky);
        // -Lc = kappa^2 + T, T the Neumann second difference (w = 0 on the walls): diagonal 2/h^2, 1/h^2 in the wall
        // rows. The mean mode's T is singular (constant null vector); T + e0 e0^T/h^2 is not, and since its
        // right-hand side sums to zero its solution is T^+ rhs plus a constant, which the solve removes.
        modes[mode].factor(nz, 1, [&](int i, int j) {
            if (i != j)
                return -ih2 * normalisation;
            const double pin = (mode == 0 && i == 0 ? ih2 : 0.0);
            return (kappa2 + ih2 * ((i > 0) + (i < nz - 1)) + pin) * normalisation;
        });
    }
    return modes;
}

PressureProjection::PressureProjection(const ChannelTransforms& transforms, const Parallel& parallel)
    : transforms_(transforms), parallel_(parallel), modes_(modeFactors(transforms.grid())) {
    const ChannelGrid& g = transforms.grid();
    pressure_.resize(g.numCells());
    spectrum_ = transforms.makeSpectrum(g.nz);
}

void PressureProjection::solveNegatedPoisson(CellField& p) {
    const ChannelGrid& g = transforms_.grid();
    const int nz = g.nz;
    transforms_.forwardXY(nz, p.data(), spectrum_.data());
    // Groups of Lanes modes whose z-recurrences run side by side (they are independent chains).
    const std::size_t numGroups = (modes_.size() + Lanes - 1) / Lanes;
    parallel_.forRange(numGroups, [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t group = begin; group < end; group++) {
            const std::size_t first = group * Lanes;
            if (first + Lanes > modes_.size()) {
                for (std::size_t mode = first; mode < modes_.size(); mode++)
                    modes_[mode].solve(&spectrum_[mode * nz]);
                continue;
            }
            const BandedLDLT* factors[Lanes];
            Complex* columns[Lanes];
            for (int j = 0; j < Lanes; j++) {
                factors[j] = &modes_[first + j];
                columns[j] = &spectrum_[(first + j) * nz];
            }
            BandedLDLT::solveTogether<Lanes>(factors, columns);
        }
    });
    // The mean pressure is arbitrary; zero it (the mean mode's levels average to it).
    Complex mean = 0.0;
    for (int k = 0; k < nz; k++)
        mean += spectrum_[k];
    mean /= (double) nz;
    for (int k = 0; k < nz; k++)
        spectrum_[k] -= mean;
    transforms_.inverseXY(nz, spectrum_.data(), p.data());
}

void PressureProjection::solvePoisson(CellField& p) {
    solveNegatedPoisson(p);
    for (double& x : p)
        x = -x;
}

void PressureProjection::project(FaceField& u) {
    // P u = u - G Lc^+ D u = u + G (-Lc)^+ D u.
    const ChannelGrid& g = transforms_.grid();
    StaggeredOperators::divergence(g, u, pressure_, parallel_);
    solveNegatedPoisson(pressure_);
    StaggeredOperators::addGradient(g, pressure_, 1.0, u, parallel_);
}

} // namespace SELM
