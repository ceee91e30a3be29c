#ifndef SELM_DEVICE_XY_TRANSFORMS_H_
#define SELM_DEVICE_XY_TRANSFORMS_H_

#include "openmm/common/ArrayInterface.h"
#include "openmm/common/ComputeContext.h"
#include "selm/ChannelGrid.h"
#include <functional>
#include <memory>

namespace SELM {

/**
 * The channel's batched xy transforms on a device, what a platform supplies to the device backend besides its
 * kernel factory (the OpenCL platform's is VkFFT on OpenMM's own queue): a stack of `planes` real planes of
 * Nx x Ny, plane l at [(l Nx + i) Ny + j] (doubles), to and from their half spectra, plane l at
 * [(l Nx + kx) (Ny/2+1) + ky] (double2). Unnormalised both ways, as FFTW's r2c and c2r (ChannelTransforms); the
 * inverse may destroy its input. The plane counts used are Nz (a cell field) and 3 Nz - 1 (a face field).
 */
class DeviceXYTransforms {
public:
    virtual ~DeviceXYTransforms() = default;
    virtual void forward(int planes, OpenMM::ArrayInterface& real, OpenMM::ArrayInterface& spectrum) = 0;
    virtual void inverse(int planes, OpenMM::ArrayInterface& spectrum, OpenMM::ArrayInterface& real) = 0;
};

/** Makes a platform's transforms for the grid on the context's device (plans for the plane counts above). */
using DeviceXYTransformsFactory = std::function<std::unique_ptr<DeviceXYTransforms>(OpenMM::ComputeContext& context, const ChannelGrid& grid)>;

} // namespace SELM

#endif
