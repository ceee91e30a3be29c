#include "selm/StaggeredOperators.h"

namespace SELM {
namespace StaggeredOperators {

void divergence(const ChannelGrid& g, const FaceField& u, CellField& div, const Parallel& parallel) {
    const int nx = g.nx, ny = g.ny, nz = g.nz;
    const double invh = 1.0 / g.h;
    div.resize(g.numCells());
    parallel.forRange(nx, [&](std::size_t begin, std::size_t end, int) {
    for (int i = (int) begin; i < (int) end; i++) {
        const int ip = (i + 1) % nx;
        for (int j = 0; j < ny; j++) {
            const int jp = (j + 1) % ny;
            const double* u0 = &u[0][g.index(0, i, j, 0)];
            const double* u1 = &u[0][g.index(0, ip, j, 0)];
            const double* v0 = &u[1][g.index(1, i, j, 0)];
            const double* v1 = &u[1][g.index(1, i, jp, 0)];
            const double* w = &u[2][g.index(2, i, j, 0)];
            double* d = &div[g.cell(i, j, 0)];
            for (int k = 0; k < nz; k++) {
                const double wTop = (k < nz - 1 ? w[k] : 0.0);
                const double wBottom = (k > 0 ? w[k - 1] : 0.0);
                d[k] = invh * (u1[k] - u0[k] + v1[k] - v0[k] + wTop - wBottom);
            }
        }
    }
    });
}

void gradient(const ChannelGrid& g, const CellField& p, FaceField& grad, const Parallel& parallel) {
    if (grad[0].size() != g.numComponent(0) || grad[2].size() != g.numComponent(2))
        grad.resize(g);
    else
        grad.setZero();
    addGradient(g, p, 1.0, grad, parallel);
}

void addGradient(const ChannelGrid& g, const CellField& p, double scale, FaceField& out, const Parallel& parallel) {
    const int nx = g.nx, ny = g.ny, nz = g.nz;
    const double a = scale / g.h;
    parallel.forRange(nx, [&](std::size_t begin, std::size_t end, int) {
        for (int i = (int) begin; i < (int) end; i++) {
            const int im = (i + nx - 1) % nx;
            for (int j = 0; j < ny; j++) {
                const int jm = (j + ny - 1) % ny;
                const double* pc = &p[g.cell(i, j, 0)];
                const double* pxm = &p[g.cell(im, j, 0)];
                const double* pym = &p[g.cell(i, jm, 0)];
                double* gu = &out[0][g.index(0, i, j, 0)];
                double* gv = &out[1][g.index(1, i, j, 0)];
                double* gw = &out[2][g.index(2, i, j, 0)];
                for (int k = 0; k < nz; k++) {
                    gu[k] += a * (pc[k] - pxm[k]);
                    gv[k] += a * (pc[k] - pym[k]);
                }
                for (int k = 0; k < nz - 1; k++)
                    gw[k] += a * (pc[k + 1] - pc[k]);
            }
        }
    });
}

void applyFaceLaplacian(const ChannelGrid& g, const FaceField& u, double b, FaceField& out, double a, const Parallel& parallel) {
    const int nx = g.nx, ny = g.ny;
    const double scale = b / (g.h * g.h);
    for (int c = 0; c < 3; c++) {
        const int n = g.columnLength(c);
        // Odd reflection about the wall for u, v (ghost = -value) adds -1 to the wall rows; w's wall
        // neighbours are the wall faces themselves, where w = 0.
        const double wallGhost = (c == 2 ? 0.0 : -1.0);
        const GridArray& f = u[c];
        GridArray& o = out[c];
        parallel.forRange(nx, [&](std::size_t begin, std::size_t end, int) {
        for (int i = (int) begin; i < (int) end; i++) {
            const int ip = (i + 1) % nx, im = (i + nx - 1) % nx;
            for (int j = 0; j < ny; j++) {
                const int jp = (j + 1) % ny, jm = (j + ny - 1) % ny;
                const double* fc = &f[g.index(c, i, j, 0)];
                const double* fxp = &f[g.index(c, ip, j, 0)];
                const double* fxm = &f[g.index(c, im, j, 0)];
                const double* fyp = &f[g.index(c, i, jp, 0)];
                const double* fym = &f[g.index(c, i, jm, 0)];
                double* oc = &o[g.index(c, i, j, 0)];
                for (int k = 0; k < n; k++) {
                    const double below = (k > 0 ? fc[k - 1] : wallGhost * fc[k]);
                    const double above = (k < n - 1 ? fc[k + 1] : wallGhost * fc[k]);
                    const double lap = fxp[k] + fxm[k] + fyp[k] + fym[k] + below + above - 6.0 * fc[k];
                    oc[k] = (a == 0.0 ? 0.0 : a * oc[k]) + scale * lap;
                }
            }
        }
        });
    }
}

} // namespace StaggeredOperators
} // namespace SELM
