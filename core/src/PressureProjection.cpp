#include "selm/PressureProjection.h"
#include "selm/LaplacianSymbols.h"
#include "selm/StaggeredOperators.h"

namespace SELM {

PressureProjection::PressureProjection(const ChannelTransforms& transforms, const Parallel& parallel) : transforms_(transforms), parallel_(parallel) {
    const ChannelGrid& g = transforms.grid();
    // r2c followed by c2r multiplies by Nx Ny; REDFT10 followed by REDFT01 by 2 Nz.
    const double normalisation = 2.0 * g.nz * g.nx * g.ny;
    inverseSymbol_.resize(g.numModes() * g.nz);
    for (int kx = 0; kx < g.nx; kx++)
        for (int ky = 0; ky < g.nyHalf(); ky++) {
            const double kappa2 = LaplacianSymbols::horizontal(g, kx, ky);
            for (int n = 0; n < g.nz; n++) {
                const double lambda = kappa2 + LaplacianSymbols::vertical(g, n);
                const std::size_t idx = ((std::size_t) kx * g.nyHalf() + ky) * g.nz + n;
                inverseSymbol_[idx] = (lambda > 0.0 ? -1.0 / (lambda * normalisation) : 0.0);
            }
        }
    pressure_.resize(g.numCells());
    spectrum_ = transforms.makeSpectrum(g.nz);
}

void PressureProjection::solvePoisson(CellField& p) {
    const ChannelGrid& g = transforms_.grid();
    transforms_.cosineForwardZ(p.data());
    transforms_.forwardXY(g.nz, p.data(), spectrum_.data());
    for (std::size_t i = 0; i < spectrum_.size(); i++)
        spectrum_[i] *= inverseSymbol_[i];
    transforms_.inverseXY(g.nz, spectrum_.data(), p.data());
    transforms_.cosineInverseZ(p.data());
}

void PressureProjection::project(FaceField& u) {
    const ChannelGrid& g = transforms_.grid();
    StaggeredOperators::divergence(g, u, pressure_, parallel_);
    solvePoisson(pressure_);
    StaggeredOperators::addGradient(g, pressure_, -1.0, u, parallel_);
}

} // namespace SELM
