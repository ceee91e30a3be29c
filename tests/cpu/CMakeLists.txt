# The CPU kernel against the Reference kernel.
find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(TestCpuMatchesReference TestCpuMatchesReference.cpp)
target_link_libraries(TestCpuMatchesReference PRIVATE OpenMMSELMCPU OpenMMSELMReference OpenMMSELM OpenMM::OpenMM GTest::gtest_main)
target_link_options(TestCpuMatchesReference PRIVATE "LINKER:--no-as-needed")
set_target_properties(TestCpuMatchesReference PROPERTIES BUILD_RPATH "${SELM_PACKAGE_DIR};${SELM_PLUGIN_DIR}")
gtest_discover_tests(TestCpuMatchesReference DISCOVERY_TIMEOUT 60 PROPERTIES LABELS kernel)
