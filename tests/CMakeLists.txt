add_subdirectory(core)
add_subdirectory(reference)
add_subdirectory(cpu)
add_subdirectory(serialization)
# The Python tests run under CTest as well, with the package from this build tree.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME python COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
set_tests_properties(python PROPERTIES ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;MPLBACKEND=Agg" LABELS python TIMEOUT 1800)
