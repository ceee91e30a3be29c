"""Run a scene from its XML files alone:

    python3 -m openmmselm.run system.xml integrator.xml state.xml --steps 100000 [--platform CPU]
        [--report-interval 1000] [--log log.csv] [--dcd trajectory.dcd --dcd-interval 100]
        [--checkpoint run.chk --checkpoint-interval 10000] [--final-state final.xml]
        [--set NAME=VALUE ...] [--seed N] [--equilibrate STEPS]
        [--record PREFIX --record-interval 100 --record-lag 5 --fluid-interval 5 --record-chunk 1000
         --record-precision double]

The integrator XML may hold a SELMChannelIntegrator or any OpenMM integrator (LangevinIntegrator for the
comparison without hydrodynamics). Progress (step, time, speed, remaining time) goes to stdout and to the log.

--set NAME=VALUE sets a global parameter of the Context after the State is loaded (e.g. fieldForce=0 for the
equilibrium runs of a rod scene, whose System drives the beads by default); --seed replaces the integrator's
random number seed (SELMChannelIntegrator.setRandomNumberSeed, LangevinIntegrator.setRandomNumberSeed);
--equilibrate runs that many steps, with progress but without trajectory output, before the --steps that are
recorded. --record writes a rod trajectory (openmmselm.recorder.TrajectoryRecorder): frames of unwrapped
positions and step-averaged velocities every --record-interval steps, positions --record-lag steps after each
frame (for displacement correlations), slab-averaged fluid velocity every --fluid-interval steps (SELM only).
"""
import argparse
import os
import sys

import openmm as mm
import openmm.app as app

import openmmselm  # noqa: F401  (loads the plugin; XmlSerializer then knows SELMChannelIntegrator)


def anonymousTopology(numParticles):
    """A Topology of unbonded beads, enough for OpenMM's trajectory reporters."""
    topology = app.Topology()
    chain = topology.addChain()
    for _ in range(numParticles):
        topology.addAtom('B', app.element.carbon, topology.addResidue('BED', chain))
    return topology


def readXml(path):
    with open(path) as f:
        return mm.XmlSerializer.deserialize(f.read())


def simulationFromXml(systemXml, integratorXml, stateXml, platform='CPU', seed=None, threads=None):
    """A Simulation whose System, Integrator and starting State come from XML files; seed, if given, replaces
    the integrator's random number seed (before the Context exists: a Context reads it when it is made);
    threads, if given, is the CPU platform's Threads property."""
    system, integrator = readXml(systemXml), readXml(integratorXml)
    if seed is not None:
        integrator.setRandomNumberSeed(int(seed))
    properties = {'Threads': str(int(threads))} if threads is not None and platform == 'CPU' else None
    simulation = app.Simulation(anonymousTopology(system.getNumParticles()), system, integrator, mm.Platform.getPlatformByName(platform),
                                properties)
    simulation.context.setState(readXml(stateXml))
    return simulation


def addReporters(simulation, totalSteps, reportInterval, log=None, dcd=None, dcdInterval=100, checkpoint=None, checkpointInterval=10000):
    columns = dict(step=True, time=True, potentialEnergy=True, kineticEnergy=True, temperature=True, progress=True, speed=True,
                   remainingTime=True, elapsedTime=True, totalSteps=totalSteps)
    simulation.reporters.append(app.StateDataReporter(sys.stdout, reportInterval, **columns))
    if log:
        simulation.reporters.append(app.StateDataReporter(log, reportInterval, **columns))
    if dcd:
        simulation.reporters.append(app.DCDReporter(dcd, dcdInterval, enforcePeriodicBox=False))
    if checkpoint:
        simulation.reporters.append(app.CheckpointReporter(checkpoint, checkpointInterval))


def parseParameterSettings(settings):
    """['name=value', ...] -> {name: float(value)}."""
    values = {}
    for setting in settings or ():
        name, sep, value = setting.partition('=')
        if not sep or not name:
            raise ValueError('--set needs NAME=VALUE, not %r' % setting)
        values[name.strip()] = float(value)
    return values


def applyParameters(simulation, parameters):
    """Set Context global parameters ({name: value}), after the State (which carries parameter values) is loaded."""
    context = simulation.context
    known = set(context.getParameters().keys())
    for name, value in (parameters or {}).items():
        if name not in known:
            raise ValueError('the System has no global parameter %r (it has %s)' % (name, sorted(known)))
        context.setParameter(name, value)


def main(argv=None):
    parser = argparse.ArgumentParser(description='Run an OpenMM scene (System, Integrator, State XML) with progress reporting.')
    parser.add_argument('system')
    parser.add_argument('integrator')
    parser.add_argument('state')
    parser.add_argument('--steps', type=int, required=True)
    parser.add_argument('--platform', default='CPU')
    parser.add_argument('--threads', type=int, help="the CPU platform's Threads (default: every core)")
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
    args = parser.parse_args(argv)
    parameters = parseParameterSettings(args.set)
    simulation = simulationFromXml(args.system, args.integrator, args.state, args.platform, args.seed, args.threads)
    applyParameters(simulation, parameters)
    if args.equilibrate:
        addReporters(simulation, args.equilibrate, args.report_interval)
        simulation.step(args.equilibrate)
        simulation.reporters = []
    addReporters(simulation, simulation.currentStep + args.steps, args.report_interval, args.log, args.dcd, args.dcd_interval,
                 args.checkpoint, args.checkpoint_interval)
    recorder = None
    if args.record:
        from .recorder import TrajectoryRecorder
        recorder = TrajectoryRecorder(args.record, args.record_interval, args.record_lag, args.fluid_interval, args.record_chunk,
                                      args.record_precision,
                                      metadata={'system': os.path.abspath(args.system), 'integratorXml': os.path.abspath(args.integrator),
                                                'state': os.path.abspath(args.state), 'parameters': dict(simulation.context.getParameters()),
                                                'seed': args.seed, 'equilibrate': args.equilibrate, 'steps': args.steps,
                                                'firstStep': simulation.currentStep})
        simulation.reporters.append(recorder)
    simulation.step(args.steps)
    if recorder is not None:
        recorder.close()
    if args.final_state:
        simulation.saveState(args.final_state)
    return simulation


if __name__ == '__main__':
    main()
