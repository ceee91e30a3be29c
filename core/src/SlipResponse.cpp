#include "selm/SlipResponse.h"
#include <cmath>

namespace SELM {

using OpenMM::Vec3;

SlipResponse::SlipResponse(const KernelCoupling& coupling, PressureProjection& projection, double fluidDensity)
    : coupling_(coupling), projection_(projection), inverseDensity_(1.0 / fluidDensity), scratch_(coupling.grid()) {}

void SlipResponse::apply(const std::vector<double>& inverseMass, const std::vector<Vec3>& q, std::vector<Vec3>& out, FaceField& fluidShare) {
    product(inverseMass, q, out, fluidShare, false);
}

void SlipResponse::applyInColumnOrder(const std::vector<double>& inverseMass, const std::vector<Vec3>& q, std::vector<Vec3>& out, FaceField& fluidShare) {
    product(inverseMass, q, out, fluidShare, true);
}

void SlipResponse::product(const std::vector<double>& inverseMass, const std::vector<Vec3>& q, std::vector<Vec3>& out, FaceField& fluidShare,
                           bool inColumnOrder) {
    if (fluidShare.size() != coupling_.grid().numFaces())
        fluidShare.resize(coupling_.grid());
    const auto overwrite = KernelCoupling::Accumulate::Overwrite;
    inColumnOrder ? coupling_.spreadInColumnOrder(q, fluidShare, overwrite) : coupling_.spread(q, fluidShare, overwrite);
    projection_.project(fluidShare);
    inColumnOrder ? coupling_.interpolateInColumnOrder(fluidShare, interpolated_) : coupling_.interpolate(fluidShare, interpolated_);
    out.resize(q.size());
    coupling_.parallel().forRange(q.size(), [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t r = begin; r < end; r++)
            out[r] = q[r] * inverseMass[r] + interpolated_[r] * inverseDensity_;
    });
}

} // namespace SELM
