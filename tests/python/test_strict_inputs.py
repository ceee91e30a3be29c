"""Strict inputs: whole-number grids, grids that fit in memory, spacings the solvers can use, finite fluids and forces,
a grid that stays fixed once a Context exists, and the XML runner's files and options read as strictly as the
integrator's own XML proxy reads its numbers. Each refusal names the parameter, the value and what is allowed."""
import os
import re
import subprocess
import sys

import numpy as np
import openmm as mm
import pytest

import openmmselm
from conftest import trappedSystem, waterIntegrator
from openmmselm.tools import run as runner
from openmmselm.tools.xmlinput import InputError, NUMBER, VERSIONS, readXml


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
    # Finite, but its kinetic energy and its projection overflow: the bound is sqrt(DBL_MAX / (faces max(1, rho h^3))).
    bound = np.sqrt(np.finfo(float).max / ((8 * 8 * 6 * 2 + 8 * 8 * 5) * 602.2))
    u, v, w = (a.copy() for a in before)
    w[7, 0, 4] = 1e308
    with pytest.raises(openmmselm.SELMError, match=r'setFluidVelocity: w is too large at face 284 = \[7, 0, 4\] \(i, j, k\): 1e\+308 nm/ps; '
                       r'on this grid every fluid velocity must lie in \[-%s, %s\] nm/ps' % ((re.escape('%g' % bound),) * 2)):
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


# The XML runner (python3 -m openmmselm.tools.run): its three files and its options. OpenMM 7.7 reads the files'
# numbers leniently (mass="abc" as 0, 1e-400 as 0, 0x10 as 16, an index 1.5 as 1, a flag "true" as 0); the runner
# refuses them before a Context exists, naming the file, the element and the attribute.

@pytest.fixture(scope='module')
def scene(tmp_path_factory):
    """system.xml (two trapped beads and a periodic bond), selm.xml, langevin.xml and state.xml (positions,
    velocities, a parameter, a time) in a folder; returns {name: path}."""
    folder = tmp_path_factory.mktemp('scene')
    system, positions = trappedSystem()
    bond = mm.HarmonicBondForce()
    bond.addBond(0, 1, 2.5, 10.0)
    bond.setUsesPeriodicBoundaryConditions(True)
    system.addForce(bond)
    integrator = waterIntegrator()
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName('Reference'))
    context.setPositions(positions)
    context.setVelocities([mm.Vec3(0.25, -0.5, 0.125), mm.Vec3(-0.75, 1.5, 0.0625)])
    context.setTime(1.25)
    state = context.getState(getPositions=True, getVelocities=True, getParameters=True)
    objects = {'system': system, 'selm': integrator, 'state': state, 'langevin': mm.LangevinIntegrator(298.15, 1.0, 0.01)}
    paths = {}
    for name, obj in objects.items():
        paths[name] = str(folder / (name + '.xml'))
        with open(paths[name], 'w') as f:
            f.write(mm.XmlSerializer.serialize(obj))
    return paths


def _edited(scene, name, old, new, tmp_path):
    """A copy of the scene's file with the first occurrence of old replaced by new; returns the scene with it."""
    with open(scene[name]) as f:
        text = f.read()
    assert old in text, (name, old)
    path = tmp_path / (name + '_edited.xml')
    path.write_text(text.replace(old, new, 1))
    return dict(scene, **{name: str(path)})


def _run(scene, *options, integrator='selm'):
    return runner.main([scene['system'], scene[integrator], scene['state'], '--platform', 'Reference'] + list(options))


NOT_DECIMAL = r'is not a decimal number \(an optional sign, digits with an optional point, an optional exponent: 300, -0\.5, 3e2\)'
OUT_OF_RANGE = r'is not a number in the range of a double \(0, or a magnitude from 2\.2250738585072014e-308 to 1\.7976931348623157e\+308\)'
INTEGER = r': write the value it is to have \(an integer where OpenMM expects one, 0 or 1 for a flag\)'

# (file, text replaced, replacement, the refusal after "FILE: "). Today's OpenMM reads each of these as another number.
BAD_FILES = [
    ('system', 'mass="2000"', 'mass="abc"', r'System/Particles/Particle\[0\]: mass="abc" ' + NOT_DECIMAL + '; a mass must be >= 0 Da'),
    ('system', 'mass="2000"', 'mass="0x10"', r'System/Particles/Particle\[0\]: mass="0x10" ' + NOT_DECIMAL),
    ('system', 'mass="2000"', 'mass="1e-400"', r'System/Particles/Particle\[0\]: mass="1e-400" ' + OUT_OF_RANGE),
    ('system', 'mass="2000"', 'mass="4.9e-324"', r'System/Particles/Particle\[0\]: mass="4.9e-324" ' + OUT_OF_RANGE),
    ('system', 'mass="2000"', 'mass="Infinity"', r'System/Particles/Particle\[0\]: mass="Infinity" ' + NOT_DECIMAL),
    ('system', 'mass="2000"', 'mass="nan"', r'System/Particles/Particle\[0\]: mass="nan" ' + NOT_DECIMAL),
    ('system', 'mass="2000"', 'mass=" 2000"', r'System/Particles/Particle\[0\]: mass=" 2000" ' + NOT_DECIMAL),
    ('system', 'mass="2000"', 'mass="2000kg"', r'System/Particles/Particle\[0\]: mass="2000kg" ' + NOT_DECIMAL),
    ('system', 'mass="2000"', 'mass="-1"', r'System/Particles/Particle\[0\]: mass="-1" is not allowed: a mass must be >= 0 Da \(0 holds the particle fixed\)'),
    ('system', '<A x="8"', '<A x="0"', r"System/PeriodicBoxVectors/A: x=\"0\" is not allowed: a box vector's diagonal component must be > 0 nm"),
    ('system', '<B x="0"', '<B x="-0x0"', r'System/PeriodicBoxVectors/B: x="-0x0" ' + NOT_DECIMAL ),
    ('system', '<A x="8"', '<A x="8e999"', r'System/PeriodicBoxVectors/A: x="8e999" ' + OUT_OF_RANGE),
    ('system', 'k="10"', 'k="abc"', r'System/Forces/Force\[1\]\(HarmonicBondForce\)/Bonds/Bond\[0\]: k="abc" ' + NOT_DECIMAL + '; OpenMM would read it as 0'),
    ('system', 'd="2.5"', 'd="2.5e-400"', r'System/Forces/Force\[1\]\(HarmonicBondForce\)/Bonds/Bond\[0\]: d="2.5e-400" ' + OUT_OF_RANGE),
    ('system', 'p2="1"', 'p2="1.5"', r'System/Forces/Force\[1\]\(HarmonicBondForce\)/Bonds/Bond\[0\]: p2="1.5" is read by OpenMM as 1' + INTEGER),
    ('system', 'p2="1"', 'p2="1e1"', r'System/Forces/Force\[1\]\(HarmonicBondForce\)/Bonds/Bond\[0\]: p2="1e1" is read by OpenMM as 1' + INTEGER),
    ('system', 'index="1"', 'index="99999999999"', r'System/Forces/Force\[0\]\(CustomExternalForce\)/Particles/Particle\[1\]: index="99999999999" '
                                                   r'is read by OpenMM as 2147483647'),
    ('system', 'usesPeriodic="1"', 'usesPeriodic="true"', r'System/Forces/Force\[1\]\(HarmonicBondForce\): usesPeriodic="true" ' + NOT_DECIMAL + '; OpenMM would read it as 0'),
    ('system', 'usesPeriodic="1"', 'usesPeriodic="2"', r'System/Forces/Force\[1\]\(HarmonicBondForce\): usesPeriodic="2" is read by OpenMM as 1' + INTEGER),
    ('system', 'forceGroup="0"', 'forceGroup="0.5"', r'System/Forces/Force\[0\]\(CustomExternalForce\): forceGroup="0.5" is read by OpenMM as 0'),
    ('system', 'param1="3.1"', 'param1="3,1"', r'System/Forces/Force\[0\]\(CustomExternalForce\)/Particles/Particle\[0\]: param1="3,1" ' + NOT_DECIMAL + '; OpenMM would read it as 3'),
    ('system', 'default="300"', 'default="3e2x"', r'System/Forces/Force\[0\]\(CustomExternalForce\)/GlobalParameters/Parameter: default="3e2x" ' + NOT_DECIMAL),
    ('state', 'x="3.1"', 'x="abc"', r'State/Positions/Position\[0\]: x="abc" ' + NOT_DECIMAL + '; OpenMM would read it as 0'),
    ('state', 'y="-.5"', 'y="-0x1"', r'State/Velocities/Velocity\[0\]: y="-0x1" ' + NOT_DECIMAL),
    ('state', 'z=".0625"', 'z="6.25e-330"', r'State/Velocities/Velocity\[1\]: z="6.25e-330" ' + OUT_OF_RANGE),
    ('state', 'time="1.25"', 'time="1.25e-400"', r'State: time="1.25e-400" ' + OUT_OF_RANGE),
    ('state', 'K="300"', 'K="NaN"', r'State/Parameters: K="NaN" ' + NOT_DECIMAL),
    ('state', 'z="6"', 'z="-6"', r"State/PeriodicBoxVectors/C: z=\"-6\" is not allowed: a box vector's diagonal component must be > 0 nm"),
    ('selm', 'temperature="298.15"', 'temperature="1e-400"', r'Integrator\(SELMChannelIntegrator\): temperature="1e-400" ' + OUT_OF_RANGE),
    ('selm', 'temperature="298.15"', 'temperature="0x10"', r'Integrator\(SELMChannelIntegrator\): temperature="0x10" ' + NOT_DECIMAL),
    ('selm', 'stepSize=".5"', 'stepSize="0"', r'Integrator\(SELMChannelIntegrator\): stepSize="0" is not allowed: the step size must be > 0 ps'),
    # The integrator's own proxy reads these (refused in the same words, by the C++ reader).
    ('selm', 'drag="20000"', 'drag="0x10"', r'OpenMM cannot read the Integrator: SELMChannelIntegrator: the XML attribute drag="0x10" ' + NOT_DECIMAL),
    ('selm', 'drag="20000"', 'drag="2e-310"', r'OpenMM cannot read the Integrator: SELMChannelIntegrator: the XML attribute drag="2e-310" ' + OUT_OF_RANGE),
    ('langevin', 'friction="1"', 'friction="abc"', r'Integrator\(LangevinIntegrator\): friction="abc" ' + NOT_DECIMAL + '; the friction must be >= 0 /ps'),
    ('langevin', 'randomSeed="0"', 'randomSeed="1.5"', r'Integrator\(LangevinIntegrator\): randomSeed="1.5" is read by OpenMM as 1' + INTEGER),
]


@pytest.mark.parametrize('name,old,new,message', BAD_FILES, ids=['%s %s' % (b[0], b[2]) for b in BAD_FILES])
def test_the_runner_refuses_a_number_openmm_would_misread_naming_the_file_element_and_attribute(scene, tmp_path, name, old, new, message):
    edited = _edited(scene, name, old, new, tmp_path)
    integrator = 'langevin' if name == 'langevin' else 'selm'
    with pytest.raises(InputError, match='^' + re.escape(edited[name]) + ': ' + message):
        _run(edited, '--steps', '2', integrator=integrator)


BAD_KINDS = [  # (the file given in the place of another, its place, what it holds)
    ('state', 'system', r'holds an OpenMM State where an OpenMM System is expected'),
    ('system', 'selm', r'holds an OpenMM System where an OpenMM Integrator is expected'),
    ('selm', 'state', r'holds an OpenMM Integrator\(SELMChannelIntegrator\) where an OpenMM State is expected'),
]


@pytest.mark.parametrize('given,place,message', BAD_KINDS)
def test_the_runner_refuses_a_file_of_the_wrong_kind_naming_it(scene, given, place, message):
    with pytest.raises(InputError, match='^' + re.escape(scene[given]) + ' ' + message):
        _run(dict(scene, **{place: scene[given]}), '--steps', '2')


def test_the_runner_refuses_a_file_that_is_not_openmms_and_a_state_of_another_system(scene, tmp_path):
    with pytest.raises(InputError, match=re.escape(str(tmp_path / 'missing.xml')) + ' cannot be read: No such file or directory'):
        _run(dict(scene, system=str(tmp_path / 'missing.xml')), '--steps', '2')
    other = tmp_path / 'forcefield.xml'
    other.write_text('<ForceField><AtomTypes/></ForceField>\n')
    with pytest.raises(InputError, match=re.escape(str(other)) + r' holds the root element <ForceField> where an OpenMM State is expected'):
        _run(dict(scene, state=str(other)), '--steps', '2')
    with open(scene['state']) as f:
        text = f.read()
    one = tmp_path / 'one.xml'
    one.write_text(re.sub(r'\s*<Velocity x="-.75"[^>]*>', '', re.sub(r'\s*<Position x="5"[^>]*>', '', text)))
    with pytest.raises(InputError, match=re.escape(str(one)) + ' holds 1 positions; the System of ' + re.escape(scene['system']) + ' has 2 particles'):
        _run(dict(scene, state=str(one)), '--steps', '2')


BAD_OPTIONS = [  # (options, the refusal)
    (['--steps', '0'], r'--steps 0 is not allowed: it must be a whole number >= 1'),
    (['--steps', '-5'], r'--steps -5 is not allowed: it must be a whole number >= 1'),
    (['--steps', '2', '--equilibrate', '-1'], r'--equilibrate -1 is not allowed: it must be a whole number >= 0'),
    (['--steps', '2', '--report-interval', '0'], r'--report-interval 0 is not allowed: it must be a whole number >= 1'),
    (['--steps', '2', '--dcd', 'x.dcd', '--dcd-interval', '0'], r'--dcd-interval 0 is not allowed: it must be a whole number >= 1'),
    (['--steps', '2', '--checkpoint', 'x.chk', '--checkpoint-interval', '-3'], r'--checkpoint-interval -3 is not allowed: it must be a whole number >= 1'),
    (['--steps', '2', '--record', 'x', '--record-interval', '0'], r'--record-interval 0 is not allowed: it must be a whole number >= 1'),
    (['--steps', '2', '--record', 'x', '--record-chunk', '0'], r'--record-chunk 0 is not allowed: it must be a whole number >= 1'),
    (['--steps', '2', '--record', 'x', '--fluid-interval', '-1'], r'--fluid-interval -1 is not allowed: it must be a whole number >= 0'),
    (['--steps', '2', '--record', 'x', '--record-lag', '-2'], r'--record-lag -2 is not allowed: it must be a whole number >= 0'),
    (['--steps', '2', '--stop-check', '0'], r'--stop-check 0 is not allowed: it must be a whole number >= 1'),
    (['--steps', '2', '--threads', '0'], r'--threads 0 is not allowed: it must be a whole number >= 1'),
    (['--steps', '2', '--seed', str(2**31)], r'--seed 2147483648 is not allowed: it must be a whole number from -2147483648 to 2147483647'),
    (['--steps', '2', '--set', 'K=abc'], r"--set K=abc: 'abc' " + NOT_DECIMAL),
    (['--steps', '2', '--set', 'K=0x10'], r"--set K=0x10: '0x10' " + NOT_DECIMAL),
    (['--steps', '2', '--set', 'K=1e-400'], r"--set K=1e-400: '1e-400' " + OUT_OF_RANGE),
    (['--steps', '2', '--set', 'noSuchParameter=1'], r"--set: the System has no global parameter 'noSuchParameter' \(it has \['K'\]\)"),
    (['--steps', '2', '--resume'], r'--resume continues a recording: it needs --record PREFIX'),
    (['--steps', '2', '--platform', 'NoSuchPlatform'], r'--platform NoSuchPlatform is not an OpenMM platform here \(there are Reference, CPU'),
]


@pytest.mark.parametrize('options,message', BAD_OPTIONS, ids=[' '.join(b[0][2:] or b[0]) for b in BAD_OPTIONS])
def test_the_runner_refuses_an_option_out_of_its_range_naming_it(scene, tmp_path, options, message):
    with pytest.raises(InputError, match='^' + message):
        _run(scene, *[str(tmp_path / o) if o in ('x.dcd', 'x.chk', 'x') else o for o in options])


def test_the_command_exits_with_status_2_and_one_line_for_refused_input(scene, tmp_path):
    edited = _edited(scene, 'system', 'mass="2000"', 'mass="abc"', tmp_path)
    for files, options, line in [(edited, ['--steps', '2'], re.escape(edited['system']) + r': System/Particles/Particle\[0\]: mass="abc" ' + NOT_DECIMAL),
                                 (scene, ['--steps', '-5'], r'--steps -5 is not allowed: it must be a whole number >= 1')]:
        result = subprocess.run([sys.executable, '-m', 'openmmselm.tools.run', files['system'], files['selm'], files['state'], '--platform',
                                 'Reference'] + options, capture_output=True, text=True, timeout=120)
        assert result.returncode == 2, result
        assert re.fullmatch('openmmselm.tools.run: error: ' + line + r'; a mass must be >= 0 Da \(0 holds the particle fixed\)\n'
                            if 'mass' in line else 'openmmselm.tools.run: error: ' + line + '\n', result.stderr), result.stderr
        assert result.stdout == ''


def test_the_runner_runs_the_files_it_accepts_with_every_number_as_written(scene):
    simulation = _run(scene, '--steps', '2', '--report-interval', '1000')
    assert simulation.currentStep == 2
    assert simulation.system.getParticleMass(0) == 2000.0 * mm.unit.dalton
    assert simulation.integrator.getTemperature() == 298.15 * mm.unit.kelvin


def _everyForceSystem():
    """A System with one of each of OpenMM's standard Forces, most options away from their defaults."""
    import math
    s = mm.System()
    s.setDefaultPeriodicBoxVectors(mm.Vec3(3, 0, 0), mm.Vec3(0.5, 3, 0), mm.Vec3(-0.4, 0.3, 3))
    for i in range(6):
        s.addParticle(12.0 + i / 7)
    s.addParticle(0.0)
    s.addConstraint(0, 1, 0.15)
    f = mm.HarmonicBondForce()
    f.addBond(0, 1, 0.1, 1e3)
    f.setUsesPeriodicBoundaryConditions(True)
    s.addForce(f)
    f = mm.HarmonicAngleForce()
    f.addAngle(0, 1, 2, 1.9, 300)
    s.addForce(f)
    f = mm.PeriodicTorsionForce()
    f.addTorsion(0, 1, 2, 3, 3, math.pi / 3, 2.5)
    s.addForce(f)
    f = mm.RBTorsionForce()
    f.addTorsion(0, 1, 2, 3, 1, -2, 3, -4, 5, -6)
    s.addForce(f)
    f = mm.CMAPTorsionForce()
    f.addMap(4, [0.1 * i for i in range(16)])
    f.addTorsion(0, 0, 1, 2, 3, 1, 2, 3, 4)
    s.addForce(f)
    f = mm.NonbondedForce()
    f.setNonbondedMethod(mm.NonbondedForce.PME)
    f.setCutoffDistance(1.2)
    f.setEwaldErrorTolerance(1e-4)
    f.setUseSwitchingFunction(True)
    f.setSwitchingDistance(1.0)
    f.setPMEParameters(3.1, 16, 18, 20)
    for i in range(7):
        f.addParticle(0.1 * (-1) ** i, 0.3, 0.5)
    f.addException(0, 1, 0.01, 0.2, 0.1)
    f.addGlobalParameter('lam', 0.5)
    f.addParticleParameterOffset('lam', 0, 0.1, 0.0, 0.0)
    f.setReciprocalSpaceForceGroup(2)
    s.addForce(f)
    f = mm.CustomNonbondedForce('a*r+t(r)')
    f.addGlobalParameter('a', 1.5)
    f.addPerParticleParameter('q')
    f.addTabulatedFunction('t', mm.Continuous1DFunction([0.0, 1.0, 0.5, 0.25], 0.0, 2.0))
    for i in range(7):
        f.addParticle([0.1 * i])
    f.addExclusion(0, 1)
    f.addInteractionGroup([0, 1], [2, 3])
    f.setNonbondedMethod(f.CutoffPeriodic)
    f.setCutoffDistance(1.1)
    f.setUseLongRangeCorrection(True)
    s.addForce(f)
    f = mm.CustomBondForce('k*(r-r0)^2')
    f.addPerBondParameter('k')
    f.addPerBondParameter('r0')
    f.addBond(2, 3, [1e2, 0.12])
    s.addForce(f)
    f = mm.CustomCompoundBondForce(2, 'distance(p1,p2)*g')
    f.addGlobalParameter('g', -3e-7)
    f.addBond([0, 4], [])
    s.addForce(f)
    f = mm.CustomCentroidBondForce(2, 'distance(g1,g2)')
    f.addGroup([0, 1])
    f.addGroup([2, 3], [0.5, 2.0])
    f.addBond([0, 1], [])
    s.addForce(f)
    f = mm.CustomTorsionForce('theta')
    f.addTorsion(0, 1, 2, 3, [])
    s.addForce(f)
    f = mm.CustomExternalForce('x*e')
    f.addPerParticleParameter('e')
    f.addParticle(5, [2.5e-3])
    s.addForce(f)
    f = mm.GBSAOBCForce()
    for i in range(7):
        f.addParticle(0.1, 0.15, 0.8)
    s.addForce(f)
    f = mm.CustomGBForce()
    f.addPerParticleParameter('q')
    f.addComputedValue('B', '1/r', mm.CustomGBForce.ParticlePair)
    f.addEnergyTerm('q*B', mm.CustomGBForce.SingleParticle)
    for i in range(7):
        f.addParticle([0.3])
    s.addForce(f)
    f = mm.CustomHbondForce('r')
    f.addDonor(0, 1, -1, [])
    f.addAcceptor(2, -1, -1, [])
    s.addForce(f)
    f = mm.CustomManyParticleForce(3, 'distance(p1,p2)')
    for i in range(7):
        f.addParticle([], 0)
    s.addForce(f)
    s.addForce(mm.RMSDForce([mm.Vec3(i, 0, 0) for i in range(7)], [0, 1, 2]))
    s.addForce(mm.CMMotionRemover(7))
    s.addForce(mm.MonteCarloBarostat(1.0, 300.0, 25))
    s.addForce(mm.AndersenThermostat(300.0, 1.0))
    return s


def _integrators():
    custom = mm.CustomIntegrator(0.001)
    custom.addGlobalVariable('g', 2.5)
    custom.addPerDofVariable('p', 0.0)
    custom.addComputePerDof('v', 'v+dt*f/m')
    custom.addUpdateContextState()
    custom.addComputeGlobal('g', '0')   # a computation that reads as a number: a string all the same
    return [mm.LangevinIntegrator(300, 1.0, 0.002), mm.LangevinMiddleIntegrator(310, 0.5, 0.004), mm.VerletIntegrator(0.001),
            mm.BrownianIntegrator(300, 91.0, 0.002), mm.VariableLangevinIntegrator(300, 1.0, 1e-4), mm.VariableVerletIntegrator(1e-3),
            custom, mm.NoseHooverIntegrator(300, 1.0, 0.002, 3, 3, 3), waterIntegrator()]


def test_every_number_of_every_standard_force_and_integrator_is_read_strictly_and_nothing_else_is_refused(tmp_path):
    """Each object's XML is accepted and read back as written; each attribute written as a number (but the versions),
    replaced by garbage and by a hexadecimal or an underflowing number (in turn), is refused naming that attribute, or, where the
    integrator's own proxy reads it, with the proxy's message (which names it) after the file's name."""
    path = tmp_path / 'object.xml'
    counts, refusedByOpenMM = {}, {}
    for obj in [_everyForceSystem()] + _integrators():
        text = mm.XmlSerializer.serialize(obj)
        path.write_text(text)
        assert mm.XmlSerializer.serialize(readXml(str(path))) == text
        # computationExpression="0" reads as a number, but is an expression: OpenMM writes back whatever it holds.
        numbers = [m for m in re.finditer(r' (\w+)="([^"]*)"', text)
                   if NUMBER.fullmatch(m.group(2)) and m.group(1) not in VERSIONS + ('computationExpression',)]
        for i, m in enumerate(numbers):
            for bad in ('abc', ('0x10', '1e-400')[i % 2]):
                path.write_text(text[:m.start(2)] + bad + text[m.end(2):])
                with pytest.raises(InputError) as refusal:
                    readXml(str(path))
                message = str(refusal.value)
                if re.match('%s: OpenMM cannot read the (System|Integrator): ' % re.escape(str(path)), message):
                    refusedByOpenMM[type(obj).__name__, m.group(1), bad] = message.split(': ', 2)[-1]
                else:
                    assert re.fullmatch(r'%s: \S+: %s="%s" is .*' % (re.escape(str(path)), m.group(1), bad), message), message
        counts[type(obj).__name__] = len(numbers)
    print(counts)
    assert counts['System'] > 250 and counts['SELMChannelIntegrator'] == 20 and counts['CustomIntegrator'] == 10
    # Only the integrator's own proxy refuses before the runner's check, in words that name the attribute (the numbers
    # other proxies check as they read them are read strictly first: xmlinput.KNOWN); stepSize, temperature and
    # constraintTolerance are read first too.
    assert {(kind, name) for kind, name, _ in refusedByOpenMM} == {('SELMChannelIntegrator', name) for name in (
        'deterministicTransforms', 'drag', 'exchangeTolerance', 'fluidDensity', 'fluidViscosity', 'gridSpacing', 'integrationForceGroups',
        'nx', 'ny', 'nz', 'randomSeed', 'fluidBodyForceX', 'fluidBodyForceY', 'lowerWallVelocityX', 'lowerWallVelocityY', 'upperWallVelocityX',
        'upperWallVelocityY')}
    for (_, name, bad), message in refusedByOpenMM.items():
        assert message.startswith('SELMChannelIntegrator: the XML attribute %s="%s" is not ' % (name, bad)), message


def test_a_version_one_integrator_file_is_read(tmp_path):
    # version is the proxy's own: OpenMM writes back version 3 for a version-1 file.
    text = mm.XmlSerializer.serialize(waterIntegrator())
    text = re.sub(r' (fluidBodyForce|lowerWallVelocity|upperWallVelocity)[XY]="0"', '', text)
    text = text.replace(' fluidStepOverlap="auto"', '').replace(' deterministicTransforms="0"', '').replace('version="3"', 'version="1"')
    path = tmp_path / 'old.xml'
    path.write_text(text)
    assert readXml(str(path), 'Integrator').getFluidStepOverlap() == 'auto'


@pytest.mark.parametrize('members,message', [
    (('3', '1'), None), (('1', '1'), None),   # OpenMM sorts a set and drops repeats: read as written
    (('2', '2.5'), r'Set2/Particle\[1\]: index="2.5" is not read by OpenMM as written: it reads 2 for the index of these <Particle>'),
    (('3', '1.5'), r'Set2/Particle\[1\]: index="1.5" is not read by OpenMM as written: it reads 1, 3 for the index of these <Particle>'),
    (('1.5', '3'), r'Set2/Particle\[0\]: index="1.5" is read by OpenMM as 1: write the value it is to have'),
])
def test_a_set_of_particles_is_read_as_written_whatever_order_openmm_keeps_it_in(tmp_path, members, message):
    system = mm.System()
    for i in range(4):
        system.addParticle(1.0)
    force = mm.CustomNonbondedForce('r')
    for i in range(4):
        force.addParticle([])
    force.addInteractionGroup([0], [1, 2])
    system.addForce(force)
    text = mm.XmlSerializer.serialize(system)
    set2 = '<Set2>\n\t\t\t\t\t\t<Particle index="1"/>\n\t\t\t\t\t\t<Particle index="2"/>'
    assert set2 in text
    path = tmp_path / 'system.xml'
    path.write_text(text.replace(set2, '<Set2><Particle index="%s"/><Particle index="%s"/>' % members))
    if message is None:
        readXml(str(path), 'System')
    else:
        with pytest.raises(InputError, match=re.escape(str(path)) + r': System/Forces/Force\[0\]\(CustomNonbondedForce\)/InteractionGroups/'
                                             r'InteractionGroup\[0\]/' + message):
            readXml(str(path), 'System')
