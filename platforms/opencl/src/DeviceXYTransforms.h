#ifndef SELM_DEVICE_XY_TRANSFORMS_H_
#define SELM_DEVICE_XY_TRANSFORMS_H_

#include "selm/ChannelGrid.h"
#include "openmm/opencl/OpenCLContext.h"
#include <memory>

namespace SELM {

/**
 * The channel's batched xy transforms on the device (VkFFT, OpenCL back end, double precision), enqueued on
 * OpenMM's own queue: a stack of `columnLength` real planes of Nx x Ny, plane l at [(l Nx + i) Ny + j], to and
 * from their half spectra, plane l at [(l Nx + kx) (Ny/2+1) + ky] (double2). Unnormalised both ways, as FFTW's
 * r2c / c2r (ChannelTransforms); the inverse destroys its input. Plans are made once, for column lengths Nz and
 * Nz-1. VkFFT rather than clFFT: it needs no library of its own, builds its kernels for the exact sizes, and
 * plans on an existing context and queue.
 */
class DeviceXYTransforms {
public:
    DeviceXYTransforms(OpenMM::OpenCLContext& cl, const ChannelGrid& grid);
    ~DeviceXYTransforms();
    DeviceXYTransforms(const DeviceXYTransforms&) = delete;
    DeviceXYTransforms& operator=(const DeviceXYTransforms&) = delete;

    void forward(int columnLength, cl::Buffer& real, cl::Buffer& spectrum);
    void inverse(int columnLength, cl::Buffer& spectrum, cl::Buffer& real);

private:
    struct Plan;
    Plan& plan(int columnLength);
    OpenMM::OpenCLContext& cl_;
    ChannelGrid grid_;
    std::unique_ptr<Plan> plans_[2];  // column lengths Nz, Nz-1
};

} // namespace SELM

#endif
