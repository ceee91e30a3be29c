"""A trajectory recorder for rod runs: an OpenMM reporter writing .npz files of what Figs. 12-16 need.

    from openmmselm.tools.recorder import TrajectoryRecorder, loadTrajectory
    simulation.reporters.append(TrajectoryRecorder('runs/dilute_selm', interval=100, lag=5, fluidInterval=5))
    simulation.step(100000)
    recorder.close()                              # writes the last chunk (run.py does this)
    trajectory = loadTrajectory('runs/dilute_selm')

Every `interval` steps it records a *frame*: the bead positions (nm, unwrapped: OpenMM does not wrap them
and the recorder asks for them unwrapped) and the step-averaged velocities (X^n - X^{n-1})/dt (nm/ps) of
the step just taken. For SELMChannelIntegrator these come from getStepAveragedVelocities(); for OpenMM's
LangevinIntegrator (leapfrog) the State velocity is exactly that quantity (its positions advance by
v^{n-1/2} dt), so the State's is taken; for other integrators the State velocity is stored as it is.
With lag > 0 (and lag < interval) it also records the positions `lag` steps after every frame (the
displacement over tau = lag steps of Fig. 16, without recording every step). With fluidInterval > 0 and a
SELMChannelIntegrator it records every fluidInterval steps the slab averages over x and y of the fluid
velocity u_x and u_y in each of the Nz cell layers (nm/ps; layer k centred at z = (k + 1/2) h), for Fig. 15.

The data go to PREFIX_00000.npz, PREFIX_00001.npz, ... each holding up to `chunk` frames, so a long run
keeps at most one chunk in memory and a crash loses at most one; PREFIX_meta.json says what was recorded.
A resumable recorder also writes, with every chunk, PREFIX_resume.npz: a Context checkpoint at that step (for
SELMChannelIntegrator it carries the fluid and the random state) and the frames still waiting for their lagged
partner. resume(simulation) continues from it; with SELMChannelIntegrator the continued recording is bit for bit
the one an uninterrupted run would have made (tested on Reference and CPU). OpenMM 7.7's CPU LangevinIntegrator
does not checkpoint its random streams (openmm/openmm#4716), so its continuation is another valid noise history.
A checkpoint belongs to its platform and machine: resume where the run started. suspend() writes the held
frames and a resume point at the current step.
Arrays of a chunk:
    steps (F,), times (F,) ps, positions (F, N, 3) nm, velocities (F, N, 3) nm/ps,
    lag_steps (F,), lag_positions (F, N, 3)                   [with lag]
    fluid_steps (G,), fluid_times (G,), fluid_ux (G, Nz), fluid_uy (G, Nz)   [with fluidInterval]
"""
import glob
import json
import numbers
import os
import time

import numpy as np

__all__ = ['TrajectoryRecorder', 'loadTrajectory', 'Trajectory']


class TrajectoryRecorder:
    """OpenMM reporter recording frames, lagged partner frames and slab-averaged fluid velocities.

    prefix:        output path prefix (directories are created)
    interval:      steps between frames (0: no frames)
    lag:           steps after each frame at which positions are recorded again (0: none; < interval)
    fluidInterval: steps between slab-averaged fluid records (0: none; only for SELMChannelIntegrator)
    chunk:         frames (and, separately, fluid records) per file
    precision:     'double' or 'single' for positions and velocities (single halves the files; unwrapped
                   positions of a few hundred nm keep about 1e-5 nm)
    metadata:      extra JSON-ready entries for PREFIX_meta.json
    resumable:     write PREFIX_resume.npz with every chunk (see resume() and suspend())
    """

    def __init__(self, prefix, interval=100, lag=0, fluidInterval=0, chunk=1000, precision='double', metadata=None,
                 resumable=False):
        for name, value, least in (('interval', interval, 0), ('lag', lag, 0), ('fluidInterval', fluidInterval, 0), ('chunk', chunk, 1)):
            if not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < least:
                raise ValueError('TrajectoryRecorder: %s = %r is not allowed: it must be a whole number of %s >= %d'
                                 % (name, value, 'frames' if name == 'chunk' else 'steps', least))
        if not interval and not fluidInterval:
            raise ValueError('TrajectoryRecorder: interval = 0 and fluidInterval = 0 record nothing: one of them must be >= 1')
        if lag and not (interval and lag < interval):
            raise ValueError('TrajectoryRecorder: need 0 < lag < interval for lagged frames (lag %d, interval %d); '
                             'for lag = interval use the frames themselves' % (lag, interval))
        if precision not in ('double', 'single'):
            raise ValueError("TrajectoryRecorder: precision must be 'double' or 'single'")
        self.prefix, self.interval, self.lag, self.fluidInterval, self.chunk = prefix, interval, lag, fluidInterval, chunk
        self.precision, self.resumable = precision, resumable
        self.dtype = np.float64 if precision == 'double' else np.float32
        self.metadata = dict(metadata or {})
        self._chunkIndex = 0
        self._metaWritten = False
        self._simulation = None
        # Wall seconds and steps timed in earlier segments of a resumed run; this segment's clock starts at its
        # first record (so set-up is not timed).
        self._timedBefore, self._clock = (0.0, 0), None
        self._reset()
        os.makedirs(os.path.dirname(os.path.abspath(prefix)), exist_ok=True)

    @property
    def resumePath(self):
        return self.prefix + '_resume.npz'

    def _chunkPaths(self):
        return sorted(glob.glob(glob.escape(self.prefix) + '_[0-9][0-9][0-9][0-9][0-9].npz'))

    def _reset(self):
        self._frames = {'steps': [], 'times': [], 'positions': [], 'velocities': [], 'lag_steps': [], 'lag_positions': []}
        self._fluid = {'fluid_steps': [], 'fluid_times': [], 'fluid_ux': [], 'fluid_uy': []}

    # -- OpenMM reporter interface -------------------------------------------------------------

    def _due(self, step):
        """Steps until the next record of any kind after `step`."""
        candidates = []
        if self.interval:
            candidates.append(self.interval - step % self.interval)
            if self.lag:
                offset = (step - self.lag) % self.interval
                candidates.append(self.interval - offset if offset else self.interval)
        if self.fluidInterval:
            candidates.append(self.fluidInterval - step % self.fluidInterval)
        return min(candidates) if candidates else 0

    def describeNextReport(self, simulation):
        steps = self._due(simulation.currentStep)
        if steps == 0:
            return (0, False, False, False, False, False)
        nextStep = simulation.currentStep + steps
        wantsPositions = bool(self.interval) and (nextStep % self.interval == 0 or
                                                  (self.lag and (nextStep - self.lag) % self.interval == 0))
        # Positions unwrapped (6th entry False): the analyses need continuous trajectories.
        return (steps, wantsPositions, wantsPositions, False, False, False)

    def report(self, simulation, state):
        import openmm.unit as unit   # here, not at the top: loadTrajectory works without OpenMM
        step = simulation.currentStep
        integrator = simulation.integrator
        self._simulation = simulation
        if not self._metaWritten:
            self._start(simulation)
        if self._clock is None:
            self._clock = (time.time(), step)
        self._lastStep, self._lastTime = step, time.time()
        if self.interval and step % self.interval == 0:
            self._frames['steps'].append(step)
            self._frames['times'].append(state.getTime().value_in_unit(unit.picosecond))
            self._frames['positions'].append(self._positions(state))
            self._frames['velocities'].append(self._stepAveragedVelocities(integrator, state).astype(self.dtype))
        if self.interval and self.lag and step >= self.lag and (step - self.lag) % self.interval == 0 \
                and len(self._frames['lag_steps']) < len(self._frames['steps']):
            self._frames['lag_steps'].append(step)
            self._frames['lag_positions'].append(self._positions(state))
        if self.fluidInterval and step % self.fluidInterval == 0 and hasattr(integrator, 'getFluidVelocity'):
            u, v, _ = integrator.getFluidVelocity()
            self._fluid['fluid_steps'].append(step)
            self._fluid['fluid_times'].append(state.getTime().value_in_unit(unit.picosecond))
            self._fluid['fluid_ux'].append(u.mean(axis=(0, 1)))
            self._fluid['fluid_uy'].append(v.mean(axis=(0, 1)))
        # A chunk is complete when it holds `chunk` frames and, with lag, every frame has its partner; fluid
        # records (often more frequent than frames) go out with the frames, or on their own when they number
        # `chunk` frames' worth.
        frames = len(self._frames['steps'])
        if frames >= self.chunk and (not self.lag or len(self._frames['lag_steps']) == frames) \
                or len(self._fluid['fluid_steps']) >= self._fluidChunk:
            self.flush()

    @property
    def _fluidChunk(self):
        if not self.interval or not self.fluidInterval:
            return self.chunk
        return self.chunk * max(1, self.interval // self.fluidInterval)

    def _positions(self, state):
        import openmm.unit as unit
        return state.getPositions(asNumpy=True).value_in_unit(unit.nanometer).astype(self.dtype)

    @staticmethod
    def _stepAveragedVelocities(integrator, state):
        import openmm.unit as unit
        if hasattr(integrator, 'getStepAveragedVelocities'):
            return integrator.getStepAveragedVelocities()
        return state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)

    # -- output ----------------------------------------------------------------------------------

    def _start(self, simulation):
        """A fresh recording: remove an earlier one's chunks and resume point, write PREFIX_meta.json."""
        for old in self._chunkPaths() + [self.resumePath]:
            if os.path.exists(old):
                os.remove(old)
        self._writeMeta(simulation)

    def _settings(self, integrator):
        """What defines the recording: a resumed one must have the same."""
        return {'interval': self.interval, 'lag': self.lag, 'fluidInterval': self.fluidInterval, 'chunk': self.chunk,
                'precision': self.precision, 'integrator': type(integrator).__name__}

    def _writeMeta(self, simulation):
        import openmm.unit as unit
        integrator = simulation.integrator
        meta = dict(self._settings(integrator),
                    **{'stepSize': integrator.getStepSize().value_in_unit(unit.picosecond),
                       'numParticles': simulation.system.getNumParticles(),
                       'velocities': 'getStepAveragedVelocities' if hasattr(integrator, 'getStepAveragedVelocities')
                                     else 'State velocities'})
        if hasattr(integrator, 'getGridSize'):
            meta['gridSize'] = list(integrator.getGridSize())
            meta['gridSpacing'] = integrator.getGridSpacing().value_in_unit(unit.nanometer)
        meta.update(self.metadata)
        self.metadata = meta
        self._dumpMeta()
        self._metaWritten = True

    def _dumpMeta(self):
        def write(path):
            with open(path, 'w') as f:
                json.dump(self.metadata, f, indent=1)
        _replaceWhole(self.prefix + '_meta.json', self.prefix + '_meta.partial.json', write)

    def flush(self):
        """Write what is held as the next chunk file (frames without their lag partner yet are kept), then, if
        resumable, the resume point."""
        frames = {k: v for k, v in self._frames.items()}
        keep = {k: [] for k in frames}
        if self.lag:
            # A frame whose partner is still to come stays for the next chunk.
            complete = len(frames['lag_steps'])
            for key in ('steps', 'times', 'positions', 'velocities'):
                keep[key], frames[key] = frames[key][complete:], frames[key][:complete]
        arrays = {}
        for key, values in list(frames.items()) + list(self._fluid.items()):
            if values:
                arrays[key] = np.asarray(values)
        if arrays:
            path = '%s_%05d.npz' % (self.prefix, self._chunkIndex)
            np.savez(path, **arrays)
            self._chunkIndex += 1
        self._reset()
        for key, values in keep.items():
            self._frames[key] = values
        if self.resumable and self._simulation is not None:
            self._writeResumePoint(self._simulation)

    def _timed(self):
        """(wall seconds, steps) timed so far, over every segment of the run."""
        seconds, steps = self._timedBefore
        if self._clock is not None:
            seconds, steps = seconds + self._lastTime - self._clock[0], steps + self._lastStep - self._clock[1]
        return seconds, steps

    def _writeResumePoint(self, simulation):
        seconds, steps = self._timed()
        arrays = {'checkpoint': np.frombuffer(simulation.context.createCheckpoint(), dtype=np.uint8),
                  'chunkIndex': self._chunkIndex, 'step': simulation.currentStep,
                  'timedSeconds': seconds, 'timedSteps': steps}
        for key, values in self._frames.items():
            arrays['pending_' + key] = np.asarray(values)
        _replaceWhole(self.resumePath, self.prefix + '_resume.partial.npz', lambda path: np.savez(path, **arrays))

    def resume(self, simulation):
        """Continue the recording from PREFIX_resume.npz: load its checkpoint into simulation's Context, take
        back the frames waiting for their partner, and remove chunks written after it (a crash between a chunk
        and its resume point). Returns False, changing nothing, when there is no resume point. ValueError when
        the recording was made with other settings or another integrator than this recorder's."""
        if not os.path.exists(self.resumePath):
            return False
        with open(self.prefix + '_meta.json') as f:
            meta = json.load(f)
        differ = {key: (meta.get(key), value) for key, value in self._settings(simulation.integrator).items()
                  if meta.get(key) != value}
        if differ:
            raise ValueError('TrajectoryRecorder.resume: %s was recorded with other settings (recorded, requested): %s'
                             % (self.prefix, differ))
        with np.load(self.resumePath) as data:
            simulation.context.loadCheckpoint(data['checkpoint'].tobytes())
            self._chunkIndex = int(data['chunkIndex'])
            self._timedBefore = (float(data['timedSeconds']), int(data['timedSteps']))
            self._reset()
            for key in self._frames:
                self._frames[key] = list(data['pending_' + key])
        for path in self._chunkPaths()[self._chunkIndex:]:
            os.remove(path)
        meta.update({key: value for key, value in self.metadata.items() if key not in meta})
        # Counted as a sitting in PREFIX_meta.json only when this one writes something (its first flush).
        meta['resumedAtSteps'] = meta.get('resumedAtSteps', []) + [simulation.currentStep]
        self.metadata, self._metaWritten, self._simulation = meta, True, simulation
        self._lastStep, self._lastTime = simulation.currentStep, time.time()
        return True

    def suspend(self):
        """Write the held frames and (if resumable) a resume point at the current step, and the timing so far to
        PREFIX_meta.json; recording can go on afterwards, or a later recorder can resume() from here."""
        self.flush()
        seconds, steps = self._timed()
        if self._metaWritten and steps > 0:
            through = self._simulation.currentStep if self._simulation is not None else self._lastStep
            self.metadata.update(timedSteps=steps, secondsPerStep=seconds / steps, recordedThrough=through)
            self._dumpMeta()

    def close(self):
        """Write the last chunk and the wall-clock time per step between the first and the last record to
        PREFIX_meta.json ('secondsPerStep', 'timedSteps'). Lagged frames whose partner never came are dropped
        from the recording (the resume point keeps them, for a run that is extended later)."""
        self.suspend()
        if self.lag:
            complete = len(self._frames['lag_steps'])
            for key in ('steps', 'times', 'positions', 'velocities'):
                self._frames[key] = self._frames[key][:complete]


def _replaceWhole(path, partial, write):
    """write(partial), then rename it to path: a kill while writing leaves the previous file whole."""
    write(partial)
    os.replace(partial, path)


class Trajectory(dict):
    """The concatenated arrays of a recording (as a dict) and its metadata in .meta."""
    meta = None


def loadTrajectory(prefix):
    """Concatenate PREFIX_00000.npz, ... into a Trajectory: a dict of arrays (see the module docstring),
    with .meta the dict of PREFIX_meta.json. Keys absent from every chunk are absent."""
    paths = sorted(glob.glob(glob.escape(prefix) + '_[0-9][0-9][0-9][0-9][0-9].npz'))
    if not paths:
        raise FileNotFoundError('no recording %s_00000.npz' % prefix)
    parts = {}
    for path in paths:
        with np.load(path) as data:
            for key in data.files:
                parts.setdefault(key, []).append(data[key])
    trajectory = Trajectory({key: np.concatenate(values) for key, values in parts.items()})
    metaPath = prefix + '_meta.json'
    trajectory.meta = {}
    if os.path.exists(metaPath):
        with open(metaPath) as f:
            trajectory.meta = json.load(f)
    return trajectory
