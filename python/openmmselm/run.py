"""Run a scene from its XML files alone:

    python3 -m openmmselm.run system.xml integrator.xml state.xml --steps 100000 [--platform CPU]
        [--report-interval 1000] [--log log.csv] [--dcd trajectory.dcd --dcd-interval 100]
        [--checkpoint run.chk --checkpoint-interval 10000] [--final-state final.xml]

The integrator XML may hold a SELMChannelIntegrator or any OpenMM integrator (LangevinIntegrator for the
comparison without hydrodynamics). Progress (step, time, speed, remaining time) goes to stdout and to the log.
"""
import argparse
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


def simulationFromXml(systemXml, integratorXml, stateXml, platform='CPU'):
    """A Simulation whose System, Integrator and starting State come from XML files."""
    system, integrator = readXml(systemXml), readXml(integratorXml)
    simulation = app.Simulation(anonymousTopology(system.getNumParticles()), system, integrator, mm.Platform.getPlatformByName(platform))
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


def main(argv=None):
    parser = argparse.ArgumentParser(description='Run an OpenMM scene (System, Integrator, State XML) with progress reporting.')
    parser.add_argument('system')
    parser.add_argument('integrator')
    parser.add_argument('state')
    parser.add_argument('--steps', type=int, required=True)
    parser.add_argument('--platform', default='CPU')
    parser.add_argument('--report-interval', type=int, default=1000)
    parser.add_argument('--log')
    parser.add_argument('--dcd')
    parser.add_argument('--dcd-interval', type=int, default=100)
    parser.add_argument('--checkpoint')
    parser.add_argument('--checkpoint-interval', type=int, default=10000)
    parser.add_argument('--final-state', help='write the final State (positions, velocities) as XML')
    args = parser.parse_args(argv)
    simulation = simulationFromXml(args.system, args.integrator, args.state, args.platform)
    addReporters(simulation, args.steps, args.report_interval, args.log, args.dcd, args.dcd_interval, args.checkpoint, args.checkpoint_interval)
    simulation.step(args.steps)
    if args.final_state:
        simulation.saveState(args.final_state)
    return simulation


if __name__ == '__main__':
    main()
