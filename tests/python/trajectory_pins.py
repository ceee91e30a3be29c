"""Short noisy trajectories of every scheme family on each platform, reduced to a hash and a few numbers.

`tests/python/test_trajectory_pins.py` checks that the code still produces them bit for bit; after a change that
is meant to change the numbers, `PYTHONPATH=build/python /usr/bin/python3 tests/python/trajectory_pins.py` rewrites
tests/python/data/trajectory_pins.json (say why in the commit).
"""
import hashlib
import json
import os
import sys

import numpy as np
import openmm as mm
import openmm.unit as unit

import openmmselm

PIN_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'data', 'trajectory_pins.json')
STEPS = 20

# name: (fluid scheme, exchange, kernel, thermal forcing, step in ps)
SCENES = {
    'default': ('crank-nicolson', 'midpoint', 'peskin4', 'spectral', 0.5),
    'explicit': ('euler-maruyama', 'explicit', 'peskin6', 'stochastic-stress', 0.05),
    'backward-euler': ('crank-nicolson', 'backward-euler', 'peskin3', 'spectral', 0.5),
    'steady-stokes': ('steady-stokes', 'midpoint', 'peskin4', 'spectral', 0.5),
}
# name: (platform, properties)
PLATFORMS = {
    'Reference': ('Reference', {}),
    'CPU-1': ('CPU', {'Threads': '1'}),
    'CPU-2': ('CPU', {'Threads': '2'}),
}


def machineSignature():
    """The CPU features that select different code paths (FFTW codelets, the AVX2 gather, FMA contraction)."""
    flags = set()
    try:
        with open('/proc/cpuinfo') as f:
            for line in f:
                if line.startswith('flags'):
                    flags = set(line.split(':', 1)[1].split())
                    break
    except OSError:
        pass
    return ' '.join(sorted(flags & {'avx', 'avx2', 'fma', 'avx512f', 'avx512dq', 'avx512vl'}))


def _system():
    """Three beads of unequal mass, two bonded, all trapped, in a 12 x 10 x 8 channel of h = 1 nm."""
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(12, 0, 0), mm.Vec3(0, 10, 0), mm.Vec3(0, 0, 8))
    trap = mm.CustomExternalForce('0.5*200*((x-x0)^2+(y-y0)^2+(z-z0)^2)')
    for p in ('x0', 'y0', 'z0'):
        trap.addPerParticleParameter(p)
    centres = [(3.1, 4.2, 2.5), (4.6, 4.9, 3.25), (8.0, 2.0, 5.5)]
    for c, m in zip(centres, (2000.0, 3000.0, 2500.0)):
        trap.addParticle(system.addParticle(m), c)
    system.addForce(trap)
    bond = mm.HarmonicBondForce()
    bond.addBond(0, 1, 1.5, 400.0)
    system.addForce(bond)
    return system, [mm.Vec3(*c) for c in centres]


def run(scene, platform):
    """The state after STEPS steps: a SHA-256 of positions, velocities and fluid (float64 bytes) and a few values."""
    fluid, exchange, kernel, forcing, dt = SCENES[scene]
    name, properties = PLATFORMS[platform]
    system, positions = _system()
    integrator = openmmselm.SELMChannelIntegrator(stepSize=dt, temperature=298.15, gridSize=(12, 10, 8), gridSpacing=1.0,
                                                  fluidDensity=602.2, fluidViscosity=602.2, drag=2e4)
    integrator.setFluidScheme(fluid)
    integrator.setExchangeScheme(exchange)
    integrator.setKernel(kernel)
    integrator.setThermalForcing(forcing)
    integrator.setRandomNumberSeed(2024)
    integrator.setDeterministicTransforms(True)  # timed FFTW plans may differ from process to process
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(name), properties)
    context.setPositions(positions)
    context.setVelocitiesToTemperature(298.15, 7)
    integrator.step(STEPS)
    state = context.getState(getPositions=True, getVelocities=True)
    x = np.asarray(state.getPositions(asNumpy=True).value_in_unit(unit.nanometer), dtype=np.float64)
    v = np.asarray(state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond), dtype=np.float64)
    u = [np.ascontiguousarray(c, dtype=np.float64) for c in integrator.getFluidVelocity()]
    digest = hashlib.sha256()
    for a in [x, v] + u:
        digest.update(np.ascontiguousarray(a).tobytes())
    return {'sha256': digest.hexdigest(), 'positions': x.tolist(), 'velocities': v.tolist(),
            'fluidSquareSum': float(sum((c**2).sum() for c in u))}


def main():
    pins = {'signature': machineSignature(), 'steps': STEPS, 'runs': {}}
    for scene in SCENES:
        for platform in PLATFORMS:
            pins['runs']['%s/%s' % (scene, platform)] = run(scene, platform)
            print(scene, platform, pins['runs']['%s/%s' % (scene, platform)]['sha256'][:16], flush=True)
    with open(PIN_FILE, 'w') as f:
        json.dump(pins, f, indent=1)
    print('wrote', PIN_FILE)


if __name__ == '__main__':
    sys.exit(main())
