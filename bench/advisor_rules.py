"""The measurements the settings advisor's rules rest on (issue 26; openmmselm._adviserules holds the constants,
tests/python/test_advise.py checks them against the CSV this writes).

    PYTHONPATH=build/python /usr/bin/python3 bench/advisor_rules.py --output bench/results      # about 15 minutes
    PYTHONPATH=build/python /usr/bin/python3 bench/advisor_rules.py --output OUT --part walls   # one part

Parts (each a set of rows of advisor_rules.csv, a table of advisor_rules.md, a panel of advisor_rules.png):
  kernels    each kernel's blob: its hydrodynamic radius a/h (the steady probe in cubic boxes of 24, 32, 48 cells,
             walls at z = 0 and L, 32 positions in a cell, extrapolated in 1/L) and half the peak-to-peak variation
             of its self-mobility over those positions (the 48-cell box)
  walls      each kernel's self-mobility parallel and perpendicular to a wall at l/a = 0.5 ... 6 (a 48^3 channel,
             16 positions in a cell, the lateral images' excess subtracted), over its own at l = 10 a: against the
             4-point blob's (the change of model a kernel swap makes) and against a rigid sphere (Faxen's parallel
             series, Brenner's exact perpendicular one; where l/a >= 1.25)
  pairs      each kernel's pair mobility over the self-mobility, along and across the line of two blobs r/a apart in
             bulk (a 32^3 box, 16 positions), against the 4-point blobs'
  forcing    a fluid-only step (one fixed particle, 298 K, CPU, one thread) with the spectral and the stochastic-stress
             thermal forcing on grids of 16^3 to 128 x 128 x 64 cells, timed in turns
  tolerance  the quick dense rod scene (24 x 24 x 12 nm, 200 trimers, field off) at dt = 0.5 ps: the exchange's
             iterations, the step's time and the kinetic and configurational temperatures against kT at exchange
             tolerances 1e-2, 1e-4, 1e-6
  steps      the same scene, from a configuration equilibrated by 2 ns of Langevin: the configurational temperature
             <|grad U|^2>/<lap U> against kT for LangevinMiddleIntegrator and for SELM (crank-nicolson + midpoint)
             at omega_max dt = 0.97 (the rule's limit) and 1.94, and for steady-stokes against lambda_max(M H) dt
  shells     no new run: the fit of the shell's hydrodynamic thickness delta(h)/h = c0 + c1 h/R to
             examples/results/convergence_h/convergence_h.csv, and of the gap factor to convergence_slit.csv
"""
import argparse
import csv
import dataclasses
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
from openmmselm.paper import rods
from openmmselm.physics import hydrodynamics as hd
from openmmselm.physics.constants import BOLTZMANN, WATER_DENSITY as RHO, WATER_VISCOSITY as MU
from openmmselm.physics.hydrodynamics import extrapolateInverseSize

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, '..', 'examples', 'results', 'convergence_h')
KERNELS = ('peskin3', 'peskin4', 'peskin6')
KT = BOLTZMANN * 298.15
WALL_DISTANCES = (0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 3.0, 4.0, 6.0)
PAIR_DISTANCES = (0.4, 0.6, 0.8, 1.0, 1.5, 2.0, 3.0, 4.0)
#: The exchange tolerances, the steps (ps; omega_max dt = 0.97 and 1.94 on the quick dense scene, the rule's limit
#: and twice it) and the steady-stokes steps measured.
TOLERANCES = (1e-2, 1e-4, 1e-6)
STEPS = (0.5, 1.0)
STEADY_STEPS = (0.2, 0.5)


def cubicContext(n, kernel, particles=1, height=None):
    height = n if height is None else height
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(n, 0, 0), mm.Vec3(0, n, 0), mm.Vec3(0, 0, height))
    for _ in range(particles):
        system.addParticle(1000.0)
    # Temperature 0 and an infinite drag: the probe gives the blob's own mobility, M F.
    integrator = openmmselm.SELMChannelIntegrator(0.1, 0.0, (n, n, height), 1.0, RHO, MU, 1e30)
    integrator.setKernel(kernel)
    integrator.setDeterministicTransforms(True)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName('CPU'), {'Threads': '1'})
    return context, integrator


def stokesRadius(mobility):
    return 1 / (6 * math.pi * MU * mobility)


def partKernels(rows):
    offsets = np.random.default_rng(1).random((32, 3))
    for kernel in KERNELS:
        began = time.time()
        means, spreads = {}, {}
        for n in (24, 32, 48):
            context, integrator = cubicContext(n, kernel)
            values = []
            for offset in offsets:
                context.setPositions([mm.Vec3(*(n / 2 + offset - 0.5))])
                values.append([integrator.computeSteadyVelocities(np.array([[1.0, 0, 0]]))[0, 0],
                               integrator.computeSteadyVelocities(np.array([[0, 0, 1.0]]))[0, 2]])
            values = np.array(values)
            means[n] = values.mean(axis=0)
            spreads[n] = 0.5 * np.ptp(values, axis=0) / values.mean(axis=0)
            del context
        sizes = (24, 32, 48)
        parallel = extrapolateInverseSize(sizes, [means[n][0] for n in sizes], powers=(1, 2))[0]
        perpendicular = extrapolateInverseSize(sizes, [means[n][1] for n in sizes], powers=(1, 2))[0]
        radius = 0.5 * (stokesRadius(parallel) + stokesRadius(perpendicular))
        rows.append(dict(part='kernels', setting=kernel, x='', quantity='radius_over_h', value=radius,
                         note='parallel %.5f, perpendicular %.5f' % (stokesRadius(parallel), stokesRadius(perpendicular))))
        rows.append(dict(part='kernels', setting=kernel, x='', quantity='variation', value=float(spreads[48].max()),
                         note='half peak-to-peak over 32 positions: parallel %.2e, perpendicular %.2e' % tuple(spreads[48])))
        print('kernels %s: a/h %.4f, variation %.3g (%.0f s)' % (kernel, radius, spreads[48].max(), time.time() - began), flush=True)


def kernelRadii(rows):
    return {r['setting']: r['value'] for r in rows if r['part'] == 'kernels' and r['quantity'] == 'radius_over_h'}


def partWalls(rows, radii):
    n = 48
    offsets = np.random.default_rng(2).random((16, 2))
    ratios = {}
    for kernel in KERNELS:
        a = radii[kernel]
        context, integrator = cubicContext(n, kernel)

        def mobility(z):
            parallel, perpendicular = [], []
            for offset in offsets:
                context.setPositions([mm.Vec3(n / 2 + offset[0], n / 2 + offset[1], z)])
                parallel.append(integrator.computeSteadyVelocities(np.array([[1.0, 0, 0]]))[0, 0]
                                - hd.lateralPeriodicCorrection([z], n, n, MU))
                perpendicular.append(integrator.computeSteadyVelocities(np.array([[0, 0, 1.0]]))[0, 2])
            return np.mean(parallel), np.mean(perpendicular)
        reference = np.array(mobility(10 * a))
        for f in WALL_DISTANCES:
            ratios[kernel, f] = np.array(mobility(f * a)) / reference
        del context
    for kernel in KERNELS:
        for f in WALL_DISTANCES:
            par, perp = ratios[kernel, f]
            difference = np.max(np.abs(ratios[kernel, f] / ratios['peskin4', f] - 1))
            sphere = ''
            if f >= 1.25:
                sp = hd.faxenParallel(1 / f) / hd.faxenParallel(0.1)
                sq = hd.brennerPerpendicular(1 / f) / hd.brennerPerpendicular(0.1)
                sphere = 'against a rigid sphere: parallel %+.3f, perpendicular %+.3f' % (par / sp - 1, perp / sq - 1)
            rows.append(dict(part='walls', setting=kernel, x=f, quantity='difference_from_peskin4', value=float(difference),
                             note='M(l)/M(10a): parallel %.4f, perpendicular %.4f; %s' % (par, perp, sphere)))
        print('walls %s: %s' % (kernel, ' '.join('%.3g' % np.max(np.abs(ratios[kernel, f] / ratios['peskin4', f] - 1))
                                                  for f in WALL_DISTANCES)), flush=True)


def partPairs(rows, radii):
    n = 32
    offsets = np.random.default_rng(3).random((16, 3))
    values = {}
    for kernel in KERNELS:
        a = radii[kernel]
        context, integrator = cubicContext(n, kernel, particles=2)
        for f in PAIR_DISTANCES:
            samples = []
            for offset in offsets:
                start = np.array([n / 2] * 3) + offset - 0.5
                context.setPositions([mm.Vec3(*start), mm.Vec3(*(start + [f * a, 0, 0]))])
                along = integrator.computeSteadyVelocities(np.array([[1.0, 0, 0], [0, 0, 0]]))
                across = integrator.computeSteadyVelocities(np.array([[0, 1.0, 0], [0, 0, 0]]))
                samples.append((along[1, 0] / along[0, 0], across[1, 1] / across[0, 1]))
            values[kernel, f] = np.mean(samples, axis=0)
        del context
    for kernel in KERNELS:
        for f in PAIR_DISTANCES:
            difference = float(np.max(np.abs(values[kernel, f] / values['peskin4', f] - 1)))
            rows.append(dict(part='pairs', setting=kernel, x=f, quantity='difference_from_peskin4', value=difference,
                             note='pair over self: along %.4f, across %.4f' % tuple(values[kernel, f])))
        print('pairs %s: %s' % (kernel, ' '.join('%.2g' % np.max(np.abs(values[kernel, f] / values['peskin4', f] - 1))
                                                  for f in PAIR_DISTANCES)), flush=True)


def partForcing(rows, blocks=5, steps=20):
    for grid in ((16, 16, 16), (32, 32, 32), (64, 64, 32), (64, 64, 64), (128, 128, 64)):
        contexts = {}
        for forcing in ('spectral', 'stochastic-stress'):
            system = mm.System()
            system.setDefaultPeriodicBoxVectors(mm.Vec3(grid[0], 0, 0), mm.Vec3(0, grid[1], 0), mm.Vec3(0, 0, grid[2]))
            system.addParticle(0.0)
            integrator = openmmselm.SELMChannelIntegrator(0.5, 298.15, grid, 1.0, RHO, MU, 1e4)
            integrator.setThermalForcing(forcing)
            integrator.setRandomNumberSeed(1)
            context = mm.Context(system, integrator, mm.Platform.getPlatformByName('CPU'), {'Threads': '1'})
            context.setPositions([mm.Vec3(1, 1, 1)])
            integrator.step(3)
            contexts[forcing] = (context, integrator)
        times = {f: [] for f in contexts}
        for _ in range(blocks):
            for forcing, (context, integrator) in contexts.items():
                began = time.time()
                integrator.step(steps)
                times[forcing].append((time.time() - began) / steps)
        cells = grid[0] * grid[1] * grid[2]
        ratios = np.array(times['stochastic-stress']) / np.array(times['spectral'])
        for forcing in contexts:
            rows.append(dict(part='forcing', setting=forcing, x=cells, quantity='ms_per_step', value=1e3 * float(np.median(times[forcing])),
                             note='grid %s; stochastic-stress / spectral block by block %.2f to %.2f' % ('x'.join(map(str, grid)),
                                                                                                        ratios.min(), ratios.max())))
        print('forcing %s: spectral %.3g ms, stochastic-stress %.3g ms' % (grid, 1e3 * np.median(times['spectral']),
                                                                         1e3 * np.median(times['stochastic-stress'])), flush=True)
        del contexts


def rodScene():
    params = dataclasses.replace(rods.denseParameters(), gridSize=(24, 24, 12), numTrimers=200)
    scene = rods.buildRodScene(params)
    for force in scene.system.getForces():
        if force.getName() == 'DrivingField':
            force.setGlobalParameterDefaultValue(0, 0.0)
    return scene


def equilibrated(scene, nanoseconds=2.0, seed=5):
    """The scene's positions after `nanoseconds` of LangevinMiddle at dt = 0.25 ps."""
    integrator = mm.LangevinMiddleIntegrator(298.15, 0.593, 0.25)
    integrator.setRandomNumberSeed(seed)
    context = mm.Context(scene.system, integrator, mm.Platform.getPlatformByName('CPU'), {'Threads': '1'})
    context.setPositions(scene.positions)
    context.setVelocitiesToTemperature(298.15, seed)
    integrator.step(int(nanoseconds * 4000))
    return pilot.positionsOf(context)


def temperatures(scene, integrator, start, probe, coupled, samples, stride, equilibration, kinetic=False):
    context = pilot.makeContext(scene.system, integrator, start, 'CPU', {'Threads': '1'})
    if not (isinstance(integrator, openmmselm.SELMChannelIntegrator) and integrator.getFluidScheme() == 'steady-stokes'):
        context.setVelocitiesToTemperature(298.15, 3)
    estimator = pilot.ConfigurationalTemperature(probe, coupled, seed=9)
    integrator.step(equilibration)
    squares, laplacians, kinetics, iterations = [], [], [], []
    masses = scene.params.trimer.beadMass
    began = time.time()
    for _ in range(samples):
        integrator.step(stride)
        state = context.getState(getPositions=True, getVelocities=kinetic)
        a, b = estimator.sample(state.getPositions(asNumpy=True).value_in_unit(unit.nanometer))
        squares.append(a)
        laplacians.append(b)
        if kinetic:
            v = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
            kinetics.append(masses * np.mean(v ** 2) / KT - 1)
            iterations.append(integrator.getLastExchangeIterations())
    seconds = (time.time() - began) / (samples * stride)
    estimate = pilot.TemperatureEstimate(squares, laplacians, KT, batches=20)
    result = dict(conf=estimate.error, conf_se=estimate.standardError, seconds=seconds)
    if kinetic:
        k = np.array(kinetics)
        means = k[:len(k) // 20 * 20].reshape(20, -1).mean(axis=1)
        result.update(kin=float(k.mean()), kin_se=float(means.std(ddof=1) / np.sqrt(20)), iterations=float(np.mean(iterations)))
    del context
    return result


def selm(scene, dt, scheme='crank-nicolson', tolerance=1e-6):
    integrator = rods.buildSELMIntegrator(scene.params)
    integrator.setStepSize(dt)
    integrator.setFluidScheme(scheme)
    integrator.setExchangeTolerance(tolerance)
    integrator.setDeterministicTransforms(True)
    integrator.setRandomNumberSeed(11)
    return integrator


def partTolerance(rows, scene, start, probe, coupled, samples):
    for tolerance in TOLERANCES:
        r = temperatures(scene, selm(scene, 0.5, tolerance=tolerance), start, probe, coupled, samples, 4, 200, kinetic=True)
        rows.append(dict(part='tolerance', setting='crank-nicolson + midpoint, dt 0.5 ps', x=tolerance, quantity='iterations',
                         value=r['iterations'], note='ms per step %.3g' % (1e3 * r['seconds'])))
        rows.append(dict(part='tolerance', setting='crank-nicolson + midpoint, dt 0.5 ps', x=tolerance, quantity='kinetic_temperature_error',
                         value=r['kin'], se=r['kin_se']))
        rows.append(dict(part='tolerance', setting='crank-nicolson + midpoint, dt 0.5 ps', x=tolerance,
                         quantity='configurational_temperature_error', value=r['conf'], se=r['conf_se']))
        print('tolerance %g: %.2f iterations, kinetic %+.4f +- %.4f, configurational %+.4f +- %.4f, %.3g ms/step'
              % (tolerance, r['iterations'], r['kin'], r['kin_se'], r['conf'], r['conf_se'], 1e3 * r['seconds']), flush=True)


def overdampedRate(scene, start, probe, coupled):
    integrator = selm(scene, 0.01, 'steady-stokes')
    integrator.setTemperature(0)
    context = pilot.makeContext(scene.system, integrator, start, 'CPU', {'Threads': '1'})
    vector = np.random.default_rng(1).standard_normal(start.shape)
    rate = 0.0
    for _ in range(40):
        vector /= np.linalg.norm(vector)
        moved = integrator.computeSteadyVelocities(-probe.hessianProduct(start, vector, coupled))
        rate = float(np.linalg.norm(moved))
        vector = -moved
    del context
    return rate


def partSteps(rows, scene, start, probe, coupled, samples):
    omega, _ = scenes.fastestFrequency(probe, start, np.full(len(start), scene.params.trimer.beadMass), coupled)
    rate = overdampedRate(scene, start, probe, coupled)
    for dt in STEPS:
        stride = max(1, int(round(2 / dt)))
        for name, integrator in (('LangevinMiddleIntegrator', mm.LangevinMiddleIntegrator(298.15, 0.593, dt)),
                                 ('SELM crank-nicolson + midpoint', selm(scene, dt))):
            integrator.setRandomNumberSeed(13)
            r = temperatures(scene, integrator, start, probe, coupled, samples, stride, int(round(100 / dt)))
            rows.append(dict(part='steps', setting=name, x=omega * dt, quantity='configurational_temperature_error',
                             value=r['conf'], se=r['conf_se'], note='dt %g ps, omega_max %.4g /ps' % (dt, omega)))
            print('steps %s omega dt %.3g: %+.4f +- %.4f' % (name, omega * dt, r['conf'], r['conf_se']), flush=True)
    for dt in STEADY_STEPS:
        r = temperatures(scene, selm(scene, dt, 'steady-stokes'), start, probe, coupled, samples, max(1, int(round(2 / dt))),
                         int(round(100 / dt)))
        rows.append(dict(part='steps', setting='SELM steady-stokes', x=rate * dt, quantity='configurational_temperature_error',
                         value=r['conf'], se=r['conf_se'], note='dt %g ps, lambda_max(M H) %.4g /ps; the rule lambda dt/2 = %.3g'
                                                                % (dt, rate, rate * dt / 2)))
        print('steps steady-stokes lambda dt %.3g: %+.4f +- %.4f (lambda dt/2 = %.3g)' % (rate * dt, r['conf'], r['conf_se'], rate * dt / 2),
              flush=True)


def partShells(rows):
    """delta/h = c0 + c1 h/R by least squares over the sphere's three spacings (level 4 at h = 1 and 0.75, level 5 at
    0.5, as examples/convergence_h.py computes a_T), and the gap factor from the slit: the smallest c with
    (delta(1) - delta(0.5)) (1/R + c/g) at least the measured change of M_par and M_perp from h = 1 to 0.5."""
    table = [r for r in csv.DictReader(open(os.path.join(RESULTS, 'convergence_h.csv'))) if r['part'] == 'sphere']
    faxen = {(float(r['h']), int(r['level'])): float(r['a_T_faxen']) for r in table}
    # As examples/convergence_h.py: the box's continuum bias, from fig05's extrapolated h = 1 radius.
    fig05 = {float(r['p']): r for r in csv.DictReader(open(os.path.join(RESULTS, '..', 'fig05_ellipsoid_mobility',
                                                                         'fig05_ellipsoid_mobility.csv')))}[1.0]
    unbounded = (float(fig05['M_axial']) + float(fig05['M_transverse_y']) + float(fig05['M_transverse_z'])) / 3
    bias = faxen[(1.0, 4)] - hd.stokesRadius(unbounded, MU)
    points = [(1.0, 4), (0.75, 4), (0.5, 5)]
    h = np.array([p[0] for p in points])
    delta = np.array([faxen[p] - bias - 5.0 for p in points])
    c1, c0 = np.polyfit(h / 5.0, delta / h, 1)
    rows.append(dict(part='shells', setting='sphere r = 5 nm', x='', quantity='blur_c0', value=float(c0),
                     note='delta/h at h = 1, 0.75, 0.5: %s' % ', '.join('%.4f' % v for v in delta / h)))
    rows.append(dict(part='shells', setting='sphere r = 5 nm', x='', quantity='blur_c1', value=float(c1)))
    slit = list(csv.DictReader(open(os.path.join(RESULTS, 'convergence_slit.csv'))))
    byKey = {(float(r['h']), int(r['level']), float(r['l'])): r for r in slit}
    blur = lambda hh: hh * (c0 + c1 * hh / 5.0)  # noqa: E731
    factor = 0.0
    for l in (7.0, 10.0, 15.0):
        gap = l - 5.0
        for key in ('M_par', 'M_perp'):
            coarse, fine = float(byKey[(1.0, 4, l)][key]), float(byKey[(0.5, 5, l)][key])
            change = abs(coarse / fine - 1)
            needed = (change / (blur(1.0) - blur(0.5)) - 1 / 5.0) * gap
            factor = max(factor, needed)
            rows.append(dict(part='shells', setting='slit l = %g nm' % l, x=gap, quantity='%s_change_h1_to_h0.5' % key, value=change,
                             note='the gap factor it needs: %.3f' % needed))
    rows.append(dict(part='shells', setting='slit', x='', quantity='gap_factor', value=float(factor)))
    print('shells: delta/h = %.4f + %.4f h/R; gap factor %.3f' % (c0, c1, factor), flush=True)


def writeTables(rows, output):
    keys = ['part', 'setting', 'x', 'quantity', 'value', 'se', 'note']
    with open(os.path.join(output, 'advisor_rules.csv'), 'w', newline='') as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        for r in rows:
            writer.writerow({k: r.get(k, '') for k in keys})
    with open(os.path.join(output, 'advisor_rules.md'), 'w') as f:
        f.write('# The settings advisor\'s measurements\n\nWritten by `bench/advisor_rules.py` (its docstring says what each part '
                'measures); `openmmselm._adviserules` holds the constants taken from them. The host\'s load average when written: '
                '%.1f, %.1f, %.1f (the forcing part times its two forcings in turns, block by block).\n' % os.getloadavg())
        for part in ('kernels', 'walls', 'pairs', 'forcing', 'tolerance', 'steps', 'shells'):
            chosen = [r for r in rows if r['part'] == part]
            if not chosen:
                continue
            f.write('\n## %s\n\n| setting | x | quantity | value | note |\n|---|---|---|---|---|\n' % part)
            for r in chosen:
                value = '%.4g' % r['value'] + (' +- %.2g' % r['se'] if r.get('se', '') != '' else '')
                x = '%.4g' % r['x'] if isinstance(r['x'], float) else str(r['x'])
                f.write('| %s | %s | %s | %s | %s |\n' % (r['setting'], x, r['quantity'], value, r.get('note', '')))


def readRows(path):
    rows = []
    for r in csv.DictReader(open(path)):
        for key in ('x', 'value', 'se'):
            try:
                r[key] = float(r[key])
            except ValueError:
                pass
        rows.append(r)
    return rows


def plot(rows, path):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5))
    ax = axes[0]
    for kernel in ('peskin3', 'peskin6'):
        chosen = [r for r in rows if r['part'] == 'walls' and r['setting'] == kernel]
        ax.plot([r['x'] for r in chosen], [r['value'] for r in chosen], 'o-', label='%s against peskin4, at a wall' % kernel)
        chosen = [r for r in rows if r['part'] == 'pairs' and r['setting'] == kernel]
        ax.plot([r['x'] for r in chosen], [r['value'] for r in chosen], 's--', label='%s against peskin4, a pair' % kernel)
    if any(r['part'] in ('walls', 'pairs') for r in rows):
        ax.set_xscale('log')
        ax.set_yscale('log')
    ax.set_xlabel('l/a (wall) or r/a (pair)')
    ax.set_ylabel('largest relative difference of the mobility')
    ax.legend(fontsize=8)
    ax.set_title('a kernel swap at the same radius')
    ax = axes[1]
    for setting, marker in (('LangevinMiddleIntegrator', 'o'), ('SELM crank-nicolson + midpoint', 's'), ('SELM steady-stokes', '^')):
        chosen = [r for r in rows if r['part'] == 'steps' and r['setting'] == setting]
        ax.errorbar([r['x'] for r in chosen], [r['value'] for r in chosen], yerr=[2 * r['se'] for r in chosen], fmt=marker + '-',
                    capsize=3, label=setting + (' (x: lambda_max dt)' if 'steady' in setting else ' (x: omega_max dt)'))
    ax.axhline(0, color='k', lw=0.8)
    ax.set_xlabel('omega_max dt, or lambda_max(M H) dt')
    ax.set_ylabel('configurational temperature / T - 1 (bars: 2 SE)')
    ax.legend(fontsize=8)
    ax.set_title('the step: quick dense rod scene')
    ax = axes[2]
    for forcing in ('spectral', 'stochastic-stress'):
        chosen = [r for r in rows if r['part'] == 'forcing' and r['setting'] == forcing]
        ax.plot([r['x'] for r in chosen], [r['value'] for r in chosen], 'o-', label=forcing)
    if any(r['part'] == 'forcing' for r in rows):
        ax.set_xscale('log')
        ax.set_yscale('log')
    ax.set_xlabel('grid cells')
    ax.set_ylabel('ms per fluid-only step (one thread)')
    ax.legend(fontsize=8)
    ax.set_title('thermal forcing by grid size')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


PARTS = ('kernels', 'walls', 'pairs', 'forcing', 'tolerance', 'steps', 'shells')


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--output', default='bench/results')
    parser.add_argument('--part', choices=PARTS, action='append', help='parts to measure (default all); the others are kept')
    parser.add_argument('--samples', type=int, default=1000, help='configurational temperature samples per setting (tolerance, steps)')
    parser.add_argument('--plot-only', dest='plotOnly', action='store_true')
    args = parser.parse_args(argv)
    os.makedirs(args.output, exist_ok=True)
    path = os.path.join(args.output, 'advisor_rules.csv')
    old = readRows(path) if os.path.exists(path) else []
    if args.plotOnly:
        plot(old, os.path.join(args.output, 'advisor_rules.png'))
        return 0
    parts = args.part or list(PARTS)
    rows = []
    if 'kernels' in parts:
        partKernels(rows)
    radii = kernelRadii(rows) or kernelRadii(old)
    if 'walls' in parts:
        partWalls(rows, radii)
    if 'pairs' in parts:
        partPairs(rows, radii)
    if 'forcing' in parts:
        partForcing(rows)
    if 'tolerance' in parts or 'steps' in parts:
        scene = rodScene()
        start = equilibrated(scene)
        probe = scenes.ForceProbe(scene.system)
        coupled = np.arange(scene.system.getNumParticles())
        if 'tolerance' in parts:
            partTolerance(rows, scene, start, probe, coupled, args.samples // 2)
        if 'steps' in parts:
            partSteps(rows, scene, start, probe, coupled, args.samples)
    if 'shells' in parts:
        partShells(rows)
    kept = [r for r in old if r['part'] not in parts]
    rows = sorted(kept + rows, key=lambda r: PARTS.index(r['part']))
    writeTables(rows, args.output)
    plot(rows, os.path.join(args.output, 'advisor_rules.png'))
    print('wrote', os.path.join(args.output, 'advisor_rules.{csv,md,png}'))
    return 0


if __name__ == '__main__':
    sys.exit(main())
