"""Step timings of whole scenes (issue 4; not run by CI), each configuration in a process of its own, timed in turns:

    PYTHONPATH=build/python /usr/bin/python3 bench/bench_scenes.py --output bench/results [--quick]

Scenes: (i) fluid only, 60 x 30 x 20; (ii) the dilute (100 trimers) and (iii) the dense (1050 trimers, 3150 beads)
channel of Sec. 5.5 with WCA, bonds, walls and the field (openmmselm.paper.rods); (iv) the dense scene at 2x and 4x the
volume. For each: ms per step and simulated ns per wall-second for the Reference kernel, the CPU kernel on 1 and
2 threads, and OpenMM's LangevinIntegrator on the CPU platform (1 and 2 threads) with the same System and dt; the step
profile (OpenMM forces, noise, exchange, fluid, coupling) and the FFTW transform lower bound of the CPU kernel;
the peak memory of each process; the growth exponent of the cost over the dense scenes; and the cost when a scene
needs less (temperature 0, all particles fixed, the quasi-steady scheme), with the exchange solved to 1e-8 instead of the
default 1e-6, on 2 threads with the fluid step run after the forces instead of beside them, and on 1 and 2 threads
beside one busy process (a spin loop the benchmark starts before each of those blocks and stops after it). Writes scenes.csv and
scenes.md. With --configs, the OpenCL configurations: the SELM kernel on OpenMM's OpenCL platform ('OpenCL' in double,
'OpenCL mixed', 'OpenCL single') and OpenMM's LangevinIntegrator there ('Langevin OpenCL', '... mixed', '... single'),
and 'CPU N threads' for any N; with --scenes, also 'channel 256x256x64 (1e5 beads)' (the GPU bundle, bench/gpu_bundle.sh,
times these scenes with its C++ driver).
The host is shared and its speed drifts by tens of percent within minutes, so a scene's configurations are started
together, each in its process, and time one block each per round, in turns: the table gives each one's best block and
median, and the summary also the range of the dense scene's block-by-block ratios to LangevinIntegrator, and the host's
pauses and CPU speeds before and after the run (host_pauses.py).
LAMMPS's fix lb/fluid on the 60 x 30 x 20 lattice with thermal noise takes about 30 ms per step on one core of
this machine and 17 ms on two MPI ranks (Debian's LAMMPS, LATBOLTZ package): the fluid-only rows compare to it.
"""
import argparse
import csv
import json
import os
import re
import resource
import subprocess
import sys
import time

import numpy as np

import host_pauses

BIG_SCENE = 'channel 256x256x64 (1e5 beads)'
SCENES = {
    'fluid 60x30x20': dict(gridSize=(60, 30, 20), numTrimers=0),
    'dilute (100 trimers)': dict(gridSize=(60, 30, 20), numTrimers=100),
    'dense (1050 trimers)': dict(gridSize=(60, 30, 20), numTrimers=1050),
    'dense x2 (120x30x20)': dict(gridSize=(120, 30, 20), numTrimers=2100),
    'dense x4 (120x60x20)': dict(gridSize=(120, 60, 20), numTrimers=4200),
    'small 16x16x8 (20 trimers)': dict(gridSize=(16, 16, 8), numTrimers=20),
    'fluid 16x16x8': dict(gridSize=(16, 16, 8), numTrimers=0),
    # A GPU-sized channel (the GPU bundle's; only with --scenes): 256 x 256 x 64 cells, 33 334 trimers (100 002 beads)
    # on a lattice (random sequential insertion of that many is too slow to set up).
    BIG_SCENE: dict(gridSize=(256, 256, 64), numTrimers=33334, placement='lattice'),
}
CONFIGS = ['Reference', 'CPU 1 thread', 'CPU 2 threads', 'Langevin CPU 1 thread', 'Langevin CPU 2 threads']
# With --configs: OpenMM's OpenCL platform (PoCL here: no GPU); the SELM kernel or OpenMM's LangevinIntegrator, in the
# Precision a configuration names (double where it names none).
OPENCL = ['OpenCL', 'OpenCL mixed', 'OpenCL single', 'Langevin OpenCL', 'Langevin OpenCL mixed', 'Langevin OpenCL single']
REDUCED = ['CPU 1 thread, T = 0', 'CPU 1 thread, all fixed', 'CPU 1 thread, steady-stokes', 'CPU 1 thread, exchange tolerance 1e-8',
           'CPU 2 threads, fluid step not overlapped', 'CPU 1 thread, beside a busy process', 'CPU 2 threads, beside a busy process']
# The configurations whose blocks run beside one busy process (a Python spin loop, started before each of their blocks
# and stopped after it, so that the other configurations' blocks do not see it): a laptop's or a shared node's load.
BUSY = 'beside a busy process'
# --threads-above-cores: the CPU kernel asked for more threads than this host has cores (the team is capped at the CPUs
# the process may use), against as many threads as the cores, in turns (bench/results/threads_above_cores.md).
THREADS_SCENES = ['small 16x16x8 (20 trimers)', 'fluid 16x16x8']
THREADS_CONFIGS = ['CPU 2 threads', 'CPU 4 threads', 'CPU 16 threads', 'Langevin CPU 2 threads', 'Langevin CPU 16 threads']
BLOCKS = 10  # rounds: each configuration of a scene times one block per round, in turns
BEAD_MOBILITY = 8.78e-5  # rods.freeSpaceBeadMobility(), measured once (ps/Da)


def latticeTrimers(params, seed=11):
    """Trimers on random sites of a lattice, each with an isotropic random direction: sites 2 s + the WCA cutoff
    apart (s the bead spacing) cannot overlap whatever the directions, and centres s + the wall cutoff from the walls
    keep every bead out of the walls' WCA. Returns (centres, directions) as rods.placeTrimers does."""
    rng = np.random.default_rng(seed)
    s = params.trimer.beadSpacing
    lx, ly, lz = params.channelSize
    least = 2 * s + params.wcaCutoff
    nx, ny = int(lx // least), int(ly // least)  # periodic in x and y: whole numbers of sites
    zLow, zHigh = params.wallCutoff + s, lz - params.wallCutoff - s
    nz = int((zHigh - zLow) // least) + 1
    if nx * ny * nz < params.numTrimers:
        raise ValueError('latticeTrimers: %d trimers do not fit on the %d x %d x %d lattice of the %g x %g x %g nm channel'
                         % (params.numTrimers, nx, ny, nz, lx, ly, lz))
    sites = rng.choice(nx * ny * nz, size=params.numTrimers, replace=False)
    i, j, k = np.unravel_index(sites, (nx, ny, nz))
    centres = np.column_stack([(i + 0.5) * lx / nx, (j + 0.5) * ly / ny, zLow + k * least])
    directions = rng.normal(size=(params.numTrimers, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return centres, directions


def buildScene(spec):
    import openmm as mm
    from openmmselm.paper import rods
    params = rods.denseParameters(gridSize=spec['gridSize'], numTrimers=spec['numTrimers'], beadMobility=BEAD_MOBILITY)
    if spec['numTrimers'] == 0:
        system = mm.System()
        system.setDefaultPeriodicBoxVectors(*params.boxVectors)
        system.addParticle(0.0)  # OpenMM needs a particle; a fixed one costs nothing
        return params, system, [mm.Vec3(1.0, 1.0, 1.0)]
    if spec.get('placement') == 'lattice':
        system, _, positions = rods.buildRodSystem(params, *latticeTrimers(params))
        return params, system, positions
    scene = rods.buildRodScene(params)
    return params, scene.system, scene.positions


def openclPrecision(config):
    """The OpenCL Precision a configuration names: 'single' or 'mixed' in its name, else double."""
    return next((p for p in ('single', 'mixed') if config.split()[-1] == p), 'double')


def serveOne(sceneName, config):
    """One configuration of one scene in this process, timed a block at a time on request: reads 'block N' (answers the
    seconds per step of N steps) and 'result' (answers the JSON of the whole, then exits) on stdin."""
    import openmm as mm
    import openmm.unit as unit
    from openmmselm.paper import rods
    params, system, positions = buildScene(SCENES[sceneName])
    dt = params.trimer.stepSize
    if config.startswith('Langevin'):
        integrator = rods.buildLangevinIntegrator(params)
    else:
        integrator = rods.buildSELMIntegrator(params)
        if 'T = 0' in config:
            integrator.setTemperature(0.0)
        if 'steady-stokes' in config:
            integrator.setFluidScheme('steady-stokes')
        if 'tolerance' in config:
            integrator.setExchangeTolerance(float(config.split()[-1]))
        if 'all fixed' in config:
            for i in range(system.getNumParticles()):
                system.setParticleMass(i, 0.0)
    if 'not overlapped' in config:
        integrator.setFluidStepOverlap('never')  # read when the Context is created
    if 'OpenCL' in config:
        platform, properties = mm.Platform.getPlatformByName('OpenCL'), {'Precision': openclPrecision(config)}
    else:
        platform = mm.Platform.getPlatformByName('Reference' if config == 'Reference' else 'CPU')
        properties = {} if config == 'Reference' else {'Threads': re.search(r'CPU (\d+) thread', config).group(1)}
    context = mm.Context(system, integrator, platform, properties)
    context.setPositions(positions)
    context.setVelocitiesToTemperature(params.trimer.temperature * unit.kelvin, 1)
    integrator.step(5)  # plans, neighbour lists and caches warm
    print('ready', flush=True)
    blocks = []
    for line in sys.stdin:
        words = line.split()
        if words[0] == 'block':
            began = time.time()
            integrator.step(int(words[1]))
            blocks.append((time.time() - began) / int(words[1]))
            print(blocks[-1], flush=True)
            continue
        seconds = min(blocks)
        result = dict(scene=sceneName, config=config, steps=int(words[1]) * len(blocks), ms_per_step=1e3 * seconds,
                      ms_per_step_median=1e3 * float(np.median(blocks)), ns_per_wall_second=dt * 1e-3 / seconds,
                      cells=int(np.prod(params.gridSize)), beads=3 * SCENES[sceneName]['numTrimers'],
                      peak_memory_MB=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, blocks_ms=[1e3 * b for b in blocks])
        if not config.startswith('Langevin'):
            profile = integrator.getStepProfile()
            for key in ('forces', 'noise', 'exchange', 'fluid', 'coupling', 'overlapped', 'transforms', 'step'):
                if key in profile:  # the OpenCL kernel times the whole step only
                    result['profile_' + key + '_ms'] = 1e3 * profile[key]
            result['exchange_iterations'] = integrator.getLastExchangeIterations()
            if 'threads' in profile:
                result['team_threads'] = int(profile['threads'])
        print(json.dumps(result), flush=True)
        return


def measureScene(sceneName, configs, quick):
    """Times the configurations of one scene in turns: each has a process of its own, and the rounds give every one a
    block in turn, so that all see the same state of the (shared, noisy) host and their ratios round by round are fair."""
    def lastError(server):
        return server.stderr.read().strip().splitlines()[-1:] or ['failed']

    def blockSteps(config):
        return max(1, stepsFor(sceneName, config, quick) // BLOCKS)

    def reply(server, accept):
        """The server's next line that accept() takes, skipping what else it prints on stdout (OpenMM's OpenCL
        platform warns there about an OpenCL implementation it does not know, PoCL); '' at its end."""
        for line in server.stdout:
            if accept(line.strip()):
                return line.strip()
        return ''

    def isNumber(text):
        try:
            float(text)
            return True
        except ValueError:
            return False

    servers = {}
    for config in configs:
        command = [sys.executable, os.path.abspath(__file__), '--serve', sceneName, config]
        server = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=os.environ)
        ready = reply(server, lambda line: line == 'ready') == 'ready'
        servers[config] = (server, None) if ready else (None, lastError(server))
    for _ in range(BLOCKS):
        for config in configs:
            server, error = servers[config]
            if server is None:
                continue
            busy = subprocess.Popen([sys.executable, '-c', 'while True: pass']) if BUSY in config else None
            try:
                server.stdin.write('block %d\n' % blockSteps(config))
                server.stdin.flush()
                if not reply(server, isNumber):
                    servers[config] = (None, lastError(server))
            finally:
                if busy is not None:
                    busy.kill()
                    busy.wait()
    rows = []
    for config in configs:
        server, error = servers[config]
        if server is None:
            rows.append(dict(scene=sceneName, config=config, error=error[0]))
            continue
        server.stdin.write('result %d\n' % blockSteps(config))
        server.stdin.flush()
        rows.append(json.loads(reply(server, lambda line: line.startswith('{'))))
        server.wait()
    return rows


def stepsFor(sceneName, config, quick):
    heavy = 'x4' in sceneName or 'x2' in sceneName
    if sceneName == BIG_SCENE:  # 4.2 million cells: seconds per step on the CPU, milliseconds on a GPU
        if 'OpenCL' in config:
            return 20 if quick else 100
        return 10 if quick else 20
    if sceneName in THREADS_SCENES:
        return 200 if quick else 2000  # a step of well under a millisecond: blocks of 200 steps
    if config == 'Reference':
        return 10 if quick else (10 if heavy else 30)
    if config.startswith('Langevin'):
        return 200 if quick else 1000
    return 20 if quick else (100 if heavy else 200)


def boundRatio(r):
    """The whole step (the kernel's part, which includes waiting for an overlapped fluid step, plus OpenMM's forces) over
    its transform lower bound plus the force time; all profile averages over the same steps."""
    return (r['profile_step_ms'] + r['profile_forces_ms']) / (r['profile_transforms_ms'] + r['profile_forces_ms'])


def table(rows):
    lines = ['| scene | configuration | ms/step (best block; median) | sim. ns per wall s | peak MB | forces | noise | exchange (CG it.) | '
             'fluid | coupling | transforms (lower bound) | (step + forces) / (transforms + forces) |',
             '|---|---|---|---|---|---|---|---|---|---|---|---|']
    for r in rows:
        if 'error' in r:
            lines.append('| %s | %s | error: %s |' % (r['scene'], r['config'], r['error']))
            continue
        p = lambda k: ('%.2f' % r[k]) if k in r else ''
        bound = ''
        if 'profile_transforms_ms' in r:
            bound = '%.1f' % boundRatio(r)
        iterations = (' (%d)' % r['exchange_iterations']) if 'exchange_iterations' in r else ''
        lines.append('| %s | %s | %.2f; %.2f | %.3g | %.0f | %s | %s | %s%s | %s | %s | %s | %s |' % (
            r['scene'], r['config'], r['ms_per_step'], r['ms_per_step_median'], r['ns_per_wall_second'], r['peak_memory_MB'],
            p('profile_forces_ms'), p('profile_noise_ms'), p('profile_exchange_ms'), iterations, p('profile_fluid_ms'),
            p('profile_coupling_ms'), p('profile_transforms_ms'), bound))
    return '\n'.join(lines)


def summary(rows):
    by = {(r['scene'], r['config']): r for r in rows if 'error' not in r}
    out = []
    fluid, dense = 'fluid 60x30x20', 'dense (1050 trimers)'
    if (fluid, 'CPU 1 thread') in by and (fluid, 'CPU 2 threads') in by:
        out.append('Fluid only against LAMMPS fix lb/fluid (30 ms/step on 1 core, 17 ms on 2 ranks): %.1fx faster on 1 thread, %.1fx on 2.' % (
            30.0 / by[(fluid, 'CPU 1 thread')]['ms_per_step'], 17.0 / by[(fluid, 'CPU 2 threads')]['ms_per_step']))
    for threads in ('1 thread', '2 threads'):
        key, langevin = (dense, 'CPU ' + threads), (dense, 'Langevin CPU ' + threads)
        if key in by and langevin in by:
            s, l = by[key], by[langevin]
            roundRatios = np.array(s['blocks_ms']) / np.array(l['blocks_ms'])
            out.append('Dense scene, CPU %s: %.2f ms/step, %.1fx LangevinIntegrator on %s (%.2f ms; block by block, in turns, the ratio '
                       'is %.1f-%.1fx, median %.1fx); the whole step is %.1fx its transform lower bound plus the OpenMM force time (%.2f + %.2f '
                       'ms, profile averages).' % (
                           threads, s['ms_per_step'], s['ms_per_step'] / l['ms_per_step'], threads, l['ms_per_step'], roundRatios.min(),
                           roundRatios.max(), np.median(roundRatios), boundRatio(s),
                           s['profile_transforms_ms'], s['profile_forces_ms']))
    one, two = by.get((dense, 'CPU 1 thread, ' + BUSY)), by.get((dense, 'CPU 2 threads, ' + BUSY))
    if one and two:
        roundRatios = np.array(two['blocks_ms']) / np.array(one['blocks_ms'])
        out.append('Dense scene %s: CPU 2 threads %.2f ms/step (median %.2f) against 1 thread %.2f (median %.2f), %.2fx (block by block, in '
                   'turns, %.2f-%.2fx, median %.2fx).' % (BUSY, two['ms_per_step'], two['ms_per_step_median'], one['ms_per_step'],
                                                         one['ms_per_step_median'], two['ms_per_step'] / one['ms_per_step'], roundRatios.min(),
                                                         roundRatios.max(), np.median(roundRatios)))
    for n in SCENES:
        for config in ('OpenCL', 'OpenCL mixed', 'OpenCL single'):
            o, c, l = by.get((n, config)), cpuKernelRow(by, n), langevinOpenCLRow(by, n, openclPrecision(config))
            if o is not None and (c is not None or l is not None):
                out.append('%s, OpenCL (%s): %.2f ms/step%s%s.' % (
                    n, openclPrecision(config), o['ms_per_step'],
                    ', %.2fx the CPU kernel (%s, %.2f ms)' % (o['ms_per_step'] / c['ms_per_step'], c['config'], c['ms_per_step']) if c else '',
                    ', %.2fx %s (%.2f ms)' % (o['ms_per_step'] / l['ms_per_step'], l['config'], l['ms_per_step']) if l else ''))
    for config in ('CPU 1 thread', 'CPU 2 threads', 'Langevin CPU 1 thread', 'Langevin CPU 2 threads'):
        sizes = [n for n in ('dense (1050 trimers)', 'dense x2 (120x30x20)', 'dense x4 (120x60x20)') if (n, config) in by]
        if len(sizes) >= 2:
            cells = np.log([by[(n, config)]['cells'] for n in sizes])
            times = np.log([by[(n, config)]['ms_per_step'] for n in sizes])
            out.append('%s: cost grows as (cells and beads)^%.2f over the dense scenes x1, x2, x4.' % (config, np.polyfit(cells, times, 1)[0]))
    for scene in THREADS_SCENES:
        for kind in ('CPU', 'Langevin CPU'):
            base = by.get((scene, kind + ' 2 threads'))
            for threads in (4, 16):
                r = by.get((scene, '%s %d threads' % (kind, threads)))
                if not (base and r):
                    continue
                roundRatios = np.array(r['blocks_ms']) / np.array(base['blocks_ms'])
                team, part = '', ''
                if 'team_threads' in r:
                    team = ' (team of %d)' % r['team_threads']
                    part = '; the integrator\'s part of the step (profile "step") %.2f against %.2f ms, %.2fx' % (
                        r['profile_step_ms'], base['profile_step_ms'], r['profile_step_ms'] / base['profile_step_ms'])
                out.append('%s, %s Threads = %d%s: %.2f ms/step against %.2f on Threads = 2, %.2fx (block by block, in turns, %.2f-%.2fx, '
                           'median %.2fx)%s.' % (scene, kind, threads, team, r['ms_per_step'], base['ms_per_step'],
                                                 r['ms_per_step'] / base['ms_per_step'], roundRatios.min(), roundRatios.max(),
                                                 np.median(roundRatios), part))
    for n in (dense, 'dense x4 (120x60x20)'):
        if (n, 'CPU 1 thread') in by:
            out.append('Peak memory of the %s scene (CPU kernel, whole process including OpenMM and Python): %.0f MB.' % (
                n, by[(n, 'CPU 1 thread')]['peak_memory_MB']))
    return out


def cpuKernelRow(by, scene):
    """The scene's CPU-kernel row with the most threads, or None."""
    rows = [r for (n, config), r in by.items() if n == scene and re.fullmatch(r'CPU (\d+) threads?', config)]
    return max(rows, key=lambda r: int(r['config'].split()[1]), default=None)


def langevinOpenCLRow(by, scene, precision):
    """The scene's LangevinIntegrator-on-OpenCL row in this precision, else in any, or None."""
    rows = [r for (n, config), r in by.items() if n == scene and config.startswith('Langevin OpenCL')]
    same = [r for r in rows if openclPrecision(r['config']) == precision]
    return (same or rows or [None])[0]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--output', default='bench/results')
    parser.add_argument('--quick', action='store_true')
    parser.add_argument('--scenes', nargs='*', default=[n for n in SCENES if n not in THREADS_SCENES and n != BIG_SCENE],
                        help='these scenes (default all but the 16 x 16 x 8 ones and %r): %s' % (BIG_SCENE, ', '.join(SCENES)))
    parser.add_argument('--threads-above-cores', action='store_true',
                        help='only the 16 x 16 x 8 scenes, on 2, 4 and 16 threads (writes threads_above_cores.csv and .md)')
    parser.add_argument('--configs', nargs='*', help='these configurations only (of %s)' % ', '.join(CONFIGS + REDUCED + OPENCL))
    parser.add_argument('--serve', nargs=2, metavar=('SCENE', 'CONFIG'), help=argparse.SUPPRESS)
    options = parser.parse_args()
    if options.serve:
        serveOne(*options.serve)
        return
    os.makedirs(options.output, exist_ok=True)
    hostBefore = host_pauses.describe(host_pauses.measure())
    rows = []
    stem = 'threads_above_cores' if options.threads_above_cores else 'scenes'
    unknown = [n for n in options.scenes + (options.configs or []) if n not in SCENES and n not in CONFIGS + REDUCED + OPENCL
               and not re.fullmatch(r'(Langevin )?CPU \d+ threads?', n)]
    if unknown:
        parser.error('unknown scene or configuration %s (scenes: %s; configurations: %s, or CPU N threads)'
                     % (', '.join(map(repr, unknown)), ', '.join(SCENES), ', '.join(CONFIGS + REDUCED + OPENCL)))
    for scene in (THREADS_SCENES if options.threads_above_cores else options.scenes):
        configs = THREADS_CONFIGS if options.threads_above_cores else (options.configs or (CONFIGS + (REDUCED if scene == 'dense (1050 trimers)' else [])))
        for r in measureScene(scene, configs, options.quick):
            rows.append(r)
            print('%-24s %-30s %s' % (scene, r['config'], ('%.2f ms/step' % r['ms_per_step']) if 'ms_per_step' in r else r.get('error')),
                  flush=True)
    keys = sorted({k for r in rows for k in r}, key=lambda k: (k not in ('scene', 'config'), k))
    with open(os.path.join(options.output, stem + '.csv'), 'w', newline='') as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)
    host = ['Host before the run: ' + hostBefore + '.', 'Host after the run: ' + host_pauses.describe(host_pauses.measure()) + '.']
    text = table(rows) + '\n\n' + '\n'.join('- ' + line for line in summary(rows) + host) + '\n'
    with open(os.path.join(options.output, stem + '.md'), 'w') as f:
        f.write(text)
    print('\n' + text)


if __name__ == '__main__':
    main()
