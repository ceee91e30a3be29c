# cmake --install into a temporary prefix, then use only what was installed: the C++ example built against it
# and run, and the installed Python package (found on PYTHONPATH alone) loading its plugins from where they went,
# the OpenCL plugin among them where it was built (a step on OpenCL where OpenMM has the platform).
set(_selm_opencl_plugin OFF)
if(TARGET OpenMMSELMOpenCL)
    set(_selm_opencl_plugin ON)
endif()
add_test(NAME install COMMAND ${CMAKE_COMMAND} -DOPENCL_PLUGIN=${_selm_opencl_plugin}
         -DBUILD_DIR=${CMAKE_BINARY_DIR} -DEXAMPLE_DIR=${CMAKE_SOURCE_DIR}/examples/cpp
         -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/prefix -DOPENMM_DIR=${OPENMM_DIR}
         -DCXX_COMPILER=${CMAKE_CXX_COMPILER} -DCXX_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
         -DPYTHON=${Python3_EXECUTABLE} -DPYTHON_INSTALL_DIR=${SELM_PYTHON_INSTALL_DIR}
         -DINTO_OPENMM_PLUGINS=${SELM_INSTALL_INTO_OPENMM_PLUGINS}
         -P ${CMAKE_CURRENT_SOURCE_DIR}/InstallAndUse.cmake)
set_tests_properties(install PROPERTIES LABELS install TIMEOUT 600)
