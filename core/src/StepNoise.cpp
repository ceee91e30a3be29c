#include "selm/StepNoise.h"
#include "selm/StepProfile.h"

namespace SELM {

void StepNoise::fill(std::uint64_t step, Stream stream, std::vector<double>& out, double& seconds) const {
    const Stopwatch watch(seconds);
    parallel_.forRange(out.size(), [&](std::size_t begin, std::size_t end, int) {
        random_.fillNormals(step, stream, begin, end - begin, out.data() + begin);
    });
}

} // namespace SELM
