#ifndef SELM_DEVICE_SOURCES_H_
#define SELM_DEVICE_SOURCES_H_

namespace SELM {

/**
 * The device programs' sources in OpenMM's common kernel dialect, embedded at build time (EmbedSources.cmake): the
 * core's portable definitions (core/include/selm/portable, their #include lines dropped) and the files of
 * platforms/common/kernels. ComputeStepBackend composes each program from them, its dependencies listed in order.
 */
namespace DeviceSources {
// The core's portable definitions.
extern const char* portable;
extern const char* philoxNormal;
extern const char* conjugateGradientRule;
extern const char* exchangeRule;
extern const char* peskinWeights;
extern const char* stencilRule;
extern const char* wallLevers;
// Libraries of device functions.
extern const char* reduction;
extern const char* layout;
extern const char* stencils;
extern const char* coupling;
extern const char* slots;
// Kernels.
extern const char* fields;
extern const char* modes;
extern const char* forcing;
extern const char* couplingKernels;
extern const char* particles;
extern const char* exchange;
} // namespace DeviceSources

} // namespace SELM

#endif
