"""Step times of two builds of the plugin on the dense Sec. 5.5 scene, in turns: before and after a change.

    git worktree add ../before REV && cmake -S ../before -B ../before/build -DSELM_BUILD_TESTS=OFF && cmake --build ../before/build
    /usr/bin/python3 bench/compare_builds.py --builds before=../before/build after=build --output bench/results

Each round runs every (configuration, build) once, each in a process of its own, in an order that alternates between
rounds, so that a host whose speed drifts slows both builds alike; a configuration's ratio after/before is taken
round by round. Configurations: 'CPU N threads' (the CPU kernel), 'OpenCL double|mixed|single' (the device kernel on
OpenMM's OpenCL platform), 'Langevin OpenCL' and 'Langevin CPU' (OpenMM's LangevinIntegrator on the same System, for
scale). The host's pauses before and after are measured as bench_scenes.py does.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
CONFIGS = ['CPU 1 thread', 'CPU 2 threads', 'OpenCL double', 'OpenCL single', 'Langevin OpenCL', 'Langevin CPU']

# One timing, in a child process: the build's Python package first on the path.
CHILD = r'''
import json, sys, time
sys.path.insert(0, sys.argv[1])
import openmm as mm, openmmselm
sys.path.insert(0, sys.argv[2])
from bench_scenes import SCENES, buildScene
from openmmselm.paper import rods
config, steps = sys.argv[3], int(sys.argv[4])
params, system, positions = buildScene(SCENES['dense (1050 trimers)'])
if 'Langevin' in config:
    integrator = rods.buildLangevinIntegrator(params)
    steps *= 20
else:
    integrator = rods.buildSELMIntegrator(params)
if config.startswith('CPU') or config == 'Langevin CPU':
    threads = config.split()[1] if config.startswith('CPU') else '2'
    platform, properties = 'CPU', {'Threads': threads}
else:
    precision = config.split()[1] if config.startswith('OpenCL') else 'double'
    platform, properties = 'OpenCL', {'Precision': precision}
context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform), properties)
context.setPositions(positions)
context.setVelocitiesToTemperature(params.trimer.temperature, 1)
integrator.step(5)
context.getState(getPositions=True)
start = time.perf_counter()
integrator.step(steps)
context.getState(getPositions=True)
print(json.dumps((time.perf_counter() - start) / steps * 1e3))
'''


def timeOnce(build, config, steps):
    out = subprocess.run([sys.executable, '-c', CHILD, os.path.join(os.path.abspath(build), 'python'), HERE, config, str(steps)],
                         capture_output=True, text=True, env=dict(os.environ, POCL_CACHE_DIR=os.environ.get('POCL_CACHE_DIR', '/tmp/pocl-compare')))
    if out.returncode != 0:
        raise RuntimeError('%s on %s failed:\n%s' % (config, build, out.stderr[-2000:]))
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--builds', nargs=2, required=True, metavar='NAME=BUILD_DIR')
    parser.add_argument('--configs', nargs='*', default=['CPU 1 thread', 'CPU 2 threads', 'OpenCL double', 'OpenCL single', 'Langevin OpenCL'],
                        choices=CONFIGS)
    parser.add_argument('--rounds', type=int, default=4)
    parser.add_argument('--steps', type=int, default=30, help='SELM steps per timing (LangevinIntegrator: 20 times as many)')
    parser.add_argument('--output', help='folder for compare_builds.md')
    args = parser.parse_args()
    if args.rounds < 1 or args.steps < 1:
        parser.error('--rounds and --steps must be >= 1')
    builds = [b.split('=', 1) for b in args.builds]
    for name, path in builds:
        if not os.path.isdir(os.path.join(path, 'python', 'openmmselm')):
            parser.error('--builds %s=%s: no python/openmmselm in that build folder' % (name, path))
    sys.path.insert(0, HERE)
    from host_pauses import describe, measure
    before = describe(measure())
    times = {(c, n): [] for c in args.configs for n, _ in builds}
    for r in range(args.rounds):
        order = builds if r % 2 == 0 else builds[::-1]
        for config in args.configs:
            runs = [(n, p) for n, p in order] if 'Langevin' not in config else order[:1]
            for name, path in runs:
                ms = timeOnce(path, config, args.steps)
                times[(config, name)].append(ms)
                print('round %d, %s, %s: %.2f ms/step' % (r + 1, config, name, ms), flush=True)
    after = describe(measure())
    (a, _), (b, _) = builds
    lines = ['# Dense Sec. 5.5 scene, %s against %s, in turns' % (b, a), '',
             '`/usr/bin/python3 bench/compare_builds.py --builds %s --configs %s --rounds %d --steps %d`' % (
                 ' '.join(args.builds), ' '.join("'%s'" % c for c in args.configs), args.rounds, args.steps), '',
             '| configuration | %s ms/step (best; median) | %s ms/step (best; median) | %s/%s round by round (median; range) |' % (a, b, b, a),
             '|---|---|---|---|']
    for config in args.configs:
        ta, tb = times[(config, a)], times[(config, b)]
        if 'Langevin' in config:
            t = ta or tb
            lines.append('| %s | %.2f; %.2f | | |' % (config, min(t), statistics.median(t)))
            continue
        ratios = [y / x for x, y in zip(ta, tb)]
        lines.append('| %s | %.2f; %.2f | %.2f; %.2f | %.3f; %.3f-%.3f |' % (config, min(ta), statistics.median(ta), min(tb), statistics.median(tb),
                                                                           statistics.median(ratios), min(ratios), max(ratios)))
    lines += ['', '- Host before the run: ' + before, '- Host after the run: ' + after]
    text = '\n'.join(lines) + '\n'
    print(text)
    if args.output:
        os.makedirs(args.output, exist_ok=True)
        with open(os.path.join(args.output, 'compare_builds.md'), 'w') as f:
            f.write(text)


if __name__ == '__main__':
    main()
