# The Python package openmmselm: pure-Python modules, the SWIG module openmmselm.selm, the API library
# and, in plugins/, the kernel plugin. Use it from the build tree with PYTHONPATH=<build>/python.
find_package(SWIG 4.0 REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)

set(WRAPPER "${CMAKE_CURRENT_BINARY_DIR}/selmPYTHON_wrap.cxx")
add_custom_command(
    OUTPUT "${WRAPPER}" "${SELM_PACKAGE_DIR}/selm.py"
    COMMAND ${CMAKE_COMMAND} -E make_directory "${SELM_PACKAGE_DIR}"
    COMMAND ${SWIG_EXECUTABLE} -python -c++ -keyword -outdir "${SELM_PACKAGE_DIR}" -I${CMAKE_SOURCE_DIR}/openmmapi/include
            -I${CMAKE_CURRENT_SOURCE_DIR} -o "${WRAPPER}" "${CMAKE_CURRENT_SOURCE_DIR}/selm.i"
    DEPENDS selm.i openmm_stub.i ${CMAKE_SOURCE_DIR}/openmmapi/include/SELMChannelIntegrator.h
    COMMENT "Generating the SWIG wrapper of openmmselm")

Python3_add_library(_selm MODULE "${WRAPPER}")
target_link_libraries(_selm PRIVATE OpenMMSELM OpenMM::OpenMM)
target_compile_options(_selm PRIVATE -Wno-missing-field-initializers -Wno-cast-function-type -Wno-deprecated-declarations)
set_target_properties(_selm PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${SELM_PACKAGE_DIR}" BUILD_RPATH "$ORIGIN")

file(GLOB PACKAGE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/openmmselm/*.py")
add_custom_target(openmmselm_python ALL
    COMMAND ${CMAKE_COMMAND} -E copy ${PACKAGE_SOURCES} "${SELM_PACKAGE_DIR}"
    DEPENDS ${PACKAGE_SOURCES}
    COMMENT "Copying the pure-Python modules of openmmselm")

# With the default prefix /usr/local this is on /usr/bin/python3's path, so no PYTHONPATH is needed.
set(SELM_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages" CACHE STRING
    "Where cmake --install puts the openmmselm package, relative to the prefix")
install(DIRECTORY "${SELM_PACKAGE_DIR}" DESTINATION "${SELM_PYTHON_INSTALL_DIR}" USE_SOURCE_PERMISSIONS PATTERN "__pycache__" EXCLUDE)
