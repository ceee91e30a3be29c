// The one translation unit that includes vkFFT.h (it takes some 13 s to compile).
#define VKFFT_BACKEND 3
#include "VkFFTTransforms.h"
#include "openmm/OpenMMException.h"
#include <vkFFT.h>
#include <string>

namespace SELM {

struct VkFFTTransforms::Plan {
    VkFFTApplication app = {};
    cl_mem real = nullptr, spectrum = nullptr;  // the buffers the plan was made on (VkFFT needs some)
    uint64_t realBytes = 0, spectrumBytes = 0;
    ~Plan() {
        deleteVkFFT(&app);
        if (real != nullptr)
            clReleaseMemObject(real);
        if (spectrum != nullptr)
            clReleaseMemObject(spectrum);
    }
};

namespace {
void check(VkFFTResult result, const char* what) {
    if (result != VKFFT_SUCCESS)
        throw OpenMM::OpenMMException(std::string("SELMChannelIntegrator (OpenCL): VkFFT failed to ") + what + " (VkFFTResult " + std::to_string((int) result) + ")");
}
} // namespace

VkFFTTransforms::VkFFTTransforms(OpenMM::OpenCLContext& cl, const ChannelGrid& grid) : cl_(cl), grid_(grid) {
    for (int planes : {grid.nz, 3 * grid.nz - 1}) {
        auto p = std::make_unique<Plan>();
        const uint64_t nx = grid.nx, ny = grid.ny, nyh = grid.nyHalf();
        p->realBytes = sizeof(double) * nx * ny * planes;
        p->spectrumBytes = 2 * sizeof(double) * nx * nyh * planes;
        cl_int error;
        p->real = clCreateBuffer(cl.getContext()(), CL_MEM_READ_WRITE, p->realBytes, nullptr, &error);
        p->spectrum = clCreateBuffer(cl.getContext()(), CL_MEM_READ_WRITE, p->spectrumBytes, nullptr, &error);
        VkFFTConfiguration config = {};
        config.FFTdim = 2;
        config.size[0] = ny;  // VkFFT's first axis is the contiguous one, and the real one of R2C
        config.size[1] = nx;
        config.numberBatches = planes;
        config.performR2C = 1;
        config.doublePrecision = 1;
        config.isInputFormatted = 1;
        config.inverseReturnToInputBuffer = 1;
        config.inputBufferStride[0] = ny;
        config.inputBufferStride[1] = ny * nx;
        config.inputBufferStride[2] = ny * nx;
        config.bufferStride[0] = nyh;
        config.bufferStride[1] = nyh * nx;
        config.bufferStride[2] = nyh * nx;
        cl_device_id device = cl.getDevice()();
        cl_context context = cl.getContext()();
        cl_command_queue queue = cl.getQueue()();
        config.device = &device;
        config.context = &context;
        config.commandQueue = &queue;
        config.inputBuffer = &p->real;
        config.inputBufferSize = &p->realBytes;
        config.buffer = &p->spectrum;
        config.bufferSize = &p->spectrumBytes;
        check(initializeVkFFT(&p->app, config), "plan the xy transforms");
        plans_[planes] = std::move(p);
    }
}

VkFFTTransforms::~VkFFTTransforms() = default;

VkFFTTransforms::Plan& VkFFTTransforms::plan(int planes) {
    auto it = plans_.find(planes);
    if (it == plans_.end())
        throw OpenMM::OpenMMException("SELMChannelIntegrator (OpenCL): no xy transform planned for " + std::to_string(planes) + " planes");
    return *it->second;
}

void VkFFTTransforms::forward(int planes, OpenMM::ArrayInterface& real, OpenMM::ArrayInterface& spectrum) {
    Plan& p = plan(planes);
    cl_command_queue queue = cl_.getQueue()();
    cl_mem in = cl_.unwrap(real).getDeviceBuffer()(), out = cl_.unwrap(spectrum).getDeviceBuffer()();
    VkFFTLaunchParams launch = {};
    launch.commandQueue = &queue;
    launch.inputBuffer = &in;
    launch.buffer = &out;
    check(VkFFTAppend(&p.app, -1, &launch), "run a forward xy transform");
}

void VkFFTTransforms::inverse(int planes, OpenMM::ArrayInterface& spectrum, OpenMM::ArrayInterface& real) {
    Plan& p = plan(planes);
    cl_command_queue queue = cl_.getQueue()();
    cl_mem in = cl_.unwrap(spectrum).getDeviceBuffer()(), out = cl_.unwrap(real).getDeviceBuffer()();
    VkFFTLaunchParams launch = {};
    launch.commandQueue = &queue;
    launch.inputBuffer = &out;
    launch.buffer = &in;
    check(VkFFTAppend(&p.app, 1, &launch), "run an inverse xy transform");
}

} // namespace SELM
