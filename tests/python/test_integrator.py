"""SELMChannelIntegrator from Python: names, units, OpenMM integration, reproducibility, serialization, errors."""
import copy
import io
import pickle
import re
import subprocess
import sys
import textwrap

import numpy as np
import openmm as mm
import openmm.app as app
import openmm.unit as unit
import pytest

import openmmselm
from conftest import trappedSystem, waterIntegrator


def test_constructor_takes_keywords_quantities_and_plain_numbers():
    a = openmmselm.SELMChannelIntegrator(stepSize=35 * unit.femtoseconds, temperature=298.15 * unit.kelvin, gridSize=(8, 9, 6),
                                         gridSpacing=1.0 * unit.nanometer, fluidDensity=602.2 * unit.dalton / unit.nanometer**3,
                                         fluidViscosity=602.2 * unit.dalton / (unit.nanometer * unit.picosecond),
                                         drag=5.676e4 * unit.dalton / unit.picosecond)
    b = openmmselm.SELMChannelIntegrator(0.035, 298.15, (8, 9, 6), 1.0, 602.2, 602.2, 5.676e4)
    assert isinstance(a, mm.Integrator)
    assert a.getStepSize() == b.getStepSize() == 0.035 * unit.picoseconds
    assert a.getGridSize() == (8, 9, 6)
    assert a.getTemperature() == 298.15 * unit.kelvin
    assert a.getGridSpacing().value_in_unit(unit.nanometer) == 1.0
    assert a.getFluidDensity().value_in_unit(unit.dalton / unit.nanometer**3) == pytest.approx(602.2)
    assert a.getFluidViscosity().value_in_unit(unit.dalton / (unit.nanometer * unit.picosecond)) == pytest.approx(602.2)
    assert a.getDrag().value_in_unit(unit.dalton / unit.picosecond) == pytest.approx(5.676e4)
    assert a.getFluidScheme() == 'crank-nicolson' and a.getExchangeScheme() == 'midpoint'
    assert a.getKernel() == 'peskin4' and a.getThermalForcing() == 'spectral'
    assert set(openmmselm.FLUID_SCHEMES) == {'crank-nicolson', 'euler-maruyama', 'steady-stokes'}
    assert set(openmmselm.EXCHANGE_SCHEMES) == {'midpoint', 'backward-euler', 'explicit'}
    assert set(openmmselm.KERNELS) == {'peskin3', 'peskin4', 'peskin6'}
    assert set(openmmselm.THERMAL_FORCINGS) == {'spectral', 'stochastic-stress'}
    assert openmmselm.FLUID_STEP_OVERLAPS == ('auto', 'never', 'always')
    assert 'Crank-Nicolson' in openmmselm.SELMChannelIntegrator.getSchemeDescription('fluidScheme', 'crank-nicolson')
    assert a.getFluidStepOverlap() == 'auto' and a.getDeterministicTransforms() is False
    a.setStepSize(2 * unit.femtoseconds)
    assert a.getStepSize() == 0.002 * unit.picoseconds


def test_runs_in_a_context_and_reports_particle_and_fluid_energies(platform):
    system, positions = trappedSystem()
    integrator = waterIntegrator()
    integrator.setRandomNumberSeed(3)
    context = mm.Context(system, integrator, platform)
    context.setPositions(positions)
    context.setVelocitiesToTemperature(298.15, 2)
    integrator.step(10)
    state = context.getState(getPositions=True, getVelocities=True, getEnergy=True)
    v = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
    kinetic = 0.5 * 2000.0 * (v**2).sum()
    assert state.getKineticEnergy().value_in_unit(unit.kilojoule_per_mole) == pytest.approx(kinetic, rel=1e-12)
    fluid = integrator.getFluidKineticEnergy()
    assert unit.is_quantity(fluid) and fluid.value_in_unit(unit.kilojoule_per_mole) > 0
    assert integrator.getFluidDegreesOfFreedom() == 3 * 8 * 8 * 6 - 8 * 8 - (8 * 8 * 6 - 1)
    assert integrator.getLastExchangeIterations() > 0
    assert state.getTime() == 5.0 * unit.picoseconds


def test_fluid_velocity_arrays_are_indexed_i_j_k_along_x_y_z():
    system, positions = trappedSystem()
    integrator = waterIntegrator(temperature=0.0)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName('Reference'))
    context.setPositions(positions)
    u, v, w = integrator.getFluidVelocity()
    assert u.shape == (8, 8, 6) and v.shape == (8, 8, 6) and w.shape == (8, 8, 5)
    # Divergence-free fields that depend on one axis only: u(y, z) and v(x). The projection must leave
    # them unchanged, which it only does if i, j, k really are x, y, z.
    i, j, k = np.meshgrid(np.arange(8), np.arange(8), np.arange(6), indexing='ij')
    u0 = np.cos(2 * np.pi * j / 8) * np.sin(np.pi * (k + 0.5) / 6)
    v0 = np.sin(2 * np.pi * i / 8) * np.ones_like(k)
    w0 = np.zeros((8, 8, 5))
    integrator.setFluidVelocity(u0, v0, w0)
    u1, v1, w1 = integrator.getFluidVelocity()
    assert np.abs(u1 - u0).max() < 1e-12 and np.abs(v1 - v0).max() < 1e-12 and np.abs(w1).max() < 1e-12
    # The same profile along the wrong axis is not divergence-free and is changed.
    integrator.setFluidVelocity(np.cos(2 * np.pi * i / 8) * 1.0, 0 * v0, w0)
    assert np.abs(integrator.getFluidVelocity()[0]).max() < 1e-12
    with pytest.raises(openmmselm.SELMError, match='shape'):
        integrator.setFluidVelocity(u0[:, :, :5], v0, w0)


def test_works_with_simulation_and_state_data_reporter(platform, tmp_path):
    system, positions = trappedSystem()
    integrator = waterIntegrator()
    topology = app.Topology()
    chain = topology.addChain()
    for _ in positions:
        topology.addAtom('B', app.element.carbon, topology.addResidue('BED', chain))
    simulation = app.Simulation(topology, system, integrator, platform)
    simulation.context.setPositions(positions)
    log = io.StringIO()
    simulation.reporters.append(app.StateDataReporter(log, 5, step=True, time=True, kineticEnergy=True, temperature=True, progress=True,
                                                      speed=True, remainingTime=True, totalSteps=20))
    simulation.step(20)
    lines = log.getvalue().strip().splitlines()
    assert len(lines) == 5 and 'Speed' in lines[0] and 'Progress' in lines[0]
    assert lines[-1].startswith('100.0%')


def test_same_seed_same_trajectory_bit_for_bit():
    def run(seed):
        system, positions = trappedSystem()
        integrator = waterIntegrator()
        integrator.setRandomNumberSeed(seed)
        context = mm.Context(system, integrator, mm.Platform.getPlatformByName('CPU'))
        context.setPositions(positions)
        integrator.step(15)
        x = context.getState(getPositions=True).getPositions(asNumpy=True)._value
        return x, integrator.getFluidVelocity()[0]
    a, b, c = run(11), run(11), run(12)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])


def test_simulation_checkpoint_carries_the_fluid_and_the_random_state(tmp_path):
    def simulation(seed):
        system, positions = trappedSystem()
        integrator = waterIntegrator()
        integrator.setRandomNumberSeed(seed)
        topology = app.Topology()
        chain = topology.addChain()
        for _ in positions:
            topology.addAtom('B', app.element.carbon, topology.addResidue('BED', chain))
        sim = app.Simulation(topology, system, integrator, mm.Platform.getPlatformByName('Reference'))
        sim.context.setPositions(positions)
        return sim
    straight = simulation(5)
    straight.step(30)
    interrupted = simulation(5)
    interrupted.step(12)
    path = str(tmp_path / 'selm.chk')
    interrupted.saveCheckpoint(path)
    resumed = simulation(77)
    resumed.loadCheckpoint(path)
    resumed.step(18)
    for sim in (straight, resumed):
        sim.state = sim.context.getState(getPositions=True, getVelocities=True)
    assert np.array_equal(straight.state.getPositions(asNumpy=True)._value, resumed.state.getPositions(asNumpy=True)._value)
    assert np.array_equal(straight.state.getVelocities(asNumpy=True)._value, resumed.state.getVelocities(asNumpy=True)._value)
    for a, b in zip(straight.integrator.getFluidVelocity(), resumed.integrator.getFluidVelocity()):
        assert np.array_equal(a, b)


def test_xml_serializer_copy_and_pickle_give_back_the_integrator():
    integrator = waterIntegrator(dt=0.1)
    integrator.setFluidScheme('euler-maruyama')
    integrator.setExchangeScheme('explicit')
    integrator.setKernel('peskin6')
    integrator.setThermalForcing('stochastic-stress')
    integrator.setRandomNumberSeed(42)
    xml = mm.XmlSerializer.serialize(integrator)
    for other in (mm.XmlSerializer.deserialize(xml), copy.copy(integrator), copy.deepcopy(integrator), pickle.loads(pickle.dumps(integrator)),
                  mm.XmlSerializer.clone(integrator)):
        assert type(other) is openmmselm.SELMChannelIntegrator
        assert other.getFluidScheme() == 'euler-maruyama' and other.getExchangeScheme() == 'explicit'
        assert other.getKernel() == 'peskin6' and other.getThermalForcing() == 'stochastic-stress'
        assert other.getRandomNumberSeed() == 42 and other.getGridSize() == (8, 8, 6)
        assert mm.XmlSerializer.serialize(other) == xml


def test_a_fresh_process_unpickles_a_pickled_integrator_and_runs_it(platform):
    """pickle imports openmmselm.selm, not the package's integrator: that import alone loads the kernel plugins, and
    after openmmselm.loadPlugins() XmlSerializer hands back the integrator (the plugin loads on first need)."""
    integrator = waterIntegrator()
    integrator.setRandomNumberSeed(3)
    child = textwrap.dedent('''
        import pickle, sys
        import openmm as mm
        integrator = pickle.loads(sys.stdin.buffer.read())
        system = mm.System()
        system.setDefaultPeriodicBoxVectors(mm.Vec3(8, 0, 0), mm.Vec3(0, 8, 0), mm.Vec3(0, 0, 6))
        system.addParticle(2000.0)
        context = mm.Context(system, integrator, mm.Platform.getPlatformByName(sys.argv[1]))
        context.setPositions([mm.Vec3(4, 4, 3)])
        integrator.step(5)
        import openmmselm
        openmmselm.loadPlugins()
        again = mm.XmlSerializer.deserialize(mm.XmlSerializer.serialize(integrator))
        print(type(integrator).__name__, type(again).__name__, integrator.getRandomNumberSeed(), context.getPlatform().getName())
    ''')
    result = subprocess.run([sys.executable, '-c', child, platform.getName()], input=pickle.dumps(integrator), capture_output=True)
    assert result.returncode == 0, result.stderr.decode()
    assert result.stdout.decode().split() == ['SELMChannelIntegrator', 'SELMChannelIntegrator', '3', platform.getName()]


@pytest.mark.parametrize('name, value, fragment', [
    ('stepSize', -1.0, 'stepSize = -1'), ('temperature', -5.0, 'temperature = -5'), ('gridSpacing', 0.0, 'gridSpacing = 0'),
    ('fluidDensity', -1.0, 'fluidDensity = -1'), ('fluidViscosity', 0.0, 'fluidViscosity = 0'), ('drag', -2.0, 'drag = -2'),
    ('gridSize', (8, 8, 1), 'gridSize = (8, 8, 1)')])
def test_bad_parameters_raise_a_value_error_that_names_them(name, value, fragment):
    arguments = dict(stepSize=0.5, temperature=300.0, gridSize=(8, 8, 6), gridSpacing=1.0, fluidDensity=602.2, fluidViscosity=602.2, drag=1e4)
    arguments[name] = value
    with pytest.raises(ValueError, match=fragment.replace('(', r'\(').replace(')', r'\)')) as error:
        openmmselm.SELMChannelIntegrator(**arguments)
    assert isinstance(error.value, mm.OpenMMException)


@pytest.mark.parametrize('table, option', [('FLUID_SCHEMES', 'FluidScheme'), ('EXCHANGE_SCHEMES', 'ExchangeScheme'),
                                           ('KERNELS', 'Kernel'), ('THERMAL_FORCINGS', 'ThermalForcing')])
def test_scheme_tables_are_the_plugins(table, option):
    """openmmselm's tables (the core's one table, through getSchemeNames) against the setters: the plugin accepts every name
    and reads it back, and the names it lists when it refuses an unknown one are the table's, in its order."""
    names = getattr(openmmselm, table)
    integrator = waterIntegrator()
    for name in names:
        getattr(integrator, 'set' + option)(name)
        assert getattr(integrator, 'get' + option)() == name
    with pytest.raises(openmmselm.SELMError) as error:
        getattr(integrator, 'set' + option)('no-such-name')
    assert tuple(re.findall(r"'([^']*)'", str(error.value).split(' are ')[-1])) == names


def test_bad_schemes_box_and_particles_raise(platform):
    integrator = waterIntegrator()
    with pytest.raises(openmmselm.SELMError, match="'crank-nicolson', 'euler-maruyama'"):
        integrator.setFluidScheme('leapfrog')
    with pytest.raises(openmmselm.SELMError, match="'midpoint', 'backward-euler', 'explicit'"):
        integrator.setExchangeScheme('none')
    with pytest.raises(openmmselm.SELMError, match="'peskin3', 'peskin4', 'peskin6'"):
        integrator.setKernel('gaussian')
    with pytest.raises(openmmselm.SELMError, match="'spectral', 'stochastic-stress'"):
        integrator.setThermalForcing('white')
    with pytest.raises(openmmselm.SELMError, match="fluidStepOverlap = 'sometimes' is unknown; the choices are 'auto', 'never', 'always'"):
        integrator.setFluidStepOverlap('sometimes')
    system, positions = trappedSystem()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(7, 0, 0), mm.Vec3(0, 8, 0), mm.Vec3(0, 0, 6))
    # Raised inside openmm's own Context constructor, so it arrives as openmm.OpenMMException.
    with pytest.raises(mm.OpenMMException, match='periodic box'):
        mm.Context(system, integrator, platform)
    system, positions = trappedSystem()
    integrator = waterIntegrator()
    context = mm.Context(system, integrator, platform)
    context.setPositions([positions[0], mm.Vec3(1, 1, -0.5)])
    with pytest.raises(openmmselm.SELMError, match='particle 1 is outside the channel'):
        integrator.step(1)
    with pytest.raises(openmmselm.SELMError, match='not bound to a Context'):
        waterIntegrator().getFluidVelocity()


@pytest.mark.parametrize('kernel', ['peskin3', 'peskin4', 'peskin6'])
@pytest.mark.parametrize('forcing', ['spectral', 'stochastic-stress'])
def test_every_kernel_and_thermal_forcing_runs(kernel, forcing):
    system, positions = trappedSystem()
    integrator = waterIntegrator(grid=(8, 8, 6))
    integrator.setKernel(kernel)
    integrator.setThermalForcing(forcing)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName('CPU'))
    context.setPositions(positions)
    integrator.step(10)
    assert np.isfinite(integrator.getFluidKineticEnergy().value_in_unit(unit.kilojoule_per_mole))


def test_quasi_steady_stokes_reports_displacements_per_step_as_velocities():
    system, positions = trappedSystem()
    integrator = waterIntegrator(dt=5.0)
    integrator.setFluidScheme('steady-stokes')
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName('Reference'))
    context.setPositions(positions)
    before = context.getState(getPositions=True).getPositions(asNumpy=True)._value
    integrator.step(1)
    state = context.getState(getPositions=True, getVelocities=True)
    after = state.getPositions(asNumpy=True)._value
    assert np.allclose(state.getVelocities(asNumpy=True)._value, (after - before) / 5.0, rtol=1e-10, atol=1e-14)
    assert np.allclose(integrator.getStepAveragedVelocities(), (after - before) / 5.0, rtol=1e-10, atol=1e-14)


def test_steady_probe_is_linear_symmetric_and_leaves_the_state_alone():
    system, positions = trappedSystem()
    integrator = waterIntegrator()
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName('Reference'))
    context.setPositions(positions)
    u0 = integrator.getFluidVelocity()[0].copy()
    f = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    g = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    vf, vg = integrator.computeSteadyVelocities(f), integrator.computeSteadyVelocities(g)
    assert np.allclose(integrator.computeSteadyVelocities(2 * f + 3 * g), 2 * vf + 3 * vg, rtol=1e-12, atol=1e-18)
    # Reciprocity of the grand mobility: the z response of particle 1 to x on 0 equals the x response of 0 to z on 1.
    assert vf[1, 2] == pytest.approx(vg[0, 0], rel=1e-10)
    assert np.array_equal(integrator.getFluidVelocity()[0], u0)
    with pytest.raises(openmmselm.SELMError, match='shape'):
        integrator.computeSteadyVelocities([1.0, 2.0, 3.0])


def test_step_profile_reports_every_phase():
    system, positions = trappedSystem()
    integrator = waterIntegrator()
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName('CPU'))
    context.setPositions(positions)
    integrator.step(20)
    profile = integrator.getStepProfile()
    assert profile['steps'] == 20
    for key in ('forces', 'step', 'noise', 'exchange', 'fluid', 'coupling', 'overlapped', 'transforms'):
        assert profile[key] >= 0
    # The fluid step (and its noise) may have run beside the forces ('overlapped'), outside 'step'.
    assert profile['overlapped'] <= profile['noise'] + profile['fluid']
    assert profile['noise'] + profile['exchange'] + profile['fluid'] <= (profile['step'] + profile['overlapped']) * 1.01
    assert 0 < profile['transforms'] < profile['step']


def test_steps_run_without_the_gil_so_python_threads_beside_them_go_on():
    # A sweep's lock heartbeat is such a thread: holding the GIL through a long block of steps would silence it.
    import threading
    import time
    grid = (32, 32, 16)
    system, positions = trappedSystem(grid=grid)
    integrator = waterIntegrator(grid=grid)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName('Reference'))
    context.setPositions(positions)
    integrator.step(1)
    start = time.perf_counter()
    integrator.step(2)
    steps = max(2, int(np.ceil(0.3 / ((time.perf_counter() - start) / 2))))  # a block of about 0.3 s
    ticks, done = [], threading.Event()

    def tick():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.002)
    thread = threading.Thread(target=tick)
    thread.start()
    time.sleep(0.05)
    start = time.perf_counter()
    integrator.step(steps)
    end = time.perf_counter()
    done.set()
    thread.join()
    during = [t for t in ticks if start < t < end]
    assert end - start > 0.05 and len(during) >= 5, (end - start, len(during))


def test_particle_drags_take_numbers_and_quantities_are_checked_and_travel_with_the_integrator():
    integrator = waterIntegrator(drag=2e4)
    integrator.setParticleDrag(1, 3e3)
    integrator.setParticleDrag(np.int64(0), 5e2 * unit.dalton / unit.picosecond)
    assert integrator.getParticleDrag(1) == 3e3 * unit.dalton / unit.picosecond
    assert integrator.getParticleDrag(0).value_in_unit(unit.dalton / unit.picosecond) == 5e2
    assert integrator.getParticleDrag(7) == integrator.getDrag()
    for index, fragment in ((1.5, 'index = 1.5 is not allowed'), (True, 'index = True is not allowed'), (-1, 'particle index -1 is out of range')):
        with pytest.raises(openmmselm.SELMError, match=re.escape(fragment)):
            integrator.setParticleDrag(index, 1e3)
    for drag in (0.0, -1.0, float('nan')):
        with pytest.raises(openmmselm.SELMError, match=re.escape('particleDrag(2) = ') + '.*' + re.escape('it must be a finite number > 0')):
            integrator.setParticleDrag(2, drag)
    for other in (mm.XmlSerializer.deserialize(mm.XmlSerializer.serialize(integrator)), copy.copy(integrator), pickle.loads(pickle.dumps(integrator))):
        assert [other.getParticleDrag(i) for i in range(3)] == [integrator.getParticleDrag(i) for i in range(3)]
    system, positions = trappedSystem()
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName('Reference'))
    with pytest.raises(openmmselm.SELMError, match=re.escape('particle index 2 is out of range; the System has 2 particles')):
        integrator.setParticleDrag(2, 1e3)
    # The probe: M F + F_i/drag_i, the slip of each particle's own drag on top of the flow.
    # A change takes effect at the next step, and so in the probe after it (here at the same positions).
    forces = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    probes = []
    for drag in (5e2, 2.5e2):
        integrator.setParticleDrag(0, drag)
        context.setPositions(positions)
        integrator.step(1)
        context.setPositions(positions)
        probes.append(integrator.computeSteadyVelocities(forces))
    one, two = probes
    assert two[0, 0] - one[0, 0] == pytest.approx(1 / 2.5e2 - 1 / 5e2, rel=1e-12)
    assert np.allclose(two[1], one[1], rtol=0, atol=1e-18)
