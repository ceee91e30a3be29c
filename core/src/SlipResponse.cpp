#include "selm/SlipResponse.h"
#include <chrono>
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
    // While the team is contended its loops run on the caller alone: the product's usual loops then cost what they
    // cost on one thread, without the slabs' extra passes.
    if (inColumnOrder && coupling_.numSlabs() > 1 && projection_.runsOnMembers() && coupling_.parallel().regionsRunOnTeamNow()) {
        productOnMembers(inverseMass, q, out, fluidShare);
        return;
    }
    inColumnOrder ? coupling_.spreadInColumnOrder(q, fluidShare, overwrite) : coupling_.spread(q, fluidShare, overwrite);
    projection_.project(fluidShare);
    inColumnOrder ? coupling_.interpolateInColumnOrder(fluidShare, interpolated_) : coupling_.interpolate(fluidShare, interpolated_);
    out.resize(q.size());
    coupling_.parallel().forRange(q.size(), [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t r = begin; r < end; r++)
            out[r] = q[r] * inverseMass[r] + interpolated_[r] * inverseDensity_;
    });
}

// One region for the whole product: each member spreads into its slabs' rows, projects (the projection's own slabs and
// blocks of modes, with its barriers), then interpolates its share of the particles in column order. Every value is
// computed as the serial product computes it, so the bits are the same.
void SlipResponse::productOnMembers(const std::vector<double>& inverseMass, const std::vector<Vec3>& q, std::vector<Vec3>& out, FaceField& fluidShare) {
    const auto overwrite = KernelCoupling::Accumulate::Overwrite;
    out.resize(q.size());
    interpolated_.resize(q.size());
    const std::size_t slabs = coupling_.numSlabs();
    coupling_.parallel().forMembers([&](const Parallel::Member& member) {
        const auto started = std::chrono::steady_clock::now();
        for (std::size_t s = member.index(); s < slabs; s += member.count())
            coupling_.spreadSlabInColumnOrder(s, q, fluidShare, overwrite);
        const auto spread = std::chrono::steady_clock::now();
        member.barrier();
        projection_.project(fluidShare, member);
        const auto projected = std::chrono::steady_clock::now();
        // Equal shares of the particles, not the slabs' (whose counts differ with the scene): the projection's last
        // barrier has made every row readable, and the stencils of a share lie mostly in its member's own slab.
        const auto ranks = member.share(q.size(), 8);
        coupling_.interpolateRanksInColumnOrder(fluidShare, ranks.first, ranks.second, interpolated_);
        for (std::size_t r = ranks.first; r < ranks.second; r++)
            out[r] = q[r] * inverseMass[r] + interpolated_[r] * inverseDensity_;
        if (member.index() == 0)
            coupling_.addSeconds(std::chrono::duration<double>(spread - started + std::chrono::steady_clock::now() - projected).count());
    });
}

} // namespace SELM
