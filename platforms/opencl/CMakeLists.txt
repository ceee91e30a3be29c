# The kernel plugin for OpenMM's OpenCL platform: the whole step on the device (see OpenCLSELMKernels.h).
# The device programs, one concept a file, are concatenated in this order into one program.
set(SELM_OPENCL_KERNELS common random peskin coupling staggered modes forcing exchange)
set(_sources "")
foreach(name ${SELM_OPENCL_KERNELS})
    list(APPEND _sources "${CMAKE_CURRENT_SOURCE_DIR}/kernels/${name}.cl")
endforeach()
set(_embedded "${CMAKE_CURRENT_BINARY_DIR}/OpenCLSELMSource.cpp")
string(REPLACE ";" "|" _joined "${_sources}")
add_custom_command(OUTPUT "${_embedded}"
    COMMAND ${CMAKE_COMMAND} "-DSOURCES=${_joined}" "-DOUTPUT=${_embedded}" -P "${CMAKE_CURRENT_SOURCE_DIR}/EmbedKernels.cmake"
    DEPENDS ${_sources} "${CMAKE_CURRENT_SOURCE_DIR}/EmbedKernels.cmake" VERBATIM)

add_library(OpenMMSELMOpenCL SHARED src/OpenCLSELMKernels.cpp src/OpenCLSELMKernelFactory.cpp src/DeviceXYTransforms.cpp "${_embedded}")
target_include_directories(OpenMMSELMOpenCL PUBLIC include PRIVATE src ${VKFFT_INCLUDE_DIR} ${SELM_LEPTON_HEADERS})
target_compile_definitions(OpenMMSELMOpenCL PRIVATE CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120 CL_TARGET_OPENCL_VERSION=120)
target_link_libraries(OpenMMSELMOpenCL PUBLIC OpenMMSELMReference OpenMMSELM OpenMM::OpenMM "${OPENMM_OPENCL_LIBRARY}" OpenCL::OpenCL)
target_link_options(OpenMMSELMOpenCL PRIVATE "LINKER:--no-as-needed")
# libOpenMMOpenCL.so lives only in OpenMM's plugins folder; the loader reuses the copy OpenMM has opened (same soname).
set_target_properties(OpenMMSELMOpenCL PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${SELM_PLUGIN_DIR}" BUILD_RPATH "$ORIGIN;$ORIGIN/..;${OPENMM_PLUGINS_DIR}"
    INSTALL_RPATH "$ORIGIN;$ORIGIN/..;${OPENMM_PLUGINS_DIR}")
# VkFFT's header warns a lot; its translation unit is built quietly.
set_source_files_properties(src/DeviceXYTransforms.cpp PROPERTIES COMPILE_OPTIONS "-w")
