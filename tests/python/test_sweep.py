"""openmmselm.sweep on dask.distributed: a sweep gives the runner's recordings bit for bit, survives a killed
worker, reports failing runs and skips finished ones (loopback only, every wait bounded)."""
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

distributed = pytest.importorskip('distributed')

from openmmselm.paper import rods
from openmmselm.tools import run as runner
from openmmselm.tools.recorder import loadTrajectory
from openmmselm.sweep import Run, Sweep, grid, loadSpec, recordingHash, replicas

SEED_BASE = 11


@pytest.fixture(scope='module')
def scene(tmp_path_factory):
    directory = str(tmp_path_factory.mktemp('tiny'))
    rods.writeSceneXml(rods.buildRodScene(rods.diluteParameters(gridSize=(8, 8, 6), numTrimers=3)), directory)
    return directory


@pytest.fixture(scope='module')
def client():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  host='127.0.0.1') as cluster, distributed.Client(cluster) as c:
        yield c


def tinyRun(scene, steps=300, **fields):
    settings = dict(system=scene + '/system.xml', integrator=scene + '/selm.xml', state=scene + '/state.xml', steps=steps,
                    equilibrate=3, platform='Reference', record={'interval': 10, 'lag': 5, 'chunk': 3, 'fluidInterval': 5},
                    reportInterval=100000)
    settings.update(fields)
    return Run(**settings)


def assertSameRecording(a, b):
    assert sorted(a) == sorted(b)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def fourRuns(scene):
    """2 seeds x (driven, field off): four runs of 300 steps (29 frames: the 30th lacks its lagged partner), one of them
    built by a builder rather than read from XML."""
    runs = grid(replicas(tinyRun(scene), 2, firstSeed=SEED_BASE), **{'parameters.fieldForce': [2.479, 0.0]})
    built = runs[-1]
    built.system = built.integrator = built.state = None
    built.builder = 'openmmselm.paper.rods:sceneObjects'
    built.builderArgs = {'gridSize': [8, 8, 6], 'numTrimers': 3}
    return runs


def test_sweep_on_two_workers_gives_the_recordings_of_the_runs_one_by_one(scene, client, tmp_path):
    sweep = Sweep(fourRuns(scene), str(tmp_path / 'sweep'))
    table = sweep.run(client=client, poll=0.2)
    assert [row['status'] for row in table] == ['done'] * 4, [row['error'] for row in table]
    assert [(row['seed'], row['fieldForce']) for row in table] == [(11, 2.479), (11, 0.0), (12, 2.479), (12, 0.0)]
    # The built scene is the XML scene (the same parameters, placement seed and integrator).
    builtFolder = sweep.folder(sweep.runs[-1])
    for name in ('system.xml', 'state.xml'):
        with open(os.path.join(builtFolder, 'scene', name)) as a, open(os.path.join(scene, name)) as b:
            assert a.read() == b.read(), name
    hashes = set()
    for run, row in zip(sweep.runs, table):
        prefix = str(tmp_path / 'alone' / run.name)
        files = [os.path.join(sweep.folder(run), 'scene', n) for n in ('system.xml', 'integrator.xml', 'state.xml')] \
            if run.builder else (None, None, None)
        alone = runner.main(run.runnerArguments(prefix, *files))
        assert alone.currentStep == row['finalStep'] == 303
        assertSameRecording(loadTrajectory(row['recording']), loadTrajectory(prefix))
        assert row['recordingHash'] == recordingHash(prefix)
        assert row['frames'] == 29 and row['sittings'] == 1
        hashes.add(row['recordingHash'])
    assert len(hashes) == 4                                   # the seeds and the field make four different runs
    with open(tmp_path / 'sweep' / 'sweep.json') as f:
        assert [r['recordingHash'] for r in json.load(f)] == [r['recordingHash'] for r in table]
    with open(tmp_path / 'sweep' / 'sweep.csv') as f:
        header = f.readline().strip().split(',')
    assert header[:3] == ['seed', 'fieldForce', 'status'] and 'recordingHash' in header


def test_failing_runs_are_reported_and_the_others_finish(scene, client, tmp_path):
    runs = [tinyRun(scene, params={'case': 'good'}),
            tinyRun(scene, params={'case': 'unknown-parameter'}, parameters={'noSuchParameter': 1.0}),
            tinyRun(scene, params={'case': 'through-the-wall'}, integratorSettings={'stepSize': 50.0}),
            Run(params={'case': 'function-raises'}, function='openmmselm.paper.rods:sceneObjects', args={'density': 'sparse'})]
    table = Sweep(runs, str(tmp_path / 'sweep')).run(client=client, poll=0.2)
    status = {row['case']: (row['status'], row['error']) for row in table}
    assert status['good'] == ('done', '')
    assert status['unknown-parameter'][0] == 'failed' and 'noSuchParameter' in status['unknown-parameter'][1]
    assert status['through-the-wall'][0] == 'failed' and 'SELMError' in status['through-the-wall'][1] \
        and 'outside the channel' in status['through-the-wall'][1]
    assert status['function-raises'][0] == 'failed' and "'sparse'" in status['function-raises'][1]
    with open(os.path.join(table[2]['folder'], 'error.txt')) as f:
        assert 'Traceback' in f.read()
    with pytest.raises(ValueError, match='steps must be'):
        tinyRun(scene, steps=0).check()
    with pytest.raises(ValueError, match='same parameters'):
        Sweep([tinyRun(scene), tinyRun(scene)], str(tmp_path / 'twice'))


class StopAtCheck:
    """A stop request that comes true at the n-th check of the runner's step loop."""

    def __init__(self, n):
        self.n = n

    @property
    def requested(self):
        self.n -= 1
        return self.n < 0


def test_rerun_skips_finished_runs_and_resumes_unfinished_ones(scene, client, tmp_path):
    runs = replicas(tinyRun(scene), 2, firstSeed=SEED_BASE)
    sweep = Sweep(runs, str(tmp_path / 'sweep'))
    # Run 1 finished in an earlier sweep; run 2 was stopped halfway (its resume point at step 153).
    first = Sweep(runs[:1], sweep.output).run(client=client, poll=0.2)[0]
    stopped = runner.main(runs[1].runnerArguments(os.path.join(sweep.folder(runs[1]), 'recording')) + ['--stop-check', '50'],
                          stop=StopAtCheck(4))
    assert stopped.stopped and stopped.currentStep == 153
    finishedFiles = {n: os.path.getmtime(os.path.join(first['folder'], n)) for n in os.listdir(first['folder'])}
    table = sweep.run(client=client, poll=0.2)
    assert [row['status'] for row in table] == ['done', 'done']
    assert table[0]['skipped'] and not table[1]['skipped']
    assert table[0]['recordingHash'] == first['recordingHash']
    assert {n: os.path.getmtime(os.path.join(first['folder'], n)) for n in os.listdir(first['folder'])} == finishedFiles
    assert table[1]['sittings'] == 2                           # resumed, not started again
    alone = str(tmp_path / 'alone')
    runner.main(runs[1].runnerArguments(alone))
    assertSameRecording(loadTrajectory(table[1]['recording']), loadTrajectory(alone))
    # Changed settings are a different run: it is run again (resumed: a longer run extends the recording).
    longer = Sweep(replicas(tinyRun(scene, steps=400), 2, firstSeed=SEED_BASE), sweep.output).run(client=client, poll=0.2)
    assert [row['skipped'] for row in longer] == [False, False] and [row['frames'] for row in longer] == [39, 39]


def freePort():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def test_killed_worker_reschedules_its_run_which_resumes_to_the_uninterrupted_recording(scene, tmp_path):
    port = freePort()
    address = 'tcp://127.0.0.1:%d' % port
    env = dict(os.environ, OMP_NUM_THREADS='1')
    processes = []
    logs = open(tmp_path / 'dask.log', 'w')
    try:
        processes.append(subprocess.Popen([sys.executable, '-m', 'distributed.cli.dask_scheduler', '--host', '127.0.0.1',
                                           '--port', str(port), '--no-dashboard'], stdout=logs, stderr=logs, env=env))
        workers = [subprocess.Popen([sys.executable, '-m', 'distributed.cli.dask_worker', address, '--nthreads', '1',
                                     '--no-nanny', '--no-dashboard', '--host', '127.0.0.1'], stdout=logs, stderr=logs, env=env)
                   for _ in range(2)]
        processes += workers
        with distributed.Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=30)
            runs = replicas(tinyRun(scene, steps=6000), 2, firstSeed=SEED_BASE)
            sweep = Sweep(runs, str(tmp_path / 'sweep'))
            result = {}
            thread = threading.Thread(target=lambda: result.update(table=sweep.run(client=client, poll=0.2)), daemon=True)
            thread.start()
            # Kill the worker of run 1 once its progress (written every second) shows 500 steps done.
            progressPath = os.path.join(sweep.folder(runs[0]), 'progress.json')
            deadline, killed = time.time() + 60, None
            while killed is None and time.time() < deadline and thread.is_alive():
                try:
                    with open(progressPath) as f:
                        progress = json.load(f)
                except (OSError, ValueError):
                    progress = {}
                if progress.get('step', 0) >= 500 and progress.get('phase') == 'running':
                    victim = next(w for w in workers if w.pid == progress['pid'])
                    victim.send_signal(signal.SIGKILL)
                    killed = progress['step']
                time.sleep(0.05)
            assert killed is not None, 'run 1 never got a third of the way'
            thread.join(timeout=90)
            assert not thread.is_alive(), 'the sweep did not finish'
        table = result['table']
        assert [row['status'] for row in table] == ['done', 'done'], [row['error'] for row in table]
        assert victim.wait(timeout=10) == -signal.SIGKILL
        assert table[0]['sittings'] == 2
        with open(os.path.join(table[0]['folder'], 'recording_meta.json')) as f:
            resumedAt = json.load(f)['resumedAtSteps']
        # It continued from a resume point (one every 30 steps) at or after the step its progress showed.
        assert len(resumedAt) == 1 and killed - 30 < resumedAt[0] < 6003
        alone = str(tmp_path / 'alone')
        runner.main(runs[0].runnerArguments(alone))
        assertSameRecording(loadTrajectory(table[0]['recording']), loadTrajectory(alone))
        assert table[0]['recordingHash'] == recordingHash(alone)
    finally:
        for process in reversed(processes):
            if process.poll() is None:
                process.terminate()
        for process in processes:
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(timeout=10)
        logs.close()


def test_spec_file_grid_replicas_and_substitution(scene, tmp_path):
    spec = tmp_path / 'spec.toml'
    spec.write_text('''
output = "out"
[defaults]
platform = "Reference"
steps = 20
record = {interval = 10}
[[runs]]
params = {density = "tiny"}
system = "%(scene)s/system.xml"
integrator = "%(scene)s/{integrator}.xml"
state = "%(scene)s/state.xml"
grid = {integrator = ["selm", "langevin"], "parameters.fieldForce" = [0.0, 1.0]}
replicas = 3
firstSeed = 5
[[runs]]
params = {density = "tiny", integrator = "none"}
function = "openmmselm.paper.rods:sceneObjects"
args = {density = "dilute"}
''' % {'scene': scene})
    sweep = loadSpec(str(spec), output=str(tmp_path / 'out'))
    assert len(sweep.runs) == 2 * 2 * 3 + 1
    first = sweep.runs[0]
    assert first.key == {'density': 'tiny', 'integrator': 'selm', 'fieldForce': 0.0, 'seed': 5}
    assert first.name == 'density=tiny_integrator=selm_fieldForce=0.0_seed=5'
    assert sweep.runs[6].integrator == scene + '/langevin.xml' and sweep.runs[6].parameters == {'fieldForce': 0.0}
    assert sweep.runs[-1].kind == 'function' and sweep.runs[-1].steps == 20
    with pytest.raises(ValueError, match='unknown settings'):
        (tmp_path / 'bad.toml').write_text('[[runs]]\nsystme = "x"\n')
        loadSpec(str(tmp_path / 'bad.toml'))


def test_spec_with_functions_prepare_and_report_through_the_command(tmp_path):
    (tmp_path / 'scan.py').write_text('''
import json, os
def prepare(output):
    os.makedirs(output, exist_ok=True)
    open(os.path.join(output, 'prepared'), 'w').write('yes')
def point(x, offset, seed):
    return {'y': x * x + offset + seed, 'cwd': os.path.basename(os.getcwd()), 'array': [x, seed]}
def report(table, output, scale):
    json.dump({'%s/%s' % (row['x'], row['seed']): scale * row['y'] for row in table}, open(os.path.join(output, 'report.json'), 'w'))
''')
    (tmp_path / 'scan.json').write_text(json.dumps({
        'output': str(tmp_path / 'out'), 'prepare': {'function': 'scan.py:prepare', 'args': {'output': '{output}'}},
        'report': {'function': 'scan.py:report', 'args': {'scale': 10}},
        'runs': [{'function': 'scan.py:point', 'args': {'offset': 0.5}, 'grid': {'args.x': [1.0, 2.0]}, 'seeds': [3, 4]}]}))
    from openmmselm import sweep
    table = sweep.main([str(tmp_path / 'scan.json'), '--in-process'])
    assert (tmp_path / 'out' / 'prepared').read_text() == 'yes'
    assert [(row['x'], row['seed'], row['y'], row['cwd']) for row in table] == [
        (1.0, 3, 4.5, 'x=1.0_seed=3'), (1.0, 4, 5.5, 'x=1.0_seed=4'), (2.0, 3, 7.5, 'x=2.0_seed=3'), (2.0, 4, 8.5, 'x=2.0_seed=4')]
    assert table[0]['result']['array'] == [1.0, 3]
    assert json.loads((tmp_path / 'out' / 'report.json').read_text()) == {'1.0/3': 45.0, '1.0/4': 55.0, '2.0/3': 75.0, '2.0/4': 85.0}
    with open(tmp_path / 'out' / 'sweep.csv') as f:
        assert f.readline().strip().split(',') == ['x', 'seed', 'status', 'error', 'seconds', 'skipped', 'folder', 'y', 'cwd']
    again = sweep.main([str(tmp_path / 'scan.json'), '--in-process'])
    assert all(row['skipped'] for row in again) and [row['y'] for row in again] == [row['y'] for row in table]


SPECS = os.path.join(os.path.dirname(__file__), '..', '..', 'examples', 'sweeps')


def _options(argv):
    """A runner argument list as {option: value} (flags: True), positional files under 0, 1, 2."""
    options, files, i = {}, [], 0
    while i < len(argv):
        if argv[i].startswith('--'):
            if i + 1 < len(argv) and not argv[i + 1].startswith('--'):
                options.setdefault(argv[i], []).append(argv[i + 1])
                i += 2
            else:
                options[argv[i]] = True
                i += 1
        else:
            files.append(argv[i])
            i += 1
    return files, options


@pytest.mark.parametrize('quick', [False, True])
def test_sec55_specs_are_the_scripts_eight_runner_commands(tmp_path, quick):
    from openmmselm.sweep import loadFunction
    rodsChannel = loadFunction(os.path.join(SPECS, '..', 'rods_channel.py') + ':runArguments').__globals__
    sweep = loadSpec(os.path.join(SPECS, 'sec55_quick.toml' if quick else 'sec55_paper.toml'), output=str(tmp_path))
    assert len(sweep.runs) == 8
    defaults = {'--platform': ['CPU'], '--record-lag': ['0'], '--fluid-interval': ['0'], '--record-chunk': ['1000'],
                '--record-precision': ['double'], '--threads': ['1']}
    for run in sweep.runs:
        density, integrator, mode = run.key['density'], run.key['integrator'], run.key['mode']
        label, script = rodsChannel['runArguments'](density, integrator, mode, rodsChannel['QUICK' if quick else 'FULL'], threads=1)
        files, mine = _options(run.runnerArguments('runs/' + label))
        scriptFiles, theirs = _options(script)
        assert files == [str(tmp_path / f) for f in scriptFiles]
        theirs = dict(defaults, **theirs)
        theirs['--resume'] = True
        theirs.pop('--log')
        mine['--set'] = [s.replace('=0.0', '=0') for s in mine.get('--set', [])] or None
        if mine['--set'] is None:
            del mine['--set']
        assert mine == theirs, label


def test_scan_specs_load_and_name_their_functions():
    from openmmselm.sweep import loadFunction
    expected = {'fig05_paper': 8, 'fig05_quick': 2, 'fig07_paper': 16, 'fig07_quick': 5, 'fig08_paper': 13, 'fig08_quick': 7,
                'fig10_paper': 30, 'fig10_quick': 4, 'speed_accuracy_paper': 14, 'speed_accuracy_quick': 8}
    for name, count in expected.items():
        sweep = loadSpec(os.path.join(SPECS, name + '.toml'), output='/nonexistent')
        assert len(sweep.runs) == count, name
        for target in {r.function for r in sweep.runs} | {sweep.report['function']}:
            assert callable(loadFunction(target)), target


def test_cpu_run_with_deterministic_transforms_continues_bit_for_bit_in_another_process(scene, tmp_path):
    """On the CPU platform the SELM kernel times its FFTW plans in each process; with deterministicTransforms (in
    the integrator XML) it uses the Reference kernel's plans, so a run stopped in one process and resumed in another
    records exactly what one uninterrupted process records."""
    xml = open(os.path.join(scene, 'selm.xml')).read()
    assert 'deterministicTransforms="0"' in xml
    integrator = str(tmp_path / 'deterministic.xml')
    with open(integrator, 'w') as f:
        f.write(xml.replace('deterministicTransforms="0"', 'deterministicTransforms="1"'))
    full = tinyRun(scene, steps=300, integrator=integrator, platform='CPU', threads=2, seed=SEED_BASE)
    half = tinyRun(scene, steps=150, integrator=integrator, platform='CPU', threads=2, seed=SEED_BASE)
    command = [sys.executable, '-m', 'openmmselm.tools.run']
    continued, alone = str(tmp_path / 'continued'), str(tmp_path / 'alone')
    for argv in (half.runnerArguments(continued), full.runnerArguments(continued), full.runnerArguments(alone)):
        subprocess.run(command + argv, check=True, capture_output=True, timeout=300)
    with open(continued + '_meta.json') as f:
        assert len(json.load(f)['resumedAtSteps']) == 1
    assertSameRecording(loadTrajectory(continued), loadTrajectory(alone))
