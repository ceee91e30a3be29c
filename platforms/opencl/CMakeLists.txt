# The kernel plugin for OpenMM's OpenCL platform: the device backend of platforms/common, with the OpenCL factory and
# VkFFT for the xy transforms.
add_subdirectory(${CMAKE_SOURCE_DIR}/platforms/common ${CMAKE_BINARY_DIR}/platforms/common)
target_include_directories(SELMCommonDevice PRIVATE ${SELM_LEPTON_HEADERS})
target_compile_definitions(SELMCommonDevice PRIVATE CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120 CL_TARGET_OPENCL_VERSION=120)

add_library(OpenMMSELMOpenCL SHARED src/OpenCLSELMKernelFactory.cpp src/VkFFTTransforms.cpp $<TARGET_OBJECTS:SELMCommonDevice>)
target_include_directories(OpenMMSELMOpenCL PRIVATE src ${VKFFT_INCLUDE_DIR} ${SELM_LEPTON_HEADERS})
target_compile_definitions(OpenMMSELMOpenCL PRIVATE CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120 CL_TARGET_OPENCL_VERSION=120)
target_link_libraries(OpenMMSELMOpenCL PUBLIC SELMCommonDevice OpenMMSELMReference OpenMMSELM OpenMM::OpenMM "${OPENMM_OPENCL_LIBRARY}" OpenCL::OpenCL)
target_link_options(OpenMMSELMOpenCL PRIVATE "LINKER:--no-as-needed")
# libOpenMMOpenCL.so lives only in OpenMM's plugins folder; the loader reuses the copy OpenMM has opened (same soname).
set_target_properties(OpenMMSELMOpenCL PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${SELM_PLUGIN_DIR}" BUILD_RPATH "$ORIGIN;$ORIGIN/..;${OPENMM_PLUGINS_DIR}"
    INSTALL_RPATH "${SELM_PLUGIN_INSTALL_RPATH};${OPENMM_PLUGINS_DIR}")
install(TARGETS OpenMMSELMOpenCL LIBRARY DESTINATION "${SELM_PLUGIN_INSTALL_DIR}")
# VkFFT's header warns a lot; its translation unit is built quietly.
set_source_files_properties(src/VkFFTTransforms.cpp PROPERTIES COMPILE_OPTIONS "-w")
