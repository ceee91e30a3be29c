#include "selm/ModeStokesSolver.h"
#include "selm/LaplacianSymbols.h"
#include <algorithm>
#include <cmath>

namespace SELM {

ModeStokesSolver::ModeStokesSolver(const ChannelGrid& grid, const Parallel& parallel)
    : grid_(grid), parallel_(parallel), modes_(grid.numModes()), scratch_(parallel.numThreads()) {
    for (Scratch& s : scratch_) {
        s.rs.resize((std::size_t) Lanes * grid.nz);
        s.rt.resize((std::size_t) Lanes * grid.nz);
        s.rw.resize((std::size_t) Lanes * grid.nz);
    }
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
    const std::size_t numGroups = (modes_.size() + Lanes - 1) / Lanes;
    parallel_.forRange(numGroups, [&](std::size_t begin, std::size_t end, int thread) {
        Scratch& scratch = scratch_[thread];
        for (std::size_t group = begin; group < end; group++) {
            const std::size_t first = group * Lanes;
            bool together = (first + Lanes <= modes_.size());
            for (int j = 0; j < Lanes && together; j++)
                together = (modes_[first + j].kappa2 > 0.0);
            if (!together) {  // the mean mode, or the last modes
                for (std::size_t mi = first; mi < std::min(first + Lanes, modes_.size()); mi++)
                    solveMode(modes_[mi], &su[mi * nz], &sv[mi * nz], &sw[mi * nw], scratch, 0);
                continue;
            }
            // Lanes modes' solves side by side: their recurrences are independent chains that overlap.
            const BandedLDLT *vertical[Lanes], *horizontal[Lanes];
            Complex *w[Lanes], *rt[Lanes];
            for (int j = 0; j < Lanes; j++) {
                const std::size_t mi = first + j;
                prepareMode(modes_[mi], &su[mi * nz], &sv[mi * nz], &sw[mi * nw], scratch, j);
                vertical[j] = &modes_[mi].vertical;
                horizontal[j] = &modes_[mi].horizontal;
                w[j] = &scratch.rw[(std::size_t) j * nz];
                rt[j] = &scratch.rt[(std::size_t) j * nz];
            }
            BandedLDLT::solveTogether<Lanes>(vertical, w);
            BandedLDLT::solveTogether<Lanes>(horizontal, rt);
            for (int j = 0; j < Lanes; j++) {
                const std::size_t mi = first + j;
                finishMode(modes_[mi], &su[mi * nz], &sv[mi * nz], &sw[mi * nw], scratch, j);
            }
        }
    });
}

void ModeStokesSolver::applyHelmholtz(double a, double b, SpectralArray& su, SpectralArray& sv, SpectralArray& sw) const {
    const int nz = grid_.nz, nw = nz - 1;
    const double bh2 = b / (grid_.h * grid_.h);
    SpectralArray* spectra[3] = {&su, &sv, &sw};
    parallel_.forRange(modes_.size(), [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t mi = begin; mi < end; mi++) {
            const double diagonal = a - b * modes_[mi].kappa2;
            for (int c = 0; c < 3; c++) {
                const int len = (c == 2 ? nw : nz);
                // Odd reflection (ghost -s) at the walls for u, v; w vanishes on the wall faces.
                const double wallGhost = (c == 2 ? 0.0 : -1.0);
                Complex* s = &(*spectra[c])[mi * len];
                Complex below = wallGhost * s[0];
                for (int k = 0; k < len; k++) {
                    const Complex here = s[k], above = (k + 1 < len ? s[k + 1] : wallGhost * s[k]);
                    s[k] = diagonal * here + bh2 * (above - 2.0 * here + below);
                    below = here;
                }
            }
        }
    });
}

void ModeStokesSolver::solveMode(const Mode& m, Complex* ru, Complex* rv, Complex* rw, Scratch& scratch, int lane) const {
    const int nw = grid_.nz - 1;
    if (m.kappa2 == 0.0) {
        m.horizontal.solve(ru);
        m.horizontal.solve(rv);
        for (int k = 0; k < nw; k++)
            rw[k] = 0.0;
        return;
    }
    prepareMode(m, ru, rv, rw, scratch, lane);
    m.vertical.solve(&scratch.rw[(std::size_t) lane * grid_.nz]);
    m.horizontal.solve(&scratch.rt[(std::size_t) lane * grid_.nz]);
    finishMode(m, ru, rv, rw, scratch, lane);
}

void ModeStokesSolver::prepareMode(const Mode& m, const Complex* ru, const Complex* rv, const Complex* rw, Scratch& scratch, int lane) const {
    const int nz = grid_.nz, nw = nz - 1;
    const double invh = 1.0 / grid_.h;
    Complex *rs = &scratch.rs[(std::size_t) lane * nz], *rt = &scratch.rt[(std::size_t) lane * nz], *w = &scratch.rw[(std::size_t) lane * nz];
    const Complex a = m.a, b = m.b, ca = std::conj(a), cb = std::conj(b);
    for (int k = 0; k < nz; k++) {
        rs[k] = a * ru[k] + b * rv[k];
        rt[k] = -cb * ru[k] + ca * rv[k];
    }
    for (int k = 0; k < nw; k++)
        w[k] = m.kappa2 * rw[k] - invh * (rs[k] - rs[k + 1]);
}

void ModeStokesSolver::finishMode(const Mode& m, Complex* ru, Complex* rv, Complex* rw, const Scratch& scratch, int lane) const {
    const int nz = grid_.nz, nw = nz - 1;
    const double invh = 1.0 / grid_.h;
    const Complex *rt = &scratch.rt[(std::size_t) lane * nz], *w = &scratch.rw[(std::size_t) lane * nz];
    const Complex a = m.a, b = m.b, ca = std::conj(a), cb = std::conj(b);
    const double inv = 1.0 / m.kappa2;
    for (int k = 0; k < nz; k++) {
        const Complex above = (k < nw ? w[k] : 0.0), below = (k > 0 ? w[k - 1] : 0.0);
        const Complex s = -invh * (above - below);
        ru[k] = inv * (ca * s - b * rt[k]);
        rv[k] = inv * (cb * s + a * rt[k]);
    }
    for (int k = 0; k < nw; k++)
        rw[k] = w[k];
}

ChannelStokesSolver::ChannelStokesSolver(const ChannelTransforms& transforms, double alpha, double beta, const Parallel& parallel)
    : transforms_(transforms), parallel_(parallel), modes_(transforms.grid(), parallel) {
    modes_.configure(alpha, beta);
    for (int c = 0; c < 3; c++)
        spectrum_[c] = transforms.makeSpectrum(transforms.grid().columnLength(c));
}

void ChannelStokesSolver::solve(const FaceField& rhs, FaceField& u) {
    toModes(rhs);
    solveModesInto(u);
}

void ChannelStokesSolver::toModes(const FaceField& f) {
    const ChannelGrid& g = transforms_.grid();
    for (int c = 0; c < 3; c++)
        transforms_.forwardXY(g.columnLength(c), f[c].data(), spectrum_[c].data());
}

void ChannelStokesSolver::solveModesInto(FaceField& u) {
    solveModes();
    modesInto(u);
}

void ChannelStokesSolver::solveModes() { modes_.solve(spectrum_[0], spectrum_[1], spectrum_[2]); }

void ChannelStokesSolver::modesInto(FaceField& u) {
    const ChannelGrid& g = transforms_.grid();
    const double norm = 1.0 / ((double) g.nx * g.ny);
    if (u[0].size() != g.numComponent(0) || u[2].size() != g.numComponent(2))
        u.resize(g);
    for (int c = 0; c < 3; c++) {
        transforms_.inverseXY(g.columnLength(c), spectrum_[c].data(), u[c].data());
        double* x = u[c].data();
        parallel_.forRange(u[c].size(), [&](std::size_t begin, std::size_t end, int) {
            for (std::size_t i = begin; i < end; i++)
                x[i] *= norm;
        });
    }
}

} // namespace SELM
