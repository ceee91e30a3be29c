# The OpenCL kernel against the Reference kernel, and its equilibrium statistics in every Precision, on whatever
# OpenCL driver is installed (PoCL in CI); each test skips itself, saying so, where OpenMM has no OpenCL platform.
find_package(GTest REQUIRED)
include(GoogleTest)
foreach(name TestOpenCLMatchesReference TestOpenCLEquilibrium)
    add_executable(${name} ${name}.cpp)
    target_link_libraries(${name} PRIVATE OpenMMSELMOpenCL OpenMMSELMCPU OpenMMSELMReference OpenMMSELM OpenMM::OpenMM Eigen3::Eigen GTest::gtest_main)
    target_link_options(${name} PRIVATE "LINKER:--no-as-needed")
    # OpenCLSELMKernels.h (the device check) includes OpenMM's OpenCLContext.h: the Lepton headers and OpenCL 1.2.
    target_include_directories(${name} PRIVATE ${SELM_LEPTON_HEADERS})
    target_compile_definitions(${name} PRIVATE CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120 CL_TARGET_OPENCL_VERSION=120)
    set_target_properties(${name} PROPERTIES BUILD_RPATH "${SELM_PACKAGE_DIR};${SELM_PLUGIN_DIR};${OPENMM_PLUGINS_DIR}")
    # PoCL compiles every program once and caches it: inside the build folder.
    # The equilibrium statistics are the long ones: labelled, so that the sanitizer build (which checks memory, not
    # statistics) can leave them out.
    set(_labels opencl)
    if(name STREQUAL "TestOpenCLEquilibrium")
        set(_labels "opencl;statistics")
    endif()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
        PROPERTIES LABELS "${_labels}" ENVIRONMENT "POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache")
endforeach()
