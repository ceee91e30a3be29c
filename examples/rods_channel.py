"""Section 5.5 of the paper, "Collective drift-diffusion of rods": trimers in the 60 x 30 x 20 nm channel, SELM
against Langevin, dilute (100 trimers) and dense (1050), driven (Fig. 12) and at equilibrium (Figs. 13-16).

    PYTHONPATH=build/python /usr/bin/python3 examples/rods_channel.py --quick        # a small version, minutes
    PYTHONPATH=build/python /usr/bin/python3 examples/rods_channel.py --dry-run      # print the full-run commands
    PYTHONPATH=build/python /usr/bin/python3 examples/rods_channel.py --estimate     # measure ms/step, estimate times
    PYTHONPATH=build/python /usr/bin/python3 examples/rods_channel.py                # everything, paper lengths

It writes the scenes (OUTPUT/scenes/{dilute,dense}/: system.xml, selm.xml, langevin.xml, state.xml, scene.json;
openmmselm.paper.rods.writeSceneXml), runs each of the eight runs below with the XML runner, one after the other,
recording to OUTPUT/runs/LABEL_*.npz, and writes OUTPUT/report/report.html (openmmselm.paper.rodreport). The runs are
independent: on several machines, run the printed commands (from OUTPUT, after writing the scenes with
--scenes-only) in parallel, then `--report-only`; or let dask do it: `python3 -m openmmselm.sweep
examples/sweeps/sec55_paper.toml [--scheduler ADDRESS]` runs the eight as a sweep (docs/sweeps.md).

The full runs (the paper's 1e6 steps, dt = 0.1 ps: 100 ns each), per density D and integrator I:
    driven       python3 -m openmmselm.tools.run scenes/D/system.xml scenes/D/I.xml scenes/D/state.xml --steps 1000000
                 --equilibrate 20000 --record runs/D-I-driven --record-interval 200 --record-precision single
                 [SELM: --fluid-interval 100] --report-interval 10000 --log runs/D-I-driven.log
    equilibrium  the same with --set fieldForce=0 --record-lag 5 [SELM: --fluid-interval 10]
and --resume on each: Ctrl-C or SIGTERM stops a run with a resume point (one is also written with every chunk
of 1000 frames), and the same command continues it, bit for bit for SELM (see openmmselm.tools.run); so does running
this script again. Delete OUTPUT/runs to start afresh.
Measured on this machine (CPU platform, 1 thread each, two runs side by side; --estimate measures speeds): the
two dilute SELM runs took 1 h 41 min (5.9 ms/step); Langevin 0.17 ms/step dilute (3 min a run) and 1.0 ms/step
dense (17 min). The two dense SELM runs ran at 11.6 (driven) and 11.0 ms/step side by side (8.3 ms/step alone,
bench/results/scenes.md; the two vCPUs slow each other), 3.2 h for the pair (--threads 1 each, two sittings).
The --quick version takes about 2.5 minutes.
The 20000 steps (2 ns) before recording let the driven flow spin up (over (1 + M_beads/M_fluid) Lz^2/(pi^2 nu):
52 ps dilute, 155 ps dense, the beads' excess mass being 0.27 and 2.8 times the fluid's) and the rods relax
from their random placement. Frames every 200 steps (20 ps) in single precision make about 0.6 GB per dense
equilibrium run (positions, lagged positions, velocities), which rodreport reads into memory in double.
"""
import argparse
import dataclasses
import os
import shlex
import signal
import subprocess
import sys
import time

import openmm.unit as unit

from openmmselm.paper import rodreport, rods
from openmmselm.tools import run as runner

DENSITIES = ('dilute', 'dense')
INTEGRATORS = ('selm', 'langevin')
MODES = ('driven', 'equilibrium')

FULL = dict(steps=1000000, equilibrateDriven=20000, equilibrateEquilibrium=20000, interval=200, fluidDriven=100,
            fluidEquilibrium=10, lag=5, precision='single', report=10000, resume=True)
# The quick version: a 24 x 24 x 12 nm channel at the two number densities (dilute doubled so that 40 rods
# give pair statistics), shorter runs.
QUICK = dict(steps=4000, equilibrateDriven=2000, equilibrateEquilibrium=300, interval=10, fluidDriven=5,
             fluidEquilibrium=5, lag=5, precision='double', report=1000, resume=False)
QUICK_SCENES = {'dilute': dict(gridSize=(24, 24, 12), numTrimers=40),
                'dense': dict(gridSize=(24, 24, 12), numTrimers=200)}


def sceneParameters(density, quick):
    base = rods.diluteParameters() if density == 'dilute' else rods.denseParameters()
    return dataclasses.replace(base, **QUICK_SCENES[density]) if quick else base


def runArguments(density, integrator, mode, protocol, steps=None, equilibrate=None, threads=None, platform=None):
    """The runner's argument list of one run, with paths relative to the output directory."""
    scene = os.path.join('scenes', density)
    label = '%s-%s-%s' % (density, integrator, mode)
    args = [os.path.join(scene, 'system.xml'), os.path.join(scene, integrator + '.xml'), os.path.join(scene, 'state.xml'),
            '--steps', str(protocol['steps'] if steps is None else steps),
            '--equilibrate', str(protocol['equilibrate' + mode.capitalize()] if equilibrate is None else equilibrate),
            '--record', os.path.join('runs', label), '--record-interval', str(protocol['interval']),
            '--record-precision', protocol['precision'], '--report-interval', str(protocol['report']),
            '--log', os.path.join('runs', label + '.log')]
    if mode == 'equilibrium':
        args += ['--set', 'fieldForce=0', '--record-lag', str(protocol['lag'])]
    if integrator == 'selm':
        args += ['--fluid-interval', str(protocol['fluidDriven' if mode == 'driven' else 'fluidEquilibrium'])]
    if threads:
        args += ['--threads', str(threads)]
    if platform:
        args += ['--platform', platform]
    if protocol['resume']:
        args.append('--resume')
    return label, args


def writeScenes(output, quick):
    for density in DENSITIES:
        scene = rods.buildRodScene(sceneParameters(density, quick))
        rods.writeSceneXml(scene, os.path.join(output, 'scenes', density))
        print('wrote %s scene: %d trimers in a %s nm channel, Langevin gamma = %.4f /ps'
              % (density, scene.params.numTrimers, ' x '.join('%g' % v for v in scene.params.channelSize),
                 scene.langevin.getFriction().value_in_unit(unit.picosecond ** -1)))


def measureSpeed(output, density, integrator, steps=50, platform='CPU'):
    """ms per step of one scene and integrator on the platform (after 5 warm-up steps)."""
    scene = os.path.join(output, 'scenes', density)
    simulation = runner.simulationFromXml(os.path.join(scene, 'system.xml'), os.path.join(scene, integrator + '.xml'),
                                          os.path.join(scene, 'state.xml'), platform)
    simulation.step(5)
    start = time.time()
    simulation.step(steps)
    return 1e3 * (time.time() - start) / steps


def runChild(command, cwd):
    """Run one runner process and return its exit status. It runs in a session of its own, and a Ctrl-C or SIGTERM
    sent to this script is passed on to it once per signal and waited for, so it stops cleanly with its resume
    point (subprocess.run would kill it 0.25 s after a Ctrl-C, before its next check for a stop)."""
    child = subprocess.Popen(command, cwd=cwd, start_new_session=True)

    def forward(signum, frame):
        child.send_signal(signum)
    previous = {signum: signal.signal(signum, forward) for signum in (signal.SIGINT, signal.SIGTERM)}
    try:
        return child.wait()
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--output', default='rods_channel')
    parser.add_argument('--quick', action='store_true', help='small channel, short runs (a few minutes in all)')
    parser.add_argument('--steps', type=int, help='recorded steps of every run (overrides the protocol)')
    parser.add_argument('--equilibrate', type=int, help='steps before recording (overrides the protocol)')
    parser.add_argument('--record-interval', type=int, help='steps between recorded frames (overrides the protocol)')
    parser.add_argument('--dry-run', action='store_true', help='print the commands, run nothing')
    parser.add_argument('--estimate', action='store_true', help='write the scenes, measure ms/step, print run times')
    parser.add_argument('--scenes-only', action='store_true')
    parser.add_argument('--report-only', action='store_true', help='build the report from existing recordings')
    parser.add_argument('--only', nargs='*', help='labels (DENSITY-INTEGRATOR-MODE) to run; default all eight')
    parser.add_argument('--threads', type=int, help="each run's CPU threads (default: every core)")
    parser.add_argument('--platform', default=None,
                        help="OpenMM platform of every run (default: the runner's, CPU); OpenCL runs in OpenMM's default Precision, single")
    args = parser.parse_args(argv)
    protocol = dict(QUICK if args.quick else FULL)
    if args.record_interval:
        protocol['interval'] = args.record_interval
    output = args.output
    runs = [runArguments(d, i, m, protocol, args.steps, args.equilibrate, args.threads, args.platform)
            for d in DENSITIES for i in INTEGRATORS for m in MODES]
    if args.only:
        runs = [(label, a) for label, a in runs if label in args.only]

    print('cd %s' % shlex.quote(output))
    for label, runArgs in runs:
        print('python3 -m openmmselm.tools.run ' + ' '.join(shlex.quote(a) for a in runArgs))
    if args.dry_run:
        return None

    if not args.report_only:
        writeScenes(output, args.quick)
    if args.estimate:
        for density in DENSITIES:
            for integrator in INTEGRATORS:
                ms = measureSpeed(output, density, integrator, platform=args.platform or 'CPU')
                total = 2 * protocol['steps'] + protocol['equilibrateDriven'] + protocol['equilibrateEquilibrium']
                print('%-7s %-8s %7.2f ms/step: the driven and the equilibrium run, %d steps, %.2f h'
                      % (density, integrator, ms, total, ms * total / 3.6e6))
        return None
    if args.scenes_only:
        return None

    if not args.report_only:
        os.makedirs(os.path.join(output, 'runs'), exist_ok=True)
        for label, runArgs in runs:
            print('== %s' % label, flush=True)
            status = runChild([sys.executable, '-m', 'openmmselm.tools.run'] + runArgs, output)
            if status > 128:
                print('%s stopped by a signal; run this script again to continue it' % label, file=sys.stderr)
                raise SystemExit(status)
            if status:
                raise subprocess.CalledProcessError(status, 'openmmselm.tools.run ' + ' '.join(runArgs))
    labels = {label: os.path.join(output, 'runs', label) for label, _ in runs}
    intro = reportIntro(args.quick, args.steps or protocol['steps'], args.report_only and not args.steps)
    page, _ = rodreport.buildRodReport(labels, os.path.join(output, 'report'), intro=intro)
    print('wrote', page)
    return page


def reportIntro(quick, steps, stepsAsListed=False):
    return ('Sec. 5.5 of Wang, Lei & Atzberger (2018) with OpenMM forces: %s. Water reading of Table 2 (rho = mu = '
            '602.2 in Da/nm^3, Da/(nm ps); bead 19 200 Da; K_short 24 000, K_long 6 000 Da/ps^2; drag 6 pi mu (5 nm); '
            'dt 0.1 ps; 298.15 K). WCA sigma = 1 nm, epsilon = kT between beads of different rods and to both walls; '
            'driving force kT/nm per bead along x (driven runs) or 0 (equilibrium runs); Langevin friction 1/(m M0), '
            'M0 = 8.78e-5 ps/Da the free-space bead mobility. See openmmselm.paper.rods and openmmselm.paper.rodreport.'
            % ('QUICK version: 24 x 24 x 12 nm channel, 40 and 200 trimers, %d recorded steps per run' % steps if quick else
               ('the 60 x 30 x 20 nm channel, 100 and 1050 trimers, %s'
                % ('the recorded steps of each run as listed under Run times' if stepsAsListed
                   else '%d recorded steps per run' % steps))))


def sweepReport(table, output, quick=False, steps=None):
    """The report of the eight runs made by a sweep (examples/sweeps/sec55_*.toml): its table's rows are keyed by
    density, integrator and mode, each with its recording. Writes OUTPUT/report/report.html."""
    order = {(d, i, m): n for n, (d, i, m) in enumerate((d, i, m) for d in DENSITIES for i in INTEGRATORS for m in MODES)}
    rows = sorted((row for row in table if row['status'] == 'done'),
                  key=lambda row: order[row['density'], row['integrator'], row['mode']])
    labels = {'%s-%s-%s' % (row['density'], row['integrator'], row['mode']): row['recording'] for row in rows}
    page, _ = rodreport.buildRodReport(labels, os.path.join(output, 'report'),
                                       intro=reportIntro(quick, steps, stepsAsListed=steps is None))
    print('wrote', page)
    return page


if __name__ == '__main__':
    main()
