#ifndef SELM_VKFFT_TRANSFORMS_H_
#define SELM_VKFFT_TRANSFORMS_H_

#include "DeviceXYTransforms.h"
#include "openmm/opencl/OpenCLContext.h"
#include <map>
#include <memory>

namespace SELM {

/**
 * The OpenCL platform's DeviceXYTransforms: VkFFT (OpenCL back end, double precision), planned once per plane count
 * on OpenMM's own context, device and queue, so that the transforms are enqueued in order with the step's kernels.
 * VkFFT rather than clFFT: it needs no library of its own, builds its kernels for the exact sizes, and plans on an
 * existing context and queue.
 */
class VkFFTTransforms : public DeviceXYTransforms {
public:
    VkFFTTransforms(OpenMM::OpenCLContext& cl, const ChannelGrid& grid);
    ~VkFFTTransforms() override;
    VkFFTTransforms(const VkFFTTransforms&) = delete;
    VkFFTTransforms& operator=(const VkFFTTransforms&) = delete;

    void forward(int planes, OpenMM::ArrayInterface& real, OpenMM::ArrayInterface& spectrum) override;
    void inverse(int planes, OpenMM::ArrayInterface& spectrum, OpenMM::ArrayInterface& real) override;

private:
    struct Plan;
    Plan& plan(int planes);
    OpenMM::OpenCLContext& cl_;
    ChannelGrid grid_;
    std::map<int, std::unique_ptr<Plan>> plans_;  // by plane count
};

} // namespace SELM

#endif
