"""One run of a sweep, in a process of its own (openmmselm.sweep starts it; its worker or client waits for it):

    python3 -m openmmselm._sweeprun < PAYLOAD.json

The payload: the run's settings, its folder, its key and the key's parts (openmmselm._sweepkey), the sweep's
session. The process holds the folder's lock (openmmselm._sweeplock) while it writes there; a live holder
elsewhere makes it exit with EXIT_HELD, writing nothing. A finished run with the same key is left as it is.
A folder last written with another key starts afresh (its files removed), except a simulation whose key
differs only in more steps: its recording is extended. The run's status goes to FOLDER/result.json, a
failure's traceback to FOLDER/error.txt. SIGTERM or SIGINT, or the death of the parent (a lost worker), stops a
simulation at its next block of steps with a resume point, without a result (exit 128 + the signal).
"""
import contextlib
import faulthandler
import hashlib
import json
import os
import shutil
import signal
import sys
import threading
import time
import traceback

import numpy as np

from ._sweepkey import extendsOnly, changes, sceneKey
from ._sweeplock import HEARTBEAT, TIMEOUT, FolderLock

__all__ = ['main', 'ProgressFile', 'recordingHash', 'readJson', 'writeJson', 'EXIT_HELD']

#: Exit status of a run whose folder a live process holds (EX_TEMPFAIL).
EXIT_HELD = 75


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (tuple, set)):
        return list(value)
    raise TypeError('not JSON-able: %r' % type(value).__name__)


def writeJson(path, value):
    partial = path + '.partial'
    with open(partial, 'w') as f:
        json.dump(value, f, indent=1, default=_jsonable)
    os.replace(partial, path)


def readJson(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


class ProgressFile:
    """An OpenMM reporter writing FOLDER/progress.json (step, total, steps per second, pid and parent pid) at most
    once a second."""

    def __init__(self, folder, session, startStep, total, interval):
        self.path = os.path.join(folder, 'progress.json')
        self.session, self.startStep, self.total, self.interval = session, startStep, total, max(1, int(interval))
        self._last = None
        self._written = 0.0

    def describeNextReport(self, simulation):
        return (self.interval - simulation.currentStep % self.interval, False, False, False, False, False)

    def report(self, simulation, state):
        now = time.time()
        step = simulation.currentStep - self.startStep
        speed = None
        if self._last is not None and step > self._last[1]:
            speed = (step - self._last[1]) / (now - self._last[0])
        if self._last is None or now - self._written >= 1.0 or step >= self.total:
            self.write('running', step, speed)
            self._written = now
        if self._last is None or now - self._last[0] >= 5.0:
            self._last = (now, step)

    def write(self, phase, step=0, speed=None):
        writeJson(self.path, {'session': self.session, 'phase': phase, 'step': step, 'total': self.total,
                              'stepsPerSecond': speed, 'pid': os.getpid(), 'ppid': os.getppid(), 'time': time.time()})


def recordingHash(prefix):
    """SHA-256 over every recorded array (name, dtype, shape, bytes) of PREFIX_00000.npz, ...: equal exactly when
    the recordings are bit-identical (the .npz files themselves carry their write times)."""
    from .tools.recorder import loadTrajectory
    trajectory = loadTrajectory(prefix)
    digest = hashlib.sha256()
    for key in sorted(trajectory):
        array = np.ascontiguousarray(trajectory[key])
        digest.update(('%s %s %s;' % (key, array.dtype.str, array.shape)).encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


class Clock:
    """The run's wall seconds over all its sittings, in FOLDER/time.json (saved every second, so a killed sitting
    loses at most a second of its count)."""

    def __init__(self, folder, fresh):
        self.path = os.path.join(folder, 'time.json')
        self.before = 0.0 if fresh else float((readJson(self.path) or {}).get('seconds', 0.0))
        self.start = time.time()
        self._saving = threading.Lock()      # the heartbeat thread and the run both save

    @property
    def seconds(self):
        return self.before + time.time() - self.start

    def save(self):
        with self._saving:
            writeJson(self.path, {'seconds': self.seconds})


def _clearFolder(folder):
    """Remove what an earlier run with another key left (everything but the lock)."""
    for name in os.listdir(folder):
        if name == 'lock.json' or name.startswith('lock.json.'):
            continue
        path = os.path.join(folder, name)
        if os.path.isdir(path) and not os.path.islink(path):
            shutil.rmtree(path)
        else:
            os.remove(path)


def _writeText(path, text):
    with open(path + '.partial', 'w') as f:
        f.write(text)
    os.replace(path + '.partial', path)


def sceneFiles(run, folder, parts):
    """(system, integrator, state) files of the run: its own, or in FOLDER/scene/ the builder's scene and the
    integrator with its settings applied, made again when what they are made from changed (scene/key.json)."""
    files = [run.system, run.integrator, run.state]
    if not run.builder and not run.integratorSettings:
        return files
    import openmm as mm
    from .sweep import loadFunction
    from .tools.run import readXml
    scene = os.path.join(folder, 'scene')
    keyPath = os.path.join(scene, 'key.json')
    wanted = sceneKey(parts)
    targets = [os.path.join(scene, n) for n in ('system.xml', 'integrator.xml', 'state.xml')]
    settled = os.path.join(scene, 'integrator_settings.xml')
    if (readJson(keyPath) or {}).get('key') != wanted:
        if os.path.exists(scene):
            shutil.rmtree(scene)
        os.makedirs(scene)
        if run.builder:
            built = loadFunction(run.builder)(**run.builderArgs)
            if isinstance(built, dict):
                built = (built['system'], built['integrator'], built['state'])
            for obj, target in zip(built, targets):
                _writeText(target, mm.XmlSerializer.serialize(obj))
        if run.integratorSettings:
            integrator = readXml(targets[1] if run.builder else files[1], 'Integrator')
            for name, value in run.integratorSettings.items():
                setter = getattr(integrator, 'set' + name[:1].upper() + name[1:], None)
                if setter is None:
                    raise ValueError('integratorSettings: %s has no setter set%s' % (type(integrator).__name__, name))
                setter(*value) if isinstance(value, list) else setter(value)
            _writeText(settled, mm.XmlSerializer.serialize(integrator))
        writeJson(keyPath, {'key': wanted})    # last: a failed build leaves no key, and is made again
    if run.builder:
        files = list(targets)
    if run.integratorSettings:
        files[1] = settled
    return files


def _deviceIndex(run):
    """The OpenCL (or CUDA) DeviceIndex of this process (SELM_OPENCL_DEVICE, set per worker), else None."""
    value = os.environ.get('SELM_OPENCL_DEVICE', '').strip()
    if not value or run.platform not in ('OpenCL', 'CUDA'):
        return None
    if not value.isdigit():
        raise ValueError('SELM_OPENCL_DEVICE must be a device index (an integer >= 0), not %r' % value)
    return value


def _simulate(run, folder, session, parts, stop):
    import openmm.unit as unit
    from .tools import run as runner
    from .tools.recorder import loadTrajectory
    system, integrator, state = sceneFiles(run, folder, parts)
    prefix = os.path.join(folder, 'recording')
    argv = run.runnerArguments(prefix, system, integrator, state) + ['--log', os.path.join(folder, 'log.csv')]
    device = _deviceIndex(run)
    if device is not None:
        argv += ['--device-index', device]
    if run.finalState:
        argv += ['--final-state', os.path.join(folder, 'final_state.xml')]
    startStep = runner.readXml(state, 'State').getStepCount()
    total = run.equilibrate + run.steps
    progress = ProgressFile(folder, session, startStep, total, min(100, max(1, total // 100)))
    progress.write('starting')
    with open(os.path.join(folder, 'stdout.txt'), 'a') as out, contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        simulation = runner.main(argv, stop=stop, reporters=[progress])
    if simulation.stopped:
        progress.write('stopped', simulation.currentStep - startStep)
        return None
    trajectory = loadTrajectory(prefix)
    meta = trajectory.meta
    context = simulation.context
    platform = context.getPlatform()
    return {'steps': run.steps, 'frames': int(len(trajectory['steps'])) if 'steps' in trajectory else 0,
            'finalStep': int(simulation.currentStep), 'simulatedPs': context.getState().getTime().value_in_unit(unit.picosecond),
            'secondsPerStep': meta.get('secondsPerStep'), 'sittings': 1 + len(meta.get('resumedAtSteps', [])),
            'platform': platform.getName(),
            'deviceIndex': platform.getPropertyValue(context, 'DeviceIndex') if 'DeviceIndex' in platform.getPropertyNames() else None,
            'recording': prefix, 'recordingHash': recordingHash(prefix)}


def _callFunction(run, folder, session):
    from .sweep import loadFunction
    ProgressFile(folder, session, 0, 1, 1).write('running')
    args = dict(run.args)
    if run.seed is not None:
        args.setdefault('seed', run.seed)
    with contextlib.chdir(folder) if hasattr(contextlib, 'chdir') else _chdir(folder):
        result = loadFunction(run.function)(**args)
    if not isinstance(result, dict):
        raise TypeError('%s returned %s, not a dict of results' % (run.function, type(result).__name__))
    return json.loads(json.dumps(result, default=_jsonable))


@contextlib.contextmanager
def _chdir(folder):
    before = os.getcwd()
    os.chdir(folder)
    try:
        yield
    finally:
        os.chdir(before)


def execute(run, folder, payload, stop, clockHolder):
    """Run it into folder (under its lock); the result record, or None when stopped before the end."""
    key, parts, session = payload['key'], payload['parts'], payload['session']
    resultPath, errorPath = os.path.join(folder, 'result.json'), os.path.join(folder, 'error.txt')
    finished = readJson(resultPath)
    if finished and finished.get('status') == 'done' and finished.get('key') == key:
        return finished
    previous = readJson(os.path.join(folder, 'run.json')) or {}
    fresh = previous.get('key') != key
    if fresh and run.kind == 'simulation' and extendsOnly(previous.get('parts'), parts):
        fresh, why = False, 'extends the recording (%s)' % ', '.join(changes(previous.get('parts'), parts))
    elif fresh:
        why = 'afresh' + (' (%s)' % ', '.join(changes(previous.get('parts'), parts)) if previous else '')
    else:
        why = 'continues'
    if fresh:
        _clearFolder(folder)
    clock = clockHolder.setdefault('clock', Clock(folder, fresh))
    clock.save()
    writeJson(os.path.join(folder, 'run.json'), {'settings': run.settings(), 'key': key, 'parts': parts})
    for path in (resultPath, errorPath):
        if os.path.exists(path):
            os.remove(path)
    with open(os.path.join(folder, 'stdout.txt'), 'a') as out:
        out.write('openmmselm.sweep: %s on %s pid %d, attempt %d: %s\n'
                  % (time.strftime('%Y-%m-%d %H:%M:%S'), os.uname().nodename, os.getpid(), payload.get('attempt', 1), why))
    record = {'settings': run.settings(), 'key': key, 'name': payload['name'], 'kind': run.kind, 'folder': folder,
              'session': session}
    try:
        result = _callFunction(run, folder, session) if run.function else _simulate(run, folder, session, parts, stop)
        if result is None:
            clock.save()
            return None
        record.update(status='done', error='', result=result)
    except (Exception, SystemExit) as error:    # a failed run is a result (SystemExit: the runner's argparse)
        record.update(status='failed', error='%s: %s' % (type(error).__name__, error), result={})
        with open(errorPath, 'w') as f:
            f.write(traceback.format_exc())
    clock.save()
    record.update(seconds=clock.seconds, host=os.uname().nodename, pid=os.getpid(), attempt=payload.get('attempt', 1))
    writeJson(resultPath, record)
    ProgressFile(folder, session, 0, 0, 1).write(record['status'])
    return record


def main():
    faulthandler.enable()     # a crash (SIGSEGV, abort) prints the Python stack to stderr, which the task keeps
    payload = json.load(sys.stdin)
    from .sweep import Run
    from .tools.run import StopRequest
    run, folder = Run(**payload['run']), payload['folder']
    os.makedirs(folder, exist_ok=True)
    lock = FolderLock(folder, payload.get('lockTimeout', TIMEOUT), payload.get('heartbeat', HEARTBEAT),
                      about={'worker': payload.get('worker'), 'session': payload.get('session')})
    holder = lock.acquire()
    if holder is not None:
        json.dump({'held': holder}, sys.stdout)
        return EXIT_HELD
    stop, parent, clock, saved = StopRequest(), os.getppid(), {}, [time.time()]
    if run.kind == 'simulation':
        stop.install()

    def tick():
        if os.getppid() != parent and not stop.requested:    # orphaned: its worker (or client) is gone
            if run.kind != 'simulation':
                lock.release()
                os._exit(128 + signal.SIGHUP)
            stop.request(signal.SIGHUP)
        if stop.requested and not lock._stopping:
            lock.stopping()
        if 'clock' in clock and time.time() - saved[0] >= 1.0:
            clock['clock'].save()
            saved[0] = time.time()
    lock.start(tick)
    try:
        record = execute(run, folder, payload, stop, clock)
    finally:
        lock.release()
    return 0 if record is not None else stop.exitStatus


if __name__ == '__main__':
    from openmmselm._sweeprun import main as _main
    sys.exit(_main())
