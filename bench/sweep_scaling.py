"""Wall time of a sweep of four independent SELM runs: one after the other without dask (inProcess: each run a
process of its own, as always), and on a LocalCluster of 1 and 2 workers (openmmselm.sweep), with the cluster's
start timed apart. On this 2-core machine the ideal
ratio of 2 workers to sequential is 1/2; what is left over is dask's overhead and the host's other load. The
three are measured in turns, --turns times, each ratio against the sequential time of its own turn.

    PYTHONPATH=build/python /usr/bin/python3 bench/sweep_scaling.py [--steps 3000] [--turns 2] [--output /tmp/sweep_scaling]
"""
import argparse
import logging
import os
import shutil
import time

from openmmselm.paper import rods
from openmmselm.sweep import Run, Sweep, replicas


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--steps', type=int, default=3000)
    parser.add_argument('--output', default='/tmp/sweep_scaling')
    parser.add_argument('--platform', default='CPU')
    parser.add_argument('--turns', type=int, default=2)
    args = parser.parse_args()
    import distributed
    scene = os.path.join(args.output, 'scene')
    rods.writeSceneXml(rods.buildRodScene(rods.diluteParameters(gridSize=(24, 24, 12), numTrimers=40)), scene)
    base = Run(system=scene + '/system.xml', integrator=scene + '/selm.xml', state=scene + '/state.xml', steps=args.steps,
               platform=args.platform, threads=1, record={'interval': 100, 'chunk': 10}, reportInterval=10 ** 9)
    runs = replicas(base, 4)

    def sweepInto(name, **options):
        folder = os.path.join(args.output, name)
        shutil.rmtree(folder, ignore_errors=True)
        start = time.time()
        table = Sweep(runs, folder).run(quiet=True, **options)
        assert all(row['status'] == 'done' for row in table), [row['error'] for row in table]
        return time.time() - start, table

    for turn in range(args.turns):
        sequential, table = sweepInto('sequential', inProcess=True)
        msPerStep = sum(row['secondsPerStep'] for row in table) / len(table) * 1e3
        print('turn %d: 4 runs of %d steps (the quick dilute SELM scene, %s, 1 thread, %.2f ms/step)'
              % (turn + 1, args.steps, args.platform, msPerStep))
        print('  one after the other, no dask:    %6.1f s' % sequential)
        for workers in (1, 2):
            start = time.time()
            with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host='127.0.0.1',
                                          dashboard_address='127.0.0.1:0', silence_logs=logging.ERROR) as cluster, \
                    distributed.Client(cluster) as client:
                started = time.time() - start
                seconds, table = sweepInto('workers%d' % workers, client=client, poll=0.2)
            print('  LocalCluster, %d worker%s:      %6.1f s (+ %.1f s to start the cluster): %.2f of sequential'
                  % (workers, ' ' if workers == 1 else 's', seconds, started, seconds / sequential), flush=True)


if __name__ == '__main__':
    main()
