# A C++ program against an installed openmm-selm (cmake --install build --prefix PREFIX):
#   cmake -S examples/cpp -B example-build -DSELM_PREFIX=PREFIX [-DOPENMM_DIR=...] && cmake --build example-build
#   example-build/trapped_particle
cmake_minimum_required(VERSION 3.18)
project(selm-trapped-particle LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

set(SELM_PREFIX "/usr/local" CACHE PATH "Where openmm-selm is installed (the --prefix of cmake --install)")
set(SELM_PLUGIN_DIR "${SELM_PREFIX}/lib/plugins" CACHE PATH
    "Its kernel plugins (empty where they were installed into OpenMM's plugin folder)")
set(OPENMM_DIR "" CACHE PATH "The OpenMM it was built against, if not the system's (OPENMM_DIR/include, OPENMM_DIR/lib)")

find_path(SELM_INCLUDE_DIR SELMChannelIntegrator.h PATHS "${SELM_PREFIX}/include" NO_DEFAULT_PATH REQUIRED)
find_library(SELM_LIBRARY OpenMMSELM PATHS "${SELM_PREFIX}/lib" NO_DEFAULT_PATH REQUIRED)
if(OPENMM_DIR)
    find_path(OPENMM_INCLUDE_DIR OpenMM.h PATHS "${OPENMM_DIR}/include" NO_DEFAULT_PATH REQUIRED)
    find_library(OPENMM_LIBRARY OpenMM PATHS "${OPENMM_DIR}/lib" NO_DEFAULT_PATH REQUIRED)
else()
    find_path(OPENMM_INCLUDE_DIR OpenMM.h REQUIRED)
    find_library(OPENMM_LIBRARY OpenMM REQUIRED)
endif()

add_executable(trapped_particle trapped_particle.cpp)
target_include_directories(trapped_particle PRIVATE "${SELM_INCLUDE_DIR}" "${OPENMM_INCLUDE_DIR}")
target_link_libraries(trapped_particle PRIVATE "${SELM_LIBRARY}" "${OPENMM_LIBRARY}")
target_compile_definitions(trapped_particle PRIVATE SELM_PLUGIN_DIR="${SELM_PLUGIN_DIR}")
get_filename_component(SELM_LIBRARY_DIR "${SELM_LIBRARY}" DIRECTORY)
set_target_properties(trapped_particle PROPERTIES BUILD_RPATH "${SELM_LIBRARY_DIR}")
