#include "selm/PressureProjection.h"
#include "selm/LaplacianSymbols.h"
#include "selm/StaggeredOperators.h"
#include <cmath>

namespace SELM {

PressureProjection::PressureProjection(const ChannelTransforms& transforms, const Parallel& parallel) : transforms_(transforms), parallel_(parallel) {
    const ChannelGrid& g = transforms.grid();
    const int nz = g.nz;
    const double ih2 = 1.0 / (g.h * g.h), scale = -1.0 / ((double) g.nx * g.ny);
    numGroups_ = (g.numModes() + Lanes - 1) / Lanes;
    multipliers_.assign(numGroups_ * nz * Lanes, 0.0);
    scaledInversePivots_.assign(numGroups_ * nz * Lanes, 0.0);
    for (std::size_t mode = 0; mode < numGroups_ * Lanes; mode++) {
        const std::size_t group = mode / Lanes, lane = mode % Lanes;
        if (mode >= g.numModes()) {
            // Padded lanes get the identity, so their dummy columns stay finite.
            for (int k = 0; k < nz; k++)
                scaledInversePivots_[(group * nz + k) * Lanes + lane] = 1.0;
            continue;
        }
        const int kx = (int) (mode / g.nyHalf()), ky = (int) (mode % g.nyHalf());
        const double kappa2 = LaplacianSymbols::horizontal(g, kx, ky);
        // kappa^2 + T with T the Neumann second difference (w = 0 on the walls): diagonal 2/h^2, 1/h^2 in the wall rows.
        // The mean mode's T is singular (constant null vector); T + e0 e0^T/h^2 is not, and since its right-hand
        // side sums to zero its solution is T^+ rhs plus a constant, which solvePoisson removes.
        double pivot = 0.0;
        for (int k = 0; k < nz; k++) {
            const double pin = (mode == 0 && k == 0 ? ih2 : 0.0);
            const double diagonal = kappa2 + ih2 * ((k > 0) + (k < nz - 1)) + pin;
            const double l = (k > 0 ? -ih2 / pivot : 0.0);
            pivot = diagonal + l * ih2;
            multipliers_[(group * nz + k) * Lanes + lane] = l;
            scaledInversePivots_[(group * nz + k) * Lanes + lane] = scale / pivot;
        }
    }
    pressure_.resize(g.numCells());
    spectrum_ = transforms.makeSpectrum(g.nz);
    padding_.assign((std::size_t) Lanes * nz, Complex());
}

void PressureProjection::solveModes(std::size_t firstGroup, std::size_t endGroup) {
    const ChannelGrid& g = transforms_.grid();
    const int nz = g.nz;
    const std::size_t numModes = g.numModes();
    for (std::size_t group = firstGroup; group < endGroup; group++) {
        double* column[Lanes];
        for (int j = 0; j < Lanes; j++) {
            const std::size_t mode = group * Lanes + j;
            column[j] = reinterpret_cast<double*>(mode < numModes ? &spectrum_[mode * nz] : &padding_[(std::size_t) j * nz]);
        }
        const double* l = &multipliers_[group * nz * Lanes];
        const double* d = &scaledInversePivots_[group * nz * Lanes];
        // Forward elimination and the pivots, then back substitution; the lanes' recurrences interleave.
        double re[Lanes], im[Lanes];
        for (int j = 0; j < Lanes; j++) {
            re[j] = column[j][0];
            im[j] = column[j][1];
            column[j][0] = re[j] * d[j];
            column[j][1] = im[j] * d[j];
        }
        for (int k = 1; k < nz; k++)
            for (int j = 0; j < Lanes; j++) {
                re[j] = column[j][2 * k] - l[k * Lanes + j] * re[j];
                im[j] = column[j][2 * k + 1] - l[k * Lanes + j] * im[j];
                column[j][2 * k] = re[j] * d[k * Lanes + j];
                column[j][2 * k + 1] = im[j] * d[k * Lanes + j];
            }
        for (int j = 0; j < Lanes; j++) {
            re[j] = column[j][2 * (nz - 1)];
            im[j] = column[j][2 * (nz - 1) + 1];
        }
        for (int k = nz - 2; k >= 0; k--)
            for (int j = 0; j < Lanes; j++) {
                re[j] = column[j][2 * k] - l[(k + 1) * Lanes + j] * re[j];
                im[j] = column[j][2 * k + 1] - l[(k + 1) * Lanes + j] * im[j];
                column[j][2 * k] = re[j];
                column[j][2 * k + 1] = im[j];
            }
    }
}

void PressureProjection::solvePoisson(CellField& p) {
    const ChannelGrid& g = transforms_.grid();
    const int nz = g.nz;
    transforms_.forwardXY(nz, p.data(), spectrum_.data());
    parallel_.forRange(numGroups_, [&](std::size_t begin, std::size_t end, int) { solveModes(begin, end); });
    // The mean pressure is arbitrary; zero it (the mean mode's levels average to it).
    Complex mean = 0.0;
    for (int k = 0; k < nz; k++)
        mean += spectrum_[k];
    mean /= (double) nz;
    for (int k = 0; k < nz; k++)
        spectrum_[k] -= mean;
    transforms_.inverseXY(nz, spectrum_.data(), p.data());
}

void PressureProjection::project(FaceField& u) {
    const ChannelGrid& g = transforms_.grid();
    StaggeredOperators::divergence(g, u, pressure_, parallel_);
    solvePoisson(pressure_);
    StaggeredOperators::addGradient(g, pressure_, -1.0, u, parallel_);
}

} // namespace SELM
