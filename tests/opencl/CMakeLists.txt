# The OpenCL kernel against the Reference kernel, on whatever OpenCL driver is installed (PoCL in CI); each test
# skips itself, saying so, where OpenMM has no OpenCL platform.
find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(TestOpenCLMatchesReference TestOpenCLMatchesReference.cpp)
target_link_libraries(TestOpenCLMatchesReference PRIVATE OpenMMSELMOpenCL OpenMMSELMCPU OpenMMSELMReference OpenMMSELM OpenMM::OpenMM GTest::gtest_main)
target_link_options(TestOpenCLMatchesReference PRIVATE "LINKER:--no-as-needed")
set_target_properties(TestOpenCLMatchesReference PROPERTIES BUILD_RPATH "${SELM_PACKAGE_DIR};${SELM_PLUGIN_DIR};${OPENMM_PLUGINS_DIR}")
# PoCL compiles every program once and caches it: inside the build folder.
gtest_discover_tests(TestOpenCLMatchesReference DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS opencl ENVIRONMENT "POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache")
