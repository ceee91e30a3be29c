# Mutated XML and checkpoints, each in a child process: fails on a crash or a hang, not on a clean refusal.
add_executable(FuzzInputs FuzzInputs.cpp)
target_link_libraries(FuzzInputs PRIVATE OpenMMSELMCPU OpenMMSELMReference OpenMMSELM OpenMM::OpenMM)
target_link_options(FuzzInputs PRIVATE "LINKER:--no-as-needed")
set_target_properties(FuzzInputs PROPERTIES BUILD_RPATH "${SELM_PACKAGE_DIR};${SELM_PLUGIN_DIR}")
add_test(NAME fuzz_inputs COMMAND FuzzInputs --xml 300 --checkpoint 300 --seed 21)
set_tests_properties(fuzz_inputs PROPERTIES LABELS fuzz TIMEOUT 600)
