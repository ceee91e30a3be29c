"""Writes a small channel scene as OpenMM XML: system.xml, integrator.xml and state.xml.

Eight beads (water reading of Table 2: 19 200 Da, drag 6 pi mu (5 nm)) in traps in a 16 x 16 x 10 nm channel,
kept off the walls by a WCA wall repulsion (CustomExternalForce). Run it with the next example or with

    PYTHONPATH=build/python /usr/bin/python3 -m openmmselm.tools.run system.xml integrator.xml state.xml --steps 2000
"""
import argparse
import math
import os

import openmm as mm
import openmm.unit as unit

import openmmselm


def channelScene(nx=16, ny=16, nz=10, h=1.0):
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(nx * h, 0, 0), mm.Vec3(0, ny * h, 0), mm.Vec3(0, 0, nz * h))
    trap = mm.CustomExternalForce('0.5*K*((x-x0)^2+(y-y0)^2+(z-z0)^2)')
    trap.addGlobalParameter('K', 500.0)
    for p in ('x0', 'y0', 'z0'):
        trap.addPerParticleParameter(p)
    # WCA repulsion from both walls (sigma = 1 nm, epsilon = kT at 298 K), zero beyond 2^(1/6) sigma.
    walls = mm.CustomExternalForce('step(rc - z) * (4*eps*((sig/z)^12 - (sig/z)^6) + eps)'
                                   ' + step(rc - top) * (4*eps*((sig/top)^12 - (sig/top)^6) + eps); top = Lz - z')
    for name, value in (('Lz', nz * h), ('eps', 2.479), ('sig', 1.0), ('rc', 2**(1 / 6))):
        walls.addGlobalParameter(name, value)
    positions = []
    for i in range(8):
        centre = (2 + 4 * (i % 4), 4 + 8 * (i // 4), 3 + 4 * (i % 2))
        index = system.addParticle(19200.0)
        trap.addParticle(index, centre)
        walls.addParticle(index, [])
        positions.append(mm.Vec3(*centre))
    system.addForce(trap)
    system.addForce(walls)
    integrator = openmmselm.SELMChannelIntegrator(stepSize=0.1 * unit.picoseconds, temperature=298.15 * unit.kelvin, gridSize=(nx, ny, nz),
                                                  gridSpacing=h * unit.nanometer, fluidDensity=602.2, fluidViscosity=602.2,
                                                  drag=6 * math.pi * 602.2 * 5.0)
    integrator.setRandomNumberSeed(7)
    return system, integrator, positions


def main():
    parser = argparse.ArgumentParser(description='Write system.xml, integrator.xml and state.xml of a small channel scene.')
    parser.add_argument('--output', default='.')
    args = parser.parse_args()
    system, integrator, positions = channelScene()
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName('Reference'))
    context.setPositions(positions)
    context.setVelocitiesToTemperature(298.15 * unit.kelvin, 7)
    os.makedirs(args.output, exist_ok=True)
    state = context.getState(getPositions=True, getVelocities=True, getParameters=True)
    for name, obj in (('system.xml', system), ('integrator.xml', integrator), ('state.xml', state)):
        with open(os.path.join(args.output, name), 'w') as f:
            f.write(mm.XmlSerializer.serialize(obj))
        print('wrote', os.path.join(args.output, name))


if __name__ == '__main__':
    main()
