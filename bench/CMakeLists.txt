# Benchmarks (not run by CI): the core's pieces (Google Benchmark) and whole scenes (bench_scenes.py).
find_package(benchmark REQUIRED)
add_executable(BenchCore BenchCore.cpp)
target_link_libraries(BenchCore PRIVATE OpenMMSELM benchmark::benchmark)
set_target_properties(BenchCore PROPERTIES BUILD_RPATH "${SELM_PACKAGE_DIR}")
add_executable(ExchangeConditioning ExchangeConditioning.cpp)
target_link_libraries(ExchangeConditioning PRIVATE OpenMMSELM)
set_target_properties(ExchangeConditioning PROPERTIES BUILD_RPATH "${SELM_PACKAGE_DIR}")
