# The device backend, written against OpenMM's common compute layer (openmm/common): compiled into each GPU
# platform's kernel plugin (OpenCL here), as OpenMM's own common kernels are. Its programs are embedded at build time.
set(_selm_core_portable "${CMAKE_SOURCE_DIR}/core/include/selm/portable")
set(_selm_kernels "${CMAKE_CURRENT_SOURCE_DIR}/kernels")
set(SELM_DEVICE_SOURCES
    "portable=${_selm_core_portable}/Portable.h"
    "philoxNormal=${_selm_core_portable}/PhiloxNormal.h"
    "conjugateGradientRule=${_selm_core_portable}/ConjugateGradientRule.h"
    "exchangeRule=${_selm_core_portable}/ExchangeRule.h"
    "peskinWeights=${_selm_core_portable}/PeskinWeights.h"
    "stencilRule=${_selm_core_portable}/StencilRule.h"
    "wallLevers=${_selm_core_portable}/WallLevers.h"
    "reduction=${_selm_kernels}/reduction.cc"
    "layout=${_selm_kernels}/layout.cc"
    "stencils=${_selm_kernels}/stencils.cc"
    "coupling=${_selm_kernels}/coupling.cc"
    "slots=${_selm_kernels}/slots.cc"
    "fields=${_selm_kernels}/fields.cc"
    "modes=${_selm_kernels}/modes.cc"
    "forcing=${_selm_kernels}/forcing.cc"
    "couplingKernels=${_selm_kernels}/couplingKernels.cc"
    "particles=${_selm_kernels}/particles.cc"
    "exchange=${_selm_kernels}/exchange.cc")
set(_files "")
foreach(entry ${SELM_DEVICE_SOURCES})
    string(REGEX REPLACE "^[^=]*=" "" file "${entry}")
    list(APPEND _files "${file}")
endforeach()
set(_embedded "${CMAKE_CURRENT_BINARY_DIR}/SELMDeviceSources.cpp")
string(REPLACE ";" "|" _joined "${SELM_DEVICE_SOURCES}")
add_custom_command(OUTPUT "${_embedded}"
    COMMAND ${CMAKE_COMMAND} "-DSOURCES=${_joined}" "-DOUTPUT=${_embedded}" -P "${CMAKE_CURRENT_SOURCE_DIR}/EmbedSources.cmake"
    DEPENDS ${_files} "${CMAKE_CURRENT_SOURCE_DIR}/EmbedSources.cmake" VERBATIM)

add_library(SELMCommonDevice OBJECT src/ComputeStepBackend.cpp src/CommonSELMKernels.cpp "${_embedded}")
target_include_directories(SELMCommonDevice PUBLIC include ${SELM_LEPTON_HEADERS})
target_link_libraries(SELMCommonDevice PUBLIC SELMCore OpenMMSELM OpenMMSELMReference OpenMM::OpenMM)
