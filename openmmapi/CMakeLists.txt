# libOpenMMSELM: the public API (integrator, abstract kernel), its serialization proxy and the numerics core.
add_library(OpenMMSELM SHARED
    src/SELMChannelIntegrator.cpp
    ${CMAKE_SOURCE_DIR}/serialization/src/SELMChannelIntegratorProxy.cpp
    ${CMAKE_SOURCE_DIR}/serialization/src/SELMSerializationRegistration.cpp)
target_include_directories(OpenMMSELM PUBLIC include ${CMAKE_SOURCE_DIR}/serialization/include)
target_link_libraries(OpenMMSELM PUBLIC SELMCore OpenMM::OpenMM)
# SELMCore is an object library: its objects go into this library only, so every user (kernel plugins,
# the Python module, tests) shares one copy of the core and gets its headers.
set_target_properties(OpenMMSELM PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${SELM_PACKAGE_DIR}" BUILD_RPATH "$ORIGIN"
                      INSTALL_RPATH "${OPENMM_LIBRARY_DIR}")
