"""Sweeps: many independent runs on dask.distributed, from one machine to a cluster without changing a line.

    python3 -m openmmselm.sweep SPEC.toml [--output DIR] [--workers N] [--scheduler ADDRESS] [--dry-run] ...

or from Python:

    from openmmselm.sweep import Run, Sweep, grid, replicas
    base = Run(system='scene/system.xml', integrator='scene/selm.xml', state='scene/state.xml', steps=10000,
               record={'interval': 100})
    runs = replicas(grid(base, **{'integratorSettings.drag': [2e4, 4e4]}), 4, firstSeed=1)   # 2 drags x 4 seeds
    table = Sweep(runs, 'out/drag_scan').run()                         # a LocalCluster, one worker per core

A run is one of two kinds:
  simulation  a scene (System, integrator and State XML files, or builder = 'module:function' returning the three
              objects), integrator settings (setter name -> value, e.g. {'stepSize': 0.05}), Context global
              parameters, platform and threads (default CPU, 1 thread), steps (after `equilibrate` steps), seed
              and what to record (openmmselm.tools.recorder's interval, lag, fluidInterval, chunk, precision, and
              resumeEvery: wall seconds between resume points). It is the XML runner (openmmselm.tools.run) with
              --record and --resume: its recording, log and resume points go to the run's folder, and
              run.runnerArguments gives the equivalent `python3 -m openmmselm.tools.run` command.
  function    function = 'module:function' or 'path/to/file.py:function' called with `args` (plus seed=, when the
              run has a seed), returning a dict (JSON-able: numbers, strings, lists, numpy arrays); for scan
              points that are not time stepping (the steady mobility probes of Figs. 5-10).
A run's parameters (the grid's and replicas' values, plus `params`) key it in the results table and name its
folder, OUTPUT/runs/NAME (name: 'key=value_key=value', deterministic). Strings in a run may use {name} for a
parameter and {output} for the sweep's folder. A grid axis that sets nothing (it changes no setting, not even
through a {name}) is refused unless the run lists it in `labels`.

Keys and reruns: a run's key is a SHA-256 of everything that determines its result (its settings, the source
file of its builder or function, its scene files' contents, the plugin's version and libraries:
openmmselm._sweepkey), kept in its folder's run.json and result.json. A rerun skips a finished run with the same
key and runs again one whose key changed, saying what changed; a simulation whose key differs only in more steps
extends its recording, any other change starts it afresh. A builder's scene (FOLDER/scene/) is made again when
what it is made from changed.

Processes and faults: every run executes in a process of its own (openmmselm._sweeprun), started by its task
(openmmselm._sweeptask) on a worker or, with --in-process, under the client, and holds its folder's lock (host,
pid, heartbeat: openmmselm._sweeplock) while it writes there; a run whose folder a live process holds is reported `held`. Its status comes from its folder
(result.json, error.txt): a run that kills its process (a signal, os._exit) is failed with the signal or the
exit status, and restarted `retries` times first, from its last resume point; a raised exception is a result
(failed), not retried. Simulations write resume points with every chunk and every resumeEvery seconds (default
300). When a worker dies, the scheduler gives its task to another worker and the run continues from its last
resume point (for SELMChannelIntegrator on Reference bit for bit the uninterrupted recording; docs/sweeps.md);
the progress shows it as lost until then. The client hands runs to the scheduler only as workers have room for
them, so a lost worker's run is the next to run. When the client stops (Ctrl-C, SIGTERM, an error) it cancels its
tasks, and their runs stop with a resume point.

Progress: the client prints a line whenever something changed: runs done, running (the scheduler's task states),
lost, queued, failed, and each running run's percentage and speed (from OUTPUT/runs/NAME/progress.json).

Results: OUTPUT/sweep.csv and OUTPUT/sweep.json, one row per run: its parameters, status, error, seconds (over
all its sittings), skipped, folder and the scalar results (simulations: steps, frames, secondsPerStep,
recordingHash, a SHA-256 of the recorded arrays, the same for bit-identical recordings). A spec's [report]
function(table, output, **args) then makes the figures. Spec files (TOML or JSON) are described in docs/sweeps.md.
"""
import argparse
import collections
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
import signal
import sys
import time
import uuid

import numpy as np

from ._sweepkey import changes, extendsOnly, keyOf, keyParts
from ._sweeplock import FolderLock
from ._sweeprun import readJson as _readJson, recordingHash, writeJson as _writeJson
from ._sweeptask import RETRIES, runTask, signalName, writeFailure

__all__ = ['Run', 'Sweep', 'grid', 'replicas', 'loadSpec', 'execute', 'recordingHash', 'main', 'SpecError', 'loadFunction']

RECORD_KEYS = ('interval', 'lag', 'fluidInterval', 'chunk', 'precision', 'resumeEvery')
RECORD_DEFAULTS = {'interval': 100, 'lag': 0, 'fluidInterval': 0, 'chunk': 1000, 'precision': 'double', 'resumeEvery': 300}
#: Run settings that a grid axis of the same name sets.
_AXIS_FIELDS = ('steps', 'equilibrate', 'seed', 'platform', 'threads', 'reportInterval')
_DICT_FIELDS = ('args', 'parameters', 'record', 'integratorSettings', 'builderArgs')


class SpecError(ValueError):
    """A spec (or a Run) that cannot be run: the message is one line naming the key, the value and what is allowed."""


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
    # What keys no result: dask resources the run's task needs ({'GPU': 1}), parameters that only label it
    resources: dict = dataclasses.field(default_factory=dict)
    labels: list = dataclasses.field(default_factory=list)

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
        """SpecError naming the setting, the value and what is allowed, for a run that cannot be run."""
        for f in dataclasses.fields(Run):
            _checkType('Run %s: %s' % (self.name, f.name), getattr(self, f.name), _FIELD_TYPES[f.name])
        files = [self.system, self.integrator, self.state]
        if self.function:
            if any(files) or self.builder:
                raise SpecError('Run %s: function=%r is a function run: it takes no system/integrator/state/builder'
                                % (self.name, self.function))
            _splitTarget(self.function, 'function')
            return self
        if self.builder:
            if any(files):
                raise SpecError('Run %s: builder=%r builds the scene: give no system/integrator/state files' % (self.name, self.builder))
            _splitTarget(self.builder, 'builder')
        elif not all(files):
            raise SpecError('Run %s: a simulation needs system, integrator and state XML files (given %s) or a builder'
                            % (self.name, dict(zip(('system', 'integrator', 'state'), files))))
        for name in ('steps', 'equilibrate'):
            value = getattr(self, name)
            if value < 0:
                raise SpecError('Run %s: %s must be an integer >= 0, not %r' % (self.name, name, value))
        if self.steps < 1:
            raise SpecError('Run %s: steps must be >= 1, not %r' % (self.name, self.steps))
        if self.threads is not None and self.threads < 1:
            raise SpecError('Run %s: threads must be an integer >= 1 (or None: every core), not %r' % (self.name, self.threads))
        unknown = set(self.record) - set(RECORD_KEYS)
        if unknown:
            raise SpecError('Run %s: record has unknown settings %s (known: %s)' % (self.name, sorted(unknown), list(RECORD_KEYS)))
        for name, value in self.record.items():
            _checkType('Run %s: record.%s' % (self.name, name), value, _RECORD_TYPES[name])
        if int(self.record.get('interval', 100)) < 1:
            raise SpecError('Run %s: record.interval must be >= 1 step, not %r' % (self.name, self.record['interval']))
        if not float(self.record.get('resumeEvery', 300)) > 0:
            raise SpecError('Run %s: record.resumeEvery must be > 0 seconds, not %r' % (self.name, self.record['resumeEvery']))
        if self.record.get('precision', 'double') not in ('double', 'single'):
            raise SpecError("Run %s: record.precision must be 'double' or 'single', not %r" % (self.name, self.record['precision']))
        return self

    def settings(self):
        """Every field of the run, as JSON (what its folder's run.json holds; its key is made from it)."""
        return json.loads(json.dumps(dataclasses.asdict(self), default=_jsonable, sort_keys=True))

    def runnerArguments(self, prefix, system=None, integrator=None, state=None):
        """The openmmselm.tools.run argument list of this simulation recording to `prefix`; system, integrator and state
        replace the run's files (the task gives its folder's copies for a builder's scene or integrator settings)."""
        r = dict(RECORD_DEFAULTS, **self.record)
        argv = [system or self.system, integrator or self.integrator, state or self.state, '--steps', str(self.steps),
                '--platform', self.platform, '--report-interval', str(self.reportInterval), '--record', prefix,
                '--record-interval', str(r['interval']), '--record-lag', str(r['lag']), '--fluid-interval', str(r['fluidInterval']),
                '--record-chunk', str(r['chunk']), '--record-precision', r['precision'], '--resume-every', _text(r['resumeEvery']),
                '--resume']
        if self.threads is not None:
            argv += ['--threads', str(self.threads)]
        if self.equilibrate:
            argv += ['--equilibrate', str(self.equilibrate)]
        if self.seed is not None:
            argv += ['--seed', str(self.seed)]
        for name, value in self.parameters.items():
            argv += ['--set', '%s=%r' % (name, float(value))]
        return argv


# What each setting may be: a type (bool is not an int here), a tuple of them, or ('list', item type).
_INT = ('int',)
_NUMBER = ('number',)
_FIELD_TYPES = {'params': dict, 'system': (str, None), 'integrator': (str, None), 'state': (str, None), 'builder': (str, None),
                'builderArgs': dict, 'integratorSettings': dict, 'parameters': dict, 'platform': str, 'threads': (_INT, None),
                'steps': _INT, 'equilibrate': _INT, 'seed': (_INT, None), 'record': dict, 'reportInterval': _INT,
                'finalState': bool, 'function': (str, None), 'args': dict, 'resources': dict, 'labels': ('list', str)}
_RECORD_TYPES = {'interval': _INT, 'lag': _INT, 'fluidInterval': _INT, 'chunk': _INT, 'precision': str, 'resumeEvery': _NUMBER}
_GROUP_TYPES = dict(_FIELD_TYPES, grid=dict, replicas=_INT, firstSeed=_INT, seeds=('list', _INT))
_SPEC_TYPES = {'output': str, 'workers': _INT, 'retries': _INT, 'prepare': dict, 'report': dict, 'defaults': dict,
               'runs': ('list', dict), 'description': str}


def _typeName(allowed):
    if allowed is None:
        return 'nothing'
    if allowed == _INT:
        return 'an integer'
    if allowed == _NUMBER:
        return 'a number'
    if isinstance(allowed, tuple) and allowed and allowed[0] == 'list':
        return 'a list of %s' % {str: 'strings', dict: 'tables'}.get(allowed[1], 'integers' if allowed[1] == _INT else 'values')
    if isinstance(allowed, tuple):
        return ' or '.join(_typeName(a) for a in allowed if a is not None)
    return {str: 'a string', dict: 'a table {...}', bool: 'true or false', list: 'a list [...]'}.get(allowed, allowed.__name__)


def _isType(value, allowed):
    if allowed is None:
        return value is None
    if allowed == _INT:
        return isinstance(value, (int, np.integer)) and not isinstance(value, bool)
    if allowed == _NUMBER:
        return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if isinstance(allowed, tuple) and allowed and allowed[0] == 'list':
        return isinstance(value, list) and all(_isType(v, allowed[1]) for v in value)
    if isinstance(allowed, tuple):
        return any(_isType(value, a) for a in allowed)
    return isinstance(value, allowed)


def _checkType(where, value, allowed):
    if not _isType(value, allowed):
        shown = repr(value) if len(repr(value)) < 60 else repr(value)[:57] + '...'
        hint = ''
        if allowed == ('list', dict) and isinstance(value, dict):
            hint = ' (a spec writes [[runs]], not [runs])'
        raise SpecError('%s must be %s, not %s%s' % (where, _typeName(allowed), shown, hint))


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
    """The runs of every combination of the axes' values (each a list, range or tuple): each axis name is a
    parameter of the run; the names %s set those settings of the run, 'args.NAME' a function argument,
    'parameters.NAME' a Context parameter, 'record.NAME' a recorder setting, 'integratorSettings.NAME' an
    integrator setter, 'builderArgs.NAME' a builder argument; any other name (e.g. 'integrator': selm or langevin)
    only keys the run and fills {name} in its strings (file names): a Sweep refuses one that changes nothing
    unless the run lists it in `labels`. base: a Run or a list of Runs (each expanded).""" % (', '.join(_AXIS_FIELDS),)
    bases = base if isinstance(base, (list, tuple)) else [base]
    names = list(axes)
    for n in names:
        if isinstance(axes[n], (str, bytes, dict)) or not hasattr(axes[n], '__iter__'):
            raise SpecError('grid axis %r must be a list of values, not %r' % (n, axes[n]))
        head, _, rest = n.partition('.')
        if rest and head not in _DICT_FIELDS:
            raise SpecError('grid axis %r: only %s take a dotted name' % (n, list(_DICT_FIELDS)))
    runs = []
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
        raise SpecError('replicas: n must be >= 1, not %r' % n)
    return grid(base, seed=range(firstSeed, firstSeed + n))


def _setField(run, name, value):
    head, _, rest = name.partition('.')
    if rest:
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
        raise SpecError("%s must be 'module:function' or 'path/to/file.py:function', not %r" % (what, target))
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
_SPEC_KEYS = set(_SPEC_TYPES)


def _checkKeys(where, table, known):
    unknown = sorted(set(table) - set(known))
    if unknown:
        raise SpecError('%s: unknown key%s %s (allowed: %s)' % (where, 's' if len(unknown) > 1 else '', ', '.join(unknown),
                                                              ', '.join(sorted(known))))


def loadSpec(path, output=None):
    """A Sweep from a TOML or JSON spec file (docs/sweeps.md). Relative paths in it are relative to the spec's folder;
    {output} is the sweep's folder (output, else the spec's `output` relative to the current directory).
    SpecError (one line naming the key and what is allowed) for a spec that cannot be run, before anything runs."""
    try:
        with open(path, 'rb') as f:
            if path.endswith('.json'):
                spec = json.load(f)
            else:
                import tomllib
                spec = tomllib.load(f)
    except OSError as error:
        raise SpecError('%s: %s' % (path, error.strerror or error)) from None
    except ValueError as error:        # json.JSONDecodeError, tomllib.TOMLDecodeError
        raise SpecError('%s: not valid %s: %s' % (path, 'JSON' if path.endswith('.json') else 'TOML', error)) from None
    if not isinstance(spec, dict):
        raise SpecError('%s: a spec is a table of settings, not %s' % (path, type(spec).__name__))
    _checkKeys(path, spec, _SPEC_KEYS)
    for key, value in spec.items():
        _checkType('%s: %s' % (path, key), value, _SPEC_TYPES[key])
    for what in ('prepare', 'report'):
        if what in spec:
            _checkKeys('%s: [%s]' % (path, what), spec[what], ('function', 'args'))
            if 'function' not in spec[what]:
                raise SpecError('%s: [%s] needs function = "module:function"' % (path, what))
            _checkType('%s: %s.function' % (path, what), spec[what]['function'], str)
            _checkType('%s: %s.args' % (path, what), spec[what].get('args', {}), dict)
    if spec.get('retries', 0) < 0 or spec.get('workers', 1) < 1:
        raise SpecError('%s: retries must be >= 0 and workers >= 1 (given retries = %r, workers = %r)'
                        % (path, spec.get('retries'), spec.get('workers')))
    base = os.path.dirname(os.path.abspath(path))
    output = os.path.abspath(output or spec.get('output') or os.path.splitext(os.path.basename(path))[0])
    fields = {'output': output, 'spec': base}
    defaults = spec.get('defaults', {})
    _checkKeys('%s: [defaults]' % path, defaults, _GROUP_KEYS)
    runs = []
    groups = spec.get('runs', [])
    if not groups:
        raise SpecError('%s: no [[runs]]' % path)
    for index, group in enumerate(groups):
        where = '%s: runs[%d]' % (path, index)
        _checkKeys(where, group, _GROUP_KEYS)
        group = dict(defaults, **group)
        for key, value in group.items():
            _checkType('%s.%s' % (where, key), value, _GROUP_TYPES[key])
        for key in ('params', 'args', 'parameters', 'record', 'integratorSettings', 'builderArgs', 'resources'):
            if key in defaults and key in group and group[key] is not defaults[key]:
                group[key] = dict(defaults[key], **group[key])
        axes = dict(group.pop('grid', {}))
        for name, values in axes.items():
            if not isinstance(values, list):
                raise SpecError('%s.grid.%s must be a list of values, not %r' % (where, name, values))
            head, _, rest = name.partition('.')
            if rest and head not in _DICT_FIELDS:
                raise SpecError('%s.grid.%s: only %s take a dotted axis name' % (where, name, ', '.join(_DICT_FIELDS)))
        if 'seeds' in group:
            axes['seed'] = list(group.pop('seeds'))
        count, firstSeed = group.pop('replicas', None), group.pop('firstSeed', 1)
        if count is not None and count < 1:
            raise SpecError('%s.replicas must be >= 1, not %r' % (where, count))
        run = Run(**{k: copy.deepcopy(v) for k, v in group.items()})
        expanded = grid(run, **axes) if axes else [run]
        if count is not None:
            expanded = replicas(expanded, int(count), int(firstSeed))
        try:
            finished = [_finish(r, dict(fields, **r.key), base) for r in expanded]
        except SpecError as error:
            raise SpecError('%s: %s' % (where, error)) from None
        _refuseLabelAxes(where, finished, [n for n in axes if '.' not in n and n not in _AXIS_FIELDS])
        runs += finished
    prepare = spec.get('prepare')
    report = spec.get('report')
    prepare = prepare and dict(function=_resolveTarget(prepare['function'], base), args=_substitute(prepare.get('args', {}), fields))
    report = report and dict(function=_resolveTarget(report['function'], base), args=_substitute(report.get('args', {}), fields))
    try:
        return Sweep(runs, output, workers=spec.get('workers'), retries=spec.get('retries', RETRIES), prepare=prepare,
                     report=report, base=base)
    except SpecError as error:
        raise SpecError('%s: %s' % (path, error)) from None


def _content(run):
    """What makes the run's result: its settings less its labels and resources."""
    settings = run.settings()
    for name in ('params', 'labels', 'resources'):
        settings.pop(name)
    return json.dumps(settings, sort_keys=True)


def _refuseLabelAxes(where, runs, axes):
    """A grid axis that changes nothing in its runs (not a setting, not used as {name}) makes identical runs
    under different names: refused unless the runs list it in `labels`."""
    for axis in axes:
        if all(axis in r.labels for r in runs):
            continue
        seen = {}
        for r in runs:
            rest = {k: v for k, v in r.params.items() if k != axis}
            key = (_content(r), json.dumps(rest, sort_keys=True, default=str))
            if key in seen and seen[key] != r.params.get(axis):
                raise SpecError('%s.grid.%s only labels its runs (it sets nothing, and no {%s} uses it: runs %s and %s '
                                'would be the same run): to set a setting name it (e.g. "integratorSettings.%s", '
                                '"args.%s", "parameters.%s"), or mark it as a label with labels = ["%s"]'
                                % (where, axis, axis, '%s=%s' % (axis, seen[key]), '%s=%s' % (axis, r.params.get(axis)),
                                   axis, axis, axis, axis))
            seen[key] = r.params.get(axis)


def _finish(run, fields, base):
    """Substitute {name} fields and make paths absolute against base."""
    for f in dataclasses.fields(Run):
        if f.name not in ('params', 'labels', 'resources'):
            setattr(run, f.name, _substitute(getattr(run, f.name), fields))
    for name in ('system', 'integrator', 'state'):
        if isinstance(getattr(run, name), str):
            setattr(run, name, _resolve(getattr(run, name), base))
    for name in ('builder', 'function'):
        if isinstance(getattr(run, name), str) and getattr(run, name):
            setattr(run, name, _resolveTarget(getattr(run, name), base))
    return run.check()


# ----------------------------------------------------------------------------------------------
# One run: the task a sweep submits (openmmselm._sweeptask) runs it in a process of its own
# ----------------------------------------------------------------------------------------------

def execute(run, folder, session=None, retries=RETRIES):
    """Run one run into folder, in a process of its own, and return its record ({'status': 'done' | 'failed' |
    'held', 'error', 'seconds', 'result', ...}): a finished run with the same key is returned as it is, an
    unfinished simulation resumes from its last resume point."""
    return runTask(_payload(run, folder, session or uuid.uuid4().hex, retries))


def _payload(run, folder, session, retries, devices=None, index=0):
    parts = keyParts(run.settings())
    return {'index': index, 'run': run.settings(), 'name': run.name, 'kind': run.kind, 'folder': os.path.abspath(folder),
            'key': keyOf(parts), 'parts': parts, 'session': session, 'retries': int(retries), 'devices': devices,
            'taskKey': 'selm-%s-%s' % (run.name, session[:8])}


# ----------------------------------------------------------------------------------------------
# The sweep, on the client
# ----------------------------------------------------------------------------------------------

class Interrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM of the client: its tasks were cancelled and their runs stop with a resume point."""

    def __init__(self, signum=signal.SIGINT):
        super().__init__(signum)
        self.signum = signum


class Sweep:
    """A list of independent Runs with a folder for their files and table.

    runs:     the Runs (their parameters must differ, and so must what they run unless the difference is `labels`)
    output:   the sweep's folder: runs/NAME/ per run, sweep.csv and sweep.json
    workers:  LocalCluster workers (default: one per core)
    retries:  restarts of a run whose process died (a signal, an exit without a result) before it is failed
    prepare:  {'function': target, 'args': {...}} called once on the client before the runs (e.g. writing scenes)
    report:   {'function': target, 'args': {...}} called as function(table, output, **args) after the runs
    """

    def __init__(self, runs, output, workers=None, retries=RETRIES, prepare=None, report=None, base=None):
        base = base or os.getcwd()
        self.runs = [_finish(copy.deepcopy(r), dict(r.key, output=os.path.abspath(output), spec=base), base) for r in runs]
        self.output = os.path.abspath(output)
        self.workers, self.retries, self.prepare, self.report = workers, int(retries), prepare, report
        if self.retries < 0:
            raise SpecError('Sweep: retries must be >= 0, not %r' % retries)
        names, contents = {}, {}
        for r in self.runs:
            if r.name in names:
                raise SpecError('Sweep: two runs have the same parameters %s: give them a parameter that differs' % r.key)
            names[r.name] = r
            other = contents.setdefault(_content(r), r)
            if other is not r:
                differ = sorted(k for k in set(r.key) | set(other.key) if r.key.get(k) != other.key.get(k))
                if not all(k in r.labels and k in other.labels for k in differ):
                    raise SpecError('Sweep: runs %s and %s are the same run (they differ only in %s, which set%s nothing): '
                                    'make the parameter set something (e.g. "integratorSettings.%s") or mark it as a label '
                                    '(labels = %s)' % (other.name, r.name, ', '.join(differ), 's' if len(differ) == 1 else '',
                                                       differ[0], json.dumps(differ)))

    def folder(self, run):
        return os.path.join(self.output, 'runs', run.name)

    def describe(self, out=sys.stdout):
        """Print the runs, their folders and, for simulations, the equivalent runner command."""
        for r in self.runs:
            folder = self.folder(r)
            print('%-40s %s' % (r.name, folder), file=out)
            if r.kind == 'simulation':
                scene = os.path.join(folder, 'scene')
                files = [os.path.join(scene, n) for n in ('system.xml', 'integrator.xml', 'state.xml')] if r.builder \
                    else [r.system, r.integrator, r.state]
                if r.integratorSettings:
                    files[1] = os.path.join(scene, 'integrator_settings.xml')
                print('    python3 -m openmmselm.tools.run ' + ' '.join(r.runnerArguments(os.path.join(folder, 'recording'), *files)),
                      file=out)
                if r.builder:
                    print('    (scene/ made by %s(%s))' % (r.builder, ', '.join('%s=%r' % kv for kv in r.builderArgs.items())), file=out)
                if r.integratorSettings:
                    print('    (scene/integrator_settings.xml: %s with %s)' % (os.path.join(scene, 'integrator.xml') if r.builder
                                                                             else r.integrator, r.integratorSettings), file=out)
            else:
                print('    %s(%s)' % (r.function, ', '.join('%s=%r' % kv for kv in r.args.items())), file=out)

    def _plan(self, session, say, devices):
        """(payloads of the runs to run, records of those finished before), saying why each one runs again."""
        pending, records, counts = [], {}, collections.Counter()
        for index, r in enumerate(self.runs):
            payload = _payload(r, self.folder(r), session, self.retries, devices, index)
            result = _readJson(os.path.join(payload['folder'], 'result.json')) or {}
            previous = _readJson(os.path.join(payload['folder'], 'run.json')) or {}
            if result.get('status') == 'done' and result.get('key') == payload['key']:
                records[r.name] = dict(result, skipped=True)
                continue
            pending.append((r, payload))
            known = previous if previous.get('key') else result
            if known.get('key') and known.get('key') != payload['key']:
                counts['changed'] += 1
                said = changes(known.get('parts'), payload['parts'])
                how = 'extends its recording' if r.kind == 'simulation' and extendsOnly(known.get('parts'), payload['parts']) \
                    else 'starts afresh'
                say('rerun %s: changed %s (%s)' % (r.name, '; '.join(said), how))
            elif result.get('status') == 'failed':
                counts['failed before'] += 1
                say('rerun %s: it failed before (%s)' % (r.name, result.get('error')))
            elif previous:
                counts['unfinished'] += 1
            else:
                counts['new'] += 1
        detail = ', '.join('%d %s' % (counts[k], k) for k in ('new', 'unfinished', 'changed', 'failed before') if counts[k])
        say('sweep %s: %d runs, %d finished before, %d to run%s' % (self.output, len(self.runs), len(records), len(pending),
                                                                  ' (%s)' % detail if detail else ''))
        return pending, records

    def run(self, scheduler=None, client=None, workers=None, poll=1.0, quiet=False, inProcess=False, security=None,
            dashboard=None, openclDevices=None, workerResources=None):
        """Run every unfinished run and return the table (a list of rows, also written to sweep.csv and sweep.json).
        scheduler: an address (tcp://host:port, tls://...) of a running dask scheduler, with `security` (a
        distributed.security.Security) where it needs one; none: a LocalCluster on 127.0.0.1 of `workers` (default
        one per core) processes of one thread each, with `workerResources` ({'GPU': 1}) and its dashboard at
        `dashboard` (an address; none: off); client: an existing distributed.Client; inProcess: one after the
        other under this process (no dask). openclDevices: device indices given to the runs of LocalCluster
        worker i, devices[i % len(devices)] (SELM_OPENCL_DEVICE; an external worker's runs read its own
        environment). Ctrl-C or an error cancels the tasks (their runs stop with a resume point) and raises."""
        os.makedirs(self.output, exist_ok=True)
        if self.prepare:
            loadFunction(self.prepare['function'])(**self.prepare['args'])
        say = (lambda *a: None) if quiet else (lambda text: print(text, flush=True))
        session = uuid.uuid4().hex
        pending, records = self._plan(session, say, openclDevices)
        if pending:
            if inProcess:
                for number, (r, payload) in enumerate(pending):
                    say('[%d/%d] %s' % (number + 1, len(pending), r.name))
                    records[r.name] = self._collect(r, payload, runTask(payload), None, session)
                    say(_doneLine(records[r.name]))
            else:
                with _client(scheduler, client, workers or self.workers, security, dashboard, workerResources, say) as c:
                    records.update(self._submitAndWatch(c, pending, session, poll, say, local=not (scheduler or client)))
        table = [self._row(r, records[r.name]) for r in self.runs]
        self.writeTable(table)
        failed = [row for row in table if row['status'] != 'done']
        say('sweep done: %d runs, %d done, %d failed%s; table %s'
            % (len(table), len(table) - len(failed), sum(1 for row in failed if row['status'] == 'failed'),
               ''.join(', %d %s' % (n, s) for s, n in collections.Counter(row['status'] for row in failed).items() if s != 'failed'),
               os.path.join(self.output, 'sweep.csv')))
        for row in failed:
            say('  %-7s %s: %s' % (row['status'], row['folder'], row['error']))
        if self.report:
            loadFunction(self.report['function'])(table, self.output, **self.report['args'])
        return table

    def _collect(self, run, payload, returned, failure, session):
        """A finished task's record, its status from the run's folder (result.json) unless it was held or cancelled."""
        if returned and returned.get('status') in ('held', 'cancelled'):
            return dict(returned, skipped=False)
        result = _readJson(os.path.join(payload['folder'], 'result.json'))
        if result and result.get('key') == payload['key'] and result.get('status') in ('done', 'failed'):
            record = dict(result, worker=(returned or {}).get('worker'))
        else:
            error = 'its task ended without a result in its folder (%s)' % (failure or 'no result.json')
            record = writeFailure(payload, error, 'the scheduler: %s' % failure)
        record['skipped'] = record.get('session') != session
        return record

    def _submitAndWatch(self, client, pending, session, poll, say, local=False):
        """Submit the runs as workers have room for them and collect them as they end. A run goes to the scheduler
        only when a worker has a free thread (and the resources it names) and no task of ours waits there, so that
        no run that has not started sits in a worker's queue: when a worker dies, what it ran is the only work
        waiting, and it runs next (a lost worker's queued tasks would otherwise be rescheduled in any order)."""
        queue, futures, records, again = list(pending), {}, {}, itertools.count(1)
        info = client.scheduler_info().get('workers', {})
        for r, payload in queue:
            if r.resources and not any(_fits(r.resources, w.get('resources', {})) for w in info.values()):
                if local:
                    raise SpecError('run %s needs dask resources %s, which no LocalCluster worker has (--worker-resources)'
                                    % (r.name, r.resources))
                say('note: %s needs resources %s, which no worker of the scheduler has yet: it waits for one' % (r.name, r.resources))
        start, lastLine, lastLook, lastSay, states = time.time(), None, 0.0, 0.0, {}
        try:
            while futures or queue:
                finished = [f for f in futures if f.done()]
                for future in finished:
                    r, payload = futures.pop(future)
                    try:
                        returned, failure = future.result(), None
                    except Exception as error:    # KilledWorker: its workers died too often; the folder says more
                        returned, failure = None, '%s: %s' % (type(error).__name__, error)
                    if returned and returned.get('status') == 'cancelled':
                        # Not by this client: its worker closed (retired, shut down), and the run stopped with a resume
                        # point; it goes back to the head of the queue, as a new task.
                        queue.insert(0, (r, dict(payload, taskKey='%s-again%d' % (payload['taskKey'], next(again)))))
                        say('again  %s: its worker closed (%s)' % (r.name, returned.get('worker')))
                        continue
                    records[r.name] = self._collect(r, payload, returned, failure, session)
                    say(_doneLine(records[r.name]))
                now = time.time()
                if finished or now - lastLook >= min(poll, 0.5):
                    states = _schedulerStates(client, [p['taskKey'] for _, p in futures.values()]) if futures else {}
                    self._dispatch(client, queue, futures, states)
                    lastLook = now
                if finished or now - lastSay >= poll:
                    line = self._progressLine(list(futures.values()), states, records, session, len(queue))
                    if line != lastLine:
                        say('[%6.0f s] %s' % (now - start, line))
                        lastLine = line
                    lastSay = now
                time.sleep(0.05)
        finally:
            if futures:
                try:
                    client.cancel(list(futures), force=True)
                except Exception:     # the scheduler is gone: its workers stop the runs (their tasks are released)
                    pass
        return records

    @staticmethod
    def _dispatch(client, queue, futures, states):
        """Submit queued runs (in the spec's order, one that fits skipping one that does not) to the room the
        workers have; all of them where the scheduler gives no task states."""
        def submit(r, payload):
            future = client.submit(runTask, payload, key=payload['taskKey'], resources=r.resources or None, retries=0,
                                   pure=False, priority=-int(payload['index']))
            futures[future] = (r, payload)
        if states is None:
            while queue:
                submit(*queue.pop(0))
            return
        if not queue or any(states.get(p['taskKey'], ('unknown',))[0] not in ('processing', 'no-worker') for _, p in futures.values()):
            return                   # a task of ours waits at the scheduler: it takes the next room
        room = {}
        for address, worker in client.scheduler_info().get('workers', {}).items():
            room[address] = [worker.get('nthreads', 1), dict(worker.get('resources', {}))]
        for r, payload in futures.values():
            state = states.get(payload['taskKey'])
            if state is not None and state[0] == 'processing' and state[1] in room:
                room[state[1]][0] -= 1
                for name, amount in r.resources.items():
                    room[state[1]][1][name] = room[state[1]][1].get(name, 0) - amount
        for r, payload in list(queue):
            address = next((a for a, (threads, resources) in room.items() if threads > 0 and _fits(r.resources, resources)), None)
            if address is None:
                continue
            queue.remove((r, payload))
            submit(r, payload)
            room[address][0] -= 1
            for name, amount in r.resources.items():
                room[address][1][name] = room[address][1].get(name, 0) - amount

    def _progressLine(self, waiting, states, records, session, held=0):
        """done, running (a task the scheduler has on a worker whose run holds its folder's lock), lost (a run that
        started in this sweep whose worker died, not yet running again), queued (at the scheduler, or `held` back by
        the client), failed. Without the scheduler's task states (it refuses client functions) running is what holds
        its lock."""
        running, lost = [], []
        for r, payload in waiting:
            state = (states or {}).get(payload['taskKey'])
            progress = _readJson(os.path.join(self.folder(r), 'progress.json')) or {}
            started, restarts = progress.get('session') == session, state[2] if state else 0
            if states is None:
                if _runsNow(self.folder(r), session):
                    running.append((r, progress, 0))
            elif state is not None and state[0] == 'processing':
                if _runsNow(self.folder(r), session, state[1]) or started and (not restarts or progress.get('phase') in ('done', 'failed')):
                    running.append((r, progress, restarts))      # (or between its process's end and its task's)
                elif started:
                    lost.append(r)                               # given to another worker, not yet running there
            elif started and restarts:
                lost.append(r)
        failed = sum(1 for rec in records.values() if rec['status'] != 'done')
        parts = ['done %d  running %d  lost %d  queued %d  failed %d'
                 % (len(records) - failed, len(running), len(lost), len(waiting) - len(running) - len(lost) + held, failed)]
        for r, p, restarts in running[:8]:
            text = r.name
            if p.get('session') == session and p.get('phase') == 'running' and p.get('total', 0) > 1:
                text += ' %5.1f%%' % (100.0 * p['step'] / p['total'])
                if p.get('stepsPerSecond'):
                    eta = (p['total'] - p['step']) / p['stepsPerSecond']
                    text += ' %.0f steps/s (%s left)' % (p['stepsPerSecond'], _duration(eta))
            if restarts:
                text += ' (restarted: its worker was lost)'
            parts.append(text)
        if len(running) > 8:
            parts.append('... %d more' % (len(running) - 8))
        parts += ['%s lost (its worker died): waits for a worker' % r.name for r in lost]
        return ' | '.join(parts)

    def _row(self, run, record):
        row = dict(run.key)
        row.update(status=record.get('status'), error=record.get('error', ''), seconds=record.get('seconds'),
                   skipped=bool(record.get('skipped')), folder=self.folder(run), worker=record.get('worker'))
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


def _fits(needs, has):
    return all(has.get(name, 0) >= amount for name, amount in (needs or {}).items())


def _runsNow(folder, session, worker=None):
    """Whether a process of this sweep runs in folder now (on `worker`, where given): its lock is this session's,
    live and not stopping (an orphan of a lost worker still stopping is not the run)."""
    lock = FolderLock(folder)
    holder = lock.holder()
    if holder is None or holder.get('stopping') or lock.staleness(holder) is not None:
        return False
    return holder.get('session') == session and (worker is None or holder.get('worker') == worker)


def _schedulerStates(client, keys):
    """{task key: (state, worker address or None, times its worker died)} from the scheduler, or None where the
    scheduler does not run client functions."""
    def states(dask_scheduler, keys):       # runs on the scheduler: sent by value, it imports nothing of ours
        out = {}
        for key in keys:
            ts = dask_scheduler.tasks.get(key)
            if ts is not None:
                out[key] = (ts.state, ts.processing_on.address if ts.processing_on is not None else None, ts.suspicious)
        return out
    try:
        return client.run_on_scheduler(states, keys=keys)
    except Exception:
        return None


def _doneLine(record):
    if record.get('status') == 'done':
        return 'done   %s (%s)%s' % (record.get('name'), _duration(record.get('seconds') or 0), ' [skipped: finished before]'
                                     if record.get('skipped') else '')
    return '%-6s %s: %s' % ({'failed': 'FAILED'}.get(record.get('status'), record.get('status', '?').upper()),
                            record.get('name'), record.get('error'))


def _duration(seconds):
    if seconds is None or not math.isfinite(seconds):
        return '?'
    if seconds < 120:
        return '%.0f s' % seconds
    if seconds < 7200:
        return '%.0f min' % (seconds / 60)
    return '%.1f h' % (seconds / 3600)


@contextlib.contextmanager
def _client(scheduler, client, workers, security, dashboard, resources, say):
    from distributed import Client, LocalCluster
    if client is not None:
        yield client
        return
    if scheduler:
        try:
            connected = Client(scheduler, security=security, timeout=30)
        except (OSError, TimeoutError, ValueError) as error:
            raise SpecError('--scheduler %s: cannot connect (%s: %s)' % (scheduler, type(error).__name__, error)) from None
        with connected as c:
            yield c
        return
    workers = int(workers or os.cpu_count() or 1)
    if workers < 1:
        raise ValueError('workers must be >= 1, not %r' % workers)
    import logging
    # The scheduler and its workers are threads of this process, talking in-process (inproc://): a run is a
    # process of its own anyway. Only their HTTP servers (health and metrics routes) listen, on 127.0.0.1; the
    # dashboard only when asked for. The workers start after their options are set (n_workers=0, then scale).
    with LocalCluster(n_workers=0, threads_per_worker=1, processes=False, protocol='inproc://',
                      dashboard_address=dashboard or '127.0.0.1:0', scheduler_kwargs={'dashboard': bool(dashboard)},
                      worker_dashboard_address='127.0.0.1:0', resources=resources or None,
                      silence_logs=logging.CRITICAL) as cluster:
        cluster.new_spec['options']['dashboard'] = False
        cluster.scale(workers)
        with Client(cluster) as c:
            c.wait_for_workers(workers, timeout=120)
            say('LocalCluster: %d worker%s in this process, each run a process of its own; servers on 127.0.0.1 only (%s)'
                % (workers, 's' * (workers > 1), 'dashboard %s' % c.dashboard_link if dashboard else 'no dashboard'))
            yield c


# ----------------------------------------------------------------------------------------------
# Command line
# ----------------------------------------------------------------------------------------------

def _parseResources(text):
    resources = {}
    for item in filter(None, (text or '').split(',')):
        name, sep, value = item.partition('=')
        try:
            resources[name.strip()] = float(value)
        except ValueError:
            sep = ''
        if not sep or not name.strip():
            raise SpecError('--worker-resources takes NAME=AMOUNT[,NAME=AMOUNT...] (e.g. GPU=1), not %r' % text)
    return resources


def _parseDevices(text):
    try:
        devices = [int(d) for d in text.split(',')] if text else None
    except ValueError:
        devices = [-1]
    if devices is not None and (not devices or min(devices) < 0):
        raise SpecError('--opencl-devices takes device indices >= 0 separated by commas (e.g. 0,1), not %r' % text)
    return devices


def _parser():
    parser = argparse.ArgumentParser(prog='python3 -m openmmselm.sweep', description=__doc__.split('\n')[0])
    parser.add_argument('spec', help='the sweep, a TOML or JSON file (docs/sweeps.md)')
    parser.add_argument('--output', help="the sweep's folder (default: the spec's output)")
    parser.add_argument('--scheduler', metavar='ADDRESS', help='a running dask scheduler (tcp://host:8786, tls://...); default: a LocalCluster')
    parser.add_argument('--tls-ca-file', help="the certificate authority of the scheduler's TLS (with --tls-cert, --tls-key)")
    parser.add_argument('--tls-cert', help="this client's TLS certificate")
    parser.add_argument('--tls-key', help="this client's TLS key (default: in --tls-cert)")
    parser.add_argument('--workers', type=int, help='LocalCluster workers (default: one per core)')
    parser.add_argument('--worker-resources', metavar='NAME=AMOUNT,...', help="LocalCluster workers' dask resources (e.g. GPU=1)")
    parser.add_argument('--opencl-devices', metavar='I,J,...', help='LocalCluster worker k runs OpenCL runs on device k mod the count')
    parser.add_argument('--dashboard', nargs='?', const='127.0.0.1:8787', metavar='ADDRESS',
                        help="LocalCluster: serve dask's dashboard (default address 127.0.0.1:8787; off without this option)")
    parser.add_argument('--in-process', action='store_true', help='run the runs one after the other under this process, without dask')
    parser.add_argument('--poll', type=float, default=2.0, help='seconds between progress lines')
    parser.add_argument('--dry-run', action='store_true', help='list the runs, their folders and runner commands; run nothing')
    return parser


def _security(args):
    if not (args.tls_ca_file or args.tls_cert or args.tls_key):
        return None
    if not (args.tls_ca_file and args.tls_cert):
        raise SpecError('--tls-ca-file and --tls-cert go together (and --tls-key where the certificate file lacks the key)')
    if not args.scheduler:
        raise SpecError('--tls-ca-file, --tls-cert and --tls-key are for --scheduler tls://HOST:PORT')
    from distributed.security import Security
    return Security(tls_ca_file=args.tls_ca_file, tls_client_cert=args.tls_cert, tls_client_key=args.tls_key,
                    require_encryption=True)


def main(argv=None):
    """The command line (argv: its arguments); returns the table (None for --dry-run). SpecError for a spec that
    cannot be run; Interrupted (a KeyboardInterrupt) when Ctrl-C or SIGTERM stopped it."""
    args = _parser().parse_args(argv)
    sweep = loadSpec(args.spec, args.output)
    security = _security(args)
    resources, devices = _parseResources(args.worker_resources), _parseDevices(args.opencl_devices)
    local = [name for name, value in (('--worker-resources', resources), ('--opencl-devices', devices), ('--dashboard', args.dashboard),
                                      ('--workers', args.workers)) if value]
    if local and (args.scheduler or args.in_process):
        raise SpecError('%s %s for the LocalCluster, not with %s (an external dask-worker takes --resources and its '
                        'SELM_OPENCL_DEVICE)' % (', '.join(local), 'is' if len(local) == 1 else 'are',
                                                 '--scheduler' if args.scheduler else '--in-process'))
    if args.dry_run:
        sweep.describe()
        return None
    return sweep.run(scheduler=args.scheduler, workers=args.workers, poll=args.poll, inProcess=args.in_process,
                     security=security, dashboard=args.dashboard, openclDevices=devices, workerResources=resources)


def _terminate(signum, frame):
    raise Interrupted(signum)


def command(argv=None):
    """`python3 -m openmmselm.sweep`: exit status 0 when every run is done, 1 when one is not, 2 for a spec that
    cannot be run, 128 + the signal when Ctrl-C or SIGTERM stopped it (each of these ends with one line)."""
    signal.signal(signal.SIGTERM, _terminate)
    # distributed 2022.12 sometimes leaves a timed-out tornado future behind when a LocalCluster closes, which asyncio
    # reports as 'Future exception was never retrieved' at exit: noise, not a result of the sweep's.
    import logging
    logging.getLogger('asyncio').setLevel(logging.CRITICAL)
    try:
        table = main(argv)
    except SpecError as error:
        print('error: %s' % error, file=sys.stderr)
        return 2
    except KeyboardInterrupt as error:
        signum = getattr(error, 'signum', signal.SIGINT)
        print('stopped by %s: its runs were cancelled and keep their last resume point; the same command continues them'
              % signalName(signum), file=sys.stderr)
        return 128 + int(signum)
    return 1 if table and any(row['status'] != 'done' for row in table) else 0


if __name__ == '__main__':
    # The module's own functions and classes from its imported copy (not __main__'s), so that dask sends them to
    # the workers by reference.
    from openmmselm.sweep import command as _command
    sys.exit(_command())
