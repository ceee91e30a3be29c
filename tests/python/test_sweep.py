"""openmmselm.sweep: a sweep gives the runner's recordings bit for bit; through its command (python3 -m
openmmselm.sweep) on a LocalCluster, on an external dask-scheduler with dask-workers and --in-process, a rerun
reruns exactly what changed, a run folder has one writer, a stopped client stops its runs, resume points come with
wall time, a lost worker's run is shown lost and goes first, specs are checked before anything runs, servers stay
on loopback, runs get their dask resources and OpenCL device, and a run that kills its process fails alone.
Loopback only; every run is a few hundred steps of three trimers on Reference (or a function), every wait bounded."""
import contextlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import types

import numpy as np
import pytest

distributed = pytest.importorskip('distributed')

import openmmselm
from openmmselm.paper import rods
from openmmselm.tools import run as runner
from openmmselm.tools.recorder import loadTrajectory
from openmmselm.sweep import Run, Sweep, grid, loadSpec, recordingHash, replicas, SpecError
from openmmselm._sweepkey import keyOf
from openmmselm._sweeplock import pidAlive

SEED_BASE = 11
ENV = dict(os.environ, OMP_NUM_THREADS='1')
TLS = os.path.join(os.path.dirname(__file__), 'data', 'tls')


@pytest.fixture(scope='module')
def scene(tmp_path_factory):
    directory = str(tmp_path_factory.mktemp('tiny'))
    rods.writeSceneXml(rods.buildRodScene(rods.diluteParameters(gridSize=(8, 8, 6), numTrimers=3)), directory)
    return directory


@pytest.fixture(scope='module')
def client(external):
    with distributed.Client(external.address, timeout=30) as c:
        yield c


def freePort():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def daskCommand(what):
    return [sys.executable, '-m', 'distributed.cli.dask_' + what]


@contextlib.contextmanager
def daskCluster(log, workers, tls=False):
    """A dask-scheduler and no-nanny dask-workers on 127.0.0.1; workers: [(options, environment), ...]. The scheduler
    runs without openmmselm on its path (it needs none of it)."""
    port = freePort()
    protocol = 'tls' if tls else 'tcp'
    address = '%s://127.0.0.1:%d' % (protocol, port)
    security = ['--tls-ca-file', os.path.join(TLS, 'ca.pem'), '--tls-cert', os.path.join(TLS, 'cert.pem'),
                '--tls-key', os.path.join(TLS, 'key.pem')] if tls else []
    processes = []
    logs = open(log, 'w')
    try:
        bare = {k: v for k, v in ENV.items() if k != 'PYTHONPATH'}
        processes.append(subprocess.Popen(daskCommand('scheduler') + ['--host', '127.0.0.1', '--port', str(port), '--no-dashboard',
                                                                      '--protocol', protocol] + security,
                                          stdout=logs, stderr=logs, env=bare))
        for options, env in workers:
            processes.append(subprocess.Popen(daskCommand('worker') + [address, '--nthreads', '1', '--no-nanny', '--no-dashboard',
                                                                      '--host', '127.0.0.1'] + security + options,
                                              stdout=logs, stderr=logs, env=dict(ENV, **env)))
        options = {}
        if tls:
            options['security'] = distributed.security.Security(tls_ca_file=security[1], tls_client_cert=security[3],
                                                                tls_client_key=security[5], require_encryption=True)
        with distributed.Client(address, timeout=30, **options) as c:
            c.wait_for_workers(len(workers), timeout=60)
            names = {w['name']: a for a, w in c.scheduler_info()['workers'].items()}
        yield types.SimpleNamespace(address=address, workers=processes[1:], names=names, security=security)
    finally:
        for process in processes:             # no graceful close: nothing of theirs is needed afterwards
            if process.poll() is None:
                process.kill()
            process.wait(timeout=10)
        logs.close()


@pytest.fixture(scope='module')
def external(tmp_path_factory):
    """A scheduler with two workers: 'gpu' (dask resource GPU=1, SELM_OPENCL_DEVICE=7) and 'plain'."""
    log = tmp_path_factory.mktemp('dask') / 'dask.log'
    with daskCluster(log, [(['--name', 'gpu', '--resources', 'GPU=1'], {'SELM_OPENCL_DEVICE': '7'}),
                           (['--name', 'plain'], {})]) as cluster:
        yield cluster


def sweepCommand(*args, timeout=180):
    return subprocess.run([sys.executable, '-m', 'openmmselm.sweep'] + [str(a) for a in args], capture_output=True, text=True,
                          timeout=timeout, env=ENV)


def startSweep(*args):
    return subprocess.Popen([sys.executable, '-m', 'openmmselm.sweep'] + [str(a) for a in args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=ENV, start_new_session=True)


def readTable(output):
    with open(os.path.join(str(output), 'sweep.json')) as f:
        return json.load(f)


def readJson(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return {}


def waitFor(condition, timeout, what, process=None):
    """condition()'s first true value within timeout seconds (AssertionError naming `what` if none, or if `process`
    ends first)."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        value = condition()
        if value:
            return value
        if process is not None and process.poll() is not None:
            raise AssertionError('the sweep ended (status %s) before %s:\n%s%s' % ((process.returncode, what) + process.communicate()))
        time.sleep(0.05)
    raise AssertionError('timed out after %.0f s waiting for %s' % (timeout, what))


def progressAt(folder, step):
    """progress.json once its run is past `step` steps."""
    def ready():
        progress = readJson(os.path.join(str(folder), 'progress.json'))
        return progress if progress.get('phase') == 'running' and progress.get('step', 0) >= step else None
    return ready


def simulationSpec(scene, output, steps=300, runs='seeds = [11, 12]', record='{interval = 10, lag = 5, chunk = 3}', head='retries = 0'):
    return '''%(head)s
output = "%(output)s"
[defaults]
platform = "Reference"
steps = %(steps)d
equilibrate = 3
record = %(record)s
reportInterval = 100000
system = "%(scene)s/system.xml"
integrator = "%(scene)s/selm.xml"
state = "%(scene)s/state.xml"
[[runs]]
%(runs)s
''' % dict(head=head, output=output, steps=steps, scene=scene, runs=runs, record=record)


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


def aloneRecording(run, prefix):
    runner.main(run.runnerArguments(str(prefix)))
    return loadTrajectory(str(prefix))


# ----------------------------------------------------------------------------------------------
# From Python: the recordings are the runner's
# ----------------------------------------------------------------------------------------------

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
    with pytest.raises(SpecError, match='steps must be'):
        tinyRun(scene, steps=0).check()
    with pytest.raises(SpecError, match='same parameters'):
        Sweep([tinyRun(scene), tinyRun(scene)], str(tmp_path / 'twice'))
    with pytest.raises(SpecError, match="differ only in mode.*labels"):        # a label that sets nothing
        Sweep(grid(tinyRun(scene), mode=['a', 'b']), str(tmp_path / 'labels'))
    assert len(Sweep(grid(tinyRun(scene, labels=['mode']), mode=['a', 'b']), str(tmp_path / 'labels')).runs) == 2


class StopAtCheck:
    """A stop request that comes true at the n-th check of the runner's step loop."""

    def __init__(self, n):
        self.n = n

    @property
    def requested(self):
        self.n -= 1
        return self.n < 0


def test_rerun_skips_finished_runs_and_resumes_unfinished_ones(scene, client, tmp_path):
    from openmmselm.sweep import _payload
    runs = replicas(tinyRun(scene), 2, firstSeed=SEED_BASE)
    sweep = Sweep(runs, str(tmp_path / 'sweep'))
    # Run 1 finished in an earlier sweep; run 2 was stopped halfway in an earlier sitting (its run.json, then its
    # resume point at step 153).
    first = Sweep(runs[:1], sweep.output).run(client=client, poll=0.2)[0]
    folder = sweep.folder(sweep.runs[1])
    payload = _payload(sweep.runs[1], folder, 'earlier', 0)
    os.makedirs(folder)
    with open(os.path.join(folder, 'run.json'), 'w') as f:
        json.dump({'settings': payload['run'], 'key': payload['key'], 'parts': payload['parts']}, f)
    stopped = runner.main(runs[1].runnerArguments(os.path.join(folder, 'recording')) + ['--stop-check', '50'], stop=StopAtCheck(4))
    assert stopped.stopped and stopped.currentStep == 153
    finishedFiles = {n: os.path.getmtime(os.path.join(first['folder'], n)) for n in os.listdir(first['folder'])}
    table = sweep.run(client=client, poll=0.2)
    assert [row['status'] for row in table] == ['done', 'done']
    assert table[0]['skipped'] and not table[1]['skipped']
    assert table[0]['recordingHash'] == first['recordingHash']
    assert {n: os.path.getmtime(os.path.join(first['folder'], n)) for n in os.listdir(first['folder'])} == finishedFiles
    assert table[1]['sittings'] == 2                           # resumed, not started again
    assertSameRecording(loadTrajectory(table[1]['recording']), aloneRecording(runs[1], tmp_path / 'alone'))


# ----------------------------------------------------------------------------------------------
# 1, 2: a rerun through the command reruns what changed (settings, scene files, plugin, builder), skips the rest
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize('where', ['local', 'external'])
def test_a_rerun_through_the_command_reruns_what_changed_and_skips_the_rest(scene, external, tmp_path, where):
    cluster = ['--workers', '2'] if where == 'local' else ['--scheduler', external.address]
    mine = str(tmp_path / 'scene')
    shutil.copytree(scene, mine)
    spec, out = tmp_path / 'spec.toml', tmp_path / 'out'
    spec.write_text(simulationSpec(mine, out))
    first = sweepCommand(spec, '--poll', '0.2', *cluster)
    assert first.returncode == 0, first.stdout + first.stderr
    rows = readTable(out)
    assert [(r['status'], r['frames'], r['skipped']) for r in rows] == [('done', 29, False)] * 2
    # run.json holds the run's settings and its key (with the module run as __main__, dask once sent a Run without them)
    stored = readJson(os.path.join(rows[0]['folder'], 'run.json'))
    assert stored['settings']['steps'] == 300 and stored['settings']['seed'] == 11
    assert stored['key'] == readJson(os.path.join(rows[0]['folder'], 'result.json'))['key'] == keyOf(stored['parts'])
    assert stored['parts']['plugin']['version'] == openmmselm.__version__ and len(stored['parts']['plugin']['libraries']) == 64
    assert set(stored['parts']['files']) == {'system', 'integrator', 'state'}

    same = sweepCommand(spec, '--poll', '0.2', *cluster)
    assert same.returncode == 0 and '2 runs, 2 finished before, 0 to run' in same.stdout, same.stdout + same.stderr
    assert [r['skipped'] for r in readTable(out)] == [True, True]

    spec.write_text(simulationSpec(mine, out, steps=400))
    longer = sweepCommand(spec, '--poll', '0.2', *cluster)
    assert longer.returncode == 0, longer.stdout + longer.stderr
    assert 'rerun seed=11: changed steps 300 -> 400 (extends its recording)' in longer.stdout
    assert 'rerun seed=12: changed steps 300 -> 400 (extends its recording)' in longer.stdout
    rows = readTable(out)
    assert [(r['status'], r['frames'], r['sittings'], r['skipped']) for r in rows] == [('done', 39, 2, False)] * 2
    if where == 'local':
        return
    run400 = loadSpec(str(spec)).runs[0]
    assertSameRecording(loadTrajectory(rows[0]['recording']), aloneRecording(run400, tmp_path / 'alone'))
    # A scene file whose content changed (same path) starts the runs afresh, with another recording; a run made by
    # another version of the plugin (as run 2's stored key parts say) too, and each says why.
    with open(os.path.join(mine, 'selm.xml')) as f:
        xml = f.read()
    assert xml.count('temperature="298.15"') == 1
    with open(os.path.join(mine, 'selm.xml'), 'w') as f:
        f.write(xml.replace('temperature="298.15"', 'temperature="310"'))
    folder = rows[1]['folder']
    stored = readJson(os.path.join(folder, 'run.json'))
    stored['parts']['plugin']['version'] = '0.0.0'
    stored['key'] = keyOf(stored['parts'])
    result = dict(readJson(os.path.join(folder, 'result.json')), key=stored['key'])
    for name, record in (('run.json', stored), ('result.json', result)):
        with open(os.path.join(folder, name), 'w') as f:
            json.dump(record, f)
    changed = sweepCommand(spec, '--poll', '0.2', *cluster)
    assert 'rerun seed=11: changed the integrator file (starts afresh)' in changed.stdout, changed.stdout
    assert "rerun seed=12: changed the integrator file; openmmselm's version 0.0.0 -> %s (starts afresh)" \
        % openmmselm.__version__ in changed.stdout, changed.stdout
    after = readTable(out)
    assert [(r['status'], r['frames'], r['sittings'], r['skipped']) for r in after] == [('done', 39, 1, False)] * 2
    assert after[0]['recordingHash'] != rows[0]['recordingHash'] and after[1]['recordingHash'] != rows[1]['recordingHash']


def test_a_builders_scene_is_made_again_when_its_source_or_settings_change(external, tmp_path):
    builder = tmp_path / 'builder.py'
    builder.write_text('def scene(numTrimers):\n    raise RuntimeError("a builder bug")\n')
    spec, out = tmp_path / 'spec.toml', tmp_path / 'out'

    def write(drag):
        spec.write_text('''retries = 0
output = "%s"
[[runs]]
builder = "builder.py:scene"
builderArgs = {numTrimers = 3}
integratorSettings = {drag = %r}
platform = "Reference"
steps = 200
record = {interval = 10, chunk = 5}
reportInterval = 100000
seeds = [11]
''' % (out, drag))
    write(3000.0)
    broken = sweepCommand(spec, '--scheduler', external.address, '--poll', '0.2')
    assert broken.returncode == 1 and readTable(out)[0]['error'] == 'RuntimeError: a builder bug', broken.stdout
    builder.write_text('from openmmselm.paper import rods\n\ndef scene(numTrimers):\n'
                       '    return rods.sceneObjects(gridSize=[8, 8, 6], numTrimers=numTrimers)\n')
    fixed = sweepCommand(spec, '--scheduler', external.address, '--poll', '0.2')
    assert fixed.returncode == 0, fixed.stdout + fixed.stderr
    assert "rerun seed=11: changed the builder's source (%s) (starts afresh)" % builder in fixed.stdout
    folder = readTable(out)[0]['folder']
    settled = os.path.join(folder, 'scene', 'integrator_settings.xml')
    with open(settled) as f:
        assert 'drag="3000"' in f.read()
    before = readTable(out)[0]['recordingHash']
    write(6000.0)
    dragged = sweepCommand(spec, '--scheduler', external.address, '--poll', '0.2')
    assert 'rerun seed=11: changed integratorSettings.drag 3000.0 -> 6000.0 (starts afresh)' in dragged.stdout, dragged.stdout
    with open(settled) as f:
        assert 'drag="6000"' in f.read()
    row = readTable(out)[0]
    assert row['status'] == 'done' and row['sittings'] == 1 and row['recordingHash'] != before


# ----------------------------------------------------------------------------------------------
# 3: one writer per run folder; a stopping client stops its runs
# ----------------------------------------------------------------------------------------------

def test_a_live_lock_is_respected_and_stale_ones_are_taken_over(scene, tmp_path):
    spec, out = tmp_path / 'spec.toml', tmp_path / 'out'
    spec.write_text(simulationSpec(scene, out, runs='seeds = [11, 12, 13]'))
    gone = subprocess.Popen(['true'])
    gone.wait()
    host = socket.gethostname()
    # Seed 11: this test's own process, alive on this host however old its heartbeat (a long block of steps).
    locks = {11: {'host': host, 'pid': os.getpid(), 'token': 'live', 'heartbeat': time.time() - 3600},
             12: {'host': host, 'pid': gone.pid, 'token': 'dead', 'heartbeat': time.time()},          # its process is gone
             13: {'host': 'elsewhere.invalid', 'pid': 1, 'token': 'old', 'heartbeat': time.time() - 3600}}  # silent an hour
    for seed, lock in locks.items():
        os.makedirs(out / 'runs' / ('seed=%d' % seed))
        with open(out / 'runs' / ('seed=%d' % seed) / 'lock.json', 'w') as f:
            json.dump(lock, f)
    result = sweepCommand(spec, '--in-process')
    assert result.returncode == 1, result.stdout + result.stderr
    rows = {r['seed']: r for r in readTable(out)}
    assert rows[11]['status'] == 'held' and 'held by %s pid %d' % (host, os.getpid()) in rows[11]['error']
    assert 'HELD   seed=11: its folder is held by %s pid %d' % (host, os.getpid()) in result.stdout
    assert sorted(os.listdir(out / 'runs' / 'seed=11')) == ['lock.json']           # nothing written under a live lock
    assert readJson(out / 'runs' / 'seed=11' / 'lock.json')['token'] == 'live'
    assert (rows[12]['status'], rows[13]['status']) == ('done', 'done') and rows[12]['frames'] == rows[13]['frames'] == 29
    assert not os.path.exists(out / 'runs' / 'seed=12' / 'lock.json') and not os.path.exists(out / 'runs' / 'seed=13' / 'lock.json')


def test_a_killed_client_leaves_no_run_writing_and_the_rerun_continues_it(scene, external, tmp_path):
    spec, out = tmp_path / 'spec.toml', tmp_path / 'out'
    spec.write_text(simulationSpec(scene, out, steps=4000, runs='seeds = [11]', record='{interval = 10, chunk = 100}'))
    folder = out / 'runs' / 'seed=11'
    client = startSweep(spec, '--scheduler', external.address, '--poll', '0.2')
    try:
        waitFor(progressAt(folder, 1), 60, 'the run to start', client)
        writer = readJson(folder / 'lock.json')
        assert writer['host'] == socket.gethostname() and pidAlive(writer['pid'])
        client.send_signal(signal.SIGKILL)
        client.wait(timeout=10)
    finally:
        if client.poll() is None:
            client.kill()
        client.communicate()
    # The scheduler drops the dead client's task; its worker stops the run, which writes a resume point and lets go
    # (where it stops depends on the host's load: anywhere past the start and before the end).
    waitFor(lambda: not pidAlive(writer['pid']), 20, 'the orphaned run to stop')
    assert not os.path.exists(folder / 'lock.json')
    progress = readJson(folder / 'progress.json')
    assert progress['phase'] == 'stopped' and 0 < progress['step'] < 4000 and os.path.exists(folder / 'recording_resume.npz')
    time.sleep(0.5)
    assert readJson(folder / 'progress.json') == progress                          # nothing writes there any more
    again = sweepCommand(spec, '--scheduler', external.address, '--poll', '0.2')
    assert again.returncode == 0, again.stdout + again.stderr
    row = readTable(out)[0]
    assert row['status'] == 'done' and row['sittings'] == 2 and row['frames'] == 400


@pytest.mark.parametrize('how', ['ctrl-c-local', 'sigterm-in-process'])
def test_ctrl_c_or_sigterm_ends_the_sweep_with_one_line_and_stops_its_runs(scene, tmp_path, how):
    spec, out = tmp_path / 'spec.toml', tmp_path / 'out'
    spec.write_text(simulationSpec(scene, out, steps=4000, runs='seeds = [11]', record='{interval = 10, chunk = 100}'))
    folder = out / 'runs' / 'seed=11'
    options = ['--workers', '1'] if how == 'ctrl-c-local' else ['--in-process']
    sweep = startSweep(spec, '--poll', '0.2', *options)
    try:
        waitFor(progressAt(folder, 1), 60, 'the run to start', sweep)
        writer = readJson(folder / 'lock.json')
        if how == 'ctrl-c-local':
            os.killpg(sweep.pid, signal.SIGINT)            # what a terminal's Ctrl-C does: the whole process group
        else:
            sweep.send_signal(signal.SIGTERM)
        stdout, stderr = sweep.communicate(timeout=60)
    finally:
        if sweep.poll() is None:
            sweep.kill()
            sweep.communicate()
    signum = signal.SIGINT if how == 'ctrl-c-local' else signal.SIGTERM
    assert sweep.returncode == 128 + signum
    assert stderr.strip().splitlines() == ['stopped by %s: its runs were cancelled and keep their last resume point; '
                                           'the same command continues them' % signal.Signals(signum).name], stderr
    assert 'Traceback' not in stdout
    waitFor(lambda: not pidAlive(writer['pid']), 20, 'the run to stop')
    assert readJson(folder / 'progress.json')['phase'] == 'stopped' and not os.path.exists(folder / 'lock.json')


# ----------------------------------------------------------------------------------------------
# 4: specs are checked before anything runs: one line each, exit status 2
# ----------------------------------------------------------------------------------------------

def test_spec_errors_are_one_line_each_with_exit_status_2_before_anything_runs(scene, tmp_path):
    files = 'system = "%s/system.xml"\nintegrator = "%s/selm.xml"\nstate = "%s/state.xml"\nsteps = 10\n' % ((scene,) * 3)
    cases = {
        'unknown-top': ('outptu = "x"\n[[runs]]\n' + files, 'unknown key outptu (allowed: defaults, description, output, '),
        'unknown-run': ('[[runs]]\nstesp = 10\n' + files, 'runs[0]: unknown key stesp (allowed: '),
        'label-axis': ('[[runs]]\n' + files + 'grid = {exchangeScheme = ["midpoint", "trapezoidal"]}\n',
                       'runs[0].grid.exchangeScheme only labels its runs'),
        'string-axis': ('[[runs]]\n' + files + 'grid = {"integratorSettings.drag" = "2e4"}\n',
                        "runs[0].grid.integratorSettings.drag must be a list of values, not '2e4'"),
        'table-runs': ('[runs]\n' + files, 'runs must be a list of tables, not {'),
        'wrong-type': ('[[runs]]\n' + files.replace('steps = 10', 'steps = "10"'), "runs[0].steps must be an integer, not '10'"),
        'record': ('[[runs]]\n' + files + 'record = {interval = 10, chunks = 3}\n', "record has unknown settings ['chunks']"),
        'syntax': ('[[runs]\n', 'not valid TOML'),
    }
    for name, (text, expected) in cases.items():
        spec = tmp_path / (name + '.toml')
        spec.write_text('output = "%s"\n' % (tmp_path / ('out-' + name)) + text)
        result = sweepCommand(spec)
        lines = result.stderr.strip().splitlines()
        assert result.returncode == 2 and len(lines) == 1 and lines[0].startswith('error: %s' % spec), (name, result.stderr)
        assert expected in lines[0], (name, lines[0])
        assert result.stdout == '' and not os.path.exists(tmp_path / ('out-' + name)), name
    message = sweepCommand(tmp_path / 'label-axis.toml').stderr
    assert '"integratorSettings.exchangeScheme"' in message and 'labels = ["exchangeScheme"]' in message
    # Marked as a label it is accepted; --dry-run prints the runner command of every simulation, a builder's too.
    marked = tmp_path / 'marked.toml'
    marked.write_text('output = "%s"\n[[runs]]\n%slabels = ["exchangeScheme"]\ngrid = {exchangeScheme = ["midpoint", "trapezoidal"]}\n'
                      '[[runs]]\nbuilder = "openmmselm.paper.rods:sceneObjects"\nsteps = 10\nintegratorSettings = {drag = 2e4}\n'
                      % (tmp_path / 'marked', files))
    listed = sweepCommand(marked, '--dry-run')
    assert listed.returncode == 0, listed.stderr
    lines = listed.stdout.splitlines()
    assert [line.split()[0] for line in lines if not line.startswith(' ')] == ['exchangeScheme=midpoint', 'exchangeScheme=trapezoidal', 'run']
    commands = [line for line in lines if 'python3 -m openmmselm.tools.run' in line]
    assert len(commands) == 3 and all('--resume-every 300' in c for c in commands)
    built = os.path.join(str(tmp_path / 'marked'), 'runs', 'run', 'scene')
    assert commands[2].split()[3:6] == [built + '/system.xml', built + '/integrator_settings.xml', built + '/state.xml']
    assert not os.path.exists(tmp_path / 'marked')


# ----------------------------------------------------------------------------------------------
# 5: resume points with wall time; seconds over sittings; retries
# ----------------------------------------------------------------------------------------------

def test_resume_points_come_with_wall_time_and_seconds_add_up_over_sittings(scene, tmp_path):
    """chunk 1000 x interval 100 would put the first resume point at step 100 000; resumeEvery 0.2 s puts them every
    few hundred steps. The run's process is killed; retries = 1 starts it again, from its last resume point."""
    spec, out = tmp_path / 'spec.toml', tmp_path / 'out'
    steps = 40000  # seconds on a quiet host: the kill must come before the run's end
    spec.write_text(simulationSpec(scene, out, steps=steps, runs='seeds = [11]', head='retries = 1',
                                   record='{interval = 100, chunk = 1000, resumeEvery = 0.2}'))
    folder = out / 'runs' / 'seed=11'
    sweep = startSweep(spec, '--in-process')
    try:
        # Killed once it has a resume point and half a second counted (time.json is saved every second).
        waitFor(lambda: os.path.exists(folder / 'recording_resume.npz') and readJson(folder / 'time.json').get('seconds', 0) >= 0.5
                and readJson(folder / 'progress.json').get('phase') == 'running', 60, 'a resume point', sweep)
        firstSitting = readJson(folder / 'time.json')['seconds']
        os.kill(readJson(folder / 'lock.json')['pid'], signal.SIGKILL)
        stdout, stderr = sweep.communicate(timeout=60)
    finally:
        if sweep.poll() is None:
            sweep.kill()
            sweep.communicate()
    assert sweep.returncode == 0, stdout + stderr
    row = readTable(out)[0]
    resumedAt = readJson(folder / 'recording_meta.json')['resumedAtSteps']
    assert row['status'] == 'done' and row['sittings'] == 2 and len(resumedAt) == 1 and 3 < resumedAt[0] < steps + 3
    # seconds: both sittings (the first one's as counted before the kill, the second's at least half its own steps'
    # time at the run's mean rate: a sitting's rate differs from the mean, the first one's start-up included). Only
    # the last sitting counted would fall short of the first alone.
    assert firstSitting >= 0.5 and row['seconds'] >= firstSitting + 0.5 * (steps + 3 - resumedAt[0]) * row['secondsPerStep']
    assertSameRecording(loadTrajectory(row['recording']), aloneRecording(loadSpec(str(spec)).runs[0], tmp_path / 'alone'))


# ----------------------------------------------------------------------------------------------
# 6: a lost worker's run is shown lost and runs again first
# ----------------------------------------------------------------------------------------------

def test_a_lost_workers_run_is_shown_lost_and_resumes_first_to_the_uninterrupted_recording(scene, tmp_path):
    spec, out = tmp_path / 'spec.toml', tmp_path / 'out'
    spec.write_text(simulationSpec(scene, out, steps=2000, runs='seeds = [11, 12, 13]',
                                   record='{interval = 10, chunk = 100}'))
    with daskCluster(tmp_path / 'dask.log', [([], {}), ([], {})]) as cluster:
        sweep = startSweep(spec, '--scheduler', cluster.address, '--poll', '0.2')
        try:
            first = out / 'runs' / 'seed=11'
            progress = waitFor(progressAt(first, 1), 60, 'run 1 to start', sweep)
            victim = next(w for w in cluster.workers if w.pid in (progress.get('ppid'), progress['pid']))   # the run's worker
            victim.send_signal(signal.SIGKILL)
            stdout, stderr = sweep.communicate(timeout=120)
        finally:
            if sweep.poll() is None:
                sweep.kill()
                sweep.communicate()
        assert victim.wait(timeout=10) == -signal.SIGKILL
    assert sweep.returncode == 0, stdout + stderr
    lines = [line for line in stdout.splitlines() if line.startswith('[')]
    lost = [i for i, line in enumerate(lines) if 'seed=11 lost (its worker died)' in line]
    assert lost, stdout
    # Never more running than live workers: two before the loss, one after it.
    running = [int(line.split('running')[1].split()[0]) for line in lines]
    assert max(running) <= 2 and max(running[lost[0]:]) <= 1, stdout
    assert 'lost 1' in lines[lost[0]]
    rows = readTable(out)
    assert [r['status'] for r in rows] == ['done'] * 3 and [r['sittings'] for r in rows] == [2, 1, 1]
    # Run 1 went again before run 3, which had not started: its second sitting's run.json is the older.
    assert os.path.getmtime(first / 'run.json') < os.path.getmtime(out / 'runs' / 'seed=13' / 'run.json'), stdout
    resumedAt = readJson(first / 'recording_meta.json')['resumedAtSteps']
    # Orphaned by its worker, its process stopped with a resume point (at or after the step its progress showed).
    assert len(resumedAt) == 1 and progress['step'] <= resumedAt[0] < 2003
    assertSameRecording(loadTrajectory(rows[0]['recording']), aloneRecording(loadSpec(str(spec)).runs[0], tmp_path / 'alone'))


# ----------------------------------------------------------------------------------------------
# 7: a LocalCluster stays on loopback; a scheduler with TLS
# ----------------------------------------------------------------------------------------------

PROBES = '''import os, signal, time

def listening():
    """The addresses every process of this sweep's client listens on (the client, its LocalCluster, the runs)."""
    import psutil
    client = next(p for p in psutil.Process().parents() if 'openmmselm.sweep' in ' '.join(p.cmdline()))
    found = set()
    for process in [client] + client.children(recursive=True):
        for connection in process.connections(kind='inet'):
            if connection.status == psutil.CONN_LISTEN:
                found.add(connection.laddr.ip)
    return {'addresses': sorted(found)}

def where(seconds=0.0, seed=None):
    time.sleep(seconds)
    return {'device': os.environ.get('SELM_OPENCL_DEVICE')}

def crash(how, seconds=0.0):
    time.sleep(seconds)
    if how == 'abort':
        os.abort()
    if how == 'segv':
        os.kill(os.getpid(), signal.SIGSEGV)
    if how == 'exit0':
        os._exit(0)
    if how == 'raise':
        raise RuntimeError('an ordinary failure')
    return {'how': how}

def flaky(failures):
    """Aborts its process `failures` times (counted in its folder, the working directory), then returns."""
    count = int(open('attempts').read()) + 1 if os.path.exists('attempts') else 1
    open('attempts', 'w').write(str(count))
    if count <= failures:
        os.abort()
    return {'attempts': count}
'''


def functionSpec(tmp_path, output, runs, head='retries = 0'):
    (tmp_path / 'probes.py').write_text(PROBES)
    return '%s\noutput = "%s"\n%s' % (head, output, runs)


def test_a_local_cluster_listens_on_loopback_only_and_gives_each_worker_its_opencl_device(tmp_path):
    spec, out = tmp_path / 'spec.toml', tmp_path / 'out'
    spec.write_text(functionSpec(tmp_path, out, '[[runs]]\nfunction = "probes.py:listening"\n[[runs]]\nfunction = "probes.py:where"\n'
                                 'resources = {GPU = 1}\nargs = {seconds = 0.5}\nseeds = [1, 2, 3, 4]\n'))
    result = sweepCommand(spec, '--workers', '2', '--worker-resources', 'GPU=1', '--opencl-devices', '3,5', '--poll', '0.2')
    assert result.returncode == 0, result.stdout + result.stderr
    rows = readTable(out)
    assert rows[0]['result']['addresses'] == ['127.0.0.1']
    assert 'servers on 127.0.0.1 only (no dashboard)' in result.stdout
    # Each worker (GPU = 1) runs its runs on its own device of --opencl-devices.
    devices = {}
    for row in rows[1:]:
        devices.setdefault(row['worker'], set()).add(row['device'])
    assert sorted(map(sorted, devices.values())) == [['3'], ['5']]


def test_a_scheduler_with_tls_takes_the_clients_certificate(tmp_path):
    spec, out = tmp_path / 'spec.toml', tmp_path / 'out'
    spec.write_text(functionSpec(tmp_path, out, '[[runs]]\nfunction = "probes.py:where"\n'))
    with daskCluster(tmp_path / 'dask.log', [([], {})], tls=True) as cluster:
        assert cluster.address.startswith('tls://127.0.0.1:')
        result = sweepCommand(spec, '--scheduler', cluster.address, '--poll', '0.2', *cluster.security)
    assert result.returncode == 0, result.stdout + result.stderr
    assert readTable(out)[0]['status'] == 'done'
    half = sweepCommand(spec, '--scheduler', cluster.address, '--tls-cert', cluster.security[3])
    assert half.returncode == 2 and half.stderr.strip().splitlines() == [
        'error: --tls-ca-file and --tls-cert go together (and --tls-key where the certificate file lacks the key)']


# ----------------------------------------------------------------------------------------------
# Per-run dask resources and an OpenCL device per worker
# ----------------------------------------------------------------------------------------------

def test_runs_get_their_dask_resources_and_their_workers_opencl_device(scene, external, tmp_path):
    spec, out = tmp_path / 'spec.toml', tmp_path / 'out'
    opencl = '''[[runs]]
params = {what = "opencl"}
platform = "OpenCL"
resources = {GPU = 1}
system = "%(scene)s/system.xml"
integrator = "%(scene)s/selm.xml"
state = "%(scene)s/state.xml"
steps = 10
''' % {'scene': scene}
    spec.write_text(functionSpec(tmp_path, out, '[[runs]]\nparams = {what = "where"}\nfunction = "probes.py:where"\n'
                                 'resources = {GPU = 1}\nargs = {seconds = 0.2}\nseeds = [1, 2, 3]\n' + opencl))
    result = sweepCommand(spec, '--scheduler', external.address, '--poll', '0.2')
    assert result.returncode == 1, result.stdout + result.stderr
    rows = readTable(out)
    # Every run that needs a GPU went to the worker that has one, and read that worker's device.
    assert [(r['status'], r['worker'], r['device']) for r in rows[:3]] == [('done', external.names['gpu'], '7')] * 3
    # The device index reaches the OpenCL platform's DeviceIndex (this machine has no device 7).
    assert rows[3]['worker'] == external.names['gpu'] and rows[3]['status'] == 'failed'
    assert 'Illegal value for DeviceIndex: 7' in rows[3]['error'], rows[3]['error']


# ----------------------------------------------------------------------------------------------
# 8: a run that kills its process fails alone, with its signal; the sweep ends with its table
# ----------------------------------------------------------------------------------------------

CRASHES = {'abort': ('killed by SIGABRT (signal 6)', 'Fatal Python error: Aborted'),
           'segv': ('killed by SIGSEGV (signal 11)', 'Fatal Python error: Segmentation fault'),
           'exit0': ('exited with status 0 without writing result.json', '')}


@pytest.mark.parametrize('where', ['local', 'in-process'])
def test_a_run_that_kills_its_process_fails_alone_with_its_signal(scene, tmp_path, where):
    """On a LocalCluster: abort and segfault beside a run in progress and a simulation; --in-process: an exit
    without a result, an abort, a raised exception and a run that aborts once, then succeeds (retries = 1)."""
    crashes, others = (['abort', 'segv'], ['slow', 'simulation']) if where == 'local' else (['exit0', 'abort', 'raise'], ['flaky'])
    runs = ''.join('[[runs]]\nparams = {case = "%s"}\nfunction = "probes.py:crash"\nargs = {how = "%s"}\n' % (how, how)
                   for how in crashes)
    pieces = {'slow': '[[runs]]\nparams = {case = "slow"}\nfunction = "probes.py:crash"\nargs = {how = "none", seconds = 1.0}\n',
             'flaky': '[[runs]]\nparams = {case = "flaky"}\nfunction = "probes.py:flaky"\nargs = {failures = 1}\n',
             'simulation': '[[runs]]\nparams = {case = "simulation"}\nsystem = "%(s)s/system.xml"\nintegrator = "%(s)s/selm.xml"\n'
                           'state = "%(s)s/state.xml"\nplatform = "Reference"\nsteps = 100\nrecord = {interval = 10}\n' % {'s': scene}}
    runs += ''.join(pieces[o] for o in others)
    spec, out = tmp_path / 'spec.toml', tmp_path / 'out'
    spec.write_text(functionSpec(tmp_path, out, runs, head='retries = 1'))
    options = ['--workers', '2'] if where == 'local' else ['--in-process']
    result = sweepCommand(spec, '--poll', '0.2', *options)
    assert result.returncode == 1, result.stdout + result.stderr
    total = len(crashes) + len(others)
    assert 'sweep done: %d runs, %d done, %d failed; table' % (total, len(others), len(crashes)) in result.stdout, result.stdout
    rows = {r['case']: r for r in readTable(out)}
    assert {c: (rows[c]['status'], rows[c]['skipped']) for c in others} == {c: ('done', False) for c in others}
    for case in set(crashes) & set(CRASHES):
        what, trace = CRASHES[case]
        row = rows[case]
        assert row['status'] == 'failed' and what in row['error'] and '(2 attempts: ' in row['error'], row['error']
        assert '  failed  %s: %s' % (row['folder'], row['error']) in result.stdout
        with open(os.path.join(row['folder'], 'error.txt')) as f:
            text = f.read()
        assert text.startswith("the run's process " + what) and trace in text
    if where == 'local':
        assert rows['simulation']['frames'] == 10 and rows['slow']['how'] == 'none'
    else:
        assert rows['flaky']['attempts'] == 2
        # A raised exception is the run's result: failed at once, not run again.
        assert rows['raise']['status'] == 'failed' and rows['raise']['error'] == 'RuntimeError: an ordinary failure'
        assert readJson(os.path.join(rows['raise']['folder'], 'result.json'))['attempt'] == 1


# ----------------------------------------------------------------------------------------------
# Spec files and the paper's specs
# ----------------------------------------------------------------------------------------------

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
    with pytest.raises(SpecError, match='unknown key systme'):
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
        assert f.readline().strip().split(',') == ['x', 'seed', 'status', 'error', 'seconds', 'skipped', 'folder', 'worker', 'y', 'cwd']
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
                '--record-precision': ['double'], '--threads': ['1'], '--resume-every': ['300']}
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


@pytest.mark.parametrize('quick', [False, True])
def test_flow_example_specs_are_the_scripts_protocols(quick):
    """examples/sweeps/{colloid_poiseuille,sheared_suspension}_{quick,full}.toml run the points the scripts run with
    (--quick) and without, and report with the same sizes."""
    from openmmselm.sweep import loadFunction
    suffix = 'quick' if quick else 'full'
    colloid = loadFunction(os.path.join(SPECS, '..', 'colloid_poiseuille.py') + ':driftPoint').__globals__
    p = colloid['QUICK' if quick else 'FULL']
    sweep = loadSpec(os.path.join(SPECS, 'colloid_poiseuille_%s.toml' % suffix), output='/nonexistent')
    size = dict(level=p['level'], period=p['period'], width=p['width'])
    drifts = [r for r in sweep.runs if r.params['what'] == 'drift']
    diffusions = [r for r in sweep.runs if r.params['what'] == 'diffusion']
    assert [r.args['height'] for r in drifts] == p['heights'] and [r.args['height'] for r in diffusions] == p['diffusionHeights']
    for r in drifts:
        assert r.function.endswith('colloid_poiseuille.py:driftPoint') and {k: r.args[k] for k in size} == size
    for r in diffusions:
        assert r.function.endswith('colloid_poiseuille.py:diffusionPoint')
        assert {k: r.args[k] for k in ('level', 'period', 'width', 'steps', 'lag', 'dt')} == dict(size, steps=p['steps'], lag=p['lag'], dt=p['dt'])
    assert sweep.report['args'] == {'width': p['width']}
    shear = loadFunction(os.path.join(SPECS, '..', 'sheared_suspension.py') + ':shearPoint').__globals__
    p = shear['QUICK' if quick else 'FULL']
    sweep = loadSpec(os.path.join(SPECS, 'sheared_suspension_%s.toml' % suffix), output='/nonexistent')
    assert [r.args['density'] for r in sweep.runs] == list(shear['DENSITIES'])
    for r in sweep.runs:
        assert r.function.endswith('sheared_suspension.py:shearPoint') and r.args['trimers'] == p['trimers'][r.args['density']]
        assert {k: r.args[k] for k in ('wallSpeed', 'equilibrate', 'steps', 'profileInterval')} == {k: p[k] for k in ('wallSpeed', 'equilibrate', 'steps', 'profileInterval')}
        assert tuple(r.args['gridSize']) == tuple(p['gridSize'])
    assert sweep.report['args']['wallSpeed'] == p['wallSpeed'] and tuple(sweep.report['args']['gridSize']) == tuple(p['gridSize'])


def test_cpu_run_with_deterministic_transforms_continues_bit_for_bit_in_another_process(scene, tmp_path):
    """On the CPU platform the SELM kernel times its FFTW plans in each process; with deterministicTransforms (in
    the integrator XML) it uses the Reference kernel's plans, so a run stopped in one process and resumed in another
    records exactly what one uninterrupted process records."""
    xml = open(os.path.join(scene, 'selm.xml')).read()
    assert 'deterministicTransforms="0"' in xml
    integrator = str(tmp_path / 'deterministic.xml')
    with open(integrator, 'w') as f:
        f.write(xml.replace('deterministicTransforms="0"', 'deterministicTransforms="1"'))
    full = tinyRun(scene, steps=300, integrator=integrator, platform='CPU', threads=1, seed=SEED_BASE)
    half = tinyRun(scene, steps=150, integrator=integrator, platform='CPU', threads=1, seed=SEED_BASE)
    command = [sys.executable, '-m', 'openmmselm.tools.run']
    continued, alone = str(tmp_path / 'continued'), str(tmp_path / 'alone')
    for argv in (half.runnerArguments(continued), full.runnerArguments(continued), full.runnerArguments(alone)):
        subprocess.run(command + argv, check=True, capture_output=True, timeout=300)
    with open(continued + '_meta.json') as f:
        assert len(json.load(f)['resumedAtSteps']) == 1
    assertSameRecording(loadTrajectory(continued), loadTrajectory(alone))
