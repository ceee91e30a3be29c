#include "selm/KernelStencil.h"
#include "selm/Error.h"
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace SELM {

using OpenMM::Vec3;

void StencilBuilder::locateAxis(double coordinate, int n, bool periodic, int length, StencilAxis& axis) const {
    kernel_.checkCoordinate(coordinate);
    axis.count = selmLocateAxis((int) kernel_.type(), coordinate, n, periodic ? 1 : 0, length, axis.index, axis.weight);
}

__attribute__((noinline, cold)) void StencilBuilder::refuseLocation(std::size_t p, const Vec3& r) const {
    std::ostringstream m;
    m << std::setprecision(17) << "the kernel cannot be located for coupled particle " << p << " at (" << r[0] << ", " << r[1] << ", " << r[2]
      << ") nm: x and y must be finite and z within [-h/4, Nz*h + h/4] = [" << -0.25 * grid_.h << ", " << (grid_.nz + 0.25) * grid_.h
      << "] nm (h = " << grid_.h << " nm), so that every stencil index lies on the grid";
    throw Error(m.str());
}

void StencilBuilder::build(const std::vector<Vec3>& positions, std::vector<ParticleStencil>& stencils, std::vector<Vec3>& squaredWeightSums,
                           const Parallel& parallel) const {
    const ChannelGrid& g = grid_;
    stencils.resize(positions.size());
    squaredWeightSums.resize(positions.size());
    parallel.forRange(positions.size(), [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t p = begin; p < end; p++) {
            double x = positions[p][0] / g.h, y = positions[p][1] / g.h;
            x -= g.nx * std::floor(x / g.nx);
            y -= g.ny * std::floor(y / g.ny);
            const double z = positions[p][2] / g.h;
            // Every index below (stencil points, the column of the sort) comes from these three numbers: once they
            // are in range, so is every index (NaN fails every comparison). Within h/4 of the channel every kernel
            // (support radius >= 3/2) keeps a point of each column, so no axis is left empty.
            if (!(x >= 0.0 && x <= g.nx && y >= 0.0 && y <= g.ny && z >= -0.25 && z <= g.nz + 0.25))
                refuseLocation(p, positions[p]);
            ParticleStencil& s = stencils[p];
            locateAxis(x, g.nx, true, g.nx, s.x[0]);
            locateAxis(x - 0.5, g.nx, true, g.nx, s.x[1]);
            locateAxis(y, g.ny, true, g.ny, s.y[0]);
            locateAxis(y - 0.5, g.ny, true, g.ny, s.y[1]);
            locateAxis(z - 1.0, 0, false, g.nz - 1, s.z[0]);  // w: interior z-faces at (k+1) h
            locateAxis(z - 0.5, 0, false, g.nz, s.z[1]);      // u, v: levels at (k+1/2) h
            for (int c = 0; c < 3; c++) {
                double product = 1.0;
                for (const StencilAxis* axis : {&s.xAxis(c), &s.yAxis(c), &s.zAxis(c)}) {
                    double sq = 0.0;
                    for (int m = 0; m < axis->count; m++)
                        sq += axis->weight[m] * axis->weight[m];
                    product *= sq;
                }
                squaredWeightSums[p][c] = product;
            }
        }
    });
}

} // namespace SELM
