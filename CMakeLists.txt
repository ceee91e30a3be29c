cmake_minimum_required(VERSION 3.18)
project(openmm-selm VERSION 0.1.0 LANGUAGES CXX)

# OpenMM plugin: fluctuating hydrodynamics in slit channels (SELM, Wang, Lei & Atzberger 2018).
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
option(SELM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer, every report fatal (CI's second build)" OFF)
if(NOT CMAKE_BUILD_TYPE)
    if(SELM_SANITIZE)
        set(CMAKE_BUILD_TYPE RelWithDebInfo)
    else()
        set(CMAKE_BUILD_TYPE Release)
    endif()
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3")
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(SELM_SANITIZE)
    # Line tables are enough for the reports' stack traces and cost less to build than full debug information.
    set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1")
    add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
    add_link_options(-fsanitize=address,undefined)
endif()

# Which OpenMM: Debian's (headers in /usr/include, library on the system path) unless OPENMM_DIR names another
# installation (e.g. a conda environment: OPENMM_DIR/include, OPENMM_DIR/lib).
set(OPENMM_DIR "" CACHE PATH "An OpenMM installation to build against (headers OPENMM_DIR/include, library OPENMM_DIR/lib); empty: the system's")
# The Python that can import that OpenMM: the installation's own python3 if it has one, else Debian's (a python3
# earlier on PATH cannot import Debian's openmm); -DPython3_EXECUTABLE=... overrides either.
if(NOT DEFINED Python3_EXECUTABLE)
    if(OPENMM_DIR AND EXISTS "${OPENMM_DIR}/bin/python3")
        set(Python3_EXECUTABLE "${OPENMM_DIR}/bin/python3" CACHE FILEPATH "The Python that can import openmm")
    elseif(NOT OPENMM_DIR AND EXISTS /usr/bin/python3)
        set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python that can import openmm")
    endif()
endif()

option(SELM_BUILD_TESTS "Build the C++ tests" ON)
option(SELM_BUILD_PYTHON "Build the Python module openmmselm" ON)
option(SELM_BUILD_BENCHMARKS "Build the C++ benchmarks (bench/, not run by CI)" ON)
set(SELM_BUILD_OPENCL AUTO CACHE STRING "Build the OpenCL kernel plugin: AUTO (when everything it needs is found), ON (required) or OFF")
set_property(CACHE SELM_BUILD_OPENCL PROPERTY STRINGS AUTO ON OFF)

# OpenMM ships no CMake config on Debian: wrap it in an imported target.
if(OPENMM_DIR)
    find_path(OPENMM_INCLUDE_DIR OpenMM.h PATHS "${OPENMM_DIR}/include" NO_DEFAULT_PATH REQUIRED)
    find_library(OPENMM_LIBRARY OpenMM PATHS "${OPENMM_DIR}/lib" NO_DEFAULT_PATH REQUIRED)
else()
    find_path(OPENMM_INCLUDE_DIR OpenMM.h REQUIRED)
    find_library(OPENMM_LIBRARY OpenMM REQUIRED)
endif()
add_library(OpenMM::OpenMM SHARED IMPORTED)
set_target_properties(OpenMM::OpenMM PROPERTIES
    IMPORTED_LOCATION "${OPENMM_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${OPENMM_INCLUDE_DIR};${OPENMM_INCLUDE_DIR}/openmm;${OPENMM_INCLUDE_DIR}/openmm/reference")
get_filename_component(OPENMM_LIBRARY_DIR "${OPENMM_LIBRARY}" DIRECTORY)
# OpenMM's own plugin folder: lib/plugins in an OpenMM installation, lib/<arch>/openmm/plugins on Debian.
if(EXISTS "${OPENMM_LIBRARY_DIR}/plugins")
    set(OPENMM_DEFAULT_PLUGIN_DIR "${OPENMM_LIBRARY_DIR}/plugins")
else()
    set(OPENMM_DEFAULT_PLUGIN_DIR "${OPENMM_LIBRARY_DIR}/openmm/plugins")
endif()
set(OPENMM_PLUGIN_DIR "${OPENMM_DEFAULT_PLUGIN_DIR}" CACHE PATH "OpenMM's plugin folder (used by SELM_INSTALL_INTO_OPENMM_PLUGINS)")

find_path(FFTW_INCLUDE_DIR fftw3.h REQUIRED)
find_library(FFTW_LIBRARY fftw3 REQUIRED)
find_library(FFTW_THREADS_LIBRARY fftw3_threads REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

# Everything the build produces lands where the Python package expects it:
#   build/python/openmmselm/             the package, the API library and the SWIG module
#   build/python/openmmselm/plugins/     the kernel plugin, in a directory of its own
set(SELM_PACKAGE_DIR "${CMAKE_BINARY_DIR}/python/openmmselm")
set(SELM_PLUGIN_DIR "${SELM_PACKAGE_DIR}/plugins")

# cmake --install: the API library in lib/, the kernel plugins in lib/plugins (or OpenMM's plugin folder, which
# `import openmm` and OpenMM's C++ Platform::loadPluginsFromDirectory(getDefaultPluginsDirectory()) read), the
# headers in include/ and the Python package (python/CMakeLists.txt).
option(SELM_INSTALL_INTO_OPENMM_PLUGINS "Install the kernel plugins into OpenMM's plugin folder (OPENMM_PLUGIN_DIR) instead of lib/plugins" OFF)
set(SELM_LIB_INSTALL_DIR lib)
if(SELM_INSTALL_INTO_OPENMM_PLUGINS)
    set(SELM_PLUGIN_INSTALL_DIR "${OPENMM_PLUGIN_DIR}")
    # Outside the prefix, so the plugins find the API library by its absolute installed path.
    set(SELM_PLUGIN_INSTALL_RPATH "${CMAKE_INSTALL_PREFIX}/${SELM_LIB_INSTALL_DIR};${OPENMM_LIBRARY_DIR}")
else()
    set(SELM_PLUGIN_INSTALL_DIR "${SELM_LIB_INSTALL_DIR}/plugins")
    set(SELM_PLUGIN_INSTALL_RPATH "$ORIGIN;$ORIGIN/..;${OPENMM_LIBRARY_DIR}")
endif()

add_subdirectory(core)
add_subdirectory(openmmapi)
add_subdirectory(platforms/reference)
add_subdirectory(platforms/cpu)
if(NOT SELM_BUILD_OPENCL STREQUAL "OFF")
    include(cmake/SELMOpenCL.cmake)
    if(SELM_OPENCL_READY)
        message(STATUS "SELM: building the OpenCL kernel plugin (OpenMM's OpenCL platform: ${OPENMM_OPENCL_LIBRARY})")
        add_subdirectory(platforms/opencl)
    else()
        string(REPLACE ";" "; " _selm_missing "${SELM_OPENCL_MISSING}")
        if(SELM_BUILD_OPENCL STREQUAL "ON")
            message(FATAL_ERROR "SELM_BUILD_OPENCL=ON, but the OpenCL kernel needs ${_selm_missing}")
        endif()
        message(WARNING "SELM: the OpenCL kernel plugin is not built (SELM_BUILD_OPENCL=AUTO); it needs ${_selm_missing}")
    endif()
endif()
if(SELM_BUILD_PYTHON)
    add_subdirectory(python)
endif()
if(SELM_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
endif()
if(SELM_BUILD_BENCHMARKS)
    add_subdirectory(bench)
endif()

install(TARGETS OpenMMSELM LIBRARY DESTINATION "${SELM_LIB_INSTALL_DIR}")
install(TARGETS OpenMMSELMReference OpenMMSELMCPU LIBRARY DESTINATION "${SELM_PLUGIN_INSTALL_DIR}")
file(GLOB SELM_PUBLIC_HEADERS "${CMAKE_SOURCE_DIR}/openmmapi/include/*.h" "${CMAKE_SOURCE_DIR}/serialization/include/*.h")
install(FILES ${SELM_PUBLIC_HEADERS} DESTINATION include)
