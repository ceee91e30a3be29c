"""BenchCore's product benchmarks of two builds, in turns: before and after a change to the CPU kernel's team.

    /usr/bin/python3 bench/compare_products.py --builds before=../before/build after=build [--rounds 4]

Each round runs BenchCore of every build once, in an order that alternates between rounds, with the benchmarks'
repetitions interleaved at random (--benchmark_enable_random_interleaving), so that a host whose speed drifts slows
the builds and the thread counts alike. Prints each benchmark's best and median repetition per build, the /2 over /1
ratios of the medians, and the load (os.getloadavg) before and after.
"""
import argparse
import collections
import json
import os
import statistics
import subprocess

FILTER = '^(SlipResponseProduct|Projection|InterpolateBeads|SpreadBeads|InterpolateAndSpreadBeads|InterpolateAndSpreadBeadsInColumnOrder)/'


def runOnce(build, repetitions, minTime):
    out = subprocess.run([os.path.join(build, 'bench', 'BenchCore'), '--benchmark_filter=' + FILTER, '--benchmark_min_time=%g' % minTime,
                          '--benchmark_repetitions=%d' % repetitions, '--benchmark_enable_random_interleaving=true', '--benchmark_format=json'],
                         capture_output=True, text=True, check=True)
    times = collections.defaultdict(list)
    for b in json.loads(out.stdout)['benchmarks']:
        if b.get('run_type') == 'iteration':
            assert b['time_unit'] == 'ms'
            times[b['run_name']].append(b['real_time'])
    return times


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--builds', nargs=2, required=True, metavar='NAME=BUILD_DIR')
    parser.add_argument('--rounds', type=int, default=4)
    parser.add_argument('--repetitions', type=int, default=3)
    parser.add_argument('--min-time', type=float, default=0.2)
    args = parser.parse_args()
    builds = [b.split('=', 1) for b in args.builds]
    load = os.getloadavg()
    times = {name: collections.defaultdict(list) for name, _ in builds}
    for r in range(args.rounds):
        for name, path in (builds if r % 2 == 0 else builds[::-1]):
            for bench, t in runOnce(path, args.repetitions, args.min_time).items():
                times[name][bench].extend(t)
    print('load average before: %.2f %.2f %.2f; after: %.2f %.2f %.2f' % (load + os.getloadavg()))
    print('| benchmark | ' + ' | '.join('%s ms (best; median)' % name for name, _ in builds) + ' |')
    print('|---|' + '---|' * len(builds))
    for bench in sorted(times[builds[0][0]]):
        print('| %s | ' % bench + ' | '.join('%.3f; %.3f' % (min(times[n][bench]), statistics.median(times[n][bench])) for n, _ in builds) + ' |')
    for name, _ in builds:
        medians = {b: statistics.median(t) for b, t in times[name].items()}
        ratios = ['%s %.2f' % (b[:-2], medians[b] / medians[b[:-2] + '/1']) for b in sorted(medians) if b.endswith('/2')]
        print('%s, /2 over /1 (medians): %s' % (name, ', '.join(ratios)))


if __name__ == '__main__':
    main()
