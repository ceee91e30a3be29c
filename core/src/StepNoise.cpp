#include "selm/StepNoise.h"
#include "selm/StepProfile.h"
#include <cmath>

namespace SELM {

void StepNoise::fill(std::uint64_t step, Stream stream, std::vector<double>& out, double& seconds) const {
    const Stopwatch watch(seconds);
    parallel_.forRange(out.size(), [&](std::size_t begin, std::size_t end, int) {
        random_.fillNormals(step, stream, begin, end - begin, out.data() + begin);
    });
}

ThermalForcingDraw::ThermalForcingDraw(const ChannelParameters& p, const ChannelTransforms& transforms, const StepNoise& noise)
    : noise_(noise), generator_(ThermalForcing::create(p.thermalForcing, transforms)), normals_(generator_->numNormals()), kT_(p.kT()),
      scale_(std::sqrt(2.0 * kT_ * p.fluidViscosity / (p.grid.cellVolume() * p.timeStep))) {}

const ForcingRequest* ThermalForcingDraw::draw(std::uint64_t step, double& seconds) {
    if (kT_ == 0.0)
        return nullptr;
    noise_.fill(step, StepNoise::FluidForcing, normals_, seconds);
    request_ = ForcingRequest{generator_.get(), normals_.data(), scale_};
    return &request_;
}

} // namespace SELM
