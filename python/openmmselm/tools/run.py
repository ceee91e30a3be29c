"""Run a scene from its XML files alone:

    python3 -m openmmselm.tools.run system.xml integrator.xml state.xml --steps 100000 [--platform CPU]
        [--threads N] [--precision single|mixed|double] [--device-index N] [--report-interval 1000] [--log log.csv] [--dcd trajectory.dcd --dcd-interval 100]
        [--checkpoint run.chk --checkpoint-interval 10000] [--final-state final.xml]
        [--set NAME=VALUE ...] [--seed N] [--equilibrate STEPS]
        [--record PREFIX --record-interval 100 --record-lag 5 --fluid-interval 5 --record-chunk 1000
         --record-precision double --resume-every 300] [--resume]

The integrator XML may hold a SELMChannelIntegrator or any OpenMM integrator (LangevinIntegrator for the
comparison without hydrodynamics). Progress (step, time, speed, remaining time) goes to stdout and to the log.

--set NAME=VALUE sets a global parameter of the Context after the State is loaded (e.g. fieldForce=0 for the
equilibrium runs of a rod scene, whose System drives the beads by default); --seed replaces the integrator's
random number seed (SELMChannelIntegrator.setRandomNumberSeed, LangevinIntegrator.setRandomNumberSeed);
--equilibrate runs that many steps, with progress but without trajectory output, before the --steps that are
recorded. --record writes a rod trajectory (openmmselm.tools.recorder.TrajectoryRecorder): frames of unwrapped
positions and step-averaged velocities every --record-interval steps, positions --record-lag steps after each
frame (for displacement correlations), slab-averaged fluid velocity every --fluid-interval steps (SELM only).

A recorded run can be stopped and continued. Ctrl-C (SIGINT) or SIGTERM stops it within --stop-check steps:
the held frames are written, with a resume point (PREFIX_resume.npz: a checkpoint carrying, for SELM, the fluid
and the random state), and the runner exits with status 128 + the signal's number (130, 143); a second signal
stops it at once. A resume point is also written with every chunk and, whatever the recording's interval and
chunk, every --resume-every seconds of wall time (default 300), so a crash loses at most that much of the run
(between blocks of --stop-check steps). The same command with --resume continues from the last
resume point (without equilibrating again; the log and DCD are appended to) until --steps recorded steps are
done, which also extends a finished run whose --steps is raised; with no resume point it starts afresh. After a
crash (no clean stop) the log and DCD repeat the steps between the last resume point and the crash.

Input is read strictly: every number of the three files as the integrator's own XML proxy reads its numbers
(openmmselm.tools.xmlinput: the whole text a finite decimal number in the range of a double, a mass >= 0, ...),
each file must hold the kind its place expects, the State one position per particle, and the step counts and
intervals must be positive. Refused input ends the command with one line naming the file (its element and
attribute) or the option and what is allowed, and exit status 2.
"""
import argparse
import os
import signal
import sys
import time

import openmm as mm
import openmm.app as app

import openmmselm  # noqa: F401 (the plugins load with the package: XmlSerializer knows SELMChannelIntegrator)
from .xmlinput import InputError, decimal, readXml  # noqa: F401 (readXml: what the examples and the sweep read files with)


def anonymousTopology(numParticles):
    """A Topology of unbonded beads, enough for OpenMM's trajectory reporters."""
    topology = app.Topology()
    chain = topology.addChain()
    for _ in range(numParticles):
        topology.addAtom('B', app.element.carbon, topology.addResidue('BED', chain))
    return topology


PRECISIONS = ('single', 'mixed', 'double')


def simulationFromXml(systemXml, integratorXml, stateXml, platform='CPU', seed=None, threads=None, precision=None,
                      deviceIndex=None):
    """A Simulation whose System, Integrator and starting State come from XML files, each read strictly
    (openmmselm.tools.xmlinput.readXml); seed, if given, replaces the integrator's random number seed (before the
    Context exists: a Context reads it when it is made); threads, if given, is the CPU platform's Threads property;
    precision, if given, the OpenCL (or CUDA) platform's Precision (single, mixed or double; OpenMM's default is
    single); deviceIndex, if given, the OpenCL (or CUDA) platform's DeviceIndex (which GPU of the machine runs it).
    InputError, naming the file or the option, for what is refused."""
    if precision is not None and precision not in PRECISIONS:
        raise InputError('precision must be one of %s, not %r' % (', '.join(PRECISIONS), precision))
    for name, value in (('precision', precision), ('deviceIndex', deviceIndex)):
        if value is not None and platform not in ('OpenCL', 'CUDA'):
            raise InputError('%s %r is a property of the OpenCL and CUDA platforms, not of platform %r' % (name, value, platform))
    if deviceIndex is not None and (not isinstance(deviceIndex, int) or deviceIndex < 0):
        raise InputError('deviceIndex must be an integer >= 0, not %r' % (deviceIndex,))
    system, integrator, state = readXml(systemXml, 'System'), readXml(integratorXml, 'Integrator'), readXml(stateXml, 'State')
    particles = system.getNumParticles()
    for what, values in (('positions', state.getPositions), ('velocities', state.getVelocities)):
        try:
            count = len(values(asNumpy=True))
        except mm.OpenMMException:
            continue  # a State without velocities
        if count != particles:
            raise InputError('%s holds %d %s; the System of %s has %d particles' % (stateXml, count, what, systemXml, particles))
    if seed is not None:
        integrator.setRandomNumberSeed(int(seed))
    properties = {}
    if threads is not None and platform == 'CPU':
        properties['Threads'] = str(int(threads))
    if precision is not None:
        properties['Precision'] = precision
    if deviceIndex is not None:
        properties['DeviceIndex'] = str(deviceIndex)
    properties = properties or None
    names = [mm.Platform.getPlatform(i).getName() for i in range(mm.Platform.getNumPlatforms())]
    if platform not in names:
        raise InputError('--platform %s is not an OpenMM platform here (there are %s)' % (platform, ', '.join(names)))
    try:
        simulation = app.Simulation(anonymousTopology(particles), system, integrator, mm.Platform.getPlatformByName(platform), properties)
        simulation.context.setState(state)
    except mm.OpenMMException as error:
        raise InputError('%s, %s and %s are refused on platform %s: %s' % (systemXml, integratorXml, stateXml, platform, str(error).strip())) from None
    return simulation


def addReporters(simulation, totalSteps, reportInterval, log=None, dcd=None, dcdInterval=100, checkpoint=None, checkpointInterval=10000,
                 append=False):
    columns = dict(step=True, time=True, potentialEnergy=True, kineticEnergy=True, temperature=True, progress=True, speed=True,
                   remainingTime=True, elapsedTime=True, totalSteps=totalSteps)
    simulation.reporters.append(app.StateDataReporter(sys.stdout, reportInterval, **columns))
    if log:
        simulation.reporters.append(app.StateDataReporter(log, reportInterval, append=append and os.path.exists(log), **columns))
    if dcd:
        simulation.reporters.append(app.DCDReporter(dcd, dcdInterval, append=append and os.path.exists(dcd), enforcePeriodicBox=False))
    if checkpoint:
        simulation.reporters.append(app.CheckpointReporter(checkpoint, checkpointInterval))


def parseParameterSettings(settings):
    """['name=value', ...] -> {name: value}, each value read as strictly as the XML files' numbers."""
    values = {}
    for setting in settings or ():
        name, sep, value = setting.partition('=')
        if not sep or not name:
            raise InputError('--set needs NAME=VALUE, not %r' % setting)
        try:
            values[name.strip()] = decimal(value)
        except ValueError as error:
            raise InputError('--set %s: %r %s' % (setting, value, error)) from None
    return values


def applyParameters(simulation, parameters):
    """Set Context global parameters ({name: value}), after the State (which carries parameter values) is loaded."""
    context = simulation.context
    known = set(context.getParameters().keys())
    for name, value in (parameters or {}).items():
        if name not in known:
            raise InputError('--set: the System has no global parameter %r (it has %s)' % (name, sorted(known)))
        context.setParameter(name, value)


class StopRequest:
    """Turns SIGINT and SIGTERM into a request that the run loop honours between blocks of steps, so a stop never
    falls inside a step or inside a reporter's record. A second signal stops at once (KeyboardInterrupt)."""

    def __init__(self):
        self.requested = False
        self.signal = None

    def install(self):
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, self._request)

    def _request(self, signum, frame):
        if self.requested:
            raise KeyboardInterrupt
        self.request(signum)

    def request(self, signum=signal.SIGTERM):
        """Ask for a stop as the signal signum would (openmmselm.sweep asks when its run's worker is gone)."""
        self.requested, self.signal = True, signum

    @property
    def exitStatus(self):
        """The shell's status for a process ended by the signal: 128 + its number (130 for SIGINT, 143 SIGTERM)."""
        return 128 + int(self.signal if self.signal is not None else signal.SIGINT)


def stepUntil(simulation, endStep, stop=None, block=100, afterBlock=None):
    """Step to endStep in blocks of at most `block` steps, calling afterBlock() after each; returns False if
    stop.requested ended it early."""
    while simulation.currentStep < endStep:
        if stop is not None and stop.requested:
            return False
        simulation.step(min(block, endStep - simulation.currentStep))
        if afterBlock is not None:
            afterBlock()
    return True


# The options of whole numbers of steps (or threads) and the least each may be; a seed is an int.
LEAST = (('steps', 1), ('equilibrate', 0), ('report_interval', 1), ('dcd_interval', 1), ('checkpoint_interval', 1), ('record_interval', 1),
         ('record_lag', 0), ('fluid_interval', 0), ('record_chunk', 1), ('stop_check', 1), ('threads', 1))
INT_RANGE = (-2**31, 2**31 - 1)


def checkOptions(args):
    """InputError naming the option, its value and the range, for an option out of its range (a non-positive interval
    or step count), or options that do not go together."""
    for name, least in LEAST:
        value = getattr(args, name)
        if value is not None and value < least:
            raise InputError('--%s %d is not allowed: it must be a whole number >= %d' % (name.replace('_', '-'), value, least))
    if args.seed is not None and not INT_RANGE[0] <= args.seed <= INT_RANGE[1]:
        raise InputError('--seed %d is not allowed: it must be a whole number from %d to %d' % ((args.seed,) + INT_RANGE))
    if args.resume and not args.record:
        raise InputError('--resume continues a recording: it needs --record PREFIX')


class PeriodicResumePoints:
    """After a block of steps, a resume point when `seconds` of wall time passed since the last one (the recorder's
    suspend(): the held frames, then the checkpoint), so that a long run's resume points do not wait for a chunk."""

    def __init__(self, recorder, seconds):
        self.recorder, self.seconds, self.last = recorder, float(seconds), time.time()

    def __call__(self):
        if time.time() - self.last >= self.seconds:
            self.recorder.suspend()
            self.last = time.time()


def main(argv=None, stop=None, reporters=()):
    """Run the command line argv; returns the Simulation. stop: a StopRequest (the command installs one for
    SIGINT and SIGTERM); when it ends the run early the recording is suspended with a resume point. reporters:
    more OpenMM reporters, attached through equilibration and the recorded steps (openmmselm.sweep's progress)."""
    parser = argparse.ArgumentParser(description='Run an OpenMM scene (System, Integrator, State XML) with progress reporting.')
    parser.add_argument('system')
    parser.add_argument('integrator')
    parser.add_argument('state')
    parser.add_argument('--steps', type=int, required=True)
    parser.add_argument('--platform', default='CPU')
    parser.add_argument('--threads', type=int, help="the CPU platform's Threads (default: every core)")
    parser.add_argument('--precision', choices=PRECISIONS, help="the OpenCL platform's Precision (default: OpenMM's, single)")
    parser.add_argument('--device-index', type=int, help="the OpenCL (or CUDA) platform's DeviceIndex: which GPU (default: OpenMM's choice)")
    parser.add_argument('--report-interval', type=int, default=1000)
    parser.add_argument('--log')
    parser.add_argument('--dcd')
    parser.add_argument('--dcd-interval', type=int, default=100)
    parser.add_argument('--checkpoint')
    parser.add_argument('--checkpoint-interval', type=int, default=10000)
    parser.add_argument('--final-state', help='write the final State (positions, velocities) as XML')
    parser.add_argument('--set', action='append', metavar='NAME=VALUE', help='set a global parameter (repeatable)')
    parser.add_argument('--seed', type=int, help="replace the integrator's random number seed")
    parser.add_argument('--equilibrate', type=int, default=0, help='steps to run before the recorded --steps')
    parser.add_argument('--record', metavar='PREFIX', help='record a rod trajectory to PREFIX_00000.npz, ...')
    parser.add_argument('--record-interval', type=int, default=100)
    parser.add_argument('--record-lag', type=int, default=0)
    parser.add_argument('--fluid-interval', type=int, default=0)
    parser.add_argument('--record-chunk', type=int, default=1000)
    parser.add_argument('--record-precision', choices=('double', 'single'), default='double')
    parser.add_argument('--resume-every', type=float, default=300.0, metavar='SECONDS',
                        help='wall seconds between resume points of a recording, whatever its chunk (default 300)')
    parser.add_argument('--resume', action='store_true',
                        help="continue the recording --record from its resume point (PREFIX_resume.npz), if it has one")
    parser.add_argument('--stop-check', type=int, default=100, help='steps between checks for a stop request (Ctrl-C, SIGTERM)')
    args = parser.parse_args(argv)
    checkOptions(args)
    parameters = parseParameterSettings(args.set)
    if not args.resume_every > 0:
        raise InputError('--resume-every %r is not allowed: it must be > 0 seconds' % (args.resume_every,))
    simulation = simulationFromXml(args.system, args.integrator, args.state, args.platform, args.seed, args.threads, args.precision,
                                   args.device_index)
    context = simulation.context
    used = context.getPlatform()
    shown = [name for name in ('Precision', 'DeviceIndex') if name in used.getPropertyNames()
             and (name != 'DeviceIndex' or args.device_index is not None)]
    print('platform %s%s' % (used.getName(), ' (%s)' % ', '.join('%s %s' % (name, used.getPropertyValue(context, name)) for name in shown)
                             if shown else ''), file=sys.stderr)
    applyParameters(simulation, parameters)
    recorder, resumed = None, False
    if args.record:
        from .recorder import TrajectoryRecorder
        try:
            recorder = TrajectoryRecorder(args.record, args.record_interval, args.record_lag, args.fluid_interval, args.record_chunk,
                                          args.record_precision, resumable=True,
                                          metadata={'system': os.path.abspath(args.system), 'integratorXml': os.path.abspath(args.integrator),
                                                    'state': os.path.abspath(args.state), 'seed': args.seed,
                                                    'equilibrate': args.equilibrate})
            resumed = args.resume and recorder.resume(simulation)
        except ValueError as error:  # the recorder's settings, or a recording made with others
            raise InputError(str(error)) from None
    if resumed:
        # The checkpoint carries the global parameters; a --set that disagrees would change the run halfway.
        recorded = recorder.metadata['parameters']
        changed = {name: (recorded.get(name), value) for name, value in parameters.items() if recorded.get(name) != value}
        if changed:
            raise InputError('--resume: --set differs from the recording %s (recorded, requested): %s' % (args.record, changed))
        firstStep = recorder.metadata['firstStep']
        print('resuming %s at step %d of %d' % (args.record, simulation.currentStep - firstStep, args.steps), file=sys.stderr)
    else:
        if args.equilibrate:
            addReporters(simulation, args.equilibrate, args.report_interval)
            simulation.reporters += list(reporters)
            if not stepUntil(simulation, simulation.currentStep + args.equilibrate, stop, args.stop_check):
                print('stopped during equilibration (step %d): nothing recorded' % simulation.currentStep, file=sys.stderr)
                simulation.stopped = True
                return simulation
            simulation.reporters = []
        firstStep = simulation.currentStep
        if recorder is not None:
            recorder.metadata.update(parameters=dict(simulation.context.getParameters()), firstStep=firstStep)
    endStep = firstStep + args.steps
    if resumed and endStep <= simulation.currentStep:
        if endStep < simulation.currentStep:
            raise InputError('--resume: --steps %d is fewer than the %d steps %s already holds'
                             % (args.steps, simulation.currentStep - firstStep, args.record))
        print('%s already holds its %d steps: nothing to do' % (args.record, args.steps), file=sys.stderr)
        simulation.stopped = False
        return simulation
    if recorder is not None:
        recorder.metadata['steps'] = args.steps
    addReporters(simulation, endStep, args.report_interval, args.log, args.dcd, args.dcd_interval,
                 args.checkpoint, args.checkpoint_interval, append=resumed)
    if recorder is not None:
        simulation.reporters.append(recorder)
    simulation.reporters += list(reporters)
    finished = stepUntil(simulation, endStep, stop, args.stop_check,
                         PeriodicResumePoints(recorder, args.resume_every) if recorder is not None and recorder.resumable else None)
    if recorder is not None:
        if finished:
            recorder.close()
        else:
            recorder.suspend()
            print('stopped at step %d of %d; %s_resume.npz holds the run: add --resume to the same command to continue'
                  % (simulation.currentStep - firstStep, args.steps, args.record), file=sys.stderr)
    if not finished and args.checkpoint:
        simulation.saveCheckpoint(args.checkpoint)
    if finished and args.final_state:
        simulation.saveState(args.final_state)
    simulation.stopped = not finished
    return simulation


def command(argv=None):
    """The command: main with SIGINT and SIGTERM as stop requests; the exit status: 0 when the run finished, 2 with
    one line on stderr for refused input (a file or an option), 128 + the signal's number for a stop."""
    request = StopRequest()
    request.install()
    try:
        simulation = main(argv, stop=request)
    except InputError as error:
        print('openmmselm.tools.run: error: %s' % error, file=sys.stderr)
        return 2
    return request.exitStatus if simulation.stopped else 0


if __name__ == '__main__':
    sys.exit(command())
