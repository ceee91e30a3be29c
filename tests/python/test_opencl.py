"""The OpenCL kernel from Python: a script only selects the platform. Skipped where OpenMM has no OpenCL platform."""
import io

import numpy as np
import openmm as mm
import openmm.app as app
import pytest

import openmmselm
from conftest import trappedSystem, waterIntegrator

try:
    mm.Platform.getPlatformByName('OpenCL')
    HAVE_OPENCL = True
except Exception:
    HAVE_OPENCL = False
pytestmark = pytest.mark.skipif(not HAVE_OPENCL, reason='OpenMM has no OpenCL platform here (apt-get install pocl-opencl-icd)')

# Trap centres exact in single precision: OpenMM's OpenCL platform keeps per-particle force parameters in float.
CENTRES = ((3.125, 4.25, 2.5), (5.0, 2.0, 4.0), (4.0, 3.5, 3.25))


def simulate(platformName, temperature, steps=50):
    system, positions = trappedSystem(centres=CENTRES)
    integrator = waterIntegrator(temperature=temperature)
    integrator.setRandomNumberSeed(7)
    integrator.setExchangeTolerance(1e-12)
    properties = {'Precision': 'double'} if platformName == 'OpenCL' else {}
    simulation = app.Simulation(app.Topology(), system, integrator, mm.Platform.getPlatformByName(platformName), properties)
    simulation.context.setPositions([p + mm.Vec3(0.1, -0.05, 0.05) for p in positions])
    simulation.step(steps)
    state = simulation.context.getState(getPositions=True, getVelocities=True)
    u, v, w = integrator.getFluidVelocity()
    plain = lambda x: np.asarray(getattr(x, '_value', x))
    return plain(state.getPositions(asNumpy=True)), plain(state.getVelocities(asNumpy=True)), plain(u), plain(w)


@pytest.mark.parametrize('temperature', [0.0, 298.15])
def test_a_simulation_on_opencl_follows_the_reference_trajectory(temperature):
    reference, opencl = simulate('Reference', temperature), simulate('OpenCL', temperature)
    for a, b in zip(opencl, reference):
        assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(b))


def test_what_opencl_lacks_is_refused_when_the_context_is_made():
    system, positions = trappedSystem(centres=CENTRES)
    integrator = waterIntegrator()
    integrator.setKernel('peskin3')
    with pytest.raises(Exception, match="the OpenCL kernel does not support kernel 'peskin3'"):
        mm.Context(system, integrator, mm.Platform.getPlatformByName('OpenCL'), {'Precision': 'double'})
