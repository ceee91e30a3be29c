"""The rod scene of Sec. 5.5 (openmmselm.paper.rods), its runner and recorder, and the physics of Figs. 12-16 on
CI-size runs (openmmselm.paper.rodreport).

Two small scenes run through `python3 -m openmmselm.tools.run` (in-process), both in a 24 x 24 x 12 nm channel:
  driven       200 trimers, the dense suspension's number density (1050 / 36 000 nm^3), field on (F = kT/nm);
               2000 + 3000 steps SELM and Langevin, frames every 10 steps, fluid layers every 5 steps.
  equilibrium  40 trimers (volume fraction 0.009: dilute), fieldForce = 0; 8000 steps SELM and Langevin,
               frames every 10 steps with partners 5 steps later, fluid layers every 5 steps.
All seeds are fixed. Statistical tolerances are 4 standard errors or more; each test says where its errors
come from. The whole module takes two to three minutes on two (shared) cores, most of it the four CI runs and
the example's quick version.
"""
import os

import numpy as np
import openmm as mm
import openmm.unit as unit
import pytest

import openmmselm
from openmmselm.paper import rodreport, rods
from openmmselm.tools import run as runner
from openmmselm.tools.recorder import TrajectoryRecorder, loadTrajectory

from conftest import CI_GRID, DRIVEN_TRIMERS, EQUILIBRIUM_TRIMERS

KT = rods.KT_298


def cpu():
    return mm.Platform.getPlatformByName('CPU')


def groupEnergy(context, group):
    return context.getState(getEnergy=True, groups={group}).getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole)


def groupForces(context, group):
    return context.getState(getForces=True, groups={group}).getForces(asNumpy=True).value_in_unit(
        unit.kilojoule_per_mole / unit.nanometer)


def verletContext(system, positions, platform='Reference'):
    context = mm.Context(system, mm.VerletIntegrator(0.1), mm.Platform.getPlatformByName(platform))
    context.setPositions(positions)
    return context


def minimumImage(d, params):
    lx, ly, _ = params.channelSize
    d = np.array(d, dtype=float)
    d[..., 0] -= lx * np.round(d[..., 0] / lx)
    d[..., 1] -= ly * np.round(d[..., 1] / ly)
    return d


# ----------------------------------------------------------------------------------------------
# The scenes
# ----------------------------------------------------------------------------------------------

@pytest.fixture(scope='module')
def diluteScene():
    return rods.buildRodScene(rods.diluteParameters())


@pytest.fixture(scope='module')
def denseScene():
    return rods.buildRodScene(rods.denseParameters())


def test_scenes_are_the_paper_channel_with_table_2_trimers(diluteScene, denseScene):
    for scene, n in ((diluteScene, 100), (denseScene, 1050)):
        params, system = scene.params, scene.system
        assert params.channelSize == (60.0, 30.0, 20.0)
        assert scene.trimers.shape == (n, 3) and system.getNumParticles() == 3 * n
        np.testing.assert_array_equal(scene.trimers, np.arange(3 * n).reshape(n, 3))
        box = [v.value_in_unit(unit.nanometer) for v in system.getDefaultPeriodicBoxVectors()]
        # Exactly the grid in x and y; taller than the channel by more than the WCA cutoff in z.
        assert box[0][0] == 60.0 and box[1][1] == 30.0 and box[2][2] == 22.0
        assert box[2][2] - 20.0 > params.wcaCutoff
        assert all(system.getParticleMass(i).value_in_unit(unit.dalton) == 19200.0 for i in range(0, 3 * n, 97))
        bonds = rods._forceNamed(system, 'TrimerBonds')
        assert bonds.getNumBonds() == 3 * n
        _, _, length, k = bonds.getBondParameters(2)
        assert length.value_in_unit(unit.nanometer) == 2.0 and k.value_in_unit(k.unit) == 6000.0
        _, _, length, k = bonds.getBondParameters(0)
        assert length.value_in_unit(unit.nanometer) == 1.0 and k.value_in_unit(k.unit) == 24000.0
        selm = scene.selm
        assert tuple(selm.getGridSize()) == (60, 30, 20)
        assert selm.getStepSize().value_in_unit(unit.picosecond) == 0.1
        assert selm.getDrag().value_in_unit(unit.dalton / unit.picosecond) == pytest.approx(6 * np.pi * 602.2 * 5.0)
        assert selm.getFluidDensity().value_in_unit(unit.dalton / unit.nanometer ** 3) == 602.2
        assert selm.getFluidViscosity().value_in_unit(unit.dalton / (unit.nanometer * unit.picosecond)) == 602.2
        # gamma = 1/(m M0) with the probe's M0 = 8.78e-5 ps/Da.
        gamma = scene.langevin.getFriction().value_in_unit(unit.picosecond ** -1)
        assert gamma == pytest.approx(1 / (19200 * 8.78e-5), rel=3e-3)
        assert scene.langevin.getStepSize().value_in_unit(unit.picosecond) == 0.1
        assert [f.getForceGroup() for f in system.getForces()] == [0, 1, 2, 3]


def test_placement_has_no_overlaps_and_starts_at_zero_steric_energy(denseScene):
    scene = denseScene
    params, X = scene.params, scene.positions
    # Every bead at least 2^(1/6) sigma from every bead of another trimer (minimum image in x, y) ...
    owner = np.repeat(np.arange(len(scene.trimers)), 3)
    closest = np.inf
    for i in range(len(X)):
        d = np.linalg.norm(minimumImage(X[i + 1:] - X[i], params), axis=1)
        other = owner[i + 1:] != owner[i]
        if other.any():
            closest = min(closest, d[other].min())
    assert closest >= params.wcaCutoff
    # ... and at least 2^(1/6) sigma_w from both walls.
    assert X[:, 2].min() >= params.wallCutoff and X[:, 2].max() <= 20.0 - params.wallCutoff
    context = verletContext(scene.system, X, 'CPU')
    assert groupEnergy(context, 1) == 0.0 and groupEnergy(context, 2) == 0.0
    # Bonds at their rest lengths: zero up to round-off of K d^2 ~ 2e4 per bond.
    assert abs(groupEnergy(context, 0)) < 1e-9
    # Field energy -F sum x.
    assert groupEnergy(context, 3) == pytest.approx(-params.fieldForce * X[:, 0].sum(), rel=1e-9)


def test_wca_excludes_exactly_each_trimers_own_three_pairs(diluteScene):
    wca = rods._forceNamed(diluteScene.system, 'TrimerWCA')
    exclusions = {tuple(sorted(wca.getExclusionParticles(n))) for n in range(wca.getNumExclusions())}
    expected = {(int(a), int(b)) for t in diluteScene.trimers for a, b in ((t[0], t[1]), (t[1], t[2]), (t[0], t[2]))}
    assert exclusions == expected
    assert wca.getNonbondedMethod() == mm.CustomNonbondedForce.CutoffPeriodic
    assert wca.getCutoffDistance().value_in_unit(unit.nanometer) == pytest.approx(2 ** (1 / 6))
    assert not wca.getUseSwitchingFunction() and not wca.getUseLongRangeCorrection()


def test_wca_energy_between_trimers_matches_the_pair_sum_and_ignores_a_trimers_own_beads():
    params = rods.diluteParameters(gridSize=(12, 10, 8), numTrimers=3)
    # Trimer 0 across the periodic x boundary; trimer 1 close to it through the boundary; trimer 2 alone.
    centres = np.array([[0.2, 5.0, 4.0], [11.0, 5.6, 4.4], [6.0, 5.0, 4.0]])
    directions = np.array([[0.3, 1.0, 0.2], [1.0, 0.1, 0.0], [0.0, 0.0, 1.0]])
    system, trimers, X = rods.buildRodSystem(params, centres, directions)
    context = verletContext(system, X)
    owner = np.repeat(np.arange(3), 3)
    expected = 0.0
    for i in range(9):
        for j in range(i + 1, 9):
            if owner[i] != owner[j]:
                r = np.linalg.norm(minimumImage(X[j] - X[i], params))
                expected += float(rods.wcaEnergy(r, 1.0, KT))
    assert expected > 1.0      # the scene really has overlapping beads across the boundary
    assert groupEnergy(context, 1) == pytest.approx(expected, rel=1e-10)
    # A lone trimer: its own beads 1 nm apart would cost 2 kT (the WCA at r = sigma is epsilon) if not excluded.
    alone, _, Y = rods.buildRodSystem(params, centres[2:], directions[2:])
    assert groupEnergy(verletContext(alone, Y), 1) == 0.0


def test_wall_force_is_zero_in_the_middle_and_the_wca_of_the_nearer_wall_near_it():
    params = rods.diluteParameters(gridSize=(40, 40, 10), numTrimers=12)
    heights = np.array([0.6, 0.8, 1.0, 1.1, 1.2, 2.0, 5.0, 8.0, 8.8, 8.9, 9.2, 9.4])
    # Trimers lying flat (all three beads at one height), 3 nm apart in y so only the walls act on them.
    centres = np.column_stack([np.full(12, 20.0), 3.0 * np.arange(12) + 1.5, heights])
    system, _, X = rods.buildRodSystem(params, centres, np.tile([1.0, 0, 0], (12, 1)))
    z = X[:, 2]
    context = verletContext(system, X)
    forces = groupForces(context, rods.FORCE_GROUPS['ChannelWalls'])
    middle = (z >= params.wallCutoff) & (z <= 10.0 - params.wallCutoff)
    assert middle.sum() == 3 * 5
    assert np.all(forces[middle] == 0.0)
    assert np.all(forces[:, :2] == 0.0)
    assert groupEnergy(context, 2) == pytest.approx(rods.wallEnergy(z, params).sum(), rel=1e-12)
    # Near a wall: -dE/dz of the WCA at the distance from that wall, pushing the bead away from it.
    dz = 1e-6
    numeric = -(rods.wallEnergy(z + dz, params) - rods.wallEnergy(z - dz, params)) / (2 * dz)
    np.testing.assert_allclose(forces[:, 2], numeric, rtol=1e-6, atol=1e-6)
    assert np.all(forces[z < 1.0, 2] > 0) and np.all(forces[z > 9.0, 2] < 0)


def test_field_is_a_constant_force_along_x_on_every_bead_and_a_global_parameter(diluteScene):
    context = verletContext(diluteScene.system, diluteScene.positions, 'CPU')
    forces = groupForces(context, 3)
    np.testing.assert_allclose(forces, np.tile([KT, 0, 0], (len(forces), 1)), rtol=1e-12)
    context.setParameter('fieldForce', 0.0)
    assert np.all(groupForces(context, 3) == 0.0)


def test_xml_round_trip_gives_the_same_scene_and_energies(diluteScene, tmp_path):
    paths = rods.writeSceneXml(diluteScene, str(tmp_path))
    assert sorted(os.listdir(tmp_path)) == sorted(rods.SCENE_FILES)
    system, state = (runner.readXml(paths[n]) for n in ('system.xml', 'state.xml'))
    selm, langevin = runner.readXml(paths['selm.xml']), runner.readXml(paths['langevin.xml'])
    assert isinstance(selm, openmmselm.SELMChannelIntegrator) and isinstance(langevin, mm.LangevinIntegrator)
    assert tuple(selm.getGridSize()) == (60, 30, 20) and selm.getRandomNumberSeed() == diluteScene.params.integratorSeed
    assert langevin.getFriction() == diluteScene.langevin.getFriction()
    np.testing.assert_array_equal(rods.trimersFromSystem(system), diluteScene.trimers)
    assert rods.channelHeightFromSystem(system) == 20.0
    meta = rods.readSceneMetadata(str(tmp_path))
    np.testing.assert_array_equal(meta['trimers'], diluteScene.trimers)
    original = verletContext(diluteScene.system, diluteScene.positions, 'CPU')
    for integrator in (selm, langevin):
        context = mm.Context(system, integrator, cpu())
        context.setState(state)
        for group in range(4):
            assert groupEnergy(context, group) == pytest.approx(groupEnergy(original, group), rel=1e-12, abs=1e-9)
        np.testing.assert_array_equal(context.getState(getVelocities=True).getVelocities(asNumpy=True).value_in_unit(
            unit.nanometer / unit.picosecond), diluteScene.velocities)
        del context


def test_free_space_bead_mobility_from_the_probe_is_stokes_with_the_blob_radius():
    mobility, parallel, perpendicular, table = rods.freeSpaceBeadMobility(detail=True)
    # Parallel and perpendicular extrapolate to the same free-space value (within 0.3%), 8.78e-5 ps/Da.
    assert parallel == pytest.approx(perpendicular, rel=3e-3)
    assert mobility == pytest.approx(8.78e-5, rel=2e-3)
    # The walls slow the perpendicular motion more than the periodic images speed up the parallel one.
    assert table[32][1] < mobility < table[32][0] * 1.01
    radius = 1 / (6 * np.pi * 602.2 * (mobility - 1 / rods.TrimerParameters().drag))
    assert radius == pytest.approx(1.255, abs=0.02)


# ----------------------------------------------------------------------------------------------
# Runner and recorder
# ----------------------------------------------------------------------------------------------

@pytest.fixture(scope='module')
def tinySceneDir(tmp_path_factory):
    directory = str(tmp_path_factory.mktemp('tiny'))
    rods.writeSceneXml(rods.buildRodScene(rods.diluteParameters(gridSize=(8, 8, 6), numTrimers=3)), directory)
    return directory


@pytest.mark.parametrize('integrator', ['selm', 'langevin'])
def test_recorded_velocities_are_the_step_averaged_ones(tinySceneDir, tmp_path, integrator):
    d = tinySceneDir
    prefix = str(tmp_path / 'rec')
    runner.main([d + '/system.xml', '%s/%s.xml' % (d, integrator), d + '/state.xml', '--steps', '30', '--report-interval',
                 '100', '--record', prefix, '--record-interval', '1', '--record-chunk', '7', '--fluid-interval', '2'])
    tr = loadTrajectory(prefix)
    chunks = [f for f in os.listdir(tmp_path) if f.endswith('.npz') and f != 'rec_resume.npz']
    assert len(chunks) == 5                                                       # 30 frames in chunks of 7
    np.testing.assert_array_equal(tr['steps'], np.arange(1, 31))
    assert tr['positions'].shape == tr['velocities'].shape == (30, 9, 3)
    # SELM's getStepAveragedVelocities and LangevinIntegrator's State velocity are both (X^n - X^{n-1})/dt.
    np.testing.assert_allclose(tr['velocities'][1:], np.diff(tr['positions'], axis=0) / 0.1, rtol=1e-6, atol=1e-9)
    assert tr.meta['integrator'] == ('SELMChannelIntegrator' if integrator == 'selm' else 'LangevinIntegrator')
    if integrator == 'selm':
        np.testing.assert_array_equal(tr['fluid_steps'], np.arange(2, 31, 2))
        assert tr['fluid_ux'].shape == tr['fluid_uy'].shape == (15, 6)
    else:
        assert 'fluid_ux' not in tr


def test_runner_sets_parameters_seed_equilibration_and_lagged_frames(tinySceneDir, tmp_path):
    d = tinySceneDir
    prefix = str(tmp_path / 'lag')
    simulation = runner.main([d + '/system.xml', d + '/selm.xml', d + '/state.xml', '--steps', '40', '--equilibrate', '7',
                              '--set', 'fieldForce=0', '--seed', '99', '--report-interval', '100', '--record', prefix,
                              '--record-interval', '10', '--record-lag', '5', '--threads', '1'])
    assert simulation.context.getPlatform().getPropertyValue(simulation.context, 'Threads') == '1'
    assert simulation.context.getParameter('fieldForce') == 0.0
    assert simulation.integrator.getRandomNumberSeed() == 99
    tr = loadTrajectory(prefix)
    # Frames at multiples of 10 after step 7, each with its partner 5 steps later; the last (47 + ...) has none.
    np.testing.assert_array_equal(tr['steps'], [10, 20, 30, 40])
    np.testing.assert_array_equal(tr['lag_steps'], [15, 25, 35, 45])
    assert tr.meta['parameters']['fieldForce'] == 0.0 and tr.meta['equilibrate'] == 7
    with pytest.raises(ValueError):
        runner.main([d + '/system.xml', d + '/selm.xml', d + '/state.xml', '--steps', '1', '--set', 'noSuchParameter=1'])
    with pytest.raises(ValueError):
        TrajectoryRecorder(str(tmp_path / 'bad'), interval=5, lag=5)


class StopAtCheck:
    """A stop request that comes true at the n-th check of runner.stepUntil (a Ctrl-C between two blocks)."""

    def __init__(self, n):
        self.n = n

    @property
    def requested(self):
        self.n -= 1
        return self.n < 0


def _recordingArgs(d, integrator, prefix, steps, extra=(), platform='Reference'):
    return [d + '/system.xml', '%s/%s.xml' % (d, integrator), d + '/state.xml', '--steps', str(steps), '--platform',
            platform, '--equilibrate', '3', '--report-interval', '1000', '--record', prefix, '--record-interval', '10',
            '--record-lag', '5', '--record-chunk', '3', '--record-precision', 'single', '--stop-check', '7', '--seed', '11'] + list(extra)


def _assertSameRecording(a, b):
    assert sorted(a) == sorted(b)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


@pytest.mark.parametrize('integrator,platform', [('selm', 'Reference'), ('selm', 'CPU'), ('langevin', 'CPU')])
def test_stopped_and_resumed_recording_is_the_uninterrupted_one(tinySceneDir, tmp_path, integrator, platform):
    d = tinySceneDir
    fluid = (['--fluid-interval', '4'] if integrator == 'selm' else []) + ['--platform', platform]
    straight = str(tmp_path / 'straight')
    runner.main(_recordingArgs(d, integrator, straight, 120, fluid))
    # Checks come every 7 steps from step 3 (the end of equilibration, itself one check). Four checks pass and
    # the fifth stops: at step 24, with the frame of step 20 waiting for its partner at 25. Resumed, the run
    # stops again after four checks, at step 52, with the frame of 50 waiting; the resume points hold them.
    stopped = str(tmp_path / 'stopped')
    for resume, stopStep, waiting in ((False, 24, 20), (True, 52, 50)):
        simulation = runner.main(_recordingArgs(d, integrator, stopped, 120, fluid + (['--resume'] if resume else [])),
                                 stop=StopAtCheck(4))
        assert simulation.stopped and simulation.currentStep == stopStep
        with np.load(stopped + '_resume.npz') as point:
            np.testing.assert_array_equal(point['pending_steps'], [waiting])
            assert int(point['step']) == stopStep
    partial = loadTrajectory(stopped)
    assert partial['steps'][-1] <= simulation.currentStep and partial.meta['timedSteps'] > 0
    resumed = runner.main(_recordingArgs(d, integrator, stopped, 120, fluid + ['--resume']))
    assert not resumed.stopped and resumed.currentStep == 123
    a, b = loadTrajectory(straight), loadTrajectory(stopped)
    if integrator == 'selm':
        _assertSameRecording(a, b)
    else:
        # OpenMM 7.7's CPU LangevinIntegrator does not checkpoint its random streams (openmm/openmm#4716): the
        # continuation is another, equally valid, noise history. The recording is still complete and the same
        # until the first stop.
        for key in ('steps', 'lag_steps', 'times'):
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
        np.testing.assert_array_equal(a['positions'][:2], b['positions'][:2])
        assert not np.array_equal(a['positions'][-1], b['positions'][-1])
    np.testing.assert_array_equal(b['steps'], np.arange(10, 121, 10)[:-1])     # 120's partner (125) never came
    assert len(b.meta['resumedAtSteps']) == 2 and b.meta['firstStep'] == 3 and b.meta['steps'] == 120
    import types
    note, = rodreport._speedNote([types.SimpleNamespace(label='run', trajectory=b)])
    assert 'over 120 recorded steps in 3 sittings' in note, note


def test_resume_extends_a_finished_recording_and_refuses_other_settings(tinySceneDir, tmp_path):
    d = tinySceneDir
    straight, extended = str(tmp_path / 'straight'), str(tmp_path / 'extended')
    runner.main(_recordingArgs(d, 'selm', straight, 100))
    runner.main(_recordingArgs(d, 'selm', extended, 50))
    assert loadTrajectory(extended)['steps'][-1] == 40               # 50's partner comes after the end...
    runner.main(_recordingArgs(d, 'selm', extended, 100, ['--resume']))
    _assertSameRecording(loadTrajectory(straight), loadTrajectory(extended))   # ...and is recorded in the extension
    with pytest.raises(ValueError, match='interval'):
        runner.main(_recordingArgs(d, 'selm', extended, 100, ['--resume', '--record-interval', '20']))
    before = loadTrajectory(extended).meta
    with pytest.raises(ValueError, match='fieldForce'):
        runner.main(_recordingArgs(d, 'selm', extended, 100, ['--resume', '--set', 'fieldForce=0']))
    assert loadTrajectory(extended).meta == before                  # a refused resume is no sitting
    with pytest.raises(ValueError, match='--record'):
        runner.main([d + '/system.xml', d + '/selm.xml', d + '/state.xml', '--steps', '5', '--resume'])
    # No resume point: --resume starts afresh.
    fresh = str(tmp_path / 'fresh')
    runner.main(_recordingArgs(d, 'selm', fresh, 100, ['--resume']))
    _assertSameRecording(loadTrajectory(straight), loadTrajectory(fresh))


def test_sigterm_stops_the_command_and_resume_completes_the_uninterrupted_recording(tinySceneDir, tmp_path):
    import subprocess
    import sys
    import time
    d = tinySceneDir
    prefix = str(tmp_path / 'long')
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    process = subprocess.Popen([sys.executable, '-m', 'openmmselm.tools.run'] + _recordingArgs(d, 'selm', prefix, 10 ** 6),
                               env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not os.path.exists(prefix + '_resume.npz') and process.poll() is None and time.time() < deadline:
        time.sleep(0.2)
    process.terminate()
    _, err = process.communicate(timeout=120)
    assert process.returncode == 143, err                     # 128 + SIGTERM, like a process the signal ended
    assert 'add --resume' in err
    stoppedAt = loadTrajectory(prefix).meta['recordedThrough']
    with np.load(prefix + '_resume.npz') as point:
        assert int(point['step']) == stoppedAt
    # Wherever the signal fell, resuming to 40 steps beyond it gives the uninterrupted recording of that length.
    steps = stoppedAt - 3 + 40
    runner.main(_recordingArgs(d, 'selm', prefix, steps, ['--resume']))
    straight = str(tmp_path / 'straight')
    runner.main(_recordingArgs(d, 'selm', straight, steps))
    _assertSameRecording(loadTrajectory(straight), loadTrajectory(prefix))
    # Asking a finished recording for fewer steps than it holds is refused; for as many, nothing happens.
    with pytest.raises(ValueError, match='fewer'):
        runner.main(_recordingArgs(d, 'selm', prefix, steps - 10, ['--resume']))
    before = loadTrajectory(prefix).meta
    runner.main(_recordingArgs(d, 'selm', prefix, steps, ['--resume']))
    assert loadTrajectory(prefix).meta == before


def test_example_passes_a_ctrl_c_on_to_its_run_and_waits_for_the_clean_stop(tinySceneDir, tmp_path):
    import signal
    import subprocess
    import sys
    import time
    d = tinySceneDir
    prefix = str(tmp_path / 'child')
    examples = os.path.join(os.path.dirname(__file__), '..', '..', 'examples')
    script = ('import sys; sys.path.insert(0, %r); import rods_channel; '
              'sys.exit(rods_channel.runChild([sys.executable, "-m", "openmmselm.tools.run"] + %r, %r))'
              % (examples, _recordingArgs(d, 'selm', prefix, 10 ** 6), str(tmp_path)))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    parent = subprocess.Popen([sys.executable, '-c', script], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              text=True)
    deadline = time.time() + 120
    while not os.path.exists(prefix + '_resume.npz') and parent.poll() is None and time.time() < deadline:
        time.sleep(0.2)
    parent.send_signal(signal.SIGINT)          # to the script only: its run is in a session of its own
    _, err = parent.communicate(timeout=120)
    assert parent.returncode == 130, err
    meta = loadTrajectory(prefix).meta         # the run's clean stop wrote its timing and the step it reached
    with np.load(prefix + '_resume.npz') as point:
        assert meta['recordedThrough'] == int(point['step']) > 0


def test_equilibration_counts_from_the_states_step(tinySceneDir, tmp_path):
    d = tinySceneDir
    later = str(tmp_path / 'later.xml')
    runner.main([d + '/system.xml', d + '/selm.xml', d + '/state.xml', '--steps', '13', '--report-interval', '100',
                 '--final-state', later])
    prefix = str(tmp_path / 'rec')
    runner.main([d + '/system.xml', d + '/selm.xml', later, '--steps', '20', '--equilibrate', '7', '--report-interval',
                 '100', '--record', prefix, '--record-interval', '5'])
    tr = loadTrajectory(prefix)
    assert tr.meta['firstStep'] == 13 + 7
    np.testing.assert_array_equal(tr['steps'], [25, 30, 35, 40])


# ----------------------------------------------------------------------------------------------
# CI runs
# ----------------------------------------------------------------------------------------------

@pytest.fixture(scope='module')
def drivenRuns(ciDrivenRuns):
    """The CI driven runs (conftest.ciDrivenRuns: 200 trimers, the dense number density, 2000 + 3000 steps)."""
    return ciDrivenRuns


@pytest.fixture(scope='module')
def equilibriumRuns(ciEquilibriumRuns):
    """The CI equilibrium runs (conftest.ciEquilibriumRuns: 40 trimers, 8000 steps, lagged frames, fluid layers)."""
    return ciEquilibriumRuns


def _zeroTemperatureMomentumBalance(stepSize, spinUp=1000.0, window=300.0):
    """(wall shear force from end-of-step layer means, as rodreport.wallShearForce computes it, + momentum gain)
    / (N F) over a window of the CI driven scene at temperature 0, after spinUp ps."""
    params = rods.diluteParameters(gridSize=CI_GRID, numTrimers=DRIVEN_TRIMERS)
    scene = rods.buildRodScene(params)
    integrator = scene.selm
    integrator.setTemperature(0)
    integrator.setStepSize(stepSize)
    context = mm.Context(scene.system, integrator, mm.Platform.getPlatformByName('CPU'), {'Threads': '1'})
    context.setPositions(scene.positions)
    integrator.step(int(round(spinUp / stepSize)))
    mass = scene.system.getParticleMass(0).value_in_unit(unit.dalton)

    def momentum():
        u = integrator.getFluidVelocity()[0]
        v = context.getState(getVelocities=True).getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
        return params.fluidDensity * u.sum() + mass * v[:, 0].sum(), u.mean(axis=(0, 1))
    start, _ = momentum()
    wall = []
    for _ in range(int(window)):
        integrator.step(int(round(1.0 / stepSize)))
        end, layers = momentum()
        wall.append(params.fluidViscosity * 2.0 * (layers[0] + layers[-1]) * CI_GRID[0] * CI_GRID[1])
    total = scene.system.getNumParticles() * params.fieldForce
    return (np.mean(wall) + (end - start) / window) / total


def test_fig12_momentum_balance_closes_as_the_step_goes_to_zero():
    """The wall shear force is read from end-of-step layer means, but the Crank-Nicolson step's wall flux uses the
    mean of the post-exchange and the end-of-step fields, and the exchange has just put the beads' force into the
    wall layers: the estimate is low by O(nu dt/h^2 times the share of the force spread into the wall layers).
    At temperature 0 (deterministic, no error bar) the deficit is 0.64 % at dt = 0.1 ps and halves at 0.05 ps, and
    the Richardson extrapolation to dt = 0 closes the balance to 1e-4 (momentum is conserved exactly: the
    exchange moves one impulse both ways and the projection keeps the k = 0 mode)."""
    coarse, fine = _zeroTemperatureMomentumBalance(0.1), _zeroTemperatureMomentumBalance(0.05)
    assert 0.002 < 1 - coarse < 0.02 and 1 - fine == pytest.approx((1 - coarse) / 2, rel=0.05)
    assert 2 * fine - coarse == pytest.approx(1.0, abs=1e-4)


def test_fig12_langevin_profile_is_flat_and_drifts_at_the_free_bead_mobility(drivenRuns):
    run = drivenRuns['langevin']
    result = rodreport.velocityProfileAnalysis(run)
    # Curvature a of a z(Lz - z) + s within 4 of its errors (weighted fit; bin errors by batch means over 10
    # blocks of 30 ps, far longer than the 1.7 ps momentum relaxation).
    for which in ('beads', 'centres'):
        assert result[which][2].isFlat, result[which][1].summary()
    # Every Langevin bead drifts at F/(m gamma) = M0 F = 2.18e-4 nm/ps whatever its z; the batch-means error of
    # the mean over all beads is about 4e-5 nm/ps.
    drift, sem = result['meanDrift']
    expected = KT * rods.freeSpaceBeadMobility()
    assert abs(drift - expected) < 4 * sem, (drift, sem, expected)


def test_fig12_selm_profile_is_poiseuille_driven_by_the_beads_force(drivenRuns):
    run = drivenRuns['selm']
    result = rodreport.velocityProfileAnalysis(run)
    langevin = rodreport.velocityProfileAnalysis(drivenRuns['langevin'])
    for which in ('beads', 'centres'):
        profile, fit, flat = result[which]
        # Poiseuille curvature positive and significant: a/aErr was 12-24 in trial runs (errors as above).
        assert not flat.isFlat and fit.a > 4 * fit.aErr, fit.summary()
    # The beads ride the flow they drive: the channel-centre velocity is many times the drift M0 F = 2.2e-4 nm/ps
    # of a lone bead (about 6e-3 nm/ps: the fluid collects the force of all 600 beads), and the Langevin mean drift
    # is that of a lone bead.
    assert result['beads'][1].centreVelocity > 10 * KT * rods.freeSpaceBeadMobility()
    assert langevin['meanDrift'][0] < 2 * KT * rods.freeSpaceBeadMobility()
    # Momentum balance: what the field puts in, N F = 1487 kJ/mol/nm, leaves through the walls, mu (2/h)(U_0 +
    # U_last) Lx Ly, or accumulates as momentum of fluid and beads (rodreport.momentumBalance; exact to 0.3% at
    # temperature 0). Thermal noise only, mostly that of the layers next to the walls (std of the wall force 2.6e3
    # kJ/mol/nm, correlation time 0.5 ps): batch means over 10 blocks of 30 ps, 7-16% of N F in trial runs; over
    # 12 seeds of a smaller scene the spread of the estimate was 1.2 times the mean block error, hence 5 errors.
    balance, sem = result['momentumBalance']
    assert abs(balance - result['drivingForce']) < 5 * sem, (balance, sem, result['drivingForce'])
    assert sem < 0.25 * result['drivingForce']
    # After the spin-up the wall force alone carries it (its error alike).
    wall, sem = result['wallForce']
    assert abs(wall - result['drivingForce']) < 5 * sem, (wall, sem, result['drivingForce'])


def test_fig13_dilute_pair_angles_match_the_isotropic_sin_theta(equilibriumRuns):
    for run in equilibriumRuns.values():
        # All pairs of the 40 rods, pooled over frames, 9 bins, against (1/2) sin(theta). The error of a bin is
        # that of one frame of independent isotropic rods, sqrt(N p (1 - p)) for N = 780 pairs: pair indicators
        # of such rods are pairwise uncorrelated (checked over 300 random placements: the z-scores have standard
        # deviation 1.00 +- 0.05), and averaging correlated frames can only shrink the error.
        edges, counts, expected, z = rodreport.pairAngleZScores(run.axes, 9, frameStride=10)
        assert np.all(np.abs(z) < 4), z
        assert counts.sum() == pytest.approx(780)
        structure = rodreport.structureAnalysis(run)
        assert structure['angles'].density @ np.diff(structure['angles'].edges) == pytest.approx(1.0)
        assert structure['density'].density @ np.diff(structure['density'].edges) == pytest.approx(1.0)


def test_fig14_msds_grow_linearly_at_long_times(equilibriumRuns):
    results = {}
    for name, run in equilibriumRuns.items():
        result = rodreport.diffusionAnalysis(run, nSigma=4.0)
        # Early and late halves of the window [50, 200] ps have the same slope within 4 batch-means errors (10
        # blocks; the window starts far past the 1.7 ps Langevin momentum relaxation and the 15 ps slowest
        # viscous mode of the 12 nm channel).
        for key in ('msd_x', 'msd_z', 'msa'):
            assert result[key][2].isLinear, (name, key, result[key][2].summary())
            assert result[key][1].slope > 4 * result[key][1].slopeErr
        results[name] = result
    # Langevin rods diffuse along the channel at kT/(3 m gamma) = 7.26e-5 nm^2/ps (internal forces cancel and
    # walls push only along z; collisions are rare at this dilution); error from the 10 block fits, ~5e-6.
    D, err = results['langevin']['D_x']
    assert abs(D - KT / (3 * 19200 * rods.langevinFriction(rods.diluteParameters()))) < 4 * err, (D, err)
    # A SELM trimer's three blobs overlap, so it is more mobile than three independent beads (free-space probe:
    # 6.6e-5 against 2.9e-5 ps/Da): it diffuses faster along x than the Langevin trimer even in the 12 nm
    # channel (1.15e-4 +- 0.08e-4 against 0.80e-4 +- 0.05e-4 nm^2/ps); only the order is asserted.
    assert results['selm']['D_x'][0] > D


def test_fig15_fluid_layer_variance_is_equipartition_and_the_centre_decorrelates_slowest(equilibriumRuns):
    run = equilibriumRuns['selm']
    result = rodreport.fluidAutocorrelationAnalysis(run, nBlocks=20)
    acf, theory = result['acf'], result['equipartition']
    assert theory == pytest.approx(KT / (602.2 * 24 * 24), rel=1e-9)
    # C(0) of each layer's mean u_x: kT/(rho h^3 Nx Ny) = 7.15e-6 nm^2/ps^2 within 5 errors (20 blocks of 40 ps,
    # errors about 4% of C(0)); the mean over the 12 independent layers within 4 of its error.
    assert np.all(np.abs(acf.c0 - theory) < 5 * acf.c0Sem), (acf.c0, acf.c0Sem)
    assert abs(acf.c0.mean() - theory) < 4 * np.sqrt(np.sum(acf.c0Sem ** 2)) / len(acf.c0)
    assert np.all(np.abs(result['acf_y'].c0 - theory) < 5 * result['acf_y'].c0Sem)
    # The wall layers lose their momentum to the no-slip walls faster than the centre layers to their neighbours
    # (the discrete viscous exchange of a layer next to a wall is 3 nu/h^2 against 2 nu/h^2 inside): at
    # tau = 0.5 ps C(tau)/C(0) of the centre layers (5, 6) exceeds that of the wall layers (0, 11), here about
    # 0.44 against 0.26, by more than 4 errors (batch means over 10 blocks of 80 ps per layer; the layers are
    # independent modes, so their errors add in quadrature; about 0.03).
    acf = rodreport.fluidAutocorrelationAnalysis(run, nBlocks=10)['acf']
    lag = int(round(0.5 / (acf.lagTimes[1] - acf.lagTimes[0])))
    c, e = acf.normalised[lag], acf.sem[lag]
    difference = c[[5, 6]].mean() - c[[0, -1]].mean()
    error = np.sqrt(np.sum(e[[5, 6, 0, -1]] ** 2)) / 2
    assert difference > 4 * error, (c, e)


def test_fig16_langevin_displacements_of_distinct_rods_are_uncorrelated(equilibriumRuns):
    for name, run in equilibriumRuns.items():
        dc = rodreport.displacementCorrelationAnalysis(run, lagSteps=5, nSlabs=4, nBlocks=20)
        assert dc.lagTime == pytest.approx(0.5)
        np.testing.assert_allclose(dc.xx, dc.xx.T, rtol=1e-9, atol=1e-18)
        assert np.all(np.isfinite(dc.xx)) and np.all(dc.pairs > 0)
        if name == 'langevin':
            # Without hydrodynamics distinct dilute rods move independently: Phi_xx = 0 within 4 batch-means
            # errors (20 blocks) for every pair of slabs.
            i, j = np.triu_indices(4)
            assert np.all(np.abs(dc.xx[i, j]) < 4 * dc.sem[i, j, 0, 0]), dc.xx / dc.sem[:, :, 0, 0]


def test_fig16_at_the_papers_lag_only_the_self_plus_distinct_reading_has_a_signal_and_it_is_the_rods_own_msd(equilibriumRuns):
    """The two readings of Phi_xx(z0; z0) at 5 steps, SELM, 4 slabs, 20 time blocks. Exact: off the diagonal they are
    the same numbers, and on it the self plus distinct reading is the pair-weighted mean of the distinct one and each
    rod's own <dx^2> (round-off). Statistics (4 batch-means errors): distinct rods are uncorrelated in every slab; the
    self plus distinct reading is not zero in any slab, and it is its self part (the rods' own <dx^2>, weighted by
    their share of the slab's pairs: about <dx^2> over the slab's occupancy) in every slab."""
    run = equilibriumRuns['selm']
    distinct = rodreport.displacementCorrelationAnalysis(run, lagSteps=5, nSlabs=4, nBlocks=20)
    both = rodreport.displacementCorrelationAnalysis(run, lagSteps=5, nSlabs=4, nBlocks=20, includeSelf=True)
    k = np.arange(4)
    off = ~np.eye(4, dtype=bool)
    np.testing.assert_array_equal(both.xx[off], distinct.xx[off])
    np.testing.assert_array_equal(both.pairs[k, k], distinct.pairs[k, k] + distinct.rods)
    weighted = (distinct.xx[k, k] * distinct.pairs[k, k] + distinct.rods * distinct.selfMsd[:, 0, 0]) / both.pairs[k, k]
    np.testing.assert_allclose(both.xx[k, k], weighted, rtol=1e-12)
    assert np.all(np.abs(distinct.xx[k, k]) < 4 * distinct.sem[k, k, 0, 0]), distinct.xx[k, k] / distinct.sem[k, k, 0, 0]
    assert np.all(both.xx[k, k] > 4 * both.sem[k, k, 0, 0])
    selfPart = distinct.rods * distinct.selfMsd[:, 0, 0] / both.pairs[k, k]
    assert np.all(np.abs(both.xx[k, k] - selfPart) < 4 * both.sem[k, k, 0, 0])
    readings = rodreport.fig16Readings(run, lagSteps=5, nSlabs=4, nBlocks=20)
    assert readings['rodsPerOrigin'].sum() == pytest.approx(EQUILIBRIUM_TRIMERS, abs=0.5)
    np.testing.assert_allclose(readings['selfPlusDistinct'] * readings['scale'], both.xx[k, k], rtol=1e-12)


def test_fig16_at_frame_lags_langevin_rods_move_independently(equilibriumRuns):
    for name, run in equilibriumRuns.items():
        correlations = rodreport.frameLagCorrelations(run, lagFrames=(1, 5), nSlabs=4, nBlocks=20)
        assert sorted(correlations) == [10, 50]
        for lagSteps, dc in correlations.items():
            assert dc.lagTime == pytest.approx(0.1 * lagSteps)
            coefficient, sem = dc.xxCoefficient()
            assert np.all(np.isfinite(coefficient)) and np.all(sem > 0)
            # A rod's own <dx^2> over 1 and 5 ps: at least the ballistic start's, no more than a free bead's
            # diffusion plus its thermal velocity's ballistic share, kT/(3m) tau^2 + 2 kT M0 tau.
            kT_m = KT / (3 * run.scene['parameters']['trimer']['beadMass'])
            assert 0 < dc.msdX < kT_m * dc.lagTime ** 2 + 2 * KT * rods.freeSpaceBeadMobility() * dc.lagTime
            if name == 'langevin':
                # Distinct rods without hydrodynamics: coefficient 0 within 4 batch-means errors (20 blocks),
                # every pair of slabs.
                i, j = np.triu_indices(4)
                assert np.all(np.abs(coefficient[i, j]) < 4 * sem[i, j]), coefficient / sem


def test_fig16_pair_diffusion_lags_and_theory(equilibriumRuns):
    run = equilibriumRuns['langevin']
    # (1 + M_beads/M_fluid) H^2/(pi^2 nu): 120 beads of 19200 Da against 602.2 * 24 * 24 * 12 Da of water; the
    # lags are the whole frames (1 ps) just past 3 of it and three times that.
    relaxation = (1 + 120 * 19200.0 / (602.2 * 24 * 24 * 12)) * 12.0 ** 2 / np.pi ** 2
    lag1 = int(np.ceil(3 * relaxation / 1.0))
    assert rodreport.pairDiffusionLags(run) == (pytest.approx(relaxation, rel=1e-12), (lag1, 3 * lag1))
    # The CI runs (800 frames) are too short for time blocks of 5 such lags.
    with pytest.raises(ValueError, match='shorter than 5 times the lag'):
        rodreport.pairDiffusionAnalysis(run, nBlocks=2)


def test_report_page_has_every_figure_and_its_numbers_are_the_physics(drivenRuns, equilibriumRuns, tmp_path):
    """The report of the four CI runs: every figure's PNGs are on the page, and the numbers it prints say what the
    physics requires, each within 4 of its own batch-means error: Fig. 12, SELM's bead profile curved (Poiseuille,
    a/err > 4), its mean drift more than 10 times a lone bead's M0 F (the fluid collects all beads' force), the wall
    force carrying the field's N F; Langevin's profile flat and its drift M0 F; Fig. 13, pair angles isotropic
    (|z| < 4 in 9 bins) for both; Fig. 15, the layers' C(0) the fluid's equipartition kT/(rho h^3 Nx Ny) (the mean
    over the layers within 3%, the wall and centre layers within 4 errors) and the centre decorrelating more slowly
    than the wall layer; Fig. 16, Langevin's distinct rods uncorrelated. A model without the fluid's coupling fails
    the Fig. 12 SELM lines, one without walls the Poiseuille curvature."""
    runs = list(drivenRuns.values()) + list(equilibriumRuns.values())
    page, numbers = rodreport.buildRodReport(runs, str(tmp_path))
    html = open(page, encoding='utf-8').read()
    for figure in ('fig12', 'fig13', 'fig14', 'fig15', 'fig16'):
        assert numbers[figure], figure
        pngs = [f for f in os.listdir(tmp_path) if f.startswith(figure) and f.endswith('.png')]
        assert pngs and all(p in html for p in pngs), figure
    assert 'class="missing"' not in html
    assert set(numbers['fig16frames']) == {'dilute-selm-equilibrium', 'dilute-langevin-equilibrium'}
    selm, langevin = numbers['fig12']['ci-selm-driven'], numbers['fig12']['ci-langevin-driven']
    M0F = selm['M0 F (nm/ps)']
    assert selm['bead a/err'] > 4 and selm['mean drift (nm/ps)'][0] > 10 * M0F
    wall, wallSem = selm['wall force / N F']
    assert abs(wall - 1) < 4 * wallSem and wallSem < 0.25
    assert abs(langevin['bead a/err']) < 4
    drift, driftSem = langevin['mean drift (nm/ps)']
    assert abs(drift - M0F) < 4 * driftSem
    for label in ('dilute-selm-equilibrium', 'dilute-langevin-equilibrium'):
        assert numbers['fig13'][label]['pair-angle max |z| (9 bins)'] < 4
    fig15 = numbers['fig15']['dilute-selm-equilibrium']
    equipartition = fig15['kT/(rho h^3 Nx Ny) (nm^2/ps^2)']
    assert fig15['C(0) mean over layers'] == pytest.approx(equipartition, rel=0.03)
    for layer in ('wall', 'centre'):
        value, sem = fig15['C(0) %s layer' % layer]
        assert abs(value - equipartition) < 4 * sem
    assert fig15['tau_c centre layer (ps)'] > fig15['tau_c wall layer (ps)']
    for key, (value, sem) in ((k, v) for k, v in numbers['fig16']['dilute-langevin-equilibrium'].items() if k.startswith('Phi')):
        assert abs(value) < 4 * sem, key


def test_example_quick_version_runs_the_eight_runs_and_their_physics(tmp_path):
    """rods_channel.py --quick, 300 steps after 600: the scenes and the eight recordings and the report are written,
    and the runs carry the physics even this short: in the dense driven SELM run the beads drift with the flow
    they drive (spun up over 60 ps, past its 55 ps), faster than a lone bead's M0 F by more than 4 batch-means errors,
    while in both Langevin runs every bead drifts at M0 F (within 4 errors). (The dilute SELM run's collective flow,
    a fifth of the dense one's, is lost in 300 steps' thermal noise.) The printed full-run
    commands are eight, with the paper's 1e6 steps."""
    import subprocess
    import sys
    script = os.path.join(os.path.dirname(__file__), '..', '..', 'examples', 'rods_channel.py')
    result = subprocess.run([sys.executable, script, '--quick', '--steps', '300', '--equilibrate', '600', '--output',
                             str(tmp_path)], capture_output=True, text=True, env=os.environ)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    for density in ('dilute', 'dense'):
        assert sorted(os.listdir(tmp_path / 'scenes' / density)) == sorted(rods.SCENE_FILES)
    assert len([f for f in os.listdir(tmp_path / 'runs') if f.endswith('_00000.npz')]) == 8
    assert (tmp_path / 'report' / 'report.html').exists()
    M0F = KT * rods.freeSpaceBeadMobility()
    for density in ('dilute', 'dense'):
        drift = {}
        for integrator in ('selm', 'langevin'):
            label = '%s-%s-driven' % (density, integrator)
            run = rodreport.loadRun(label, str(tmp_path / 'runs' / label))
            drift[integrator] = rodreport.velocityProfileAnalysis(run)['meanDrift']
        (v, sem), (vl, seml) = drift['selm'], drift['langevin']
        print(density, 'SELM drift %.3g +- %.2g, Langevin %.3g +- %.2g, M0 F %.3g' % (v, sem, vl, seml, M0F))
        assert abs(vl - M0F) < 4 * seml, density
        if density == 'dense':
            assert v - M0F > 4 * sem, density
    # The documented full-run commands are printed, eight of them, and run from the output directory.
    dry = subprocess.run([sys.executable, script, '--dry-run', '--output', str(tmp_path / 'full')], capture_output=True,
                         text=True, env=os.environ)
    commands = [line for line in dry.stdout.splitlines() if line.startswith('python3 -m openmmselm.tools.run')]
    assert len(commands) == 8 and all('--steps 1000000' in c and c.endswith('--resume') for c in commands)
    assert sum('--set fieldForce=0' in c for c in commands) == 4


def test_rotational_diffusion_is_fitted_while_the_angles_are_small():
    """Axes diffusing on the sphere with D_r = 0.01/ps, followed until <theta^2> saturates (4 D_r tau reaches 50 at
    a quarter of the run): the fit over the last quarter of the lags would be meaningless; the small-angle window
    (<theta^2> <= 0.3 rad^2) gives D_r within 6% (the curve's own bend there costs about 4%, and 400 axes over
    5000 frames have a statistical error near 1%)."""
    from openmmselm.paper import analysis as A
    rng = np.random.default_rng(7)
    Dr, dt, frames, rods_ = 0.01, 1.0, 1000 * 5, 400
    u = np.empty((frames, rods_, 3))
    u[0] = rng.normal(size=(rods_, 3))
    u[0] /= np.linalg.norm(u[0], axis=1, keepdims=True)
    for t in range(1, frames):
        # A small isotropic rotation: add a tangent Gaussian step of variance 2 D_r dt per direction, renormalise.
        step = rng.normal(scale=np.sqrt(2 * Dr * dt / 10), size=(rods_, 3))
        v = u[t - 1]
        for _ in range(10):
            tangent = step - (step * v).sum(axis=1, keepdims=True) * v
            v = v + tangent
            v /= np.linalg.norm(v, axis=1, keepdims=True)
            step = rng.normal(scale=np.sqrt(2 * Dr * dt / 10), size=(rods_, 3))
        u[t] = v
    times = np.arange(frames) * dt
    curve = A.angularMsd(u, times, A.logSpacedLags(frames, 30))
    assert curve.mean.max() > 2.5                                   # saturated at the longest lags
    naive = A.rotationalDiffusionCoefficient(A.fitLinearGrowth(curve))[0]
    assert naive < 0.2 * Dr
    limit = rodreport.smallAngleLimit(curve)
    assert limit is not None
    fitted = A.rotationalDiffusionCoefficient(A.fitLinearGrowth(curve, tMax=limit))[0]
    print("D_r fitted %.5f, naive %.5f, window up to %.1f ps" % (fitted, naive, limit))
    assert fitted == pytest.approx(Dr, rel=0.06)


def test_the_runner_refuses_a_truncated_xml_file_naming_it(tmp_path):
    """OpenMM 7.7's XML reader reads past the end of a document cut inside a tag; the runner checks first."""
    integrator = openmmselm.SELMChannelIntegrator(0.1, 300.0, (8, 8, 6), 1.0, 602.2, 602.2, 1e4)
    text = mm.XmlSerializer.serialize(integrator)
    path = tmp_path / 'integrator.xml'
    path.write_text(text[:text.index('kernel=') + 5])
    with pytest.raises(ValueError, match=r'integrator.xml is not well-formed XML .* it may be truncated'):
        runner.readXml(str(path))
    path.write_text(text)
    assert isinstance(runner.readXml(str(path)), openmmselm.SELMChannelIntegrator)
