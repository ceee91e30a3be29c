"""Sec. 5.5's dilute equilibrium runs as independent replicas: Figs. 13 and 16 with error bars from the scatter
between replicas.

One dilute run of the paper's length (100 ns) starts from one random placement and cannot forget it: a rod takes
about H^2/D_z = 4 us to cross the 20 nm channel, so the density profile of one run carries its placement. Replicas
with independent placements (rods.placeTrimers with its own placementSeed, and their own integrator seed) average
that out, and the spread between them is the error bar, even when each replica is much shorter than the paper's
run. The random sequential placement is already close to equilibrium at this density (the docstring of
rods.placeTrimers); the steps before recording relax the soft WCA contacts.

    python3 -m openmmselm.sweep examples/sweeps/sec55_dilute_replicas.toml --workers 1     # the committed set
    PYTHONPATH=build/python /usr/bin/python3 examples/sec55_dilute_replicas.py --report-only sec55_dilute_replicas \\
        --output examples/results/sec55_dilute_replicas                                     # the report again
    PYTHONPATH=build/python /usr/bin/python3 examples/sec55_dilute_replicas.py --quick --output OUT   # CI size, seconds

The sweep (examples/sweeps/sec55_dilute_replicas.toml) runs REPLICAS replicas each of SELM and of Langevin in the
paper's 60 x 30 x 20 nm channel with 100 trimers, one worker and one thread, Langevin first. The report
(openmmselm.paper.replicas) writes into OUTPUT/ (the sweep's report/):
  fig13_dilute_replicas_density.csv/.png   centre density across the channel, mean and error over replicas, SELM
                                           and Langevin, with the ideal-rod Boltzmann profile (rods.idealRodCentreDensity)
  fig13_dilute_replicas_angles.csv/.png    pair-angle density, mean and error over replicas, against (1/2) sin(theta)
  fig16_dilute_replicas.csv/.png           Fig. 16's two readings at 5 steps on the diagonal, mean and error over replicas
  replicas.csv                             one row per replica: its seeds, frames, lower-half fraction, cost
  summary.json                             the numbers docs/validation.md quotes
--quick: the quick dilute scene (24 x 24 x 12 nm, 40 trimers), 3 replicas of each integrator, 600 steps, in process.
"""
import argparse
import json
import os
import sys

from openmmselm.paper import rods

#: placementSeed = PLACEMENT_BASE + 10 r and integratorSeed = INTEGRATOR_BASE + r for replica r. Seeds of replicas
#: are 10 apart: rods.maxwellVelocities draws with placementSeed + 1, which must not be another replica's placement.
PLACEMENT_BASE = 30011
INTEGRATOR_BASE = 4001
QUICK_SCENE = dict(gridSize=(24, 24, 12), numTrimers=40)


def replicaParameters(replica, quick=False):
    """The dilute scene's RodSceneParameters of replica r (an integer >= 0)."""
    if int(replica) != replica or replica < 0:
        raise ValueError('replicaParameters: replica must be an integer >= 0, not %r' % (replica,))
    overrides = dict(QUICK_SCENE) if quick else {}
    return rods.diluteParameters(placementSeed=PLACEMENT_BASE + 10 * int(replica),
                                 integratorSeed=INTEGRATOR_BASE + int(replica), fieldForce=0.0, **overrides)


def replicaScene(integrator, replica, quick=False):
    """A builder for openmmselm.sweep: {'system', 'integrator', 'state'} of replica r with the given integrator."""
    if integrator not in ('selm', 'langevin'):
        raise ValueError("replicaScene: integrator must be 'selm' or 'langevin', not %r" % (integrator,))
    scene = rods.buildRodScene(replicaParameters(replica, quick))
    return {'system': scene.system, 'integrator': scene.selm if integrator == 'selm' else scene.langevin,
            'state': rods.sceneState(scene)}


def sweepReport(table, output, quick=False):
    """The report of a replica sweep (its table's rows carry integrator, replica and the recording); writes
    OUTPUT/report/. Replicas that did not finish are left out and counted."""
    from openmmselm.paper import replicas as R
    return R.replicaReport(table, os.path.join(output, 'report'), lambda r: replicaParameters(r, quick))


def finishedRuns(folder):
    """The table rows of a sweep's runs from their OUTPUT/runs/*/result.json (so that a sweep still running, or one
    stopped, is reported with the replicas it has): {'integrator', 'replica', 'status', 'seconds', 'result'}."""
    rows = []
    runs = os.path.join(folder, 'runs')
    for name in sorted(os.listdir(runs)):
        path = os.path.join(runs, name, 'result.json')
        if os.path.exists(path):
            with open(path) as f:
                record = json.load(f)
            # The run's parameters: its settings' params (with its seed, as Run.key), or, in the result.json of a
            # sweep before run keys were hashes, the key itself.
            key = record['key'] if isinstance(record['key'], dict) else dict(record['settings']['params'])
            if not isinstance(record['key'], dict) and record['settings'].get('seed') is not None:
                key.setdefault('seed', record['settings']['seed'])
            rows.append(dict(key, status=record['status'], seconds=record.get('seconds'), result=record.get('result', {})))
    return rows


def quickSweep(output, replicas=3, steps=600, equilibrate=200, platform='CPU'):
    from openmmselm.sweep import Run, Sweep, grid
    runs = []
    for integrator in ('langevin', 'selm'):
        base = Run(params={'integrator': integrator}, builder=os.path.abspath(__file__) + ':replicaScene',
                   builderArgs={'integrator': integrator, 'quick': True}, steps=steps, equilibrate=equilibrate,
                   platform=platform, threads=1, reportInterval=steps,
                   record={'interval': 10, 'lag': 5, 'precision': 'double'})
        runs += grid(base, **{'builderArgs.replica': list(range(replicas))})
    return Sweep(runs, output).run(inProcess=True, quiet=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--output', default='sec55_dilute_replicas_report')
    parser.add_argument('--quick', action='store_true', help='the quick scene, 3 replicas of 600 steps, in process')
    parser.add_argument('--report-only', metavar='SWEEP', help="a finished (or partly finished) sweep's folder")
    parser.add_argument('--platform', default='CPU', help='OpenMM platform of the --quick runs (the sweep: its spec)')
    args = parser.parse_args(argv)
    from openmmselm.paper import replicas as R
    if args.report_only:
        summary = R.replicaReport(finishedRuns(args.report_only), args.output, lambda r: replicaParameters(r, False))
    elif args.quick:
        table = quickSweep(os.path.join(args.output, 'sweep'), platform=args.platform)
        summary = R.replicaReport(table, os.path.join(args.output, 'report'), lambda r: replicaParameters(r, True))
    else:
        parser.error('run the sweep (examples/sweeps/sec55_dilute_replicas.toml), then --report-only; or --quick')
    json.dump(summary, sys.stdout, indent=1)
    print()
    return summary


if __name__ == '__main__':
    main()
