"""A trajectory recorder for rod runs: an OpenMM reporter writing .npz files of what Figs. 12-16 need.

    from openmmselm.recorder import TrajectoryRecorder, loadTrajectory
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
Arrays of a chunk:
    steps (F,), times (F,) ps, positions (F, N, 3) nm, velocities (F, N, 3) nm/ps,
    lag_steps (F,), lag_positions (F, N, 3)                   [with lag]
    fluid_steps (G,), fluid_times (G,), fluid_ux (G, Nz), fluid_uy (G, Nz)   [with fluidInterval]
"""
import glob
import json
import os
import time

import numpy as np
import openmm.unit as unit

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
    """

    def __init__(self, prefix, interval=100, lag=0, fluidInterval=0, chunk=1000, precision='double', metadata=None):
        if interval < 0 or fluidInterval < 0 or lag < 0:
            raise ValueError('TrajectoryRecorder: intervals and lag must be >= 0')
        if lag and not (interval and lag < interval):
            raise ValueError('TrajectoryRecorder: need 0 < lag < interval for lagged frames (lag %d, interval %d); '
                             'for lag = interval use the frames themselves' % (lag, interval))
        if precision not in ('double', 'single'):
            raise ValueError("TrajectoryRecorder: precision must be 'double' or 'single'")
        self.prefix, self.interval, self.lag, self.fluidInterval, self.chunk = prefix, interval, lag, fluidInterval, chunk
        self.dtype = np.float64 if precision == 'double' else np.float32
        self.metadata = dict(metadata or {})
        self._chunkIndex = 0
        self._metaWritten = False
        self._reset()
        directory = os.path.dirname(os.path.abspath(prefix))
        os.makedirs(directory, exist_ok=True)
        for old in glob.glob(glob.escape(prefix) + '_[0-9][0-9][0-9][0-9][0-9].npz'):
            os.remove(old)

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
        step = simulation.currentStep
        integrator = simulation.integrator
        if not self._metaWritten:
            self._writeMeta(simulation)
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
        return state.getPositions(asNumpy=True).value_in_unit(unit.nanometer).astype(self.dtype)

    @staticmethod
    def _stepAveragedVelocities(integrator, state):
        if hasattr(integrator, 'getStepAveragedVelocities'):
            return integrator.getStepAveragedVelocities()
        return state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)

    # -- output ----------------------------------------------------------------------------------

    def _writeMeta(self, simulation):
        integrator = simulation.integrator
        meta = {'interval': self.interval, 'lag': self.lag, 'fluidInterval': self.fluidInterval, 'chunk': self.chunk,
                'integrator': type(integrator).__name__,
                'stepSize': integrator.getStepSize().value_in_unit(unit.picosecond),
                'numParticles': simulation.system.getNumParticles(),
                'velocities': 'getStepAveragedVelocities' if hasattr(integrator, 'getStepAveragedVelocities')
                              else 'State velocities'}
        if hasattr(integrator, 'getGridSize'):
            meta['gridSize'] = list(integrator.getGridSize())
            meta['gridSpacing'] = integrator.getGridSpacing().value_in_unit(unit.nanometer)
        meta.update(self.metadata)
        self.metadata = meta
        self._dumpMeta()
        self._metaWritten = True

    def _dumpMeta(self):
        with open(self.prefix + '_meta.json', 'w') as f:
            json.dump(self.metadata, f, indent=1)

    def flush(self):
        """Write what is held as the next chunk file (frames without their lag partner yet are kept)."""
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

    def close(self):
        """Write the last chunk (lagged frames whose partner never came are dropped with their frame) and add
        the wall-clock time per step between the first and the last record to PREFIX_meta.json
        ('secondsPerStep', 'timedSteps')."""
        if self._metaWritten and self._lastStep > self._clock[1]:
            steps = self._lastStep - self._clock[1]
            self.metadata.update(timedSteps=steps, secondsPerStep=(self._lastTime - self._clock[0]) / steps)
            self._dumpMeta()
        if self.lag:
            complete = len(self._frames['lag_steps'])
            for key in ('steps', 'times', 'positions', 'velocities'):
                self._frames[key] = self._frames[key][:complete]
        self.flush()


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
