#include "selm/StaggeredOperators.h"
#include "selm/Vectorised.h"

namespace SELM {
namespace StaggeredOperators {

namespace {

// The divergence on the cells of one x row (all j and k). __restrict: the output cannot alias the faces, so the
// z loops vectorise.
SELM_VECTORISED void divergenceRow(const ChannelGrid& g, const FaceField& u, double* __restrict div, int i) {
    const int nx = g.nx, ny = g.ny, nz = g.nz;
    const double invh = 1.0 / g.h;
    const int ip = (i + 1) % nx;
    for (int j = 0; j < ny; j++) {
        const int jp = (j + 1) % ny;
        const double* __restrict u0 = &u[0][g.index(0, i, j, 0)];
        const double* __restrict u1 = &u[0][g.index(0, ip, j, 0)];
        const double* __restrict v0 = &u[1][g.index(1, i, j, 0)];
        const double* __restrict v1 = &u[1][g.index(1, i, jp, 0)];
        const double* __restrict w = &u[2][g.index(2, i, j, 0)];
        double* __restrict d = div + g.cell(i, j, 0);
        // The wall cells apart (no w face beyond the walls), so that the interior loop is branch-free.
        if (nz == 1) {
            d[0] = invh * (u1[0] - u0[0] + v1[0] - v0[0]);
            continue;
        }
        d[0] = invh * (u1[0] - u0[0] + v1[0] - v0[0] + w[0] - 0.0);
        for (int k = 1; k < nz - 1; k++)
            d[k] = invh * (u1[k] - u0[k] + v1[k] - v0[k] + w[k] - w[k - 1]);
        d[nz - 1] = invh * (u1[nz - 1] - u0[nz - 1] + v1[nz - 1] - v0[nz - 1] + 0.0 - w[nz - 2]);
    }
}

// out += (scale/h) G p on the faces of one x row.
SELM_VECTORISED void addGradientRow(const ChannelGrid& g, const double* __restrict p, double a, FaceField& out, int i) {
    const int nx = g.nx, ny = g.ny, nz = g.nz;
    const int im = (i + nx - 1) % nx;
    for (int j = 0; j < ny; j++) {
        const int jm = (j + ny - 1) % ny;
        const double* __restrict pc = p + g.cell(i, j, 0);
        const double* __restrict pxm = p + g.cell(im, j, 0);
        const double* __restrict pym = p + g.cell(i, jm, 0);
        double* __restrict gu = &out[0][g.index(0, i, j, 0)];
        double* __restrict gv = &out[1][g.index(1, i, j, 0)];
        double* __restrict gw = &out[2][g.index(2, i, j, 0)];
        for (int k = 0; k < nz; k++)
            gu[k] += a * (pc[k] - pxm[k]);
        for (int k = 0; k < nz; k++)
            gv[k] += a * (pc[k] - pym[k]);
        for (int k = 0; k < nz - 1; k++)
            gw[k] += a * (pc[k + 1] - pc[k]);
    }
}

} // namespace

void divergence(const ChannelGrid& g, const FaceField& u, CellField& div, const Parallel& parallel) {
    div.resize(g.numCells());
    parallel.forRange(g.nx, [&](std::size_t begin, std::size_t end, int) {
        for (int i = (int) begin; i < (int) end; i++)
            divergenceRow(g, u, div.data(), i);
    });
}

void divergence(const ChannelGrid& g, const FaceField& u, CellField& div, int first, int last) {
    for (int i = first; i < last; i++)
        divergenceRow(g, u, div.data(), i);
}

void gradient(const ChannelGrid& g, const CellField& p, FaceField& grad, const Parallel& parallel) {
    if (grad[0].size() != g.numComponent(0) || grad[2].size() != g.numComponent(2))
        grad.resize(g);
    else
        grad.setZero();
    addGradient(g, p, 1.0, grad, parallel);
}

void addGradient(const ChannelGrid& g, const CellField& p, double scale, FaceField& out, const Parallel& parallel) {
    const double a = scale / g.h;
    parallel.forRange(g.nx, [&](std::size_t begin, std::size_t end, int) {
        for (int i = (int) begin; i < (int) end; i++)
            addGradientRow(g, p.data(), a, out, i);
    });
}

void addGradient(const ChannelGrid& g, const CellField& p, double scale, FaceField& out, int first, int last) {
    const double a = scale / g.h;
    for (int i = first; i < last; i++)
        addGradientRow(g, p.data(), a, out, i);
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
