"""Runs a scene from its System, Integrator and State XML files (as written by write_channel_xml.py).

    PYTHONPATH=build/python /usr/bin/python3 examples/run_from_xml.py system.xml integrator.xml state.xml --steps 2000

The integrator comes back from XML as a SELMChannelIntegrator (openmmselm.tools.run loads the plugin, which
teaches XmlSerializer the class); the run reports progress and writes the final state. Refused input (a number
OpenMM would misread, a file of the wrong kind, a non-positive step count or interval) ends it with one line and
exit status 2, as the command does.
"""
import sys

import openmmselm.tools.run

if __name__ == '__main__':
    try:
        simulation = openmmselm.tools.run.main(sys.argv[1:])
    except openmmselm.tools.run.InputError as error:
        print('run_from_xml.py: error: %s' % error, file=sys.stderr)
        sys.exit(2)
    integrator = simulation.integrator
    print('ran %s on a %s grid; fluid kinetic energy %s over %d fluid modes' % (
        type(integrator).__name__, integrator.getGridSize(), integrator.getFluidKineticEnergy(), integrator.getFluidDegreesOfFreedom()))
