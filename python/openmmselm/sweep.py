"""Sweeps: many independent runs on dask.distributed, from one machine to a cluster without changing a line.

    python3 -m openmmselm.sweep SPEC.toml [--output DIR] [--workers N] [--scheduler ADDRESS] [--dry-run]

or from Python:

    from openmmselm.sweep import Run, Sweep, grid, replicas
    base = Run(system='scene/system.xml', integrator='scene/selm.xml', state='scene/state.xml', steps=10000,
               record={'interval': 100})
    runs = replicas(grid(base, drag=[2e4, 4e4]), 4, firstSeed=1)      # 2 drags x 4 seeds: 8 runs
    table = Sweep(runs, 'out/drag_scan').run()                         # a LocalCluster, one worker per core

A run is one of two kinds:
  simulation  a scene (System, integrator and State XML files, or builder = 'module:function' returning the three
              objects), integrator settings (setter name -> value, e.g. {'StepSize': 0.05}), Context global
              parameters, platform and threads (default CPU, 1 thread), steps (after `equilibrate` steps), seed
              and what to record (openmmselm.tools.recorder's interval, lag, fluidInterval, chunk, precision). It is the
              XML runner (openmmselm.tools.run) with --record and --resume: its recording, log and resume points go to
              the run's folder, and run.runnerArguments gives the equivalent `python3 -m openmmselm.tools.run` command.
  function    function = 'module:function' or 'path/to/file.py:function' called with `args` (plus seed=, when the
              run has a seed), returning a dict (JSON-able: numbers, strings, lists, numpy arrays); for scan
              points that are not time stepping (the steady mobility probes of Figs. 5-10).
A run's parameters (the grid's and replicas' values, plus `params`) key it in the results table and name its
folder, OUTPUT/runs/NAME (name: 'key=value_key=value', deterministic). Strings in a run may use {name} for a
parameter and {output} for the sweep's folder.

Faults: every simulation writes resume points (the recorder's, one with every chunk); a task is idempotent (it
skips a finished run and resumes an unfinished one), so when a worker dies dask runs it again elsewhere and it
continues from its last resume point: for SELMChannelIntegrator on Reference bit for bit the uninterrupted
recording (on CPU to round-off, the FFTW plans being timed per process; OpenMM 7.7's CPU LangevinIntegrator
continues with another valid noise history; docs/sweeps.md). A rerun of
the same sweep skips finished runs (same settings: OUTPUT/runs/NAME/result.json) and resumes unfinished ones. A run
that fails (bad input, a particle through a wall) is reported with its error in the table and in
OUTPUT/runs/NAME/error.txt; the others go on.

Progress: each run writes OUTPUT/runs/NAME/progress.json (step, total, steps per second, pid); the client prints
one line per update: runs done, running, queued, failed, and each running run's percentage and speed, and dask's
dashboard link where the dashboard is installed (Debian's python3-bokeh).

Results: OUTPUT/sweep.csv and OUTPUT/sweep.json, one row per run: its parameters, status, error, seconds, folder
and the scalar results (simulations: steps, frames, secondsPerStep, recordingHash, a SHA-256 of the recorded
arrays, the same for bit-identical recordings). A spec's [report] function(table, output, **args) then makes the
figures. Spec files (TOML or JSON) are described in docs/sweeps.md.
"""
import argparse
import contextlib
import copy
import csv
import dataclasses
import hashlib
import importlib
import importlib.util
import itertools
import json
import math
import os
import re
import sys
import time
import traceback
import uuid

import numpy as np

__all__ = ['Run', 'Sweep', 'grid', 'replicas', 'loadSpec', 'execute', 'recordingHash', 'main']

RECORD_KEYS = ('interval', 'lag', 'fluidInterval', 'chunk', 'precision')
#: Run settings that a grid axis of the same name sets.
_AXIS_FIELDS = ('steps', 'equilibrate', 'seed', 'platform', 'threads', 'reportInterval')
_DICT_FIELDS = ('args', 'parameters', 'record', 'integratorSettings', 'builderArgs')


@dataclasses.dataclass
class Run:
    """One independent run of a sweep (see the module docstring). Paths are made absolute when the Sweep is made."""
    params: dict = dataclasses.field(default_factory=dict)        # labels of the run (with grid values and seed: its key)
    # A simulation: the scene as XML files, or a builder 'module:function' returning {'system', 'integrator', 'state'}
    system: str = None
    integrator: str = None
    state: str = None
    builder: str = None
    builderArgs: dict = dataclasses.field(default_factory=dict)
    integratorSettings: dict = dataclasses.field(default_factory=dict)  # setter name -> value ({'stepSize': 0.05}, ps)
    parameters: dict = dataclasses.field(default_factory=dict)    # Context global parameters (the runner's --set)
    platform: str = 'CPU'
    threads: int = 1                                              # the CPU platform's Threads; None: every core
    steps: int = 0                                                # recorded steps
    equilibrate: int = 0                                          # steps before recording
    seed: int = None                                              # replaces the integrator's random number seed
    record: dict = dataclasses.field(default_factory=lambda: {'interval': 100})  # TrajectoryRecorder settings (steps)
    reportInterval: int = 1000                                    # steps between lines of log.csv
    finalState: bool = False                                      # write final_state.xml
    # A function run: 'module:function' or 'file.py:function', called with args (and seed=)
    function: str = None
    args: dict = dataclasses.field(default_factory=dict)

    @property
    def kind(self):
        return 'function' if self.function else 'simulation'

    @property
    def key(self):
        """The run's parameters, with its seed when it has one: its row's key in the table."""
        key = dict(self.params)
        if self.seed is not None:
            key.setdefault('seed', self.seed)
        return key

    @property
    def name(self):
        """The folder name: 'key=value_key=value' in the parameters' order, characters outside [A-Za-z0-9.+-] as
        '-'; a long one is cut and ends with a hash of the whole."""
        key = self.key
        if not key:
            return 'run'
        text = '_'.join('%s=%s' % (k, _text(v)) for k, v in key.items())
        text = re.sub(r'[^A-Za-z0-9.+=_-]', '-', text)
        if len(text) > 120:
            text = text[:100] + '-' + hashlib.sha256(text.encode()).hexdigest()[:12]
        return text

    def check(self):
        """ValueError naming the setting, the value and what is allowed, for a run that cannot be run."""
        files = [self.system, self.integrator, self.state]
        if self.function:
            if any(files) or self.builder:
                raise ValueError('Run %s: function=%r is a function run: it takes no system/integrator/state/builder'
                                 % (self.name, self.function))
            _splitTarget(self.function, 'function')
            return self
        if self.builder:
            if any(files):
                raise ValueError('Run %s: builder=%r builds the scene: give no system/integrator/state files' % (self.name, self.builder))
            _splitTarget(self.builder, 'builder')
        elif not all(files):
            raise ValueError('Run %s: a simulation needs system, integrator and state XML files (given %s) or a builder'
                             % (self.name, dict(zip(('system', 'integrator', 'state'), files))))
        for name in ('steps', 'equilibrate'):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < 0:
                raise ValueError('Run %s: %s must be an integer >= 0, not %r' % (self.name, name, value))
        if self.steps < 1:
            raise ValueError('Run %s: steps must be >= 1, not %r' % (self.name, self.steps))
        if self.threads is not None and (not isinstance(self.threads, (int, np.integer)) or self.threads < 1):
            raise ValueError('Run %s: threads must be an integer >= 1 (or None: every core), not %r' % (self.name, self.threads))
        unknown = set(self.record) - set(RECORD_KEYS)
        if unknown:
            raise ValueError('Run %s: record has unknown settings %s (known: %s)' % (self.name, sorted(unknown), list(RECORD_KEYS)))
        if int(self.record.get('interval', 100)) < 1:
            raise ValueError('Run %s: record interval must be >= 1 step, not %r' % (self.name, self.record['interval']))
        if self.record.get('precision', 'double') not in ('double', 'single'):
            raise ValueError("Run %s: record precision must be 'double' or 'single', not %r" % (self.name, self.record['precision']))
        return self

    def settings(self):
        """Everything that defines the run (a finished run with other settings is run again)."""
        return json.loads(json.dumps(dataclasses.asdict(self), default=_jsonable, sort_keys=True))

    def runnerArguments(self, prefix, system=None, integrator=None, state=None):
        """The openmmselm.tools.run argument list of this simulation recording to `prefix`; system, integrator and state
        replace the run's files (the task gives its folder's copies for a builder's scene or integrator settings)."""
        r = dict({'interval': 100, 'lag': 0, 'fluidInterval': 0, 'chunk': 1000, 'precision': 'double'}, **self.record)
        argv = [system or self.system, integrator or self.integrator, state or self.state, '--steps', str(self.steps),
                '--platform', self.platform, '--report-interval', str(self.reportInterval), '--record', prefix,
                '--record-interval', str(r['interval']), '--record-lag', str(r['lag']), '--fluid-interval', str(r['fluidInterval']),
                '--record-chunk', str(r['chunk']), '--record-precision', r['precision'], '--resume']
        if self.threads is not None:
            argv += ['--threads', str(self.threads)]
        if self.equilibrate:
            argv += ['--equilibrate', str(self.equilibrate)]
        if self.seed is not None:
            argv += ['--seed', str(self.seed)]
        for name, value in self.parameters.items():
            argv += ['--set', '%s=%r' % (name, float(value))]
        return argv


def _text(value):
    if isinstance(value, float) and value == int(value) and abs(value) < 1e15:
        return repr(value)
    return str(value)


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (tuple, set)):
        return list(value)
    raise TypeError('not JSON-able: %r' % type(value).__name__)


# ----------------------------------------------------------------------------------------------
# Building sweeps
# ----------------------------------------------------------------------------------------------

def grid(base, **axes):
    """The runs of every combination of the axes' values: each axis name is a parameter of the run; the names
    %s set those settings of the run, 'args.NAME' a function argument, 'parameters.NAME' a Context parameter,
    'record.NAME' a recorder setting, 'integratorSettings.NAME' an integrator setter, 'builderArgs.NAME' a builder
    argument; any other name (e.g. 'integrator': selm or langevin) only keys the run and fills {name} in its
    strings (file names). base: a Run or a list of Runs (each expanded).""" % (', '.join(_AXIS_FIELDS),)
    bases = base if isinstance(base, (list, tuple)) else [base]
    runs = []
    names = list(axes)
    for b in bases:
        for values in itertools.product(*(list(axes[n]) for n in names)):
            run = copy.deepcopy(b)
            for n, v in zip(names, values):
                _setField(run, n, v)
                run.params[n.split('.')[-1]] = v
            runs.append(run)
    return runs


def replicas(base, n, firstSeed=1):
    """n copies of each run with seeds firstSeed, firstSeed + 1, ... (the seed keys the run)."""
    if n < 1:
        raise ValueError('replicas: n must be >= 1, not %r' % n)
    return grid(base, seed=range(firstSeed, firstSeed + n))




def _setField(run, name, value):
    head, _, rest = name.partition('.')
    if rest:
        if head not in _DICT_FIELDS:
            raise ValueError('grid axis %r: only %s take a dotted name' % (name, list(_DICT_FIELDS)))
        getattr(run, head)[rest] = value
    elif name in _AXIS_FIELDS:
        setattr(run, name, value)


def _substitute(value, fields):
    """{name} in strings (recursively) replaced by fields[name]; unknown names are left as they are."""
    if isinstance(value, str):
        return re.sub(r'\{([A-Za-z_][A-Za-z0-9_]*)\}', lambda m: _text(fields[m.group(1)]) if m.group(1) in fields else m.group(0), value)
    if isinstance(value, dict):
        return {k: _substitute(v, fields) for k, v in value.items()}
    if isinstance(value, list):
        return [_substitute(v, fields) for v in value]
    return value


def _resolve(path, base):
    """A file path made absolute against base; 'module:function' targets and absolute paths are left alone."""
    if path is None or os.path.isabs(path):
        return path
    return os.path.normpath(os.path.join(base, path))


def _resolveTarget(target, base):
    file, _, function = target.rpartition(':')
    if file.endswith('.py'):
        return _resolve(file, base) + ':' + function
    return target


def _splitTarget(target, what):
    module, sep, function = str(target).rpartition(':')
    if not sep or not module or not function:
        raise ValueError("%s must be 'module:function' or 'path/to/file.py:function', not %r" % (what, target))
    return module, function


def loadFunction(target):
    """The function named by 'package.module:function' or '/path/to/file.py:function'."""
    module, function = _splitTarget(target, 'a function')
    if module.endswith('.py'):
        name = 'openmmselm_sweep_' + hashlib.sha256(os.path.abspath(module).encode()).hexdigest()[:12]
        loaded = sys.modules.get(name)
        if loaded is None:
            if not os.path.exists(module):
                raise FileNotFoundError('no file %s (of %r)' % (module, target))
            spec = importlib.util.spec_from_file_location(name, module)
            loaded = importlib.util.module_from_spec(spec)
            sys.modules[name] = loaded
            # As when the file runs as a script, its own folder is on the path: it may import its neighbours
            # (the figure examples share examples/figure_common.py).
            folder = os.path.dirname(os.path.abspath(module))
            added = folder not in sys.path
            if added:
                sys.path.insert(0, folder)
            try:
                spec.loader.exec_module(loaded)
            except BaseException:
                del sys.modules[name]
                raise
            finally:
                if added:
                    sys.path.remove(folder)
    else:
        loaded = importlib.import_module(module)
    if not hasattr(loaded, function):
        raise ValueError('%s has no function %r' % (module, function))
    return getattr(loaded, function)


_FIELDS = {f.name for f in dataclasses.fields(Run)}


# ----------------------------------------------------------------------------------------------
# Spec files
# ----------------------------------------------------------------------------------------------

_GROUP_KEYS = _FIELDS | {'grid', 'replicas', 'firstSeed', 'seeds'}
_SPEC_KEYS = {'output', 'workers', 'retries', 'prepare', 'report', 'defaults', 'runs', 'description'}


def loadSpec(path, output=None):
    """A Sweep from a TOML or JSON spec file (docs/sweeps.md). Relative paths in it are relative to the spec's folder;
    {output} is the sweep's folder (output, else the spec's `output` relative to the current directory)."""
    with open(path, 'rb') as f:
        if path.endswith('.json'):
            spec = json.load(f)
        else:
            import tomllib
            spec = tomllib.load(f)
    unknown = set(spec) - _SPEC_KEYS
    if unknown:
        raise ValueError('%s: unknown settings %s (known: %s)' % (path, sorted(unknown), sorted(_SPEC_KEYS)))
    base = os.path.dirname(os.path.abspath(path))
    output = os.path.abspath(output or spec.get('output') or os.path.splitext(os.path.basename(path))[0])
    fields = {'output': output, 'spec': base}
    defaults = spec.get('defaults', {})
    runs = []
    groups = spec.get('runs', [])
    if not groups:
        raise ValueError('%s: no [[runs]]' % path)
    for index, group in enumerate(groups):
        group = dict(defaults, **group)
        for key in ('params', 'args', 'parameters', 'record', 'integratorSettings', 'builderArgs'):
            if key in defaults and key in group and group[key] is not defaults[key]:
                group[key] = dict(defaults[key], **group[key])
        unknown = set(group) - _GROUP_KEYS
        if unknown:
            raise ValueError('%s: [[runs]] %d has unknown settings %s (known: %s)' % (path, index, sorted(unknown), sorted(_GROUP_KEYS)))
        axes = dict(group.pop('grid', {}))
        if 'seeds' in group:
            axes['seed'] = list(group.pop('seeds'))
        count, firstSeed = group.pop('replicas', None), group.pop('firstSeed', 1)
        run = Run(**{k: copy.deepcopy(v) for k, v in group.items()})
        expanded = grid(run, **axes) if axes else [run]
        if count is not None:
            expanded = replicas(expanded, int(count), int(firstSeed))
        for r in expanded:
            runs.append(_finish(r, dict(fields, **r.key), base))
    prepare = spec.get('prepare')
    report = spec.get('report')
    for what, step in (('prepare', prepare), ('report', report)):
        if step is not None and 'function' not in step:
            raise ValueError('%s: [%s] needs function = "module:function"' % (path, what))
    prepare = prepare and dict(function=_resolveTarget(prepare['function'], base), args=_substitute(prepare.get('args', {}), fields))
    report = report and dict(function=_resolveTarget(report['function'], base), args=_substitute(report.get('args', {}), fields))
    return Sweep(runs, output, workers=spec.get('workers'), retries=spec.get('retries', 3), prepare=prepare, report=report,
                 base=base)


def _finish(run, fields, base):
    """Substitute {name} fields and make paths absolute against base."""
    for f in dataclasses.fields(Run):
        if f.name != 'params':
            setattr(run, f.name, _substitute(getattr(run, f.name), fields))
    for name in ('system', 'integrator', 'state'):
        setattr(run, name, _resolve(getattr(run, name), base))
    for name in ('builder', 'function'):
        if getattr(run, name):
            setattr(run, name, _resolveTarget(getattr(run, name), base))
    return run.check()


# ----------------------------------------------------------------------------------------------
# One run, on a worker
# ----------------------------------------------------------------------------------------------

class ProgressFile:
    """An OpenMM reporter writing FOLDER/progress.json (step, total, steps per second, pid) at most once a second."""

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
        _writeJson(self.path, {'session': self.session, 'phase': phase, 'step': step, 'total': self.total,
                               'stepsPerSecond': speed, 'pid': os.getpid(), 'time': time.time()})


def _writeJson(path, value):
    partial = path + '.partial'
    with open(partial, 'w') as f:
        json.dump(value, f, indent=1, default=_jsonable)
    os.replace(partial, path)


def _readJson(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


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


def _sceneFiles(run, folder):
    """(system, integrator, state) files of the run: its own, or in FOLDER/scene/ the builder's scene and the
    integrator with its settings applied (written once: a rerun or a rescheduled task reuses them)."""
    import openmm as mm
    files = [run.system, run.integrator, run.state]
    scene = os.path.join(folder, 'scene')
    targets = [os.path.join(scene, n) for n in ('system.xml', 'integrator.xml', 'state.xml')]
    if run.builder:
        if not all(os.path.exists(t) for t in targets):
            built = loadFunction(run.builder)(**run.builderArgs)
            if isinstance(built, dict):
                built = (built['system'], built['integrator'], built['state'])
            os.makedirs(scene, exist_ok=True)
            for obj, target in zip(built, targets):
                _writeText(target, mm.XmlSerializer.serialize(obj))
        files = targets
    if run.integratorSettings:
        settled = os.path.join(scene, 'integrator_settings.xml')
        if not os.path.exists(settled):
            from .tools.run import readXml
            integrator = readXml(files[1], 'Integrator')
            for name, value in run.integratorSettings.items():
                setter = getattr(integrator, 'set' + name[:1].upper() + name[1:], None)
                if setter is None:
                    raise ValueError('integratorSettings: %s has no setter set%s' % (type(integrator).__name__, name))
                setter(*value) if isinstance(value, list) else setter(value)
            os.makedirs(scene, exist_ok=True)
            _writeText(settled, mm.XmlSerializer.serialize(integrator))
        files[1] = settled
    return files


def _writeText(path, text):
    with open(path + '.partial', 'w') as f:
        f.write(text)
    os.replace(path + '.partial', path)


def _simulate(run, folder, session):
    import openmm.unit as unit
    from .tools import run as runner
    from .tools.recorder import loadTrajectory
    system, integrator, state = _sceneFiles(run, folder)
    prefix = os.path.join(folder, 'recording')
    argv = run.runnerArguments(prefix, system, integrator, state) + ['--log', os.path.join(folder, 'log.csv')]
    if run.finalState:
        argv += ['--final-state', os.path.join(folder, 'final_state.xml')]
    startStep = runner.readXml(state, 'State').getStepCount()
    total = run.equilibrate + run.steps
    progress = ProgressFile(folder, session, startStep, total, min(100, max(1, total // 100)))
    progress.write('starting')
    with open(os.path.join(folder, 'stdout.txt'), 'a') as out, contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        simulation = runner.main(argv, reporters=[progress])
    trajectory = loadTrajectory(prefix)
    meta = trajectory.meta
    return {'steps': run.steps, 'frames': int(len(trajectory['steps'])) if 'steps' in trajectory else 0,
            'finalStep': int(simulation.currentStep), 'simulatedPs': simulation.context.getState().getTime().value_in_unit(unit.picosecond),
            'secondsPerStep': meta.get('secondsPerStep'), 'sittings': 1 + len(meta.get('resumedAtSteps', [])),
            'recording': prefix, 'recordingHash': recordingHash(prefix)}


def _callFunction(run, folder, session):
    ProgressFile(folder, session, 0, 1, 1).write('running')
    args = dict(run.args)
    if run.seed is not None:
        args.setdefault('seed', run.seed)
    with contextlib.chdir(folder) if hasattr(contextlib, 'chdir') else contextlib.nullcontext():
        result = loadFunction(run.function)(**args)
    if not isinstance(result, dict):
        raise TypeError('%s returned %s, not a dict of results' % (run.function, type(result).__name__))
    return json.loads(json.dumps(result, default=_jsonable))


def finishedRecord(run, folder):
    """The result record of a finished run with these settings in folder, else None."""
    record = _readJson(os.path.join(folder, 'result.json'))
    if record and record.get('status') == 'done' and record.get('settings') == run.settings():
        return record
    return None


def execute(run, folder, session=None):
    """Run one run into folder (the task a sweep submits; idempotent): a finished run with the same settings is
    returned as it is, an unfinished simulation resumes from its last resume point. Returns the result record
    {'status': 'done' | 'failed', 'error', 'seconds', 'result', ...}; an error is caught and recorded, not raised."""
    os.makedirs(folder, exist_ok=True)
    record = finishedRecord(run, folder)
    if record is not None:
        return dict(record, skipped=True)
    settings = run.settings()
    _writeJson(os.path.join(folder, 'run.json'), settings)
    errorPath = os.path.join(folder, 'error.txt')
    if os.path.exists(errorPath):
        os.remove(errorPath)
    start = time.time()
    record = {'settings': settings, 'key': run.key, 'name': run.name, 'kind': run.kind, 'folder': folder}
    try:
        result = (_callFunction if run.function else _simulate)(run, folder, session)
        record.update(status='done', error='', result=result)
    except (Exception, SystemExit) as error:    # a failed run is a result (SystemExit: the runner's argparse)
        record.update(status='failed', error='%s: %s' % (type(error).__name__, error), result={})
        with open(errorPath, 'w') as f:
            f.write(traceback.format_exc())
    record.update(seconds=time.time() - start, host=os.uname().nodename, pid=os.getpid())
    _writeJson(os.path.join(folder, 'result.json'), record)
    ProgressFile(folder, session, 0, 0, 1).write(record['status'])
    return record


# ----------------------------------------------------------------------------------------------
# The sweep, on the client
# ----------------------------------------------------------------------------------------------

class Sweep:
    """A list of independent Runs with a folder for their files and table.

    runs:     the Runs (their keys must differ)
    output:   the sweep's folder: runs/NAME/ per run, sweep.csv and sweep.json
    workers:  LocalCluster workers (default: one per core)
    retries:  dask retries of a task that raised (a worker's death is rescheduled by dask anyway)
    prepare:  {'function': target, 'args': {...}} called once on the client before the runs (e.g. writing scenes)
    report:   {'function': target, 'args': {...}} called as function(table, output, **args) after the runs
    """

    def __init__(self, runs, output, workers=None, retries=3, prepare=None, report=None, base=None):
        base = base or os.getcwd()
        self.runs = [_finish(copy.deepcopy(r), dict(r.key, output=os.path.abspath(output), spec=base), base) for r in runs]
        self.output = os.path.abspath(output)
        self.workers, self.retries, self.prepare, self.report = workers, int(retries), prepare, report
        names = {}
        for r in self.runs:
            if r.name in names:
                raise ValueError('Sweep: two runs have the same parameters %s: give them a parameter that differs' % r.key)
            names[r.name] = r

    def folder(self, run):
        return os.path.join(self.output, 'runs', run.name)

    def describe(self, out=sys.stdout):
        """Print the runs, their folders and, for simulations, the equivalent runner command."""
        for r in self.runs:
            print('%-40s %s' % (r.name, self.folder(r)), file=out)
            if r.kind == 'simulation' and not r.builder and not r.integratorSettings:
                print('    python3 -m openmmselm.tools.run ' + ' '.join(r.runnerArguments(os.path.join(self.folder(r), 'recording'))), file=out)
            elif r.kind == 'function':
                print('    %s(%s)' % (r.function, ', '.join('%s=%r' % kv for kv in r.args.items())), file=out)

    def run(self, scheduler=None, client=None, workers=None, poll=1.0, quiet=False, inProcess=False):
        """Run every unfinished run and return the table (a list of rows, also written to sweep.csv and sweep.json).
        scheduler: an address (tcp://host:port) of a running dask scheduler; none: a LocalCluster of `workers`
        (default one per core) processes of one thread each; client: an existing distributed.Client;
        inProcess: run them one after the other in this process (no dask)."""
        os.makedirs(self.output, exist_ok=True)
        if self.prepare:
            loadFunction(self.prepare['function'])(**self.prepare['args'])
        session = uuid.uuid4().hex
        records, pending = {}, []
        for r in self.runs:
            record = finishedRecord(r, self.folder(r))
            if record is not None:
                records[r.name] = dict(record, skipped=True)
            else:
                pending.append(r)
        say = (lambda *a: None) if quiet else (lambda text: print(text, flush=True))
        say('sweep %s: %d runs, %d finished before, %d to run' % (self.output, len(self.runs), len(records), len(pending)))
        if pending:
            if inProcess:
                for r in pending:
                    records[r.name] = execute(r, self.folder(r), session)
                    say(_doneLine(records[r.name]))
            else:
                with _client(scheduler, client, workers or self.workers) as c:
                    if getattr(c, 'dashboard_link', None) and _hasDashboard():
                        say('dask dashboard: %s' % c.dashboard_link)
                    records.update(self._submitAndWatch(c, pending, session, poll, say))
        table = [self._row(r, records[r.name]) for r in self.runs]
        self.writeTable(table)
        failed = [row for row in table if row['status'] != 'done']
        say('sweep done: %d runs, %d failed; table %s' % (len(table), len(failed), os.path.join(self.output, 'sweep.csv')))
        if self.report:
            loadFunction(self.report['function'])(table, self.output, **self.report['args'])
        return table

    def _submitAndWatch(self, client, pending, session, poll, say):
        from distributed import wait
        futures = {}
        for r in pending:
            futures[client.submit(execute, r, self.folder(r), session, key='selm-%s-%s' % (r.name, session[:8]),
                                  retries=self.retries, pure=False)] = r
        records = {}
        start, lastLine = time.time(), None
        while futures:
            try:
                wait(list(futures), timeout=poll, return_when='FIRST_COMPLETED')
            except Exception:    # distributed's TimeoutError: nothing finished in this poll
                pass
            for future in [f for f in futures if f.done()]:
                r = futures.pop(future)
                try:
                    record = future.result()
                except Exception as error:    # e.g. KilledWorker: the task killed its workers too often
                    record = {'status': 'failed', 'error': '%s: %s' % (type(error).__name__, error), 'result': {},
                              'key': r.key, 'name': r.name, 'seconds': None}
                records[r.name] = record
                say(_doneLine(record))
            line = self._progressLine(futures.values(), records, session)
            if line != lastLine:
                say('[%6.0f s] %s' % (time.time() - start, line))
                lastLine = line
        return records

    def _progressLine(self, waiting, records, session):
        running = []
        for r in waiting:
            progress = _readJson(os.path.join(self.folder(r), 'progress.json'))
            if progress and progress.get('session') == session and progress.get('phase') in ('starting', 'running'):
                running.append((r, progress))
        failed = sum(1 for rec in records.values() if rec['status'] != 'done')
        parts = ['done %d  running %d  queued %d  failed %d'
                 % (len(records) - failed, len(running), len(list(waiting)) - len(running), failed)]
        for r, p in running[:8]:
            text = r.name
            if p.get('total', 0) > 1:
                text += ' %5.1f%%' % (100.0 * p['step'] / p['total'])
                if p.get('stepsPerSecond'):
                    eta = (p['total'] - p['step']) / p['stepsPerSecond']
                    text += ' %.0f steps/s (%s left)' % (p['stepsPerSecond'], _duration(eta))
            silent = time.time() - p.get('time', time.time())
            if silent > 30:    # its worker may have died: dask will run it again, from its last resume point
                text += ' (silent for %s)' % _duration(silent)
            parts.append(text)
        if len(running) > 8:
            parts.append('... %d more' % (len(running) - 8))
        return ' | '.join(parts)

    def _row(self, run, record):
        row = dict(run.key)
        row.update(status=record.get('status'), error=record.get('error', ''), seconds=record.get('seconds'),
                   skipped=bool(record.get('skipped')), folder=self.folder(run))
        for name, value in (record.get('result') or {}).items():
            if isinstance(value, (int, float, str, bool)) or value is None:
                row[name if name not in row else 'result_' + name] = value
        row['result'] = record.get('result') or {}
        return row

    def writeTable(self, table):
        """sweep.json (every row, each with its whole result) and sweep.csv (the scalar columns)."""
        _writeJson(os.path.join(self.output, 'sweep.json'), table)
        columns = []
        for row in table:
            columns += [c for c in row if c not in columns and c != 'result']
        with open(os.path.join(self.output, 'sweep.csv'), 'w', newline='') as f:
            writer = csv.DictWriter(f, fieldnames=columns, extrasaction='ignore')
            writer.writeheader()
            writer.writerows(table)


def _doneLine(record):
    if record.get('status') == 'done':
        return 'done   %s (%s)' % (record.get('name'), _duration(record.get('seconds') or 0))
    return 'FAILED %s: %s' % (record.get('name'), record.get('error'))


def _duration(seconds):
    if seconds is None or not math.isfinite(seconds):
        return '?'
    if seconds < 120:
        return '%.0f s' % seconds
    if seconds < 7200:
        return '%.0f min' % (seconds / 60)
    return '%.1f h' % (seconds / 3600)


def _hasDashboard():
    try:
        import bokeh  # noqa: F401  (distributed serves its dashboard only with bokeh)
        return True
    except ImportError:
        return False


@contextlib.contextmanager
def _client(scheduler, client, workers):
    from distributed import Client, LocalCluster
    if client is not None:
        yield client
        return
    if scheduler:
        with Client(scheduler) as c:
            yield c
        return
    workers = int(workers or os.cpu_count() or 1)
    if workers < 1:
        raise ValueError('workers must be >= 1, not %r' % workers)
    import logging
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=':0' if _hasDashboard() else None, silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as c:
        yield c


# ----------------------------------------------------------------------------------------------
# Command line
# ----------------------------------------------------------------------------------------------

def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('spec', help='the sweep, a TOML or JSON file (docs/sweeps.md)')
    parser.add_argument('--output', help="the sweep's folder (default: the spec's output)")
    parser.add_argument('--scheduler', metavar='ADDRESS', help='a running dask scheduler (tcp://host:8786); default: a LocalCluster')
    parser.add_argument('--workers', type=int, help='LocalCluster workers (default: one per core)')
    parser.add_argument('--in-process', action='store_true', help='run the runs one after the other in this process, without dask')
    parser.add_argument('--poll', type=float, default=2.0, help='seconds between progress lines')
    parser.add_argument('--dry-run', action='store_true', help='list the runs, their folders and runner commands; run nothing')
    args = parser.parse_args(argv)
    sweep = loadSpec(args.spec, args.output)
    if args.dry_run:
        sweep.describe()
        return None
    table = sweep.run(scheduler=args.scheduler, workers=args.workers, poll=args.poll, inProcess=args.in_process)
    return table


if __name__ == '__main__':
    table = main()
    sys.exit(1 if table and any(row['status'] != 'done' for row in table) else 0)
