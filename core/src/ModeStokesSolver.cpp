#include "selm/ModeStokesSolver.h"
#include "selm/LaplacianSymbols.h"
#include <cmath>

namespace SELM {

ModeStokesSolver::ModeStokesSolver(const ChannelGrid& grid) : grid_(grid), modes_(grid.numModes()) {
    rs_.resize(grid.nz);
    rt_.resize(grid.nz);
    rw_.resize(grid.nz);
}

void ModeStokesSolver::configure(double alpha, double beta) {
    alpha_ = alpha;
    beta_ = beta;
    const ChannelGrid& g = grid_;
    const int nz = g.nz;
    const double ih2 = 1.0 / (g.h * g.h);
    for (int kx = 0; kx < g.nx; kx++)
        for (int ky = 0; ky < g.nyHalf(); ky++) {
            Mode& m = modes_[(std::size_t) kx * g.nyHalf() + ky];
            m.kappa2 = LaplacianSymbols::horizontal(g, kx, ky);
            m.a = (std::polar(1.0, 2.0 * M_PI * kx / g.nx) - 1.0) / g.h;
            m.b = (std::polar(1.0, 2.0 * M_PI * ky / g.ny) - 1.0) / g.h;
            const double k2 = m.kappa2;
            // A = alpha + beta (kappa^2 - Lz) on u, v levels: odd reflection adds 1 to both wall rows.
            auto A = [=](int i, int j) -> double {
                if (i < 0 || j < 0 || i >= nz || j >= nz)
                    return 0.0;
                if (i == j)
                    return alpha + beta * (k2 + ih2 * (2.0 + (i == 0) + (i == nz - 1)));
                return (std::abs(i - j) == 1 ? -beta * ih2 : 0.0);
            };
            auto Aw = [=](int i, int j) -> double {
                if (i == j)
                    return alpha + beta * (k2 + 2.0 * ih2);
                return (std::abs(i - j) == 1 ? -beta * ih2 : 0.0);
            };
            m.horizontal.factor(nz, 1, A);
            if (k2 > 0.0)
                m.vertical.factor(nz - 1, 2, [=](int i, int j) {
                    // (Dz w)_k = (w_k - w_{k-1})/h, so (Dz^T A Dz)_ij = (A_ij - A_i,j+1 - A_i+1,j + A_i+1,j+1)/h^2.
                    return k2 * Aw(i, j) + ih2 * (A(i, j) - A(i, j + 1) - A(i + 1, j) + A(i + 1, j + 1));
                });
        }
}

void ModeStokesSolver::solve(SpectralArray& su, SpectralArray& sv, SpectralArray& sw) const {
    const int nz = grid_.nz, nw = nz - 1;
    const double invh = 1.0 / grid_.h;
    for (std::size_t mi = 0; mi < modes_.size(); mi++) {
        const Mode& m = modes_[mi];
        Complex* ru = &su[mi * nz];
        Complex* rv = &sv[mi * nz];
        Complex* rw = &sw[mi * nw];
        if (m.kappa2 == 0.0) {
            m.horizontal.solve(ru);
            m.horizontal.solve(rv);
            for (int k = 0; k < nw; k++)
                rw[k] = 0.0;
            continue;
        }
        const Complex a = m.a, b = m.b, ca = std::conj(a), cb = std::conj(b);
        for (int k = 0; k < nz; k++) {
            rs_[k] = a * ru[k] + b * rv[k];
            rt_[k] = -cb * ru[k] + ca * rv[k];
        }
        for (int k = 0; k < nw; k++)
            rw_[k] = m.kappa2 * rw[k] - invh * (rs_[k] - rs_[k + 1]);
        m.vertical.solve(rw_.data());
        m.horizontal.solve(rt_.data());
        const double inv = 1.0 / m.kappa2;
        for (int k = 0; k < nz; k++) {
            const Complex above = (k < nw ? rw_[k] : 0.0), below = (k > 0 ? rw_[k - 1] : 0.0);
            const Complex s = -invh * (above - below);
            ru[k] = inv * (ca * s - b * rt_[k]);
            rv[k] = inv * (cb * s + a * rt_[k]);
        }
        for (int k = 0; k < nw; k++)
            rw[k] = rw_[k];
    }
}

ChannelStokesSolver::ChannelStokesSolver(const ChannelTransforms& transforms, double alpha, double beta)
    : transforms_(transforms), modes_(transforms.grid()) {
    modes_.configure(alpha, beta);
    for (int c = 0; c < 3; c++)
        spectrum_[c] = transforms.makeSpectrum(transforms.grid().columnLength(c));
}

void ChannelStokesSolver::solve(const FaceField& rhs, FaceField& u) {
    const ChannelGrid& g = transforms_.grid();
    for (int c = 0; c < 3; c++)
        transforms_.forwardXY(g.columnLength(c), rhs[c].data(), spectrum_[c].data());
    modes_.solve(spectrum_[0], spectrum_[1], spectrum_[2]);
    const double norm = 1.0 / ((double) g.nx * g.ny);
    u.resize(g);
    for (int c = 0; c < 3; c++) {
        transforms_.inverseXY(g.columnLength(c), spectrum_[c].data(), u[c].data());
        for (double& x : u[c])
            x *= norm;
    }
}

} // namespace SELM
