#include "selm/WallShearStress.h"
#include "selm/RandomStream.h"
#include "selm/StepNoise.h"
#include "selm/portable/WallLevers.h"
#include <cmath>

namespace SELM {

WallMoments& WallMoments::operator+=(const WallMoments& o) {
    for (int c = 0; c < 2; c++) {
        lower[c] += o.lower[c];
        upper[c] += o.upper[c];
    }
    return *this;
}

namespace WallShearStress {

double uniformStressDeviation(const ChannelParameters& p) {
    const ChannelGrid& g = p.grid;
    const double area = g.lengthX() * g.lengthY(), kT = p.kT();
    return kT == 0.0 ? 0.0 : std::sqrt(2.0 * kT * p.fluidViscosity / (area * g.lengthZ() * p.timeStep));
}

void assemble(const ChannelParameters& p, const WallMoments& m, std::uint64_t seed, std::uint64_t step, OpenMM::Vec3& lower, OpenMM::Vec3& upper) {
    const double H = p.grid.lengthZ(), mu = p.fluidViscosity;
    double s[2] = {0.0, 0.0};
    const double deviation = uniformStressDeviation(p);
    if (deviation != 0.0) {
        RandomStream(seed).fillNormals(step, StepNoise::WallStress, 2, s);
        s[0] *= deviation;
        s[1] *= deviation;
    }
    lower = upper = OpenMM::Vec3();
    for (int c = 0; c < 2; c++) {
        const double couette = mu * (p.flow.upperWall[c] - p.flow.lowerWall[c]) / H, poiseuille = 0.5 * p.flow.bodyForce[c] * H;
        lower[c] = couette + poiseuille + m.lower[c] - s[c];
        upper[c] = -couette + poiseuille + m.upper[c] + s[c];
    }
}

WallMoments fieldMoments(const ChannelGrid& g, const FaceField& f, double scale, const Parallel& parallel) {
    constexpr std::size_t Block = 64;  // columns
    const std::size_t columns = g.numColumns(), blocks = (columns + Block - 1) / Block;
    const int nz = g.nz;
    // The blocks' sums in storage kept by the calling thread, so that a step allocates nothing once it has the grid's
    // size; the workers reach it through this reference (a thread_local named in the lambda would be each worker's own).
    static thread_local std::vector<WallMoments> storage;
    std::vector<WallMoments>& partial = storage;
    partial.assign(blocks, WallMoments());
    parallel.forRange(blocks, [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t b = begin; b < end; b++) {
            WallMoments& m = partial[b];
            for (int c = 0; c < 2; c++) {
                const double* x = f[c].data();
                for (std::size_t col = b * Block; col < std::min(columns, (b + 1) * Block); col++)
                    for (int k = 0; k < nz; k++) {
                        m.lower[c] += selmLowerWallLever(k, nz) * x[col * nz + k];
                        m.upper[c] += selmUpperWallLever(k, nz) * x[col * nz + k];
                    }
            }
        }
    });
    WallMoments total;
    for (const WallMoments& m : partial)
        total += m;
    const double factor = scale * g.h / (double) columns;
    for (int c = 0; c < 2; c++) {
        total.lower[c] *= factor;
        total.upper[c] *= factor;
    }
    return total;
}

WallMoments modeMoments(const ChannelGrid& g, const SpectralArray* spectra, double scale) {
    const int nz = g.nz;
    const double factor = scale * g.h / (double) g.numColumns();
    WallMoments m;
    for (int c = 0; c < 2; c++) {
        for (int k = 0; k < nz; k++) {
            const double mean = spectra[c][k].real();  // mode 0's column
            m.lower[c] += selmLowerWallLever(k, nz) * mean;
            m.upper[c] += selmUpperWallLever(k, nz) * mean;
        }
        m.lower[c] *= factor;
        m.upper[c] *= factor;
    }
    return m;
}

} // namespace WallShearStress
} // namespace SELM
