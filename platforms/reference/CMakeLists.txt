# The kernel plugin for the Reference platform (and every platform derived from it).
add_library(OpenMMSELMReference SHARED src/ReferenceSELMKernels.cpp src/ReferenceSELMKernelFactory.cpp)
target_include_directories(OpenMMSELMReference PUBLIC include)
target_link_libraries(OpenMMSELMReference PUBLIC OpenMMSELM OpenMM::OpenMM)
# Keep the dependency on the API library even under --as-needed, so only one copy of it is ever loaded.
target_link_options(OpenMMSELMReference PRIVATE "LINKER:--no-as-needed")
set_target_properties(OpenMMSELMReference PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${SELM_PLUGIN_DIR}" BUILD_RPATH "$ORIGIN/.."
                      INSTALL_RPATH "${SELM_PLUGIN_INSTALL_RPATH}")
