"""The OpenCL kernel from Python: a script only selects the platform, in any Precision, or none (OpenMM then picks
OpenCL, in its default Precision, single); every scheme runs there; the harmonic-trap demo and the Sec. 5.5 quick run
on OpenCL. Skipped where OpenMM has no OpenCL platform."""
import csv
import io
import os
import subprocess
import sys

import numpy as np
import openmm as mm
import openmm.app as app
import openmm.unit as unit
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


EXAMPLES = os.path.join(os.path.dirname(__file__), '..', '..', 'examples')


def simulate(platformName, temperature, steps=50, precision='double', schemes=None):
    system, positions = trappedSystem(centres=CENTRES)
    integrator = waterIntegrator(temperature=temperature)
    for setter, name in (schemes or {}).items():
        getattr(integrator, setter)(name)
    integrator.setRandomNumberSeed(7)
    integrator.setExchangeTolerance(1e-12)
    properties = {'Precision': precision} if platformName == 'OpenCL' else {}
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


@pytest.mark.parametrize('schemes', [
    {'setFluidScheme': 'steady-stokes', 'setKernel': 'peskin6'},
    {'setExchangeScheme': 'backward-euler', 'setKernel': 'peskin3', 'setThermalForcing': 'stochastic-stress'},
], ids=['steady-stokes', 'backward-euler'])
def test_every_scheme_runs_on_opencl_and_follows_reference(schemes):
    """Nothing is refused on OpenCL: the schemes beyond the defaults run there too (tests/opencl has every one)."""
    reference, opencl = simulate('Reference', 298.15, schemes=schemes), simulate('OpenCL', 298.15, schemes=schemes)
    for a, b in zip(opencl, reference):
        assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(b))


@pytest.mark.parametrize('precision', ['mixed', 'single'])
def test_mixed_and_single_precision_follow_the_reference_trajectory_to_single_precision(precision):
    """OpenMM's positions and velocities in float (posq plus its correction in mixed); the SELM step in double:
    deterministic trajectories agree with Reference to 1e-4 relative."""
    reference, opencl = simulate('Reference', 0.0), simulate('OpenCL', 0.0, precision=precision)
    for a, b in zip(opencl, reference):
        assert np.max(np.abs(a - b)) <= 1e-4 * np.max(np.abs(b))


def test_a_context_made_without_a_platform_runs_on_opencl_in_single_precision():
    """With the plugin's OpenCL kernel installed OpenMM picks OpenCL (its fastest platform here) in its default
    Precision, single: the script runs and follows Reference to single precision."""
    system, positions = trappedSystem(centres=CENTRES)
    integrator = waterIntegrator(temperature=0.0)
    integrator.setRandomNumberSeed(7)
    integrator.setExchangeTolerance(1e-12)
    context = mm.Context(system, integrator)
    assert context.getPlatform().getName() == 'OpenCL'
    assert context.getPlatform().getPropertyValue(context, 'Precision') == 'single'
    context.setPositions([p + mm.Vec3(0.1, -0.05, 0.05) for p in positions])
    integrator.step(50)
    x = context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    reference = simulate('Reference', 0.0)[0]
    assert np.max(np.abs(x - reference)) <= 1e-4 * np.max(np.abs(reference))


def runExample(script, *args):
    result = subprocess.run([sys.executable, os.path.join(EXAMPLES, script), *args], capture_output=True, text=True, env=os.environ)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return result.stdout + result.stderr


def trapNumbers(directory):
    with open(os.path.join(directory, 'harmonic_trap.csv')) as f:
        return {row['quantity']: row for row in csv.DictReader(f)}


def test_harmonic_trap_demo_on_opencl_samples_gibbs_boltzmann_and_follows_the_cpu_run(tmp_path):
    """The demo (Fig. 3; 30^3 grid, the paper's step, omega0 dt = 1.70) on OpenCL in OpenMM's default Precision
    (single). 300 steps: the position, kept-velocity and full-step-velocity standard deviations within 4 of their
    standard errors (the demo's 50 batch means) of the theory, and the standard errors as small as 300 steps give. 50 steps on OpenCL and on CPU
    with the same seed: the same random streams and OpenMM's initial velocities from the same seed give the same path,
    so the printed numbers agree to single precision's round-off grown over the steps. The
    paths part later (the step map at omega0 dt = 1.7 with the kernel moving 1.7 h a step amplifies round-off: even
    OpenCL in double and CPU differ by 1e-4 nm after 300 steps at the default exchange tolerance, single by 0.2 nm)."""
    out = runExample('harmonic_trap.py', '--steps', '300', '--equilibration', '10', '--platform', 'OpenCL', '--output', str(tmp_path / 'long'))
    assert 'position std' in out and 'velocity std' in out and 'explicit exchange is refused' in out and '300 steps on OpenCL' in out
    assert (tmp_path / 'long' / 'harmonic_trap.png').exists()
    numbers = trapNumbers(tmp_path / 'long')
    for quantity, largestError in (('position_std_nm', 0.05), ('velocity_std_nm_per_ps', 0.0006), ('full_step_velocity_std_nm_per_ps', 0.0004)):
        row = numbers[quantity]
        measured, error, theory = float(row['measured']), float(row['standard_error']), float(row['theory'])
        assert error < largestError, quantity
        assert abs(measured - theory) < 4 * error, quantity
    short = ['--steps', '50', '--equilibration', '1']
    runExample('harmonic_trap.py', *short, '--platform', 'OpenCL', '--output', str(tmp_path / 'opencl'))
    runExample('harmonic_trap.py', *short, '--platform', 'CPU', '--output', str(tmp_path / 'cpu'))
    opencl, cpu = trapNumbers(tmp_path / 'opencl'), trapNumbers(tmp_path / 'cpu')
    for quantity in ('position_std_nm', 'velocity_std_nm_per_ps', 'full_step_velocity_std_nm_per_ps'):
        measured, reference = float(opencl[quantity]['measured']), float(cpu[quantity]['measured'])
        print(quantity, measured, reference, abs(measured / reference - 1))
        assert measured == pytest.approx(reference, rel=1e-4), quantity
        assert opencl[quantity]['theory'] == cpu[quantity]['theory']


def test_rods_quick_run_on_opencl_writes_scenes_runs_and_report(tmp_path):
    """Sec. 5.5's quick version (examples/rods_channel.py --quick) with every run on OpenCL, in OpenMM's default
    Precision (single), with test_rods.py's few steps: the scenes, eight recordings and the report, and the runs
    really on OpenCL; the recorded beads stay between the walls and their trimers' bonds near rest length."""
    from openmmselm.paper import rods
    from openmmselm.tools.recorder import loadTrajectory
    out = runExample('rods_channel.py', '--quick', '--platform', 'OpenCL', '--steps', '300', '--equilibrate', '20',
                     '--output', str(tmp_path))
    assert out.count('platform OpenCL (Precision single)') == 8
    for density in ('dilute', 'dense'):
        assert sorted(os.listdir(tmp_path / 'scenes' / density)) == sorted(rods.SCENE_FILES)
    assert len([f for f in os.listdir(tmp_path / 'runs') if f.endswith('_00000.npz')]) == 8
    assert (tmp_path / 'report' / 'report.html').exists()
    for label in ('dense-selm-driven', 'dense-selm-equilibrium', 'dense-langevin-equilibrium'):
        t = loadTrajectory(str(tmp_path / 'runs' / label))
        X = t['positions']
        # A frame every 10 of the 300 steps (an equilibrium run drops a last frame whose lagged partner never came).
        assert X.shape[0] in (29, 30) and X.shape[1:] == (600, 3) and np.all(np.isfinite(X))
        assert 0.0 < X[..., 2].min() and X[..., 2].max() < 12.0
        # End-middle bonds (rest length 1 nm, K = 24 000 kJ/mol/nm^2: thermal spread 0.01 nm).
        bond = np.linalg.norm(X[:, 1::3] - X[:, 0::3], axis=-1)
        assert np.abs(bond - 1.0).max() < 0.1
