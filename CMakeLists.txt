cmake_minimum_required(VERSION 3.18)
project(openmm-selm VERSION 0.1.0 LANGUAGES CXX)

# OpenMM plugin: fluctuating hydrodynamics in slit channels (SELM, Wang, Lei & Atzberger 2018).
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3")
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

# OpenMM's Python bindings exist for Debian's interpreter only (a python3 earlier on PATH cannot import openmm).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python that can import openmm")
endif()

option(SELM_BUILD_TESTS "Build the C++ tests" ON)
option(SELM_BUILD_PYTHON "Build the Python module openmmselm" ON)
option(SELM_BUILD_BENCHMARKS "Build the C++ benchmarks (bench/, not run by CI)" ON)
set(SELM_BUILD_OPENCL AUTO CACHE STRING "Build the OpenCL kernel plugin: AUTO (when everything it needs is found), ON (required) or OFF")
set_property(CACHE SELM_BUILD_OPENCL PROPERTY STRINGS AUTO ON OFF)

# OpenMM ships no CMake config on Debian: wrap it in an imported target.
find_path(OPENMM_INCLUDE_DIR OpenMM.h REQUIRED)
find_library(OPENMM_LIBRARY OpenMM REQUIRED)
add_library(OpenMM::OpenMM SHARED IMPORTED)
set_target_properties(OpenMM::OpenMM PROPERTIES
    IMPORTED_LOCATION "${OPENMM_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${OPENMM_INCLUDE_DIR};${OPENMM_INCLUDE_DIR}/openmm;${OPENMM_INCLUDE_DIR}/openmm/reference")
get_filename_component(OPENMM_LIBRARY_DIR "${OPENMM_LIBRARY}" DIRECTORY)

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
