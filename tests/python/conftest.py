"""Shared fixtures: a small water channel with trapped particles, on every platform."""
import openmm as mm
import openmm.unit as unit
import pytest

import openmmselm

PLATFORMS = ['Reference', 'CPU']


def trappedSystem(grid=(8, 8, 6), h=1.0, centres=((3.1, 4.2, 2.5), (5.0, 2.0, 4.0)), mass=2000.0, K=300.0):
    """A System whose periodic box matches the grid, each particle in a harmonic trap (K in kJ/mol/nm^2)."""
    nx, ny, nz = grid
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(nx * h, 0, 0), mm.Vec3(0, ny * h, 0), mm.Vec3(0, 0, nz * h))
    trap = mm.CustomExternalForce('0.5*K*((x-x0)^2+(y-y0)^2+(z-z0)^2)')
    trap.addGlobalParameter('K', K)
    for p in ('x0', 'y0', 'z0'):
        trap.addPerParticleParameter(p)
    for c in centres:
        trap.addParticle(system.addParticle(mass), c)
    system.addForce(trap)
    positions = [mm.Vec3(*c) for c in centres]
    return system, positions


def waterIntegrator(grid=(8, 8, 6), h=1.0, dt=0.5, drag=2e4, temperature=298.15):
    return openmmselm.SELMChannelIntegrator(stepSize=dt, temperature=temperature, gridSize=grid, gridSpacing=h,
                                            fluidDensity=602.2, fluidViscosity=602.2, drag=drag)


@pytest.fixture(params=PLATFORMS)
def platform(request):
    return mm.Platform.getPlatformByName(request.param)
