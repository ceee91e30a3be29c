"""Strict inputs: whole-number grids, grids that fit in memory, spacings the solvers can use, finite fluids and forces,
and a grid that stays fixed once a Context exists. Each refusal names the parameter, the value and what is allowed."""
import os

import numpy as np
import openmm as mm
import pytest

import openmmselm
from conftest import trappedSystem, waterIntegrator


def test_the_issue_reproducer_is_refused_naming_the_particle_and_the_component(platform):
    # One bead, a force that is NaN wherever x < 100 (sqrt of a negative number): it used to crash in the gather.
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(16, 0, 0), mm.Vec3(0, 16, 0), mm.Vec3(0, 0, 8))
    system.addParticle(100.0)
    force = mm.CustomExternalForce('sqrt(x-100)')
    force.addParticle(0, [])
    system.addForce(force)
    integrator = waterIntegrator(grid=(16, 16, 8), dt=0.1, drag=1e4)
    context = mm.Context(system, integrator, platform)
    context.setPositions([mm.Vec3(5, 5, 4)])
    with pytest.raises(openmmselm.SELMError, match='at step 0 the force on particle 0 is not finite: its x component is -?nan'):
        integrator.step(1)
    assert context.getState(getPositions=True).getPositions()[0] == mm.Vec3(5, 5, 4) * mm.unit.nanometer


@pytest.mark.parametrize('gridSize', [(4.5, 8, 6), (8, float('nan'), 6), (8, 8, '6'), (8, 8, True), (2**31, 8, 6), 8])
def test_grid_size_must_be_whole_numbers(gridSize):
    with pytest.raises(openmmselm.SELMError, match='gridSize = .* is not allowed'):
        waterIntegrator(grid=gridSize)
    integrator = waterIntegrator()
    with pytest.raises(openmmselm.SELMError, match='gridSize'):
        integrator.setGridSize(gridSize)
    assert integrator.getGridSize() == (8, 8, 6)


def test_whole_numbers_of_other_types_are_taken():
    assert waterIntegrator(grid=(8.0, np.int64(8), np.int32(6))).getGridSize() == (8, 8, 6)


def test_a_grid_beyond_int_indexing_is_refused_at_construction():
    with pytest.raises(openmmselm.SELMError, match=r'gridSize = \(100000, 100000, 100000\) is not allowed: .* faces \(estimated memory .* GB\) exceed the limit of 2147483647'):
        waterIntegrator(grid=(10**5, 10**5, 10**5))


def test_a_grid_beyond_the_machines_memory_is_refused_at_context_creation():
    grid = (1300, 1300, 400)  # 2.0e9 faces, within int; 6.8e8 cells, about 243 GB
    if os.sysconf('SC_PHYS_PAGES') * os.sysconf('SC_PAGE_SIZE') > 300e9:
        pytest.skip('this machine has the memory for the grid')
    system, positions = trappedSystem(grid=grid, centres=((3.0, 3.0, 3.0),))
    integrator = waterIntegrator(grid=grid)
    with pytest.raises(mm.OpenMMException, match=r'gridSize = \(1300, 1300, 400\) needs an estimated 243 GB .* more than the .* GB of memory'):
        mm.Context(system, integrator, mm.Platform.getPlatformByName('Reference'))


@pytest.mark.parametrize('h', [1e-320, 1e-7, 1e7, float('inf')])
def test_grid_spacing_outside_the_solvers_range_is_refused(h):
    with pytest.raises(openmmselm.SELMError, match=r'gridSpacing = .* nm is not allowed; it must lie in \[1e-06, 1e\+06\] nm'):
        waterIntegrator(h=h)


def test_products_that_are_not_normal_doubles_are_refused_at_context_creation():
    # Each parameter alone is allowed; the cell's fluid mass rho h^3 = 1e-318 is a denormal.
    system, positions = trappedSystem(grid=(8, 8, 6), h=1e-6, centres=((4e-6, 4e-6, 3e-6),))
    integrator = openmmselm.SELMChannelIntegrator(1e-3, 0.0, (8, 8, 6), 1e-6, 1e-300, 602.2, 1e4)
    with pytest.raises(mm.OpenMMException, match=r'fluidDensity\*gridSpacing\^3 .* = 9.99999e-319 is not a normal double'):
        mm.Context(system, integrator, mm.Platform.getPlatformByName('Reference'))


def test_exchange_tolerance_error_prints_the_value_readably():
    with pytest.raises(openmmselm.SELMError, match=r'exchangeTolerance = -1e-09 is not allowed; it must lie in \(0, 1\)'):
        waterIntegrator().setExchangeTolerance(-1e-9)


def test_the_grid_of_a_bound_integrator_cannot_change_but_step_and_temperature_can(platform):
    system, positions = trappedSystem()
    integrator = waterIntegrator()
    context = mm.Context(system, integrator, platform)
    context.setPositions(positions)
    modes = integrator.getFluidDegreesOfFreedom()
    with pytest.raises(openmmselm.SELMError, match=r'cannot change the grid of an integrator bound to a Context \(gridSize \(8, 8, 6\) -> \(10, 8, 6\)\); create a new Context'):
        integrator.setGridSize((10, 8, 6))
    with pytest.raises(openmmselm.SELMError, match=r'cannot change the grid of an integrator bound to a Context \(gridSpacing 1 -> 0.5 nm\)'):
        integrator.setGridSpacing(0.5)
    integrator.setGridSize((8, 8, 6))  # the same grid again is no change
    integrator.setGridSpacing(1.0)
    assert integrator.getGridSize() == (8, 8, 6) and integrator.getFluidDegreesOfFreedom() == modes
    assert [a.shape for a in integrator.getFluidVelocity()] == [(8, 8, 6), (8, 8, 6), (8, 8, 5)]
    integrator.setStepSize(0.25)
    integrator.setTemperature(310.0)
    integrator.step(2)
    assert context.getState().getStepCount() == 2


def test_set_fluid_velocity_refuses_non_finite_values_and_complex_arrays(platform):
    system, positions = trappedSystem()
    integrator = waterIntegrator()
    context = mm.Context(system, integrator, platform)
    context.setPositions(positions)
    before = integrator.getFluidVelocity()
    for bad in (np.nan, np.inf, -np.inf):
        u, v, w = (a.copy() for a in before)
        v[1, 2, 3] = bad
        v[5, 0, 0] = bad
        with pytest.raises(openmmselm.SELMError, match=r'setFluidVelocity: v is not finite at face %d = \[1, 2, 3\] \(i, j, k\)' % ((1 * 8 + 2) * 6 + 3)):
            integrator.setFluidVelocity(u, v, w)
    u, v, w = (a.copy() for a in before)
    with pytest.raises(openmmselm.SELMError, match='setFluidVelocity: w: the array has complex dtype complex128; it must be real'):
        integrator.setFluidVelocity(u, v, w + 1j)
    for a, b in zip(integrator.getFluidVelocity(), before):
        assert np.array_equal(a, b)  # unchanged by the refusals
    integrator.step(1)


def test_steady_probe_refuses_non_finite_and_complex_forces():
    system, positions = trappedSystem()
    integrator = waterIntegrator()
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName('Reference'))
    context.setPositions(positions)
    forces = np.zeros((2, 3))
    forces[1, 2] = np.nan
    with pytest.raises(openmmselm.SELMError, match='computeSteadyVelocities: the force on particle 1 is not finite: its z component is nan'):
        integrator.computeSteadyVelocities(forces)
    forces[1, 2] = np.inf
    with pytest.raises(openmmselm.SELMError, match='particle 1 .* its z component is inf'):
        integrator.computeSteadyVelocities(forces)
    with pytest.raises(openmmselm.SELMError, match='complex'):
        integrator.computeSteadyVelocities(np.ones((2, 3)) * (1 + 1j))
