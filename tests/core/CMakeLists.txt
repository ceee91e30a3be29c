# Exact identities of the numerics core, to round-off, on small grids (and a few sampled checks).
find_package(GTest REQUIRED)
include(GoogleTest)
set(CORE_TESTS TestStaggeredOperators TestPressureProjection TestThermalForcing TestKernelCoupling TestModeStokesSolver
    TestEquilibriumExactness TestRandomStream TestFluidEquipartition TestSteadyDrift TestOverdampedStokes TestStabilityMatrix
    TestParallel TestBackgroundFluidStep TestExchangeSolve)
# It replaces malloc and operator new to count the calls, as AddressSanitizer's allocator does: not with sanitizers.
if(SELM_SANITIZE)
    message(STATUS "SELM_SANITIZE: TestNoAllocationInStep is not built (it replaces the allocator that AddressSanitizer replaces)")
else()
    list(APPEND CORE_TESTS TestNoAllocationInStep)
endif()
foreach(test ${CORE_TESTS})
    add_executable(${test} ${test}.cpp)
    target_link_libraries(${test} PRIVATE OpenMMSELM Eigen3::Eigen GTest::gtest_main)
    set_target_properties(${test} PROPERTIES BUILD_RPATH "${SELM_PACKAGE_DIR}")
    gtest_discover_tests(${test} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS core TIMEOUT 600)
endforeach()
