# The kernel plugin for the CPU platform: the Reference kernel's numerics core on the platform's threads with
# measured FFTW plans. It replaces the Reference kernel on the CPU platform.
add_library(OpenMMSELMCPU SHARED src/CpuSELMKernels.cpp src/CpuSELMKernelFactory.cpp)
target_include_directories(OpenMMSELMCPU PUBLIC include)
target_link_libraries(OpenMMSELMCPU PUBLIC OpenMMSELMReference OpenMMSELM OpenMM::OpenMM)
target_link_options(OpenMMSELMCPU PRIVATE "LINKER:--no-as-needed")
set_target_properties(OpenMMSELMCPU PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${SELM_PLUGIN_DIR}" BUILD_RPATH "$ORIGIN;$ORIGIN/.."
                      INSTALL_RPATH "${SELM_PLUGIN_INSTALL_RPATH}")
