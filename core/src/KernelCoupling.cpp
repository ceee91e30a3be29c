#include "selm/KernelCoupling.h"
#include <cmath>

namespace SELM {

using OpenMM::Vec3;

KernelCoupling::KernelCoupling(const ChannelGrid& grid, const PeskinKernel& kernel) : grid_(grid), kernel_(kernel) {}

void KernelCoupling::locate(const std::vector<Vec3>& positions) {
    stencils_.resize(positions.size());
    for (std::size_t p = 0; p < positions.size(); p++)
        for (int c = 0; c < 3; c++)
            build(positions[p], c, stencils_[p].comp[c]);
}

void KernelCoupling::build(const Vec3& r, int c, ComponentStencil& s) const {
    const ChannelGrid& g = grid_;
    const int W = kernel_.width();
    // Grid coordinates of component c's points: u at (i, j+1/2, k+1/2), v at (i+1/2, j, k+1/2), w at (i+1/2, j+1/2, k+1).
    const double offX = (c == 0 ? 0.0 : 0.5), offY = (c == 1 ? 0.0 : 0.5), offZ = (c == 2 ? 1.0 : 0.5);
    double x = r[0] / g.h, y = r[1] / g.h;
    x -= g.nx * std::floor(x / g.nx);
    y -= g.ny * std::floor(y / g.ny);
    int first;
    kernel_.weights(x - offX, first, s.wx);
    for (int m = 0; m < W; m++)
        s.i[m] = ((first + m) % g.nx + g.nx) % g.nx;
    kernel_.weights(y - offY, first, s.wy);
    for (int m = 0; m < W; m++)
        s.j[m] = ((first + m) % g.ny + g.ny) % g.ny;
    double wz[PeskinKernel::MaxWidth];
    kernel_.weights(r[2] / g.h - offZ, first, wz);
    const int len = g.columnLength(c);
    double sum = 0.0;
    s.numZ = 0;
    for (int m = 0; m < W; m++) {
        const int k = first + m;
        if (k < 0 || k >= len || wz[m] == 0.0)
            continue;
        s.k[s.numZ] = k;
        s.wz[s.numZ] = wz[m];
        sum += wz[m];
        s.numZ++;
    }
    for (int m = 0; m < s.numZ; m++)
        s.wz[m] /= sum;
}

void KernelCoupling::interpolate(const FaceField& u, std::vector<Vec3>& out) const {
    const ChannelGrid& g = grid_;
    const int W = kernel_.width();
    out.resize(stencils_.size());
    for (std::size_t p = 0; p < stencils_.size(); p++)
        for (int c = 0; c < 3; c++) {
            const ComponentStencil& s = stencils_[p].comp[c];
            const GridArray& f = u[c];
            double sum = 0.0;
            for (int a = 0; a < W; a++)
                for (int b = 0; b < W; b++) {
                    const double wxy = s.wx[a] * s.wy[b];
                    const double* col = &f[g.index(c, s.i[a], s.j[b], 0)];
                    for (int m = 0; m < s.numZ; m++)
                        sum += wxy * s.wz[m] * col[s.k[m]];
                }
            out[p][c] = sum;
        }
}

void KernelCoupling::spread(const std::vector<Vec3>& force, FaceField& f) const {
    const ChannelGrid& g = grid_;
    const int W = kernel_.width();
    const double invVolume = 1.0 / g.cellVolume();
    for (std::size_t p = 0; p < stencils_.size(); p++)
        for (int c = 0; c < 3; c++) {
            const ComponentStencil& s = stencils_[p].comp[c];
            const double F = force[p][c] * invVolume;
            GridArray& out = f[c];
            for (int a = 0; a < W; a++)
                for (int b = 0; b < W; b++) {
                    const double wxy = s.wx[a] * s.wy[b] * F;
                    double* col = &out[g.index(c, s.i[a], s.j[b], 0)];
                    for (int m = 0; m < s.numZ; m++)
                        col[s.k[m]] += wxy * s.wz[m];
                }
        }
}

double KernelCoupling::sumSquaredWeights(int p, int c) const {
    const ComponentStencil& s = stencils_[p].comp[c];
    const int W = kernel_.width();
    double sx = 0, sy = 0, sz = 0;
    for (int m = 0; m < W; m++) {
        sx += s.wx[m] * s.wx[m];
        sy += s.wy[m] * s.wy[m];
    }
    for (int m = 0; m < s.numZ; m++)
        sz += s.wz[m] * s.wz[m];
    return sx * sy * sz;
}

} // namespace SELM
