"""The speed-accuracy study of SELMChannelIntegrator's knobs (issue 3, item 4; not run by CI).

    PYTHONPATH=build/python /usr/bin/python3 bench/speed_accuracy.py --output bench/results [--quick]

For each setting (fluid scheme x exchange scheme x thermal forcing x kernel x dt x h, one knob at a time about
the defaults, plus the paper's explicit schemes where they are stable) it measures, on fixed scenes in water:
  - wall time per simulated ns (the diffusion scene, CPU platform),
  - the fluid kinetic energy per mode against kT/2 (fluid alone),
  - trapped beads' position and velocity variances against kT/K and kT/m,
  - the steady mobility of one blob parallel and perpendicular to a wall at 2h and 5h, reached by stepping at
    temperature 0, against the exact steady mobility of the same discretisation (the direct probe: the dt -> 0
    limit), and the wall ratio M(l)/M(mid-channel) against the same ratio at the finest h and smallest dt,
  - the long-time diffusion coefficient of free blobs parallel to the walls against kT times their mobility
    (the probe at their starting positions).
Every error comes with its standard error (batch means over time, or over independent blobs). Writes
speed_accuracy.csv, speed_accuracy.md and speed_accuracy.png.
"""
import argparse
import csv
import os
import sys
import time

import numpy as np
import openmm as mm
import openmm.unit as unit

import openmmselm
from openmmselm.physics.constants import BOLTZMANN, WATER_DENSITY, WATER_VISCOSITY

KT = BOLTZMANN * 298.15
RHO, MU = WATER_DENSITY, WATER_VISCOSITY
DRAG = 6 * np.pi * MU * 1.25  # a blob's own Stokes drag (radius about 1.25 h at h = 1 nm)
BEAD_MASS = 2000.0


def batchMeans(samples, batches=20):
    """Mean and its standard error from batch means of a time series (batches longer than its correlation)."""
    samples = np.asarray(samples, dtype=float)
    usable = len(samples) // batches * batches
    means = samples[:usable].reshape(batches, -1).mean(axis=1)
    return float(samples.mean()), float(means.std(ddof=1) / np.sqrt(batches))


def snapped(lengths, h):
    """The scene's box rounded to whole cells of the setting's spacing (the box must be N h)."""
    return tuple(round(L / h) * h for L in lengths)


def channelSystem(lengths, masses, positions=None, trapStiffness=None):
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(lengths[0], 0, 0), mm.Vec3(0, lengths[1], 0), mm.Vec3(0, 0, lengths[2]))
    for m in masses:
        system.addParticle(m)
    if trapStiffness is not None:
        trap = mm.CustomExternalForce('0.5*K*((x-x0)^2+(y-y0)^2+(z-z0)^2)')
        trap.addGlobalParameter('K', trapStiffness)
        for p in ('x0', 'y0', 'z0'):
            trap.addPerParticleParameter(p)
        for i, r in enumerate(positions):
            trap.addParticle(i, list(r))
        system.addForce(trap)
    return system


def integratorFor(setting, lengths, temperature=298.15, drag=DRAG):
    h = setting['h']
    grid = tuple(int(round(L / h)) for L in lengths)
    integrator = openmmselm.SELMChannelIntegrator(setting['dt'], temperature, grid, h, RHO, MU, drag)
    integrator.setFluidScheme(setting['fluid'])
    integrator.setExchangeScheme(setting['exchange'])
    integrator.setThermalForcing(setting['forcing'])
    integrator.setKernel(setting['kernel'])
    integrator.setRandomNumberSeed(11)
    return integrator


def context(system, integrator, positions, platform, threads):
    properties = {'Threads': str(threads)} if platform == 'CPU' else {}
    c = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform), properties)
    c.setPositions([mm.Vec3(*r) for r in positions])
    return c


def fluidEquipartition(setting, options):
    """Fluid kinetic energy per divergence-free mode / (kT/2) - 1, fluid alone (one fixed particle)."""
    lengths = snapped((12.0, 12.0, 8.0), setting['h'])
    system = channelSystem(lengths, [0.0])
    integrator = integratorFor(setting, lengths)
    c = context(system, integrator, [(1.0, 1.0, 1.0)], options.platform, options.threads)
    modes = integrator.getFluidDegreesOfFreedom()
    integrator.step(100)
    samples = []
    for _ in range(options.steps):
        integrator.step(1)
        samples.append(integrator.getFluidKineticEnergy().value_in_unit(unit.kilojoule_per_mole) / (0.5 * KT * modes) - 1)
    return batchMeans(samples)


def stepsFor(simulatedTime, dt, cap=60000):
    """Steps covering a simulated time (ps), capped so that the paper's small explicit steps stay affordable."""
    return int(min(cap, max(200, round(simulatedTime / dt))))


def trappedBeads(setting, options):
    """<x^2> K/kT - 1 and <v^2> m/kT - 1 of 8 beads in traps (K = 1000 kJ/mol/nm^2, m = 2000 Da: omega0 = 0.7/ps, and
    positions relax in about 14 ps), over a fixed simulated time."""
    lengths = snapped((12.0, 12.0, 8.0), setting['h'])
    centres = [(3 + 6 * (i % 2), 3 + 6 * (i // 2 % 2), 2.5 + 3 * (i // 4)) for i in range(8)]
    K = 1000.0
    system = channelSystem(lengths, [BEAD_MASS] * 8, centres, K)
    integrator = integratorFor(setting, lengths)
    c = context(system, integrator, centres, options.platform, options.threads)
    if setting['fluid'] != 'steady-stokes':
        c.setVelocitiesToTemperature(298.15, 2)
    integrator.step(stepsFor(50.0, setting['dt']))
    x2, v2 = [], []
    for _ in range(stepsFor(options.trapTime, setting['dt'])):
        integrator.step(1)
        state = c.getState(getPositions=True, getVelocities=True)
        d = state.getPositions(asNumpy=True)._value - np.array(centres)
        v = state.getVelocities(asNumpy=True)._value
        x2.append((d ** 2).mean() * K / KT - 1)
        v2.append((v ** 2).mean() * BEAD_MASS / KT - 1)
    return batchMeans(x2), batchMeans(v2)


def steadyMobilities(setting, options):
    """Stepped steady mobility of one blob at l = 2h and 5h from the bottom wall, along x and z, against the probe
    of the same discretisation; also the wall ratios M(l)/M(mid-channel) from the probe."""
    h = setting['h']
    lengths = snapped((16.0, 16.0, 12.0), setting['h'])
    results, bulk = {}, {}
    for axis in (0, 2):
        # The mid-channel reference of the wall ratio: one probe per axis.
        force = np.zeros(3)
        force[axis] = 1e-3
        mid = channelSystem(lengths, [1e4])
        midIntegrator = integratorFor(setting, lengths, temperature=0.0)
        midContext = context(mid, midIntegrator, [(8.0 + 0.3 * h, 8.0 - 0.2 * h, 0.5 * lengths[2])], options.platform, options.threads)
        bulk[axis] = midIntegrator.computeSteadyVelocities([force])[0][axis] / 1e-3
        del midContext
    for l in (2, 5):
        for axis, name in ((0, 'parallel'), (2, 'perpendicular')):
            position = (8.0 + 0.3 * h, 8.0 - 0.2 * h, l * h)
            system = channelSystem(lengths, [1e4])
            force = np.zeros(3)
            force[axis] = 1e-3
            load = mm.CustomExternalForce('-(fx*x+fy*y+fz*z)')
            for p in ('fx', 'fy', 'fz'):
                load.addPerParticleParameter(p)
            load.addParticle(0, list(force))
            system.addForce(load)
            integrator = integratorFor(setting, lengths, temperature=0.0)
            c = context(system, integrator, [position], options.platform, options.threads)
            probe = integrator.computeSteadyVelocities([force])[0][axis] / 1e-3
            previous, stepped = None, None
            for _ in range(20000):
                integrator.step(10)
                stepped = integrator.getStepAveragedVelocities()[0][axis] / 1e-3
                if previous is not None and abs(stepped - previous) < 1e-7 * abs(stepped):
                    break
                previous = stepped
            results['%s %dh' % (name, l)] = (stepped / probe - 1, probe / bulk[axis])
    return results


def freeDiffusion(setting, options):
    """D = <dx^2 + dy^2>/(4 tau) of 16 free blobs over lags tau = 50 ps (far longer than their velocity correlations,
    short enough that a blob stays near its height) against kT times their self-mobility parallel to the walls
    from the probe at the starting positions; returns the error with its SE and ms per step."""
    lengths = snapped((32.0, 32.0, 10.0), setting['h'])
    n = 16
    start = np.array([(4 + 8 * (i % 4), 4 + 8 * (i // 4), 2.0 + 6.0 * ((i * 7) % n) / (n - 1)) for i in range(n)])
    # Walls 1.5 h thick in WCA-free harmonic form keep a blob off them; free elsewhere.
    system = channelSystem(lengths, [BEAD_MASS] * n)
    walls = mm.CustomExternalForce('0.5*kw*(step(d0 - z)*(d0 - z)^2 + step(z - (Lz - d0))*(z - (Lz - d0))^2)')
    for name, value in (('kw', 200.0), ('d0', 1.0), ('Lz', lengths[2])):
        walls.addGlobalParameter(name, value)
    for i in range(n):
        walls.addParticle(i, [])
    system.addForce(walls)
    integrator = integratorFor(setting, lengths)
    c = context(system, integrator, start, options.platform, options.threads)
    mobility = []
    for i in range(n):
        forces = np.zeros((n, 3))
        forces[i, 0] = 1.0
        mobility.append(integrator.computeSteadyVelocities(forces)[i, 0])
    expected = KT * np.mean(mobility)
    if setting['fluid'] != 'steady-stokes':
        c.setVelocitiesToTemperature(298.15, 3)
    lagSteps = max(1, int(round(50.0 / setting['dt'])))
    origins = max(10, int(options.diffusionTime / 50.0))
    displacements = []
    began = time.time()
    previous = c.getState(getPositions=True).getPositions(asNumpy=True)._value
    for _ in range(origins):
        integrator.step(lagSteps)
        now = c.getState(getPositions=True).getPositions(asNumpy=True)._value
        d = now - previous
        displacements.append(((d[:, 0] ** 2 + d[:, 1] ** 2) / (4 * lagSteps * setting['dt'])).mean() / expected - 1)
        previous = now
    msPerStep = 1e3 * (time.time() - began) / (origins * lagSteps)
    return batchMeans(displacements, batches=min(20, len(displacements) // 2)), msPerStep


def settings(quick):
    base = dict(fluid='crank-nicolson', exchange='midpoint', forcing='spectral', kernel='peskin4', h=1.0)
    out = []

    def add(label, **changes):
        s = dict(base, **changes)
        s['label'] = label
        out.append(s)
    steps = (0.1, 0.5, 2.0) if not quick else (0.5,)
    for dt in steps:
        add('default', dt=dt)
        add('backward-euler', dt=dt, exchange='backward-euler')
    add('paper: euler-maruyama fluid + explicit exchange', dt=0.1 / 6, fluid='euler-maruyama', exchange='explicit')
    add('euler-maruyama fluid', dt=0.1, fluid='euler-maruyama')
    add('stochastic-stress forcing', dt=0.5, forcing='stochastic-stress')
    for dt in ((0.5, 2.0) if not quick else (0.5,)):
        add('steady-stokes (overdamped)', dt=dt, fluid='steady-stokes')
    for kernel in ('peskin3', 'peskin6'):
        add(kernel, dt=0.5, kernel=kernel)
    if not quick:
        add('h = 0.75 nm', dt=0.5 * 0.75 ** 2, h=0.75)
    return out


# The errors the figure shows: (title, CSV key, which settings are exact in theory for it).
def _exactEquilibrium(r):
    # Crank-Nicolson fluid with an equilibrium-keeping exchange samples Gibbs-Boltzmann exactly at any step.
    return r['fluid'] == 'crank-nicolson' and r['exchange'] in ('midpoint', 'backward-euler')


PLOTTED_ERRORS = [
    ('fluid kinetic energy per mode / (kT/2) - 1', 'fluid_ke_err', lambda r: r['fluid'] == 'crank-nicolson'),
    ('trapped beads: <x^2> K/kT - 1', 'x2_err', _exactEquilibrium),
    ('trapped beads: <v^2> m/kT - 1', 'v2_err', _exactEquilibrium),
    ('free blobs: D / (kT M) - 1', 'diffusion_err', lambda r: False),
    ('stepped steady mobility at 2h, parallel / exact - 1', 'mob_parallel_2h_err',
     lambda r: r['exchange'] == 'midpoint' and r['fluid'] in ('crank-nicolson', 'steady-stokes')),
]
_FAMILY_COLOURS = {'default': 'tab:blue', 'backward-euler': 'tab:red', 'paper': 'tab:purple', 'euler-maruyama fluid': 'tab:pink',
                   'stochastic-stress forcing': 'tab:olive', 'steady-stokes (overdamped)': 'tab:green', 'peskin3': 'tab:orange',
                   'peskin6': 'tab:brown', 'h = 0.75 nm': 'tab:cyan'}
_STEP_MARKERS = {0.1: 'o', 0.5: 's', 2.0: '^'}


def readRows(path):
    """The rows of a speed_accuracy.csv, numbers as floats and empty cells left out."""
    rows = []
    with open(path, newline='') as f:
        for record in csv.DictReader(f):
            row = {}
            for key, value in record.items():
                if value == '':
                    continue
                try:
                    row[key] = float(value)
                except ValueError:
                    row[key] = value
            rows.append(row)
    return rows


def _settingName(r):
    name = 'the paper\'s explicit schemes' if r['label'].startswith('paper') else r['label']
    return '%s, dt = %.3g ps' % (name, r['dt'])


def _style(r):
    family = 'paper' if r['label'].startswith('paper') else r['label']
    return _FAMILY_COLOURS.get(family, 'black'), _STEP_MARKERS.get(round(r['dt'], 3), 'D')


def paretoFront(points):
    """The points (error, cost) that no other point beats in both, ordered by error."""
    front = []
    for e, c in sorted(points):
        if not front or c < front[-1][1]:
            front.append((e, c))
    return front


def plot(rows, path):
    """Cost per simulated ns against each error, one panel per error; exact-in-theory settings ringed, Pareto front dashed."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    rows = [r for r in rows if 'refused' not in r and 'ns_per_day' in r]
    fig, axes = plt.subplots(2, 3, figsize=(15, 9.5))
    panels = list(axes.flat)
    floor = 1e-5  # errors below this (the deterministic mobility's solver tolerance) are drawn at the axis' left edge
    for ax, (title, key, exact) in zip(panels, PLOTTED_ERRORS):
        points = []
        for r in rows:
            if key not in r:
                continue
            colour, marker = _style(r)
            cost = 86400.0 / r['ns_per_day']  # wall seconds per simulated ns
            error, se = abs(r[key]), r.get(key + '_se')
            shown = max(error, floor)
            resolved = se is None or error > 2 * se
            if exact(r):
                ax.plot(shown, cost, 'o', ms=19, mfc='none', mec='0.35', mew=1.6, zorder=1)
            if se is not None:
                ax.errorbar(shown, cost, xerr=[[min(se, shown - floor)], [se]], fmt='none', ecolor=colour, elinewidth=1, capsize=3,
                            alpha=0.7, zorder=2)
            ax.plot(shown, cost, marker, ms=9, color=colour, mfc=colour if resolved else 'white', mew=1.8, zorder=3)
            points.append((shown, cost))
        # The front as a staircase from the top of the panel down to the cheapest setting and out to the right edge.
        front = paretoFront(points)
        xmax, ymax = 10.0, 6e4
        xs = [front[0][0]] + [e for e, _ in front] + [xmax]
        ys = [ymax] + [c for _, c in front] + [front[-1][1]]
        ax.step(xs, ys, where='post', color='0.2', ls='--', lw=1, zorder=0)
        ax.set_xscale('log')
        ax.set_yscale('log')
        ax.set_xlim(floor / 2, xmax)
        ax.set_ylim(250, ymax)
        ax.axvspan(floor / 2, floor * 1.5, color='0.93', zorder=-1)
        ax.set_title(title, fontsize=11)
        ax.set_xlabel('|relative error|  (bars: one standard error)')
        ax.set_ylabel('wall seconds per simulated ns')
        ax.grid(True, which='major', color='0.9')
        perDay = lambda s: 86400.0 / np.maximum(s, 1e-300)  # noqa: E731 (its own inverse)
        right = ax.secondary_yaxis('right', functions=(perDay, perDay))
        right.set_ylabel('simulated ns per day')
    legendAx = panels[-1]
    legendAx.axis('off')
    handles = []
    for r in rows:
        colour, marker = _style(r)
        handles.append(Line2D([], [], ls='none', marker=marker, ms=8, color=colour, label=_settingName(r)))
    handles += [Line2D([], [], ls='none', marker='o', ms=15, mfc='none', mec='0.35', mew=1.6, label='exact in theory for this error'),
                Line2D([], [], ls='none', marker='o', ms=8, mfc='white', mec='k', mew=1.6, label='hollow: within 2 standard errors of 0'),
                Line2D([], [], color='0.2', ls='--', lw=1, label='Pareto front (no setting cheaper and more accurate)')]
    legendAx.legend(handles=handles, loc='center', fontsize=9, frameon=False, title='setting (h = 1 nm unless named)')
    run = ''
    if rows and 'platform' in rows[0]:
        run = ', %s platform, %d thread%s' % (rows[0]['platform'], rows[0]['threads'], '' if rows[0]['threads'] == 1 else 's')
    fig.suptitle('Speed and accuracy of the settings: cost timed on 16 free blobs in a 32 x 32 x 10 nm channel of water%s. '
                 'Grey band: below 1e-5 (exact to the solver tolerance)' % run, fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def measureSetting(s, options):
    """The row of one setting (a dict of settings()): every measurement, or 'refused' with the integrator's reason."""
    row = dict(label=s['label'], fluid=s['fluid'], exchange=s['exchange'], forcing=s['forcing'], kernel=s['kernel'], dt=s['dt'], h=s['h'],
               platform=options.platform, threads=options.threads)
    try:
        # The quasi-steady scheme has no fluid or particle inertia: no fluid energy, no velocity distribution.
        inertial = s['fluid'] != 'steady-stokes'
        if inertial:
            (row['fluid_ke_err'], row['fluid_ke_err_se']) = fluidEquipartition(s, options)
        (row['x2_err'], row['x2_err_se']), v2 = trappedBeads(s, options)
        if inertial:
            (row['v2_err'], row['v2_err_se']) = v2
        for key, (error, ratio) in steadyMobilities(s, options).items():
            name = 'mob_' + key.replace(' ', '_')
            row[name + '_err'], row[name + '_wall_ratio'] = error, ratio
        (row['diffusion_err'], row['diffusion_err_se']), row['ms_per_step'] = freeDiffusion(s, options)
        row['ns_per_day'] = s['dt'] / row['ms_per_step'] * 1e-3 * 86400
    except mm.OpenMMException as error:
        row['refused'] = str(error).split(': ', 1)[-1][:120]
    return row


def settingPoint(index, quick, steps, trapTime, diffusionTime, platform='CPU', threads=2):
    """One scan point (openmmselm.sweep): the row of settings(quick)[index]."""
    options = argparse.Namespace(steps=steps, trapTime=trapTime, diffusionTime=diffusionTime, platform=platform, threads=threads)
    return measureSetting(settings(quick)[index], options)


def printRow(row, seconds=None):
    print('%-50s dt %-7g %s%s' % (row['label'], row['dt'], {k: round(v, 4) for k, v in row.items() if isinstance(v, float) and k != 'dt'},
                                  '  (%.0f s)' % seconds if seconds is not None else ''), flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--output', default='bench/results')
    parser.add_argument('--quick', action='store_true', help='a few settings, short runs')
    parser.add_argument('--steps', type=int, default=None, help='steps of the fluid measurement (default 2000, quick 400)')
    parser.add_argument('--trap-time', dest='trapTime', type=float, default=None, help='simulated ps of the trap runs (default 2000, quick 400)')
    parser.add_argument('--diffusion-time', dest='diffusionTime', type=float, default=None,
                        help='simulated ps of the diffusion runs (default 3000, quick 600)')
    parser.add_argument('--platform', default='CPU')
    parser.add_argument('--threads', type=int, default=2)
    parser.add_argument('--plot-only', dest='plotOnly', action='store_true',
                        help='redraw speed_accuracy.png from the speed_accuracy.csv in --output, measuring nothing')
    options = parser.parse_args()
    if options.plotOnly:
        plot(readRows(os.path.join(options.output, 'speed_accuracy.csv')), os.path.join(options.output, 'speed_accuracy.png'))
        print('wrote', os.path.join(options.output, 'speed_accuracy.png'))
        return 0
    if options.steps is None:
        options.steps = 400 if options.quick else 2000
    if options.trapTime is None:
        options.trapTime = 400.0 if options.quick else 2000.0
    if options.diffusionTime is None:
        options.diffusionTime = 600.0 if options.quick else 3000.0
    rows = []
    for s in settings(options.quick):
        began = time.time()
        rows.append(measureSetting(s, options))
        printRow(rows[-1], time.time() - began)
    report(rows, options.output)


def sweepReport(table, output):
    """The tables and figure from a sweep's table (examples/sweeps/speed_accuracy_*.toml): one row per setting."""
    rows = [row['result'] for row in table if row['status'] == 'done']
    for row in rows:
        printRow(row)
    report(rows, output)


def report(rows, output):
    """speed_accuracy.csv, .md and .png from the settings' rows."""
    os.makedirs(output, exist_ok=True)
    # The wall ratios against the finest h and smallest dt of the default scheme.
    finest = min((r for r in rows if r['label'] in ('default', 'h = 0.75 nm') and 'refused' not in r), key=lambda r: (r['h'], r['dt']))
    for r in rows:
        for key in [k for k in r if k.endswith('_wall_ratio')]:
            r[key.replace('_wall_ratio', '_ratio_err')] = r[key] / finest[key] - 1
    keys = sorted({k for r in rows for k in r}, key=lambda k: (k not in ('label', 'fluid', 'exchange', 'forcing', 'kernel', 'dt', 'h'), k))
    with open(os.path.join(output, 'speed_accuracy.csv'), 'w', newline='') as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)
    shown = ['label', 'dt', 'h', 'ms_per_step', 'ns_per_day', 'fluid_ke_err', 'x2_err', 'v2_err', 'diffusion_err', 'mob_parallel_2h_err',
             'mob_perpendicular_2h_err', 'mob_parallel_2h_ratio_err', 'refused']
    with open(os.path.join(output, 'speed_accuracy.md'), 'w') as f:
        f.write('| ' + ' | '.join(shown) + ' |\n|' + '---|' * len(shown) + '\n')
        for r in rows:
            cells = []
            for k in shown:
                v = r.get(k, '')
                se = r.get(k + '_se')
                cells.append(('%.3g +- %.2g' % (v, se)) if se is not None else ('%.3g' % v if isinstance(v, float) else str(v)))
            f.write('| ' + ' | '.join(cells) + ' |\n')
    plot([r for r in rows if 'refused' not in r], os.path.join(output, 'speed_accuracy.png'))
    print('wrote', os.path.join(output, 'speed_accuracy.{csv,md,png}'))


if __name__ == '__main__':
    sys.exit(main())
