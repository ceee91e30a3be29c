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

void SlipResponse::applyInColumnOrder(const std::vector<double>& inverseMass, const std::vector<Vec3>& q, std::vector<Vec3>& out, FaceField& fluidShare) {
    if (fluidShare.size() != coupling_.grid().numFaces())
        fluidShare.resize(coupling_.grid());
    coupling_.spreadInColumnOrder(q, fluidShare, KernelCoupling::Accumulate::Overwrite);
    projection_.project(fluidShare);
    coupling_.interpolateInColumnOrder(fluidShare, interpolated_);
    out.resize(q.size());
    coupling_.parallel().forRange(q.size(), [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t r = begin; r < end; r++)
            out[r] = q[r] * inverseMass[r] + interpolated_[r] * inverseDensity_;
    });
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
