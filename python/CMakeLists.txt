# The Python package openmmselm: pure-Python modules in sub-packages, the SWIG module openmmselm.selm, the API
# library and, in plugins/, the kernel plugins. Use it from the build tree with PYTHONPATH=<build>/python.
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

# With the default prefix /usr/local and Debian's Python the package lands on its path, so no PYTHONPATH is needed.
if(Python3_EXECUTABLE STREQUAL "/usr/bin/python3")
    set(SELM_DEFAULT_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages")
else()
    set(SELM_DEFAULT_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages")
endif()
set(SELM_PYTHON_INSTALL_DIR "${SELM_DEFAULT_PYTHON_INSTALL_DIR}" CACHE STRING
    "Where cmake --install puts the openmmselm package, relative to the prefix")
set(SELM_PACKAGE_INSTALL_DIR "${SELM_PYTHON_INSTALL_DIR}/openmmselm")
# Installed paths relative to the package, so that any --prefix (and DESTDIR) works.
file(RELATIVE_PATH SELM_PACKAGE_TO_LIB "/${SELM_PACKAGE_INSTALL_DIR}" "/${SELM_LIB_INSTALL_DIR}")

Python3_add_library(_selm MODULE "${WRAPPER}")
target_link_libraries(_selm PRIVATE OpenMMSELM OpenMM::OpenMM)
target_compile_options(_selm PRIVATE -Wno-missing-field-initializers -Wno-cast-function-type -Wno-deprecated-declarations)
set_target_properties(_selm PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${SELM_PACKAGE_DIR}" BUILD_RPATH "$ORIGIN"
                      INSTALL_RPATH "$ORIGIN/${SELM_PACKAGE_TO_LIB};${OPENMM_LIBRARY_DIR}")

# The pure-Python modules, sub-packages included, copied with their folders into the build tree.
file(GLOB_RECURSE PACKAGE_SOURCES CONFIGURE_DEPENDS RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}/openmmselm/*.py")
set(PACKAGE_COPIES)
foreach(source ${PACKAGE_SOURCES})
    add_custom_command(OUTPUT "${CMAKE_BINARY_DIR}/python/${source}"
                       COMMAND ${CMAKE_COMMAND} -E copy "${CMAKE_CURRENT_SOURCE_DIR}/${source}" "${CMAKE_BINARY_DIR}/python/${source}"
                       DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${source}")
    list(APPEND PACKAGE_COPIES "${CMAKE_BINARY_DIR}/python/${source}")
endforeach()
# A module moved or removed from the sources leaves no copy behind in the build tree to be imported by mistake.
file(GLOB_RECURSE BUILT_MODULES RELATIVE "${CMAKE_BINARY_DIR}/python" "${SELM_PACKAGE_DIR}/*.py")
foreach(built ${BUILT_MODULES})
    if(NOT built IN_LIST PACKAGE_SOURCES AND NOT built MATCHES "^openmmselm/(selm|_paths)\\.py$")
        file(REMOVE "${CMAKE_BINARY_DIR}/python/${built}")
    endif()
endforeach()
add_custom_target(openmmselm_python ALL DEPENDS ${PACKAGE_COPIES} COMMENT "Copying the pure-Python modules of openmmselm")

# _paths.py: in the build tree the plugins are in the package's plugins/; installed, where SELM_PLUGIN_INSTALL_DIR says.
set(SELM_PATHS_FOR "the build tree")
set(SELM_PLUGIN_DIRECTORY_EXPRESSION "os.path.join(os.path.dirname(os.path.abspath(__file__)), 'plugins')")
configure_file(openmmselm/_paths.py.in "${SELM_PACKAGE_DIR}/_paths.py" @ONLY)
set(SELM_PATHS_FOR "an installed package")
if(SELM_INSTALL_INTO_OPENMM_PLUGINS)
    set(SELM_PLUGIN_DIRECTORY_EXPRESSION "None")
else()
    file(RELATIVE_PATH SELM_PACKAGE_TO_PLUGINS "/${SELM_PACKAGE_INSTALL_DIR}" "/${SELM_PLUGIN_INSTALL_DIR}")
    set(SELM_PLUGIN_DIRECTORY_EXPRESSION
        "os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), '${SELM_PACKAGE_TO_PLUGINS}'))")
endif()
configure_file(openmmselm/_paths.py.in "${CMAKE_CURRENT_BINARY_DIR}/install/_paths.py" @ONLY)

# Installed: the Python files (sub-packages, selm.py) and the SWIG module with an RPATH to the installed API
# library; the API library and the plugins themselves go to lib/ and the plugin folder (top-level CMakeLists).
install(DIRECTORY "${SELM_PACKAGE_DIR}/" DESTINATION "${SELM_PACKAGE_INSTALL_DIR}" FILES_MATCHING PATTERN "*.py"
        PATTERN "__pycache__" EXCLUDE PATTERN "plugins" EXCLUDE PATTERN "_paths.py" EXCLUDE)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/install/_paths.py" DESTINATION "${SELM_PACKAGE_INSTALL_DIR}")
install(TARGETS _selm LIBRARY DESTINATION "${SELM_PACKAGE_INSTALL_DIR}")
