"""The settings advisor (openmmselm.advise, issue 26): its advice keeps the accuracy asked on the README's trap, the
Sec. 5.5 dilute and dense scenes and a shell sphere near a wall, at 10% and 1%; the integrator runs every advice;
the scenes it cannot model are refused with the reason; its rules' constants are the committed measurements.

Statistical checks size their samples so that the accuracy asked is at least 4 standard errors (batch means), and
say the standard error they reach."""
import csv
import math
import os
import subprocess
import sys

import numpy as np
import openmm as mm
import openmm.unit as unit
import pytest

import openmmselm
from openmmselm import _advisepilot as pilot
from openmmselm import _advisescene as scenes
from openmmselm import _adviserules as rules
from openmmselm.advise import AdviceRefused, adviseSettings
from openmmselm.paper import rods
from openmmselm.physics import models
from openmmselm.physics.constants import BOLTZMANN

ROOT = os.path.join(os.path.dirname(__file__), '..', '..')
RULES_CSV = os.path.join(ROOT, 'bench', 'results', 'advisor_rules.csv')
KT = BOLTZMANN * 298.15
PILOT = 1.0  # seconds a pilot may take in these tests


def advise(*args, **kwargs):
    """adviseSettings with short pilots on one thread."""
    return adviseSettings(*args, **dict(dict(pilotSeconds=PILOT, threads=1), **kwargs))


def readmeTrap():
    """The README quick start's scene: two beads of 2000 Da in traps of 1000 kJ/mol/nm^2, 16 x 16 x 12 nm."""
    centres = np.array([(5.0, 8.0, 6.0), (11.0, 8.0, 2.5)])
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(16, 0, 0), mm.Vec3(0, 16, 0), mm.Vec3(0, 0, 12))
    trap = mm.CustomExternalForce('0.5*K*((x-x0)^2+(y-y0)^2+(z-z0)^2)')
    trap.addGlobalParameter('K', 1000.0)
    for name in ('x0', 'y0', 'z0'):
        trap.addPerParticleParameter(name)
    for centre in centres:
        trap.addParticle(system.addParticle(2000.0), list(centre))
    system.addForce(trap)
    return system, centres


def rodScene(density):
    scene = rods.buildRodScene(rods.diluteParameters() if density == 'dilute' else rods.denseParameters())
    for force in scene.system.getForces():
        if force.getName() == 'DrivingField':
            force.setGlobalParameterDefaultValue(0, 0.0)
    return scene


def shellNearWall(level):
    """A shell sphere of radius 2 nm, its nodes 2 nm from the lower wall (centre at z = 4 nm), in a 9.6 nm cube."""
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(9.6, 0, 0), mm.Vec3(0, 9.6, 0), mm.Vec3(0, 0, 9.6))
    shell = models.addShell(system, (4.8, 4.8, 4.0), radius=2.0, level=level)
    return system, shell


def batchError(samples, batches=20):
    samples = np.asarray(samples)
    usable = len(samples) // batches * batches
    means = samples[:usable].reshape(batches, -1).mean(axis=1)
    return float(samples.mean()), float(means.std(ddof=1) / np.sqrt(batches))


def context(system, integrator, positions):
    c = mm.Context(system, integrator, mm.Platform.getPlatformByName('CPU'), {'Threads': '1'})
    c.setPositions(positions)
    return c


# --- the rules rest on the committed measurements -----------------------------------------------------------------

def committedRules():
    rows = list(csv.DictReader(open(RULES_CSV)))
    for r in rows:
        for key in ('x', 'value', 'se'):
            r[key] = float(r[key]) if r[key] not in ('',) else None
    return rows


def test_rule_constants_are_the_committed_measurements():
    rows = committedRules()

    def value(part, setting, quantity, x=None):
        found = [r for r in rows if r['part'] == part and r['setting'] == setting and r['quantity'] == quantity
                 and (x is None or math.isclose(r['x'], x))]
        assert len(found) == 1, (part, setting, quantity, x)
        return found[0]['value']
    for kernel in rules.KERNEL_RADIUS:
        assert rules.KERNEL_RADIUS[kernel] == pytest.approx(value('kernels', kernel, 'radius_over_h'), abs=1e-4)
        assert rules.KERNEL_VARIATION[kernel] == pytest.approx(value('kernels', kernel, 'variation'), rel=0.05)
    for kernel, table in rules.KERNEL_WALL_DIFFERENCE.items():
        measured = [value('walls', kernel, 'difference_from_peskin4', x) for x in rules.WALL_DISTANCES]
        assert np.allclose(table, measured, rtol=0.05, atol=2e-4), (kernel, measured)
    for kernel, table in rules.KERNEL_PAIR_DIFFERENCE.items():
        measured = [value('pairs', kernel, 'difference_from_peskin4', x) for x in rules.PAIR_DISTANCES]
        assert np.allclose(table, measured, rtol=0.05, atol=2e-4), (kernel, measured)
    assert rules.SHELL_BLUR == pytest.approx((value('shells', 'sphere r = 5 nm', 'blur_c0'), value('shells', 'sphere r = 5 nm', 'blur_c1')),
                                             abs=1e-4)
    assert rules.SHELL_GAP_FACTOR == pytest.approx(value('shells', 'slit', 'gap_factor'), abs=1e-3)
    # STEP_BIAS bounds what the steps measured at omega_max dt <= OMEGA_STEP (|error| + 2 SE).
    steps = [r for r in rows if r['part'] == 'steps' and 'steady' not in r['setting'] and r['x'] <= rules.OMEGA_STEP * 1.001]
    assert {r['setting'] for r in steps} == {'LangevinMiddleIntegrator', 'SELM crank-nicolson + midpoint'}
    assert max(abs(r['value']) + 2 * r['se'] for r in steps) <= rules.STEP_BIAS
    # steady-stokes: the configurational error is lambda_max dt / 2 within 2 SE or less (the rule bounds it).
    for r in (r for r in rows if r['part'] == 'steps' and 'steady' in r['setting']):
        assert r['value'] - 2 * r['se'] <= r['x'] / 2, r
    # The thermal forcing: spectral is the cheaper at every grid measured unless the rule says otherwise.
    forcing = {(r['setting'], r['x']): r['value'] for r in rows if r['part'] == 'forcing'}
    for (name, cells), ms in forcing.items():
        if name == 'spectral':
            cheaper = 'spectral' if ms <= forcing[('stochastic-stress', cells)] else 'stochastic-stress'
            assert rules.thermalForcing(int(cells)) == cheaper, (cells, ms)


def test_shell_blur_fit_is_the_committed_convergence_study():
    """The blur law refitted here from examples/results/convergence_h (as bench/advisor_rules.py 'shells' does)."""
    results = os.path.join(ROOT, 'examples', 'results')
    table = {(float(r['h']), int(r['level'])): float(r['a_T_faxen'])
             for r in csv.DictReader(open(os.path.join(results, 'convergence_h', 'convergence_h.csv'))) if r['part'] == 'sphere'}
    fig05 = [r for r in csv.DictReader(open(os.path.join(results, 'fig05_ellipsoid_mobility', 'fig05_ellipsoid_mobility.csv')))
             if float(r['p']) == 1.0][0]
    unbounded = (float(fig05['M_axial']) + float(fig05['M_transverse_y']) + float(fig05['M_transverse_z'])) / 3
    bias = table[(1.0, 4)] - 1 / (6 * np.pi * 602.2 * unbounded)
    h = np.array([1.0, 0.75, 0.5])
    delta = np.array([table[(1.0, 4)], table[(0.75, 4)], table[(0.5, 5)]]) - bias - 5.0
    c1, c0 = np.polyfit(h / 5.0, delta / h, 1)
    assert (c0, c1) == pytest.approx(rules.SHELL_BLUR, abs=1e-4)
    # The law through its two constants reproduces the three measured thicknesses to 1% of delta.
    assert np.allclose(rules.shellBlur(h, 5.0), delta, rtol=0.01)


# --- equilibrium: OpenMM's Langevin, checked against theory -------------------------------------------------------

def test_readme_trap_equilibrium_at_10_and_1_percent_is_langevin_and_samples_kT_over_K():
    system, centres = readmeTrap()
    advices = [advise(system, centres, 298.15, accuracy, 'equilibrium') for accuracy in (0.1, 0.01)]
    for advice in advices:
        assert isinstance(advice.integrator, mm.LangevinMiddleIntegrator)
        assert 'cost saved' in advice.report and 'SELMChannelIntegrator' in advice.report
        assert set(advice.settings) == {'setTemperature', 'setFriction', 'setStepSize', 'setRandomNumberSeed'}
        assert advice.costPerNanosecond > 0 and advice.expectedError['equilibrium'] <= advice.accuracy
    # omega_max = sqrt(K/m) = 0.707/ps: both ask for omega dt <= 1, the same step.
    assert advices[0].settings == advices[1].settings
    integrator = advices[1].integrator
    c = mm.Context(system, integrator, mm.Platform.getPlatformByName('Reference'))  # the cheapest getState for two beads
    c.setPositions(centres)
    c.setVelocitiesToTemperature(298.15, 1)
    integrator.step(200)
    samples = []
    for _ in range(100000):
        integrator.step(4)
        x = c.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        samples.append(((x - centres) ** 2).mean() * 1000.0 / KT - 1)
    error, se = batchError(samples)
    # 100 000 samples of the 6 coordinates, 4 steps (4 relaxation times 1/friction) apart: se about 0.2%.
    assert se < 0.0025 and abs(error) < 0.01, (error, se)


def equilibriumError(scene, integrator, equilibration, samples, stride):
    """The configurational temperature's error of a run of the integrator (TemperatureEstimate)."""
    c = context(scene.system, integrator, scene.positions)
    c.setVelocitiesToTemperature(298.15, 2)
    integrator.step(equilibration)
    probe = scenes.ForceProbe(scene.system)
    estimator = pilot.ConfigurationalTemperature(probe, np.arange(scene.system.getNumParticles()), seed=3)
    squares, laplacians = [], []
    for _ in range(samples):
        integrator.step(stride)
        a, b = estimator.sample(pilot.positionsOf(c))
        squares.append(a)
        laplacians.append(b)
    return pilot.TemperatureEstimate(squares, laplacians, KT, batches=20)


def test_dilute_rod_scene_equilibrium_at_10_and_1_percent_samples_the_configurational_temperature():
    """The dilute Sec. 5.5 scene live; the dense one (3150 beads) is measured by bench/advise_scenes.py, whose
    committed table test_committed_scene_table_keeps_the_accuracy_asked checks."""
    scene = rodScene('dilute')
    advices = [advise(scene.system, scene.positions, 298.15, accuracy, 'equilibrium', channelHeight=20.0)
               for accuracy in (0.1, 0.01)]
    for advice in advices:
        assert isinstance(advice.integrator, mm.LangevinMiddleIntegrator)
        assert 'static equilibrium averages do not depend on the hydrodynamics' in advice.report
    # The trimers' bonds set omega_max = sqrt(3 K_short/m) = 1.94/ps. At 10% the step is omega dt <= 0.97 (0.5 ps),
    # whose measured bound, 1.01%, is more than 1% allows: at 1% the O(dt^2) rule asks for 0.497 ps, 0.25 ps.
    assert advices[0].settings['setStepSize'] == pytest.approx(0.5)
    assert advices[1].settings['setStepSize'] == pytest.approx(0.25)
    integrator = advices[1].integrator
    estimate = equilibriumError(scene, integrator, equilibration=4000, samples=2500, stride=16)
    # 2500 samples of 300 beads, 4 ps apart after 1 ns: se about 0.19% (batch means of 20), under a quarter of 1%.
    assert estimate.standardError < 0.0025 and abs(estimate.error) < 0.01, (estimate.error, estimate.standardError)


# --- mobility: the shell sphere near a wall against a finer resolution --------------------------------------------

def test_shell_near_a_wall_mobility_at_1_percent_is_refused_naming_the_nodes():
    """At 1% the shell's blur asks for h <= 0.035 nm, finer than its nodes allow (h >= 0.18 nm): refused, without a
    pilot. bench/advise_scenes.py measures that the finest grid the nodes allow misses 1% against the level-6 shell
    at half its spacing, and the 10% advice's error against it (the committed table's rows, checked below)."""
    system, shell = shellNearWall(level=5)
    with pytest.raises(AdviceRefused, match='no grid models this scene to') as refusal:
        advise(system, shell.positions, 298.15, 0.01, 'mobility', drag=models.ShellParameters().drag)
    assert 'refine its nodes' in str(refusal.value)


SCENES_CSV = os.path.join(ROOT, 'bench', 'results', 'advise_scenes.csv')


def test_committed_scene_table_keeps_the_accuracy_asked():
    """bench/results/advise_scenes.csv (bench/advise_scenes.py): on the README's trap, the Sec. 5.5 dilute and dense
    scenes and the shell near a wall, at 10% and 1%, every measured error is within the accuracy asked (equilibrium:
    with the accuracy at least 4 standard errors), every advice was advised in under a minute and stepped by the
    integrator (its cost is a timing of the advice), and the 1% shell is refused with the reason, rightly: the
    finest grid its nodes allow misses the 1%."""
    rows = list(csv.DictReader(open(SCENES_CSV)))
    asked = {(r['scene'], r['quantity'], float(r['accuracy'])) for r in rows}
    for scene in ('README trap', 'Sec. 5.5 dilute', 'Sec. 5.5 dense'):
        for quantity in ('equilibrium', 'mobility'):
            assert {(scene, quantity, 0.1), (scene, quantity, 0.01)} <= asked, (scene, quantity)
    assert {('shell near a wall', 'mobility', 0.1), ('shell near a wall', 'mobility', 0.01), ('Sec. 5.5 dense', 'diffusion', 0.05)} <= asked
    measured = 0
    for r in rows:
        accuracy = float(r['accuracy'])
        assert float(r['seconds']) < 60, r
        if r['advice'].startswith('refused'):
            assert (r['scene'], r['quantity'], accuracy) == ('shell near a wall', 'mobility', 0.01), r
            assert 'refine its nodes' in r['advice'] and abs(float(r['measured'])) > accuracy, r
            continue
        assert float(r['cost']) > 0 and float(r['expected']) <= accuracy, r
        if r['measured'] not in ('', 'None'):
            measured += 1
            assert abs(float(r['measured'])) <= accuracy, r
            if r['quantity'] == 'equilibrium':
                assert 4 * float(r['measured_se']) <= accuracy, r
    assert measured == 14


def test_committed_diffusion_comparison_agrees_within_the_5_percent_asked():
    """examples/results/advised_rods_diffusion_medium (examples/advised_rods_diffusion.py --medium): the advice for
    the rods' diffusion at 5% against the paper's settings, both run 4 ns on the quick scene (the dense scene's
    density): D_x, D_z and D_r at 45 ps agree within 5% (standard errors of the ratio 2.2%, 1.4%, 1.1%: 10 blocks of
    400 ps); the advice is the paper's model at 5x the step. Its cost against the paper's settings, timed in turns:
    cost.csv there and, on the dense scene itself, examples/results/advised_rods_diffusion/cost.csv."""
    directory = os.path.join(ROOT, 'examples', 'results', 'advised_rods_diffusion_medium')
    rows = list(csv.DictReader(open(os.path.join(directory, 'comparison.csv'))))
    assert [r['coefficient'] for r in rows] == ['D_x', 'D_z', 'D_r']
    for r in rows:
        assert 40 <= float(r['lag_ps']) <= 60 and float(r['ratio_se']) < 0.025, r
        assert abs(float(r['ratio']) - 1) <= 0.05, r
    advice = open(os.path.join(directory, 'advice.txt')).read()
    assert 'step 0.5 ps' in advice and 'scheme crank-nicolson + midpoint' in advice and 'grid: peskin4 kernel, h = 1 nm' in advice


def test_committed_dense_scene_diffusion_agrees_with_the_paper_settings_run_within_the_5_percent_asked():
    """examples/results/advised_rods_diffusion (examples/advised_rods_diffusion.py, no options): the advice for the
    rods' diffusion at 5% on the dense Sec. 5.5 scene itself (1050 trimers, 60 x 30 x 20 nm), run as long as the
    paper-settings run committed in examples/results/rods_channel (100 ns, frames every 20 ps), both analysed alike.
    D_x, D_z and D_r at the lag nearest 2 ns (10 blocks of 7.5 ns of time origins) agree within 5%, with ratio SEs
    below 2% so that the comparison resolves the 5% (found 0.981 +- 0.014, 1.012 +- 0.009, 0.997 +- 0.005: the 5%
    bound lies 2.1, 4.1 and 10 SE from the ratios). The long-time
    fits (slopes over 6-25 ns, SE 6%, 2%, 0.5%: they understate the noise) agree within 4 SE. Its cost, in turns on
    one thread: more than 4x cheaper per simulated ns than the paper's settings in every block (found 5.2-5.4x)."""
    directory = os.path.join(ROOT, 'examples', 'results', 'advised_rods_diffusion')
    rows = list(csv.DictReader(open(os.path.join(directory, 'comparison.csv'))))
    assert [r['coefficient'] for r in rows] == ['D_x', 'D_z', 'D_r']
    for r in rows:
        assert 1500 <= float(r['lag_ps']) <= 2500, r
        ratio, se = float(r['ratio']), float(r['ratio_se'])
        assert abs(ratio - 1) <= 0.05 and se < 0.02, r
        assert abs(float(r['fit_ratio']) - 1) < 4 * float(r['fit_ratio_se']), r
    cost = {r['settings']: r for r in csv.DictReader(open(os.path.join(directory, 'cost.csv')))}
    assert float(cost['advice']['ratio_min']) > 4 and float(cost['advice']['step_ps']) == 0.5
    assert float(cost['paper']['step_ps']) == 0.1
    advice = open(os.path.join(directory, 'advice.txt')).read()
    assert 'step 0.5 ps' in advice and 'scheme crank-nicolson + midpoint' in advice and 'grid: peskin4 kernel, h = 1 nm' in advice


# --- the advice's settings, the command, refusals -----------------------------------------------------------------

def test_settings_rebuild_the_advised_integrator_and_flow_rests_on_the_mobility_rules():
    system, centres = readmeTrap()
    advice = advise(system, centres, 298.15, 0.1, 'flow', particleRadius=1.25)
    assert isinstance(advice.integrator, openmmselm.SELMChannelIntegrator)
    assert 'flow' in advice.expectedError and advice.expectedError['flow'] <= 0.1
    assert 'the flow rests on the mobility\'s resolution rules' in advice.report
    s = advice.settings
    rebuilt = openmmselm.SELMChannelIntegrator(s['setStepSize'], s['setTemperature'], s['setGridSize'], s['setGridSpacing'],
                                               s['setFluidDensity'], s['setFluidViscosity'], s['setDrag'])
    for name, value in s.items():
        if name not in ('setGridSize',):
            getattr(rebuilt, name)(value)
    rebuilt.setDeterministicTransforms(advice.integrator.getDeterministicTransforms())
    assert mm.XmlSerializer.serialize(rebuilt) == mm.XmlSerializer.serialize(advice.integrator)


def test_the_package_exports_the_advisor():
    assert openmmselm.adviseSettings is adviseSettings and openmmselm.AdviceRefused is AdviceRefused
    assert issubclass(AdviceRefused, openmmselm.SELMError)


def test_refusals_say_why():
    system, centres = readmeTrap()
    with pytest.raises(AdviceRefused, match='as wide as the channel'):
        advise(system, centres, 298.15, 0.1, 'mobility', particleRadius=6.0)
    with pytest.raises(AdviceRefused, match='give particleRadius'):
        advise(system, centres, 298.15, 0.1, 'mobility')
    with pytest.raises(AdviceRefused, match='temperature 0'):
        advise(system, centres, 0.0, 0.1, 'equilibrium')
    stiff = mm.XmlSerializer.clone(system)
    bond = mm.HarmonicBondForce()
    bond.addBond(0, 1, 6.95, 1e17)
    stiff.addForce(bond)
    with pytest.raises(AdviceRefused, match='no stable step resolves it'):
        advise(stiff, centres, 298.15, 0.1, 'equilibrium')
    for arguments, message in ((dict(accuracy=0.0), 'accuracy'), (dict(accuracy=2.0), 'accuracy'), (dict(quantity='speed'), 'quantity'),
                               (dict(particleRadius=-1.0), 'particleRadius'), (dict(temperature=-1.0), 'temperature'),
                               (dict(channelHeight=20.0), 'channelHeight')):
        arguments = dict(dict(temperature=298.15), **arguments)
        with pytest.raises(openmmselm.SELMError, match=message):
            advise(system, centres, pilotSeconds=PILOT, **arguments)


def test_command_writes_the_advised_integrator_and_refuses_with_status_3(tmp_path):
    system, centres = readmeTrap()
    context_ = mm.Context(system, mm.VerletIntegrator(0.001), mm.Platform.getPlatformByName('Reference'))
    context_.setPositions(centres)
    (tmp_path / 'system.xml').write_text(mm.XmlSerializer.serialize(system))
    (tmp_path / 'state.xml').write_text(mm.XmlSerializer.serialize(context_.getState(getPositions=True)))
    command = [sys.executable, '-m', 'openmmselm.advise', 'system.xml', 'state.xml', '--accuracy', '10%', '--quantity', 'mobility',
               '--particle-radius', '1.25', '--integrator-xml', 'advised.xml']
    # The child runs in tmp_path: it finds this package where this process found it.
    package = os.path.dirname(os.path.dirname(os.path.abspath(openmmselm.__file__)))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([package] + os.environ.get('PYTHONPATH', '').split(os.pathsep)))
    result = subprocess.run(command, capture_output=True, text=True, cwd=str(tmp_path), env=env)
    assert result.returncode == 0, result.stdout + result.stderr
    openmmselm.loadPlugins()  # the serialization proxy of SELMChannelIntegrator
    advised = mm.XmlSerializer.deserialize((tmp_path / 'advised.xml').read_text())
    assert isinstance(advised, openmmselm.SELMChannelIntegrator)
    api = advise(system, centres, 298.15, 0.1, 'mobility', particleRadius=1.25)
    # The grid and the kernel follow from the rules alone (the scheme from timings, here 4x apart): the same here.
    assert (advised.getKernel(), advised.getGridSpacing().value_in_unit(unit.nanometer), advised.getFluidScheme()) == \
        (api.settings['setKernel'], pytest.approx(api.settings['setGridSpacing']), api.settings['setFluidScheme'])
    assert 'grid: %s kernel, h = %.4g nm' % (api.settings['setKernel'], api.settings['setGridSpacing']) in result.stdout
    refused = subprocess.run(command[:-2] + ['--particle-radius', '7'], capture_output=True, text=True, cwd=str(tmp_path), env=env)
    assert refused.returncode == 3 and 'refused:' in refused.stderr and 'as wide as the channel' in refused.stderr


# --- the diffusion comparison's quick mode ------------------------------------------------------------------------

def test_quick_diffusion_comparison_steps_the_advice_and_the_paper_settings_alike(tmp_path):
    """examples/advised_rods_diffusion.py --quick: the quick dense scene (200 trimers, the dense scene's density)
    advised for the rods' diffusion at 5%, both the advice and the paper's settings run over 200 ps. The advice is
    the paper's model at 5x the step and a 2000x looser tolerance; D(12.5 ps) of the two runs agree within 4
    standard errors of their ratio (about 3% each here: a check of the machinery and of the short-time dynamics,
    not of the 5%, which needs the long run)."""
    example = os.path.join(ROOT, 'examples', 'advised_rods_diffusion.py')
    package = os.path.dirname(os.path.dirname(os.path.abspath(openmmselm.__file__)))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([package] + os.environ.get('PYTHONPATH', '').split(os.pathsep)))
    result = subprocess.run([sys.executable, example, '--quick', '--output', str(tmp_path)], capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stdout + result.stderr
    openmmselm.loadPlugins()
    advised = mm.XmlSerializer.deserialize((tmp_path / 'scenes' / 'dense' / 'advised.xml').read_text())
    paper = mm.XmlSerializer.deserialize((tmp_path / 'scenes' / 'dense' / 'selm.xml').read_text())
    assert (advised.getFluidScheme(), advised.getExchangeScheme(), advised.getKernel()) == ('crank-nicolson', 'midpoint', 'peskin4')
    assert advised.getGridSpacing().value_in_unit(unit.nanometer) == pytest.approx(1.0)
    assert advised.getStepSize().value_in_unit(unit.picosecond) == pytest.approx(5 * paper.getStepSize().value_in_unit(unit.picosecond))
    assert advised.getExchangeTolerance() == pytest.approx(0.05 / rules.TOLERANCE_FACTOR)
    rows = list(csv.DictReader(open(tmp_path / 'comparison.csv')))
    assert [r['coefficient'] for r in rows] == ['D_x', 'D_z', 'D_r']
    for r in rows:
        ratio, se = float(r['ratio']), float(r['ratio_se'])
        assert float(r['lag_ps']) == pytest.approx(12.5, abs=1.0) and 0 < se < 0.05, r
        assert abs(ratio - 1) <= 4 * se, r
    costs = list(csv.DictReader(open(tmp_path / 'cost.csv')))
    assert [c['settings'] for c in costs] == ['paper', 'advice'] and all(float(c['seconds_per_ns_median']) > 0 for c in costs)
