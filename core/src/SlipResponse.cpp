#include "selm/SlipResponse.h"
#include "selm/Lanczos.h"
#include <cmath>

namespace SELM {

using OpenMM::Vec3;

SlipResponse::SlipResponse(const KernelCoupling& coupling, PressureProjection& projection, double fluidDensity)
    : coupling_(coupling), projection_(projection), inverseDensity_(1.0 / fluidDensity), scratch_(coupling.grid()) {}

void SlipResponse::apply(const std::vector<double>& inverseMass, const std::vector<Vec3>& q, std::vector<Vec3>& out, FaceField& fluidShare) {
    fluidShare.resize(coupling_.grid());
    coupling_.spread(q, fluidShare);
    projection_.project(fluidShare);
    coupling_.interpolate(fluidShare, interpolated_);
    out.resize(q.size());
    for (std::size_t p = 0; p < q.size(); p++)
        out[p] = q[p] * inverseMass[p] + interpolated_[p] * inverseDensity_;
}

double SlipResponse::largestEigenvalue(const std::vector<double>& inverseMass, int iterations) {
    const std::size_t n = inverseMass.size();
    if (n == 0)
        return 0.0;
    std::vector<Vec3> start(n);
    for (std::size_t p = 0; p < n; p++)
        start[p] = Vec3(1.0 + 0.37 * std::sin(1.0 + p), 1.0 + 0.29 * std::cos(2.0 + p), 1.0 + 0.31 * std::sin(3.0 * p + 0.5));
    return lanczosRitzValues([&](const std::vector<Vec3>& q, std::vector<Vec3>& out) { apply(inverseMass, q, out, scratch_); }, start, iterations)
        .maxCoeff();
}

} // namespace SELM
