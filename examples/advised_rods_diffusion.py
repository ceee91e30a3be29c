"""The settings advisor on the dense scene of Sec. 5.5 (issue 26): the rods' diffusion to 5%, against the paper's
settings.

    PYTHONPATH=build/python /usr/bin/python3 examples/advised_rods_diffusion.py --output examples/results/advised_rods_diffusion
    PYTHONPATH=build/python /usr/bin/python3 examples/advised_rods_diffusion.py --quick --output OUT     # what CI runs
    ... --medium --output examples/results/advised_rods_diffusion_medium     # the quick scene over 4 ns, 15 minutes
    ... --cost-only --output examples/results/advised_rods_diffusion          # steps 1 to 3 alone, 2 minutes

1. The scene: 1050 trimers in the 60 x 30 x 20 nm channel (openmmselm.paper.rods.denseParameters), the field off
   (equilibrium), written to OUTPUT/scenes/dense/ (system.xml, selm.xml: the paper's settings, state.xml).
2. The advice: openmmselm.advise.adviseSettings(quantity='diffusion', accuracy=0.05) with the paper's own particle
   model, the 4-point blob at h = 1 nm (radius 1.25 nm) and its drag 6 pi mu (5 nm); its report goes to advice.txt
   and its integrator to scenes/dense/advised.xml.
3. The cost: the paper's settings (dt = 0.1 ps, crank-nicolson, midpoint, tolerance 1e-6) and the advice stepped in
   turns, block by block, on one CPU thread: wall seconds per simulated ns of each, and their ratio (cost.csv).
4. The run: the advice for as long as the paper's committed run (100 ns, the paper's 1e6 steps of 0.1 ps), frames
   every 20 ps as there, with openmmselm.tools.run (Ctrl-C stops it with a resume point; run again to continue).
5. The comparison, against the paper-settings run committed in examples/results/rods_channel (the same scene,
   placement and analysis, openmmselm.paper.rodreport.diffusionAnalysis): the rods' D_x = MSD_x/(2 lag),
   D_z = MSD_z/(2 lag) and D_r = MSA/(4 lag) at the lag nearest 2 ns, 13 times the channel's viscous relaxation
   with the rods (155 ps), where the curves' errors (10 blocks of 7.5 ns of time origins) are those of independent
   blocks; and the long-time fits of the report's Fig. 14 (slopes over lags of 6 to 25 ns, whose blocks are
   shorter than the lags, so that their errors understate the noise): comparison.csv, advised_rods_diffusion.png.

--medium: the quick scene below, both runs made here over 4 ns each, compared at 50 ps (the channel's viscous
relaxation with the rods, 55 ps; 10 blocks of 400 ps).

--quick: the quick dense scene of rods_channel.py (24 x 24 x 12 nm, 200 trimers) after 2 ns of Langevin, both runs
made here over 200 ps (the paper's settings too), lags up to 50 ps, the advice asked for 12.5 ps and longer (timeScale,
the fit window's start): under a minute, what the tests run. Its lags are within the channel's viscous relaxation
(55 ps with the rods' mass), not the long-time limit, and 10 blocks of 200 ps understate the noise of the rods'
collective motion: a check of the machinery and of the short-time agreement, not of the long-time D.
"""
import argparse
import csv
import html
import os
import re
import subprocess
import sys
import time

import numpy as np
import openmm as mm
import openmm.unit as unit

import openmmselm  # noqa: F401 (the plugin)
from openmmselm.advise import adviseSettings
from openmmselm.paper import rodreport, rods
from openmmselm.physics.models import TrimerParameters

HERE = os.path.dirname(os.path.abspath(__file__))
COMMITTED_REPORT = os.path.join(HERE, 'results', 'rods_channel', 'report.html')
LABEL = 'dense-selm-equilibrium'
#: The paper's particle: the 4-point blob at h = 1 nm, hydrodynamic radius 1.2544 h (bench/results/advisor_rules.md).
PAPER_RADIUS = 1.25
#: The paper's run: 1e6 steps of 0.1 ps after 20 000, frames every 20 ps (examples/rods_channel.py FULL).
FULL = dict(time=1e5, equilibrate=2000.0, frame=20.0, timeScale=None, langevin=0.0, lag=2000.0)
#: The quick runs start from 2 ns of Langevin and fit lags of 12.5 to 50 ps: the advice is asked for that time scale.
QUICK = dict(time=200.0, equilibrate=20.0, frame=1.0, timeScale=12.5, langevin=2000.0, lag=12.5)
QUICK_SCENE = dict(gridSize=(24, 24, 12), numTrimers=200)
#: --medium: the quick scene (the dense scene's density in a quarter of its box), both runs made here over 4 ns,
#: compared at 50 ps (the channel's viscous relaxation with the rods, 55 ps), whose errors over 10 blocks of 400 ps
#: are those of independent blocks.
MEDIUM = dict(time=4000.0, equilibrate=20.0, frame=1.0, timeScale=None, langevin=2000.0, lag=50.0)


def sceneParameters(quick):
    return rods.denseParameters(**(QUICK_SCENE if quick else {}))


def writeScene(params, directory, equilibrate=0.0):
    """The scene's XML with the field off, its positions after `equilibrate` ps of LangevinMiddleIntegrator at
    0.25 ps (for the quick runs, too short to leave the random placement themselves); returns the RodScene."""
    scene = rods.buildRodScene(params)
    for force in scene.system.getForces():
        if force.getName() == 'DrivingField':
            force.setGlobalParameterDefaultValue(0, 0.0)
    if equilibrate:
        integrator = mm.LangevinMiddleIntegrator(params.trimer.temperature, scene.langevin.getFriction(), 0.25)
        integrator.setRandomNumberSeed(params.integratorSeed)
        context = mm.Context(scene.system, integrator, mm.Platform.getPlatformByName('CPU'), {'Threads': '1'})
        context.setPositions(scene.positions)
        context.setVelocities(scene.velocities)
        integrator.step(int(round(equilibrate / 0.25)))
        scene = scene._replace(positions=context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer))
        del context
    rods.writeSceneXml(scene, directory)
    return scene


def advise(scene, output, pilotSeconds, timeScale):
    advice = adviseSettings(scene.system, scene.positions, scene.params.trimer.temperature, accuracy=0.05, quantity='diffusion',
                            particleRadius=PAPER_RADIUS, drag=TrimerParameters().drag, channelHeight=scene.params.channelSize[2],
                            timeScale=timeScale, threads=1, pilotSeconds=pilotSeconds)
    with open(os.path.join(output, 'advice.txt'), 'w') as f:
        f.write(advice.report + '\n')
    path = os.path.join(output, 'scenes', 'dense', 'advised.xml')
    xml = mm.XmlSerializer.serialize(advice.integrator)
    if os.path.exists(path) and open(path).read() != xml:
        print('%s differs from the advice now; the run goes on with the recorded one' % path, flush=True)
        advice.integrator = mm.XmlSerializer.deserialize(open(path).read())
    else:
        with open(path, 'w') as f:
            f.write(xml)
    print(advice.report, flush=True)
    return advice


def timeInTurns(scene, integrators, blocks, steps):
    """Wall seconds per simulated ns of each integrator on the scene, stepped in turns on one thread: the median and
    the best block, and the block-by-block ratios to the first."""
    contexts = []
    for integrator in integrators:
        integrator = mm.XmlSerializer.clone(integrator)
        context = mm.Context(scene.system, integrator, mm.Platform.getPlatformByName('CPU'), {'Threads': '1'})
        context.setPositions(scene.positions)
        context.setVelocities(scene.velocities)
        integrator.step(5)
        contexts.append((context, integrator))
    costs = [[] for _ in integrators]
    for _ in range(blocks):
        for n, (context, integrator) in enumerate(contexts):
            began = time.time()
            integrator.step(steps)
            perStep = (time.time() - began) / steps
            costs[n].append(perStep * 1000 / integrator.getStepSize().value_in_unit(unit.picosecond))
    return np.array(costs)


def runAdvised(output, label, steps, equilibrate, interval, integratorFile, quick):
    args = [sys.executable, '-m', 'openmmselm.tools.run', os.path.join('scenes', 'dense', 'system.xml'),
            os.path.join('scenes', 'dense', integratorFile), os.path.join('scenes', 'dense', 'state.xml'),
            '--steps', str(steps), '--equilibrate', str(equilibrate), '--record', os.path.join('runs', label),
            '--record-interval', str(interval), '--record-precision', 'double' if quick else 'single',
            '--report-interval', str(max(steps // 20, 1)), '--threads', '1']
    if not quick:
        args += ['--resume', '--log', os.path.join('runs', label + '.log')]
    os.makedirs(os.path.join(output, os.path.dirname(os.path.join('runs', label))), exist_ok=True)
    print('cd %s && python3 %s' % (output, ' '.join(args[1:])), flush=True)
    # The child runs in the output folder: it finds this package where this process found it.
    package = os.path.dirname(os.path.dirname(os.path.abspath(openmmselm.__file__)))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([package] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p]))
    subprocess.run(args, cwd=output, check=True, env=env)


CURVES = (('D_x', 'msd_x', 2.0), ('D_z', 'msd_z', 2.0), ('D_r', 'msa', 4.0))


def diffusion(output, label, sceneDirectory):
    """rodreport.diffusionAnalysis of a recorded run: {'D_x' ...: (value, error)} of the long-time fits, and
    {'msd_x' ...: (lags ps, mean, sem)} of the curves."""
    run = rodreport.loadRun(LABEL, os.path.join(output, 'runs', label), scene=sceneDirectory)
    result = rodreport.diffusionAnalysis(run)
    fits = {key: result[key] for key, _, _ in CURVES}
    curves = {name: (result[name][0].lagTimes, result[name][0].mean, result[name][0].sem) for _, name, _ in CURVES}
    return fits, curves


def committedDiffusion(path=COMMITTED_REPORT):
    """The committed paper-settings dense run: its report's Fig. 14 table (D_x, D_z, D_r as (value, error)) and its
    Fig. 14 CSVs (the curves)."""
    with open(path) as f:
        text = html.unescape(f.read())
    table = text[text.index('D_x (nm^2/ps)'):]
    row = re.search(r'<tr><td>%s</td>(.*?)</tr>' % LABEL, table).group(1)
    cells = re.findall(r'<td>([^<]*)</td>', row)[:3]
    fits = {}
    for (key, _, _), cell in zip(CURVES, cells):
        value, error = (float(x) for x in cell.split('±'))
        fits[key] = (value, error)
    curves = {}
    for _, name, _ in CURVES:
        data = np.loadtxt(os.path.join(HERE, 'results', 'rods_channel', 'fig14_%s_%s.csv' % (LABEL, name)), delimiter=',', skiprows=1)
        curves[name] = (data[:, 0], data[:, 1], data[:, 2])
    return fits, curves


def compare(advised, reference, lag):
    """Per coefficient: D(lag) = curve(lag)/(f lag) of both runs at the common lag nearest `lag` (errors: the curves'
    batch-means errors over 10 blocks of time origins, each longer than that lag), and the long-time fits."""
    (advisedFits, advisedCurves), (referenceFits, referenceCurves) = advised, reference
    rows = []
    for key, name, factor in CURVES:
        lagsA, meanA, semA = advisedCurves[name]
        lagsR, meanR, semR = referenceCurves[name]
        common = [t for t in lagsA if np.any(np.isclose(lagsR, t))]
        t = min(common, key=lambda x: abs(x - lag))
        i, j = int(np.argmin(abs(lagsA - t))), int(np.argmin(abs(lagsR - t)))
        a, ea, r, er = meanA[i] / (factor * t), semA[i] / (factor * t), meanR[j] / (factor * t), semR[j] / (factor * t)
        (fa, fea), (fr, fer) = advisedFits[key], referenceFits[key]
        rows.append(dict(coefficient=key, lag_ps=float(t), advised=a, advised_se=ea, paper_settings=r, paper_settings_se=er,
                         ratio=a / r, ratio_se=a / r * np.hypot(ea / a, er / r), fit_advised=fa, fit_advised_se=fea,
                         fit_paper_settings=fr, fit_paper_settings_se=fer, fit_ratio=fa / fr, fit_ratio_se=fa / fr * np.hypot(fea / fa, fer / fr)))
    return rows


def plot(rows, costs, advised, reference, path, sceneName):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.3))
    ax = axes[0]
    for key, name, factor in CURVES:
        lagsA, meanA, semA = advised[1][name]
        lagsR, meanR, semR = reference[1][name]
        common = np.array([t for t in lagsA if np.any(np.isclose(lagsR, t))])
        a = np.array([meanA[np.argmin(abs(lagsA - t))] for t in common])
        ea = np.array([semA[np.argmin(abs(lagsA - t))] for t in common])
        r = np.array([meanR[np.argmin(abs(lagsR - t))] for t in common])
        er = np.array([semR[np.argmin(abs(lagsR - t))] for t in common])
        ratio = a / r
        ax.errorbar(common, ratio - 1, yerr=2 * ratio * np.hypot(ea / a, er / r), fmt='o-', ms=3, capsize=2,
                    label='%s(lag) = %s/(%g lag)' % (key, name, factor))
    ax.axhspan(-0.05, 0.05, color='0.9', label='the 5% asked')
    ax.axhline(0, color='k', lw=0.8)
    ax.axvline(rows[0]['lag_ps'], color='0.5', ls=':', label='the lag compared')
    ax.set_xscale('log')
    ax.set_xlabel('lag (ps)')
    ax.set_ylabel('advice / paper\'s settings - 1  (bars: 2 SE)')
    ax.legend(fontsize=8)
    ax = axes[1]
    ax.boxplot([costs[0], costs[1]], labels=['paper\'s settings', 'advice'])
    ax.set_ylabel('wall seconds per simulated ns (one thread, in turns)')
    ax.set_yscale('log')
    fig.suptitle('The advice for the rods\' diffusion to 5%% against the paper\'s settings (%s): %.2gx cheaper (median of the '
                 'block-by-block ratios)' % (sceneName, np.median(costs[0] / costs[1])), fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--output', default='advised_rods_diffusion')
    parser.add_argument('--quick', action='store_true')
    parser.add_argument('--medium', action='store_true', help='the quick scene over 4 ns (about 15 minutes)')
    parser.add_argument('--analyse-only', dest='analyseOnly', action='store_true', help='compare the recorded run, run nothing')
    parser.add_argument('--cost-only', dest='costOnly', action='store_true', help='advise and time, run nothing (steps 1 to 3)')
    args = parser.parse_args(argv)
    protocol = QUICK if args.quick else MEDIUM if args.medium else FULL
    small = args.quick or args.medium
    output = args.output
    sceneDirectory = os.path.join(output, 'scenes', 'dense')
    os.makedirs(sceneDirectory, exist_ok=True)
    params = sceneParameters(small)
    scene = writeScene(params, sceneDirectory, protocol['langevin'])
    advice = advise(scene, output, 2.0 if small else 10.0, protocol['timeScale'])
    paper = scene.selm
    advised = advice.integrator
    dt = advised.getStepSize().value_in_unit(unit.picosecond)
    blocks, steps = (3, 5) if args.quick else (8, 50)
    costs = timeInTurns(scene, [paper, advised], blocks, steps)
    ratios = costs[0] / costs[1]
    with open(os.path.join(output, 'cost.csv'), 'w', newline='') as f:
        writer = csv.writer(f)
        writer.writerow(['settings', 'step_ps', 'seconds_per_ns_median', 'seconds_per_ns_best', 'ratio_median', 'ratio_min', 'ratio_max'])
        writer.writerow(['paper', paper.getStepSize().value_in_unit(unit.picosecond), np.median(costs[0]), costs[0].min(), 1, 1, 1])
        writer.writerow(['advice', dt, np.median(costs[1]), costs[1].min(), np.median(ratios), ratios.min(), ratios.max()])
    print('cost, one thread, in turns: the paper\'s settings %.3g s/ns, the advice %.3g s/ns (median of %d blocks): %.2fx cheaper '
          '(block by block %.2fx to %.2fx)' % (np.median(costs[0]), np.median(costs[1]), blocks, np.median(ratios), ratios.min(),
                                               ratios.max()), flush=True)
    if args.costOnly:
        return None
    frame = protocol['frame']
    label = os.path.join('advised', LABEL)
    if not args.analyseOnly:
        runAdvised(output, label, int(round(protocol['time'] / dt)), int(round(protocol['equilibrate'] / dt)),
                   int(round(frame / dt)), 'advised.xml', small)
    advisedRun = diffusion(output, label, sceneDirectory)
    if small:
        paperLabel = os.path.join('paper', LABEL)
        step = paper.getStepSize().value_in_unit(unit.picosecond)
        if not args.analyseOnly:
            runAdvised(output, paperLabel, int(round(protocol['time'] / step)), int(round(protocol['equilibrate'] / step)),
                       int(round(frame / step)), 'selm.xml', True)
        reference = diffusion(output, paperLabel, sceneDirectory)
    else:
        reference = committedDiffusion()
    rows = compare(advisedRun, reference, protocol['lag'])
    with open(os.path.join(output, 'comparison.csv'), 'w', newline='') as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    for r in rows:
        print('%s at lag %g ps: advice %.4g +- %.2g, paper\'s settings %.4g +- %.2g: ratio %.4f +- %.4f; long-time fits: ratio %.3f +- %.3f'
              % (r['coefficient'], r['lag_ps'], r['advised'], r['advised_se'], r['paper_settings'], r['paper_settings_se'], r['ratio'],
                 r['ratio_se'], r['fit_ratio'], r['fit_ratio_se']))
    plot(rows, costs, advisedRun, reference, os.path.join(output, 'advised_rods_diffusion.png'),
         'the quick dense scene, 200 trimers, %g ns each' % (protocol['time'] / 1000) if small else 'the dense Sec. 5.5 scene')
    print('wrote %s' % ', '.join(os.path.join(output, name) for name in ('advice.txt', 'cost.csv', 'comparison.csv',
                                                                          'advised_rods_diffusion.png')))
    return rows


if __name__ == '__main__':
    main()
