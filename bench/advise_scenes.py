"""The settings advisor on the paper's scenes (issue 26): what it advises, how long advising takes, what the advice
costs here, and the errors measured on each advice.

    PYTHONPATH=build/python /usr/bin/python3 bench/advise_scenes.py --output bench/results     # about 15 minutes

Scenes: the README's trap (two beads of 2000 Da), the Sec. 5.5 dilute and dense rods (field off) and a shell
sphere near a wall (r = 2 nm, level 5, its nodes 2 nm from the wall), each for the accuracies of issue 26 (10% and
1%; the rods' diffusion at 5%). Rod and trap blobs are the paper's 4-point blob at h = 1 nm (radius 1.25 nm, drag as
in each scene). The measured error of each advice:
  equilibrium  a run of the advised integrator: <x^2> K/kT - 1 (the trap) or the configurational temperature's
               error (rods, samples 4 ps apart), with its standard error (batch means of 20);
  mobility     bodies: the mobility across the wall under a uniform load from the advised settings against the same
               sphere one refinement level finer at h/2 (and, where refused, the finest grid its nodes allow against
               that reference); blobs: the self-mobility along x and z of three blobs (one the closest to a wall)
               against the paper's blob, the 4-point kernel at h = 1 nm, with the advice's scheme and drag;
  diffusion    the dense scene's comparison with the paper's settings, examples/results/advised_rods_diffusion.
Writes advise_scenes.md (the table and each advice's report) and advise_scenes.csv; one thread throughout.
"""
import argparse
import csv
import math
import os
import sys
import time

import numpy as np
import openmm as mm
import openmm.unit as unit

import openmmselm
from openmmselm import _advisepilot as pilot
from openmmselm import _advisescene as scenes
from openmmselm.advise import AdviceRefused, adviseSettings
from openmmselm.paper import rods
from openmmselm.physics import models
from openmmselm.physics.constants import BOLTZMANN

HERE = os.path.dirname(os.path.abspath(__file__))
#: The diffusion comparison the dense scene's 'diffusion' row reports: examples/advised_rods_diffusion.py --medium (the
#: quick scene at the dense scene's density, both runs over 4 ns).
COMPARISON = os.path.join(HERE, '..', 'examples', 'results', 'advised_rods_diffusion_medium', 'comparison.csv')
KT = BOLTZMANN * 298.15
MU = 602.2


def trapScene(centres, box, mass, K):
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(box[0], 0, 0), mm.Vec3(0, box[1], 0), mm.Vec3(0, 0, box[2]))
    trap = mm.CustomExternalForce('0.5*K*((x-x0)^2+(y-y0)^2+(z-z0)^2)')
    trap.addGlobalParameter('K', K)
    for name in ('x0', 'y0', 'z0'):
        trap.addPerParticleParameter(name)
    for centre in centres:
        trap.addParticle(system.addParticle(mass), list(centre))
    system.addForce(trap)
    return system, np.array(centres, dtype=float)


def readmeTrap():
    system, positions = trapScene([(5.0, 8.0, 6.0), (11.0, 8.0, 2.5)], (16, 16, 12), 2000.0, 1000.0)
    return dict(system=system, positions=positions, K=1000.0, kwargs=dict(drag=6 * math.pi * MU * 1.25, particleRadius=1.25))


def rodScene(density):
    scene = rods.buildRodScene(rods.diluteParameters() if density == 'dilute' else rods.denseParameters())
    for force in scene.system.getForces():
        if force.getName() == 'DrivingField':
            force.setGlobalParameterDefaultValue(0, 0.0)
    return dict(system=scene.system, positions=scene.positions,
                kwargs=dict(channelHeight=20.0, drag=models.TrimerParameters().drag, particleRadius=1.25))


def shellScene(radius, level, box, centre):
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(box[0], 0, 0), mm.Vec3(0, box[1], 0), mm.Vec3(0, 0, box[2]))
    shell = models.addShell(system, centre, radius=radius, level=level)
    return dict(system=system, positions=shell.positions, nodes=shell.indices, shell=(radius, level, box, centre),
                kwargs=dict(drag=models.ShellParameters().drag))


SCENES = {
    'README trap': (readmeTrap, [('equilibrium', 0.1), ('equilibrium', 0.01), ('mobility', 0.1), ('mobility', 0.01)]),
    'shell near a wall': (lambda: shellScene(2.0, 5, (9.6, 9.6, 9.6), (4.8, 4.8, 4.0)), [('mobility', 0.1), ('mobility', 0.01)]),
    'Sec. 5.5 dense': (lambda: rodScene('dense'), [('equilibrium', 0.1), ('equilibrium', 0.01), ('mobility', 0.1), ('mobility', 0.01),
                                                  ('diffusion', 0.05)]),
    'Sec. 5.5 dilute': (lambda: rodScene('dilute'), [('equilibrium', 0.1), ('equilibrium', 0.01), ('mobility', 0.1), ('mobility', 0.01),
                                                    ('diffusion', 0.05)]),
}
#: The configurational temperature's samples are this far apart (ps): closer ones are correlated, and their
#: batch-means error is larger than a quarter of 1% in the samples given.
SAMPLE_INTERVAL = 4.0
#: The paper's blob, the reference a blob's mobility is measured against: the 4-point kernel at h = 1 nm.
REFERENCE_SPACING = 1.0


def measureEquilibrium(scene, advice, samples, stride=2):
    integrator = mm.XmlSerializer.clone(advice.integrator)
    context = pilot.makeContext(scene['system'], integrator, scene['positions'], 'CPU', {'Threads': '1'})
    context.setVelocitiesToTemperature(298.15, 2)
    dt = integrator.getStepSize().value_in_unit(unit.picosecond)
    integrator.step(int(min(4000, 1000 / dt)))
    if 'K' in scene:
        values = []
        # 4 steps apart (the overdamped relaxation friction/omega^2 is 14 ps at the advised 1 ps), as the test does.
        for _ in range(samples * 67):
            integrator.step(4)
            x = pilot.positionsOf(context)
            values.append(((x - scene['positions']) ** 2).mean() * scene['K'] / KT - 1)
        values = np.array(values)
        means = values[:len(values) // 20 * 20].reshape(20, -1).mean(axis=1)
        return float(values.mean()), float(means.std(ddof=1) / np.sqrt(20)), '<x^2> K/kT - 1'
    probe = scenes.ForceProbe(scene['system'])
    estimator = pilot.ConfigurationalTemperature(probe, np.arange(scene['system'].getNumParticles()), seed=3)
    estimate, _ = pilot.configurationalTemperature(context, integrator, estimator, KT, stride=stride, samples=samples, seconds=1e9)
    return estimate.error, estimate.standardError, 'configurational temperature / T - 1'


def bodyMobility(system, integrator, positions, nodes):
    context = pilot.makeContext(system, integrator, positions, 'CPU', {'Threads': '1'})
    forces = np.zeros((system.getNumParticles(), 3))
    forces[nodes, 2] = 1.0 / len(nodes)
    value = float(integrator.computeSteadyVelocities(forces)[nodes, 2].mean())
    del context
    return value


def blobMobilities(system, integrator, positions, particles):
    """Each particle's self-mobility along x and z (a unit force on it alone, one steady solve each)."""
    context = pilot.makeContext(system, integrator, positions, 'CPU', {'Threads': '1'})
    values = []
    for i in particles:
        for axis in (0, 2):
            forces = np.zeros((system.getNumParticles(), 3))
            forces[i, axis] = 1.0
            values.append(integrator.computeSteadyVelocities(forces)[i, axis])
    del context
    return np.array(values)


def measureMobility(scene, advice):
    if 'shell' not in scene:
        # Blobs: the advice against the paper's blob (4-point at h = 1 nm) with the advice's own scheme, drag and
        # tolerance, for the blob closest to a wall and two others, along x and z.
        positions = scene['positions']
        height = scene['kwargs'].get('channelHeight', scene['system'].getDefaultPeriodicBoxVectors()[2][2].value_in_unit(unit.nanometer))
        closest = int(np.argmin(np.minimum(positions[:, 2], height - positions[:, 2])))
        particles = sorted({closest, 0, len(positions) // 2})
        advised = mm.XmlSerializer.clone(advice.integrator)
        reference = mm.XmlSerializer.clone(advice.integrator)
        box = [v[i].value_in_unit(unit.nanometer) for i, v in enumerate(scene['system'].getDefaultPeriodicBoxVectors())]
        reference.setKernel('peskin4')
        reference.setGridSize(mm.Vec3(*[int(round(L / REFERENCE_SPACING)) for L in box[:2]] + [int(round(height / REFERENCE_SPACING))]))
        reference.setGridSpacing(REFERENCE_SPACING)
        ratio = (blobMobilities(scene['system'], advised, positions, particles)
                 / blobMobilities(scene['system'], reference, positions, particles))
        worst = float(ratio[np.argmax(np.abs(ratio - 1))] - 1)
        return worst, None, 'the largest of 6 self-mobilities (3 blobs incl. the closest to a wall, x and z) against the paper\'s blob'
    settings = advice.settings
    radius, level, box, centre = scene['shell']
    mobility = bodyMobility(scene['system'], mm.XmlSerializer.clone(advice.integrator), scene['positions'], scene['nodes'])
    fine = shellScene(radius, level + 1, box, centre)
    h = settings['setGridSpacing'] / 2
    grid = tuple(int(round(L / h)) for L in box)
    reference = openmmselm.SELMChannelIntegrator(0.01, 0.0, grid, h, 602.2, 602.2, 1e30)
    reference.setFluidScheme('steady-stokes')
    fineMobility = bodyMobility(fine['system'], reference, fine['positions'], fine['nodes'])
    return mobility / fineMobility - 1, None, 'mobility across the wall against level %d at h/2' % (level + 1)


def measureRefusedShell(scene):
    """Whether the refusal holds: the mobility at the finest fitting grid the shell's nodes allow against the shell
    one level finer at half that spacing."""
    radius, level, box, centre = scene['shell']
    body = scenes.readScene(scene['system'], scene['positions'], 298.15).bodies[0]
    from openmmselm import _adviserules as rules
    h, grid = [(h, g) for h, g in rules.fittingSpacings(box, box[2], rules.finestSpacingForNodes(body), 10.0)][-1]
    coarse = openmmselm.SELMChannelIntegrator(0.01, 0.0, grid, h, 602.2, 602.2, 1e30)
    coarse.setFluidScheme('steady-stokes')
    mobility = bodyMobility(scene['system'], coarse, scene['positions'], scene['nodes'])
    fine = shellScene(radius, level + 1, box, centre)
    reference = openmmselm.SELMChannelIntegrator(0.01, 0.0, tuple(2 * n for n in grid), h / 2, 602.2, 602.2, 1e30)
    reference.setFluidScheme('steady-stokes')
    fineMobility = bodyMobility(fine['system'], reference, fine['positions'], fine['nodes'])
    return mobility / fineMobility - 1, None, ('the finest grid the nodes allow (h = %.4g nm) against level %d at h/2: the refusal holds'
                                               % (h, level + 1))


def committedDiffusion():
    if not os.path.exists(COMPARISON):
        return None, None, 'examples/results/advised_rods_diffusion_medium not committed'
    rows = list(csv.DictReader(open(COMPARISON)))
    worst = max(rows, key=lambda r: abs(float(r['ratio']) - 1))
    return (float(worst['ratio']) - 1, float(worst['ratio_se']),
            'the largest of D_x, D_z, D_r at %g ps against the paper\'s settings, the quick scene over 4 ns '
            '(examples/results/advised_rods_diffusion_medium)'
            % float(worst['lag_ps']))


def summary(advice):
    s = advice.settings
    if isinstance(advice.integrator, mm.LangevinMiddleIntegrator):
        return 'LangevinMiddleIntegrator, dt %g ps, friction %.3g /ps' % (s['setStepSize'], s['setFriction'])
    return '%s%s, %s, h %.4g nm (%s), dt %g ps, T %g K, tolerance %g' % (
        s['setFluidScheme'], '' if s['setFluidScheme'] == 'steady-stokes' else ' + midpoint', s['setKernel'], s['setGridSpacing'],
        'x'.join(map(str, s['setGridSize'])), s['setStepSize'], s['setTemperature'], s['setExchangeTolerance'])


def previous(output, wanted):
    """The rows and reports of an earlier run in output that are not to be rerun."""
    import re
    path = os.path.join(output, 'advise_scenes.csv')
    if not os.path.exists(path):
        return [], []
    text = open(os.path.join(output, 'advise_scenes.md')).read()
    sections = {(s, q, float(a) / 100): r for s, q, a, r in re.findall(r'\n## (.+?): (\w+) at ([0-9.]+)%\n\n```\n(.*?)\n```\n', text, flags=re.S)}
    rows, reports = [], []
    for r in csv.DictReader(open(path)):
        if wanted(r['scene'], r['quantity']):
            continue
        row = {k: v for k, v in r.items() if v != ''}
        for key in ('accuracy', 'expected', 'measured', 'measured_se', 'cost', 'seconds', 'cpu_seconds'):
            if key in row:
                row[key] = None if row[key] == 'None' else float(row[key])
        rows.append(row)
        reports.append((row, sections[(row['scene'], row['quantity'], row['accuracy'])]))
    return rows, reports


def order(rows, reports):
    """Rows and reports in SCENES' order."""
    names = list(SCENES)

    def key(pair):
        row = pair[0]
        requests = SCENES[row['scene']][1]
        return names.index(row['scene']), requests.index((row['quantity'], row['accuracy']))
    pairs = sorted(zip(rows, reports), key=key)
    return [p[0] for p in pairs], [p[1] for p in pairs]


def write(rows, reports, output, load):
    """advise_scenes.csv and .md of the rows so far (written after each row: a stopped run keeps them)."""
    rows, reports = order(rows, reports)
    os.makedirs(output, exist_ok=True)
    keys = ['scene', 'quantity', 'accuracy', 'advice', 'expected', 'measured', 'measured_se', 'measured_what', 'cost', 'seconds', 'cpu_seconds']
    with open(os.path.join(output, 'advise_scenes.csv'), 'w', newline='') as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        for r in rows:
            writer.writerow({k: r.get(k, '') for k in keys})
    with open(os.path.join(output, 'advise_scenes.md'), 'w') as f:
        f.write('# The settings advisor on the paper\'s scenes\n\nWritten by `bench/advise_scenes.py` (one thread; the host\'s '
                'load average %.1f, %.1f, %.1f at the start, %.1f, %.1f, %.1f at the last row: advising and timing shared the 2 '
                'vCPUs, so that the wall times are longer and the costs higher than on a quiet host; \'advised in\' gives the '
                'wall and the CPU seconds).\n\n' % (load + os.getloadavg()))
        f.write('| scene | quantity | accuracy | advice | expected error | measured error | s per simulated ns | advised in (s: wall, CPU) |\n'
                '|---|---|---|---|---|---|---|---|\n')
        for r in rows:
            if 'measured' in r and r['measured'] is not None:
                measured = '%+.2g%%%s (%s)' % (100 * r['measured'], ' +- %.2g%%' % (100 * r['measured_se']) if r.get('measured_se') else '',
                                              r['measured_what'])
            else:
                measured = r.get('measured_what', '')
            f.write('| %s | %s | %g%% | %s | %s | %s | %s | %.1f, %.1f |\n' % (
                r['scene'], r['quantity'], 100 * r['accuracy'], r['advice'], '%.2g%%' % (100 * r['expected']) if 'expected' in r else '',
                measured, '%.3g' % r['cost'] if 'cost' in r else '', r['seconds'], r['cpu_seconds']))
        for row, report in reports:
            f.write('\n## %s: %s at %g%%\n\n```\n%s\n```\n' % (row['scene'], row['quantity'], 100 * row['accuracy'], report))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--output', default='bench/results')
    parser.add_argument('--samples', type=int, default=1500, help='equilibrium samples (the trap: 67 times as many)')
    parser.add_argument('--dense-samples', dest='denseSamples', type=int, default=800, help='equilibrium samples of the dense scene')
    parser.add_argument('--only', nargs='*', help='scene names, or SCENE:QUANTITY: rerun these, keep the other rows of OUTPUT')
    args = parser.parse_args(argv)
    load = os.getloadavg()
    chosen = [tuple(o.split(':')) if ':' in o else (o, None) for o in args.only or []]

    def wanted(name, quantity):
        return not chosen or (name, quantity) in chosen or (name, None) in chosen
    rows, reports = previous(args.output, wanted) if chosen else ([], [])
    for name, (build, requests) in SCENES.items():
        if not any(wanted(name, q) for q, _ in requests):
            continue
        scene = build()
        for quantity, accuracy in requests:
            if not wanted(name, quantity):
                continue
            began, cpu = time.time(), time.process_time()
            row = dict(scene=name, quantity=quantity, accuracy=accuracy)
            try:
                advice = adviseSettings(scene['system'], scene['positions'], 298.15, accuracy, quantity, threads=1, **scene['kwargs'])
            except AdviceRefused as refusal:
                row.update(advice='refused: %s' % refusal, seconds=time.time() - began, cpu_seconds=time.process_time() - cpu)
                if 'shell' in scene:
                    row.update(zip(('measured', 'measured_se', 'measured_what'), measureRefusedShell(scene)))
                reports.append((row, refusal.report))
                rows.append(row)
                write(rows, reports, args.output, load)
                print('%s, %s at %g: refused (%.1f s)' % (name, quantity, accuracy, row['seconds']), flush=True)
                continue
            row.update(advice=summary(advice), seconds=advice.adviceSeconds, cpu_seconds=time.process_time() - cpu, cost=advice.costPerNanosecond,
                       expected=advice.expectedError[quantity])
            if quantity == 'equilibrium':
                dt = advice.settings['setStepSize']
                measured = measureEquilibrium(scene, advice, args.denseSamples if name == 'Sec. 5.5 dense' else args.samples,
                                              max(1, int(round(SAMPLE_INTERVAL / dt))))
            elif quantity == 'mobility':
                measured = measureMobility(scene, advice)
            else:
                measured = committedDiffusion() if name == 'Sec. 5.5 dense' else (None, None, 'not measured')
            row.update(measured=measured[0], measured_se=measured[1], measured_what=measured[2])
            rows.append(row)
            reports.append((row, advice.report))
            write(rows, reports, args.output, load)
            print('%s, %s at %g: %s; expected %.3g, measured %s; %.3g s/ns; advised in %.1f s' % (
                name, quantity, accuracy, row['advice'], row['expected'], measured[:2], row['cost'], row['seconds']), flush=True)
    print('wrote', os.path.join(args.output, 'advise_scenes.{md,csv}'))
    return 0


if __name__ == '__main__':
    sys.exit(main())
