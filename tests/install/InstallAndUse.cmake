# Run by the ctest test 'install' (tests/install/CMakeLists.txt) with cmake -P.
function(run)
    execute_process(COMMAND ${ARGN} RESULT_VARIABLE status)
    if(NOT status EQUAL 0)
        message(FATAL_ERROR "failed (${status}): ${ARGN}")
    endif()
endfunction()

if(INTO_OPENMM_PLUGINS)
    # Installing would write into OpenMM's own plugin folder, outside the temporary prefix.
    message(FATAL_ERROR "the install test needs SELM_INSTALL_INTO_OPENMM_PLUGINS=OFF")
endif()
file(REMOVE_RECURSE "${PREFIX}")
run(${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${PREFIX}")
set(expected include/SELMChannelIntegrator.h lib/libOpenMMSELM.so lib/plugins/libOpenMMSELMReference.so lib/plugins/libOpenMMSELMCPU.so
    ${PYTHON_INSTALL_DIR}/openmmselm/__init__.py ${PYTHON_INSTALL_DIR}/openmmselm/tools/run.py ${PYTHON_INSTALL_DIR}/openmmselm/_paths.py)
if(OPENCL_PLUGIN)
    list(APPEND expected lib/plugins/libOpenMMSELMOpenCL.so)
endif()
foreach(installed ${expected})
    if(NOT EXISTS "${PREFIX}/${installed}")
        message(FATAL_ERROR "cmake --install did not install ${installed}")
    endif()
endforeach()

# The C++ example, configured against the prefix only (the build tree is not on any path it sees).
set(options -DSELM_PREFIX=${PREFIX} -DCMAKE_CXX_COMPILER=${CXX_COMPILER} -DCMAKE_BUILD_TYPE=Release)
if(OPENMM_DIR)
    list(APPEND options -DOPENMM_DIR=${OPENMM_DIR})
endif()
if(CXX_LAUNCHER)
    list(APPEND options -DCMAKE_CXX_COMPILER_LAUNCHER=${CXX_LAUNCHER})
endif()
run(${CMAKE_COMMAND} -S "${EXAMPLE_DIR}" -B "${PREFIX}/example-build" ${options})
run(${CMAKE_COMMAND} --build "${PREFIX}/example-build")
run("${PREFIX}/example-build/trapped_particle")

# The installed Python package: imported from the prefix, it loads the installed plugins and runs on both platforms.
set(check [=[
import os, sys
import openmm as mm
import openmmselm
from openmmselm import _paths
prefix = os.path.realpath(sys.argv[1])
for path in (openmmselm.__file__, _paths.PLUGIN_DIRECTORY):
    assert os.path.realpath(path).startswith(prefix + os.sep), (path, prefix)
platforms = ['Reference', 'CPU']
if sys.argv[2] == 'ON' and 'OpenCL' in [mm.Platform.getPlatform(i).getName() for i in range(mm.Platform.getNumPlatforms())]:
    platforms.append('OpenCL')
for platform in platforms:
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(8, 0, 0), mm.Vec3(0, 8, 0), mm.Vec3(0, 0, 6))
    system.addParticle(2000.0)
    integrator = openmmselm.SELMChannelIntegrator(0.5, 298.15, (8, 8, 6), 1.0, 602.2, 602.2, 2e4)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform))
    context.setPositions([mm.Vec3(4, 4, 3)])
    integrator.step(10)
    assert context.getPlatform().getName() == platform
print('installed openmmselm runs on', ', '.join(platforms), 'with the plugins in', _paths.PLUGIN_DIRECTORY)
]=])
set(ENV{PYTHONPATH} "${PREFIX}/${PYTHON_INSTALL_DIR}")
run(${PYTHON} -c "${check}" "${PREFIX}" "${OPENCL_PLUGIN}")
