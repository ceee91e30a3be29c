#include "selm/KernelCoupling.h"
#include "selm/StepProfile.h"
#include <cmath>

namespace SELM {

using OpenMM::Vec3;

KernelCoupling::KernelCoupling(const ChannelGrid& grid, const PeskinKernel& kernel, const Parallel& parallel)
    : grid_(grid), kernel_(kernel), parallel_(parallel) {
    // Slabs at least one kernel wide: a kernel centred in slab s reaches at most into s-1 and s+1, so slabs
    // two apart never share a face.
    slabWidth_ = kernel.width();
    numSlabs_ = grid.nx / slabWidth_;
    slabParticles_.resize(numSlabs_);
}

void KernelCoupling::locateAxis(double coordinate, int n, bool periodic, int length, Axis& axis) const {
    int first;
    double w[W];
    kernel_.weights(coordinate, first, w);
    const int width = kernel_.width();
    if (periodic) {
        for (int m = 0; m < width; m++) {
            axis.index[m] = ((first + m) % n + n) % n;
            axis.weight[m] = w[m];
        }
        axis.count = width;
        return;
    }
    double sum = 0.0;
    axis.count = 0;
    for (int m = 0; m < width; m++) {
        const int k = first + m;
        if (k < 0 || k >= length || w[m] == 0.0)
            continue;
        axis.index[axis.count] = k;
        axis.weight[axis.count] = w[m];
        sum += w[m];
        axis.count++;
    }
    for (int m = 0; m < axis.count; m++)
        axis.weight[m] /= sum;
}

void KernelCoupling::locate(const std::vector<Vec3>& positions) {
    const Stopwatch watch(seconds_);
    const ChannelGrid& g = grid_;
    stencils_.resize(positions.size());
    parallel_.forRange(positions.size(), [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t p = begin; p < end; p++) {
            double x = positions[p][0] / g.h, y = positions[p][1] / g.h;
            x -= g.nx * std::floor(x / g.nx);
            y -= g.ny * std::floor(y / g.ny);
            const double z = positions[p][2] / g.h;
            ParticleStencil& s = stencils_[p];
            locateAxis(x, g.nx, true, g.nx, s.x[0]);
            locateAxis(x - 0.5, g.nx, true, g.nx, s.x[1]);
            locateAxis(y, g.ny, true, g.ny, s.y[0]);
            locateAxis(y - 0.5, g.ny, true, g.ny, s.y[1]);
            locateAxis(z - 1.0, 0, false, g.nz - 1, s.z[0]);  // w: interior z-faces at (k+1) h
            locateAxis(z - 0.5, 0, false, g.nz, s.z[1]);      // u, v: levels at (k+1/2) h
        }
    });
    if (parallel_.numThreads() > 1 && numSlabs_ >= 2) {
        for (auto& list : slabParticles_)
            list.clear();
        for (std::size_t p = 0; p < positions.size(); p++) {
            double x = positions[p][0] / g.h;
            x -= g.nx * std::floor(x / g.nx);
            slabParticles_[std::min(numSlabs_ - 1, (int) x / slabWidth_)].push_back((int) p);
        }
    }
}

void KernelCoupling::interpolate(const FaceField& u, std::vector<Vec3>& out) const {
    const Stopwatch watch(seconds_);
    const ChannelGrid& g = grid_;
    out.resize(stencils_.size());
    parallel_.forRange(stencils_.size(), [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t p = begin; p < end; p++) {
            const ParticleStencil& s = stencils_[p];
            for (int c = 0; c < 3; c++) {
                const Axis &ax = xAxis(s, c), &ay = yAxis(s, c), &az = zAxis(s, c);
                const int len = g.columnLength(c), k0 = az.index[0], nzPoints = az.count;
                const double* f = u[c].data() + k0;
                double sum = 0.0;
                for (int a = 0; a < ax.count; a++) {
                    const double* row = f + (std::size_t) ax.index[a] * g.ny * len;
                    double sumY = 0.0;
                    for (int b = 0; b < ay.count; b++) {
                        const double* col = row + (std::size_t) ay.index[b] * len;
                        double sumZ = 0.0;
                        for (int m = 0; m < nzPoints; m++)
                            sumZ += az.weight[m] * col[m];
                        sumY += ay.weight[b] * sumZ;
                    }
                    sum += ax.weight[a] * sumY;
                }
                out[p][c] = sum;
            }
        }
    });
}

void KernelCoupling::spreadParticle(std::size_t p, const Vec3& force, FaceField& f) const {
    const ChannelGrid& g = grid_;
    const ParticleStencil& s = stencils_[p];
    const double invVolume = 1.0 / g.cellVolume();
    for (int c = 0; c < 3; c++) {
        const Axis &ax = xAxis(s, c), &ay = yAxis(s, c), &az = zAxis(s, c);
        const int len = g.columnLength(c), k0 = az.index[0], nzPoints = az.count;
        double* out = f[c].data() + k0;
        const double F = force[c] * invVolume;
        for (int a = 0; a < ax.count; a++) {
            double* row = out + (std::size_t) ax.index[a] * g.ny * len;
            const double fx = F * ax.weight[a];
            for (int b = 0; b < ay.count; b++) {
                double* col = row + (std::size_t) ay.index[b] * len;
                const double fxy = fx * ay.weight[b];
                for (int m = 0; m < nzPoints; m++)
                    col[m] += fxy * az.weight[m];
            }
        }
    }
}

void KernelCoupling::spread(const std::vector<Vec3>& force, FaceField& f) const {
    const Stopwatch watch(seconds_);
    if (parallel_.numThreads() == 1 || numSlabs_ < 2) {
        for (std::size_t p = 0; p < stencils_.size(); p++)
            spreadParticle(p, force[p], f);
        return;
    }
    // Colours: even slabs, odd slabs, and, when the number of slabs is odd, the last slab (it borders slab 0).
    const bool oddCount = (numSlabs_ % 2 == 1);
    for (int colour = 0; colour < (oddCount ? 3 : 2); colour++) {
        std::vector<int> slabs;
        for (int s = colour; s < numSlabs_; s += 2)
            if (!(oddCount && s == numSlabs_ - 1 && colour != 2))
                slabs.push_back(s);
        if (colour == 2)
            slabs = {numSlabs_ - 1};
        parallel_.forEachItem(slabs.size(), [&](std::size_t item, int) {
            for (int p : slabParticles_[slabs[item]])
                spreadParticle(p, force[p], f);
        });
    }
}

double KernelCoupling::sumSquaredWeights(int p, int c) const {
    const ParticleStencil& s = stencils_[p];
    double result = 1.0;
    for (const Axis* axis : {&xAxis(s, c), &yAxis(s, c), &zAxis(s, c)}) {
        double sq = 0.0;
        for (int m = 0; m < axis->count; m++)
            sq += axis->weight[m] * axis->weight[m];
        result *= sq;
    }
    return result;
}

} // namespace SELM
