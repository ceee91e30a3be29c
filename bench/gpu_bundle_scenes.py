"""Writes the scenes of the GPU bundle (bench/gpu_bundle.sh) as OpenMM XML, one folder per scene, for its C++ driver
(bench/GpuBench.cpp) to read where there is no Python that can import OpenMM:

    PYTHONPATH=build/python /usr/bin/python3 bench/gpu_bundle_scenes.py OUTPUT [--quick-only]

Each folder holds system.xml.gz (the System), state.xml.gz (positions and velocities), selm.xml (the
SELMChannelIntegrator), langevin.xml (OpenMM's LangevinIntegrator with the matched friction; the rod scenes only) and
scene.txt (name, beads, cells, step; one key=value a line). The rod scenes are bench/bench_scenes.py's, built by the
same builders (openmmselm.paper.rods; the 256 x 256 x 64 channel on a lattice), with Maxwell velocities at the
scene's temperature (rods.maxwellVelocities). The 'essentials' scene is the trap scene of the OpenCL tests
(tests/opencl/TestOpenCLMatchesReference.cpp): twelve particles with overlapping kernels in traps whose centres are
exact in float (OpenMM's OpenCL platform keeps per-particle force parameters in single precision), one fixed and one
across the periodic boundary, so that Reference and OpenCL in double agree to round-off.
"""
import argparse
import gzip
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_scenes  # noqa: E402

#: Folder name -> the scene's name in bench_scenes.SCENES, or its spec there.
QUICK = {'small': 'small 16x16x8 (20 trimers)',
         'small-lattice': ('channel 32x32x16 (lattice, 600 beads)', dict(gridSize=(32, 32, 16), numTrimers=200, placement='lattice'))}
FULL = {'dense': 'dense (1050 trimers)', 'channel-256': bench_scenes.BIG_SCENE}


def writeGzip(path, text):
    # mtime 0: the same scene gives the same bytes.
    with open(path, 'wb') as raw, gzip.GzipFile(fileobj=raw, mode='wb', compresslevel=6, mtime=0) as f:
        f.write(text.encode())


def writeScene(directory, name, system, selm, langevin, positions, velocities, cells, stepSize):
    import openmm as mm
    os.makedirs(directory, exist_ok=True)
    context = mm.Context(system, mm.VerletIntegrator(stepSize), mm.Platform.getPlatformByName('Reference'))
    context.setPositions(positions)
    context.setVelocities(velocities)
    state = context.getState(getPositions=True, getVelocities=True)
    writeGzip(os.path.join(directory, 'system.xml.gz'), mm.XmlSerializer.serialize(system))
    writeGzip(os.path.join(directory, 'state.xml.gz'), mm.XmlSerializer.serialize(state))
    with open(os.path.join(directory, 'selm.xml'), 'w') as f:
        f.write(mm.XmlSerializer.serialize(selm))
    if langevin is not None:
        with open(os.path.join(directory, 'langevin.xml'), 'w') as f:
            f.write(mm.XmlSerializer.serialize(langevin))
    masses = [system.getParticleMass(i)._value for i in range(system.getNumParticles())]
    with open(os.path.join(directory, 'scene.txt'), 'w') as f:
        f.write('name=%s\nbeads=%d\nmoving=%d\ncells=%d\nstepSize=%r\n' % (
            name, len(masses), sum(1 for m in masses if m > 0), cells, stepSize))


def writeRodScene(directory, entry):
    import numpy as np
    from openmmselm.paper import rods
    name, spec = (entry, bench_scenes.SCENES[entry]) if isinstance(entry, str) else entry
    params, system, positions = bench_scenes.buildScene(spec)
    velocities = rods.maxwellVelocities(params, system.getNumParticles())
    writeScene(directory, name, system, rods.buildSELMIntegrator(params), rods.buildLangevinIntegrator(params), positions,
               velocities, int(np.prod(params.gridSize)), params.trimer.stepSize)


def writeEssentials(directory):
    """The OpenCL tests' trap scene: 12 x 10 x 8 cells of 1 nm, water, drag 3e4 Da/ps, 0.5 ps, 298.15 K, seed 12, the
    exchange solved to 1e-12 (so that the CG iteration counts, and the trajectories, agree to round-off)."""
    import openmm as mm
    import openmmselm
    nx, ny, nz, h = 12, 10, 8, 1.0
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(nx * h, 0, 0), mm.Vec3(0, ny * h, 0), mm.Vec3(0, 0, nz * h))
    trap = mm.CustomExternalForce('0.5*K*((x-x0)^2+(y-y0)^2+(z-z0)^2)')
    trap.addGlobalParameter('K', 400.0)
    for p in ('x0', 'y0', 'z0'):
        trap.addPerParticleParameter(p)
    centres = [(1.0 + 0.875 * i, 2.0 + 0.5625 * (i % 5), 1.5 + 0.375 * (i % 7)) for i in range(12)]
    for c in centres:
        trap.addParticle(system.addParticle(3000.0), c)
    system.addForce(trap)
    system.setParticleMass(5, 0.0)  # one fixed particle
    positions = [mm.Vec3(c[0] + 0.1 * math.sin(i), c[1] + 0.1 * math.cos(i), c[2] + 0.05) for i, c in enumerate(centres)]
    positions[3] = positions[3] - mm.Vec3(4.0, 0, 0)  # across the periodic boundary (x < 0)
    velocities = [mm.Vec3(0.01 * math.cos(3.0 * i), 0.02, -0.01 * math.sin(i)) for i in range(12)]
    selm = openmmselm.SELMChannelIntegrator(stepSize=0.5, temperature=298.15, gridSize=(nx, ny, nz), gridSpacing=h,
                                            fluidDensity=602.2, fluidViscosity=602.2, drag=3e4)
    selm.setRandomNumberSeed(12)
    selm.setExchangeTolerance(1e-12)
    writeScene(directory, 'essentials: 12 trapped particles, 12x10x8', system, selm, None, positions, velocities,
               nx * ny * nz, 0.5)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('output', help='the folder that receives one folder per scene')
    parser.add_argument('--quick-only', action='store_true', help='the essentials and the small scenes only')
    options = parser.parse_args()
    writeEssentials(os.path.join(options.output, 'essentials'))
    scenes = dict(QUICK)
    if not options.quick_only:
        scenes.update(FULL)
    for folder, entry in scenes.items():
        writeRodScene(os.path.join(options.output, folder), entry)
        print('gpu_bundle_scenes: wrote %s' % os.path.join(options.output, folder), flush=True)


if __name__ == '__main__':
    main()
