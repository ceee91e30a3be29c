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

namespace {
// The solves of n modes, Lanes side by side where they come in full groups: mode i's factor is factor(i), its column
// column(i). Grouping does not change a solve's arithmetic, so the bits do not depend on where the groups fall.
template <int Lanes, class Factor, class Column>
void solveInGroups(std::size_t n, const Factor& factor, const Column& column) {
    std::size_t i = 0;
    for (; i + Lanes <= n; i += Lanes) {
        const BandedLDLT* factors[Lanes];
        Complex* columns[Lanes];
        for (int j = 0; j < Lanes; j++) {
            factors[j] = &factor(i + j);
            columns[j] = column(i + j);
        }
        BandedLDLT::solveTogether<Lanes>(factors, columns);
    }
    for (; i < n; i++)
        factor(i).solve(column(i));
}
} // namespace

void PressureProjection::solveModes(std::size_t first, std::size_t last) {
    const std::size_t nz = transforms_.grid().nz;
    solveInGroups<Lanes>(last - first, [&](std::size_t i) -> const BandedLDLT& { return modes_[first + i]; },
                         [&](std::size_t i) { return &spectrum_[(first + i) * nz]; });
}

void PressureProjection::solveSlabModes(int ky) {
    const std::size_t nyHalf = transforms_.grid().nyHalf();
    solveInGroups<Lanes>(transforms_.grid().nx, [&](std::size_t kx) -> const BandedLDLT& { return modes_[kx * nyHalf + ky]; },
                         [&](std::size_t kx) { return &spectrum_[transforms_.slabModeOffset((int) kx, ky)]; });
}

void PressureProjection::removeMeanPressure() {
    // The mean pressure is arbitrary; zero it (the mean mode's levels average to it).
    const int nz = transforms_.grid().nz;
    Complex mean = 0.0;
    for (int k = 0; k < nz; k++)
        mean += spectrum_[k];
    mean /= (double) nz;
    for (int k = 0; k < nz; k++)
        spectrum_[k] -= mean;
}

void PressureProjection::solveNegatedPoisson(CellField& p) {
    const ChannelGrid& g = transforms_.grid();
    const int nz = g.nz;
    transforms_.forwardXY(nz, p.data(), spectrum_.data());
    // Groups of Lanes modes whose z-recurrences run side by side (they are independent chains).
    const std::size_t numGroups = (modes_.size() + Lanes - 1) / Lanes;
    parallel_.forRange(numGroups, [&](std::size_t begin, std::size_t end, int) { solveModes(begin * Lanes, std::min(modes_.size(), end * Lanes)); });
    removeMeanPressure();
    transforms_.inverseXY(nz, spectrum_.data(), p.data());
}

void PressureProjection::solvePoisson(CellField& p) {
    solveNegatedPoisson(p);
    for (double& x : p)
        x = -x;
}

void PressureProjection::project(FaceField& u) {
    // A region only where it runs on the team: in the background task the loops below let the caller help.
    if (runsOnMembers() && parallel_.regionsRunOnTeamNow()) {
        parallel_.forMembers([&](const Parallel::Member& member) { project(u, member); });
        return;
    }
    // P u = u - G Lc^+ D u = u + G (-Lc)^+ D u.
    const ChannelGrid& g = transforms_.grid();
    StaggeredOperators::divergence(g, u, pressure_, parallel_);
    solveNegatedPoisson(pressure_);
    StaggeredOperators::addGradient(g, pressure_, 1.0, u, parallel_);
}

void PressureProjection::project(FaceField& u, const Parallel::Member& member) {
    const ChannelGrid& g = transforms_.grid();
    const Slabs& slabs = transforms_.slabs();
    // Member m takes slabs m, m + count, ... (with as many members as slabs: its own).
    auto eachSlab = [&](const auto& body) {
        for (int s = member.index(); s < slabs.count(); s += member.count())
            body(s);
    };
    eachSlab([&](int s) {
        const RowRange rows = slabs.rows(s);
        StaggeredOperators::divergence(g, u, pressure_, rows.first, rows.last);
        transforms_.forwardRows(s, pressure_.data(), spectrum_.data());
    });
    member.barrier();
    eachSlab([&](int s) {
        // The x pass, the solves and the inverse x pass of block s's ky, contiguous in the slab passes' spectrum.
        const RowRange ky = slabs.modes(s);
        transforms_.forwardModes(s, spectrum_.data());
        for (int k = ky.first; k < ky.last; k++)
            solveSlabModes(k);
        if (ky.contains(0))
            removeMeanPressure();
        transforms_.inverseModes(s, spectrum_.data());
    });
    member.barrier();
    eachSlab([&](int s) { transforms_.inverseRows(s, spectrum_.data(), pressure_.data()); });
    member.barrier();
    eachSlab([&](int s) {
        const RowRange rows = slabs.rows(s);
        StaggeredOperators::addGradient(g, pressure_, 1.0, u, rows.first, rows.last);
    });
    member.barrier();
}

} // namespace SELM
