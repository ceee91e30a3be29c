"""The task of one sweep run (openmmselm.sweep submits it to dask, or calls it under the client with --in-process):
it starts the run's own process (python3 -m openmmselm._sweeprun), waits for it, stops it when the scheduler
releases the task (its client cancelled it or went away) or the worker closes, starts it again `retries` times
when it dies without a result, and then records the failure (the signal or the exit status, the end of its
stderr) in the run's folder. Its return value is the run's record; the client takes the status from the folder.
"""
import collections
import json
import os
import signal
import subprocess
import sys
import threading

from ._sweeplock import HEARTBEAT, TIMEOUT, FolderLock
from ._sweeprun import EXIT_HELD, readJson as _readJson, writeJson as _writeJson

__all__ = ['runTask', 'writeFailure', 'RETRIES', 'signalName']

#: Restarts of a run whose process died (a signal, an exit without a result) before it is reported failed.
RETRIES = 2
#: Seconds a stopped run's process is given to write its resume point before it is killed.
STOP_GRACE = 60.0


def signalName(number):
    try:
        return signal.Signals(number).name
    except ValueError:
        return 'signal %d' % number


def _describeExit(code):
    if code < 0:
        return 'killed by %s (signal %d)' % (signalName(-code), -code)
    if code > 128 and code - 128 in signal.valid_signals():
        return 'stopped by %s (exit status %d) before its end' % (signalName(code - 128), code)
    return 'exited with status %d without writing result.json' % code


def _currentWorker():
    if 'distributed' not in sys.modules:       # --in-process: no dask here (and no need to import it)
        return None
    from distributed import get_worker
    try:
        return get_worker()
    except ValueError:
        return None


def _taskCancelled(worker, key):
    """Whether the scheduler released this task (its client cancelled it or went away) or the worker closes."""
    if worker is None:
        return False
    if 'clos' in str(getattr(worker, 'status', '')):
        return True
    tasks = getattr(getattr(worker, 'state', worker), 'tasks', {})
    task = tasks.get(key)
    return task is None or task.state in ('cancelled', 'released', 'forgotten')


class _Tail:
    """The last `size` characters of a stream, read by a thread."""

    def __init__(self, stream, size=20000):
        self.chunks, self.size = collections.deque(), size
        self._thread = threading.Thread(target=self._read, args=(stream,), daemon=True)
        self._thread.start()

    def _read(self, stream):
        kept = 0
        for line in iter(stream.readline, b''):
            self.chunks.append(line)
            kept += len(line)
            while kept > self.size and len(self.chunks) > 1:
                kept -= len(self.chunks.popleft())
        stream.close()

    def text(self):
        self._thread.join(timeout=5)
        return b''.join(self.chunks).decode(errors='replace')


def _stopChild(process):
    if process.poll() is None:
        process.send_signal(signal.SIGTERM)
        try:
            process.wait(timeout=STOP_GRACE)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def _runChild(payload, env, cancelled):
    """Run openmmselm._sweeprun with the payload; (exit status or None when cancelled, stdout, stderr)."""
    process = subprocess.Popen([sys.executable, '-m', 'openmmselm._sweeprun'], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, env=env, start_new_session=True)
    out, err = _Tail(process.stdout), _Tail(process.stderr)
    try:
        try:
            process.stdin.write(json.dumps(payload).encode())
            process.stdin.close()
        except BrokenPipeError:
            pass
        while True:
            try:
                code = process.wait(timeout=0.25)
                break
            except subprocess.TimeoutExpired:
                pass
            if cancelled():
                _stopChild(process)
                return None, out.text(), err.text()
    except BaseException:     # Ctrl-C (--in-process) or SIGTERM of the client: the run stops with a resume point
        _stopChild(process)
        raise
    return code, out.text(), err.text()


def _childEnvironment(payload, worker):
    env = dict(os.environ)
    package = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env['PYTHONPATH'] = package + (os.pathsep + env['PYTHONPATH'] if env.get('PYTHONPATH') else '')
    devices = payload.get('devices')
    if devices:
        index = worker.name if worker is not None and isinstance(worker.name, int) else 0
        env['SELM_OPENCL_DEVICE'] = str(devices[index % len(devices)])
    return env


def writeFailure(payload, error, detail):
    """result.json (failed) and error.txt of a run whose process left no result, under the folder's lock."""
    folder = payload['folder']
    record = {'settings': payload['run'], 'key': payload['key'], 'name': payload['name'], 'kind': payload['kind'],
              'folder': folder, 'session': payload['session'], 'status': 'failed', 'error': error, 'result': {},
              'seconds': (_readJson(os.path.join(folder, 'time.json')) or {}).get('seconds'),
              'host': os.uname().nodename}
    lock = FolderLock(folder, payload.get('lockTimeout', TIMEOUT), payload.get('heartbeat', HEARTBEAT))
    if lock.acquire(grace=1.0) is None:
        try:
            with open(os.path.join(folder, 'error.txt'), 'w') as f:
                f.write(error + '\n\n' + detail)
            _writeJson(os.path.join(folder, 'result.json'), record)
        finally:
            lock.release()
    return record


def runTask(payload):
    """Run one run (the payload of Sweep) in a process of its own, restarting it `retries` times when the process
    dies; its record (from its folder's result.json), or {'status': 'held' | 'cancelled'}."""
    worker = _currentWorker()
    env = _childEnvironment(payload, worker)
    where = worker.address if worker is not None else 'client %s pid %d' % (os.uname().nodename, os.getpid())
    attempts = 1 + int(payload.get('retries', 0))
    folder = payload['folder']
    os.makedirs(folder, exist_ok=True)
    deaths = []
    for attempt in range(1, attempts + 1):
        code, out, err = _runChild(dict(payload, attempt=attempt, worker=where), env,
                                   lambda: _taskCancelled(worker, payload.get('taskKey')))
        if code is None:
            return {'status': 'cancelled', 'name': payload['name'], 'error': 'cancelled', 'worker': where}
        if code == EXIT_HELD:
            try:
                holder = json.loads(out)['held']
            except (ValueError, KeyError, TypeError):
                holder = {}
            return {'status': 'held', 'name': payload['name'], 'worker': where,
                    'error': 'its folder is ' + FolderLock.describe(holder) + ': another process runs it'}
        record = _readJson(os.path.join(folder, 'result.json'))
        if code == 0 and record and record.get('key') == payload['key'] and record.get('status') in ('done', 'failed'):
            return dict(record, worker=where, restarts=deaths)
        deaths.append(_describeExit(code))
        detail = err
    error = "the run's process %s on %s" % (deaths[-1], where)
    if attempts > 1:
        error += ' (%d attempts: %s)' % (attempts, '; '.join(deaths))
    return dict(writeFailure(payload, error, "its stderr's end:\n" + detail), worker=where, restarts=deaths)
