# Tests of the platform kernels through OpenMM (Context, State, checkpoints), on Reference and CPU.
find_package(GTest REQUIRED)
include(GoogleTest)
set(KERNEL_TESTS TestSELMEquilibrium TestSELMIntegratorBehaviour TestSELMBadInput TestSELMCheckpointIntegrity TestSELMNonFiniteForces
    TestSELMLeavingQuasiSteady TestSELMRefusedSteps TestSELMParticleDrags)
foreach(test ${KERNEL_TESTS})
    add_executable(${test} ${test}.cpp)
    target_link_libraries(${test} PRIVATE OpenMMSELMCPU OpenMMSELMReference OpenMMSELM OpenMM::OpenMM GTest::gtest_main)
    target_link_options(${test} PRIVATE "LINKER:--no-as-needed")
    set_target_properties(${test} PROPERTIES BUILD_RPATH "${SELM_PACKAGE_DIR};${SELM_PLUGIN_DIR}")
    gtest_discover_tests(${test} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS kernel)
endforeach()
