# The GPU bundle (bench/gpu_bundle.sh) built into this build tree and run as a GPU machine would run it, from a clean
# environment, on PoCL: its size, that every library finds its dependencies inside it, and run.sh --quick's table
# (the essentials passed, a row for every part). Skips itself, saying why, without PoCL or the OpenCL plugin.
add_test(NAME gpu_bundle COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/TestGpuBundle.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(gpu_bundle PROPERTIES LABELS bundle TIMEOUT 150 SKIP_RETURN_CODE 77)
