"""Shared fixtures: a small water channel with trapped particles, on every platform; the CI-size driven rod runs
of Sec. 5.5 (test_rods.py and test_continuum.py both analyse them; made once per session)."""
import os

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


# The CI rod scene: a 24 x 24 x 12 nm channel with the dense suspension's number density, driven by F = kT/nm.
CI_GRID = (24, 24, 12)
DRIVEN_TRIMERS = 200       # 1050 / (60 * 30 * 20) nm^-3 * 24 * 24 * 12 nm^3 = 202
# The driven flow spins up over (1 + M_beads/M_fluid) Lz^2/(pi^2 nu) = (1 + 11.5/4.16) 14.6 ps = 55 ps: the
# beads' excess mass is 2.8 times the fluid's. 2000 steps (200 ps) before recording leave under 3% of it.
DRIVEN_STEPS, DRIVEN_EQUILIBRATION = 3000, 2000


def runRodScene(sceneDir, integrator, prefix, steps, extra):
    """python3 -m openmmselm.tools.run on a scene folder, in process; returns the recording's prefix."""
    from openmmselm.tools import run as runner
    runner.main([os.path.join(sceneDir, 'system.xml'), os.path.join(sceneDir, integrator + '.xml'),
                 os.path.join(sceneDir, 'state.xml'), '--steps', str(steps), '--report-interval', str(steps),
                 '--record', prefix] + extra)
    return prefix


@pytest.fixture(scope='session')
def ciDrivenRuns(tmp_path_factory):
    """{'selm', 'langevin'}: RodRuns of the CI driven scene, 2000 + 3000 steps, frames every 10 steps, SELM's fluid
    layers every 5 (fixed seeds)."""
    from openmmselm.paper import rodreport, rods
    base = tmp_path_factory.mktemp('driven')
    scene = str(base / 'scene')
    rods.writeSceneXml(rods.buildRodScene(rods.diluteParameters(gridSize=CI_GRID, numTrimers=DRIVEN_TRIMERS)), scene)
    extra = ['--equilibrate', str(DRIVEN_EQUILIBRATION), '--record-interval', '10']
    return {
        'selm': rodreport.loadRun('ci-selm-driven', runRodScene(scene, 'selm', str(base / 'selm'), DRIVEN_STEPS,
                                                                extra + ['--fluid-interval', '5'])),
        'langevin': rodreport.loadRun('ci-langevin-driven', runRodScene(scene, 'langevin', str(base / 'langevin'),
                                                                        DRIVEN_STEPS, extra))}


EQUILIBRIUM_TRIMERS = 40   # volume fraction 0.009: dilute
EQUILIBRIUM_STEPS = 8000


@pytest.fixture(scope='session')
def ciEquilibriumRuns(tmp_path_factory):
    """{'selm', 'langevin'}: RodRuns of the CI equilibrium scene (40 trimers, fieldForce = 0), 8000 steps, frames every
    10 steps with partners 5 steps later, SELM's fluid layers every 5 (fixed seeds)."""
    from openmmselm.paper import rodreport, rods
    base = tmp_path_factory.mktemp('equilibrium')
    scene = str(base / 'scene')
    rods.writeSceneXml(rods.buildRodScene(rods.diluteParameters(gridSize=CI_GRID, numTrimers=EQUILIBRIUM_TRIMERS)), scene)
    extra = ['--set', 'fieldForce=0', '--record-interval', '10', '--record-lag', '5']
    return {
        'selm': rodreport.loadRun('dilute-selm-equilibrium', runRodScene(scene, 'selm', str(base / 'selm'),
                                                                         EQUILIBRIUM_STEPS, extra + ['--fluid-interval', '5'])),
        'langevin': rodreport.loadRun('dilute-langevin-equilibrium', runRodScene(scene, 'langevin', str(base / 'langevin'),
                                                                                 EQUILIBRIUM_STEPS, extra))}
