#include "selm/StochasticStressForcing.h"
#include <cmath>

namespace SELM {

StochasticStressForcing::StochasticStressForcing(const ChannelGrid& g) : grid_(g) {
    const std::size_t columns = g.numColumns();
    // Per component: x and y stresses, one per face; z stresses, Nz+1 levels for u, v and Nz for w.
    numNormals_ = 2 * g.numFaces() + 2 * columns * (g.nz + 1) + columns * g.nz;
}

void StochasticStressForcing::generate(const double* normals, double scale, FaceField& out) {
    const ChannelGrid& g = grid_;
    const int nx = g.nx, ny = g.ny, nz = g.nz;
    const double a = scale / g.h, wall = std::sqrt(2.0);
    out.resize(g);
    for (int c = 0; c < 3; c++) {
        const int len = g.columnLength(c);
        GridArray& f = out[c];
        // x and y: the stress xi sits between a face and its + neighbour; the face gets (xi_here - xi_behind).
        for (int d = 0; d < 2; d++) {
            const double* xi = normals;
            for (int i = 0; i < nx; i++)
                for (int j = 0; j < ny; j++) {
                    const int ib = (d == 0 ? (i + nx - 1) % nx : i), jb = (d == 1 ? (j + ny - 1) % ny : j);
                    const double* here = xi + g.index(c, i, j, 0);
                    const double* behind = xi + g.index(c, ib, jb, 0);
                    double* col = &f[g.index(c, i, j, 0)];
                    for (int k = 0; k < len; k++)
                        col[k] += a * (here[k] - behind[k]);
                }
            normals += g.numComponent(c);
        }
        // z: stress level e lies below face level e; u, v have levels 0..Nz (walls at 0 and Nz), w has 0..Nz-1.
        const int levels = (c == 2 ? nz : nz + 1);
        for (std::size_t col = 0; col < g.numColumns(); col++) {
            const double* xi = normals + col * levels;
            double* column = &f[col * len];
            for (int k = 0; k < len; k++) {
                const double below = (c < 2 && k == 0 ? wall : 1.0) * xi[k];
                const double above = (c < 2 && k == len - 1 ? wall : 1.0) * xi[k + 1];
                column[k] += a * (below - above);
            }
        }
        normals += g.numColumns() * levels;
    }
}

} // namespace SELM
