"""The Sec. 5.5 trimer suspension sheared between moving walls (setWallVelocities): its effective viscosity from
the wall shear stress (getWallShearStress) against the fluid's, at the dilute and the dense density, with
standard errors, and the velocity profile.

The scene is Sec. 5.5's (openmmselm.paper.rods: trimers of three 19 200 Da beads, WCA between rods and against the
walls, water at 298 K, dt = 0.1 ps, default schemes) without the driving field; the walls move at -U/2 and +U/2
along x, a shear rate U/H (0.03/ps in both sizes). The fluid alone has the stress mu U/H on each wall (in the mean, and exactly at kT = 0);
the rods add theirs. The effective viscosity is eta = <(tau_lower - tau_upper)/2> H/U over the production steps,
its standard error from batch means; the same run with no rods shows the estimator's noise about mu. Fluid and
beads start on the Couette line, the rods from their random placement (their alignment by the shear, over the
rotational diffusion time of 1e4 ps, is still forming in both sizes' runs: 100 ps quick, 1 ns full; the figure
shows eta over ten blocks of the run, and the table over its second half). The
stresses' sum has mean 0 (no body force, and the walls' WCA pushes along z only). The profile is the fluid's mean
velocity by level and the beads' step-averaged velocity by 1 nm slab.

    PYTHONPATH=build/python /usr/bin/python3 examples/sheared_suspension.py --platform CPU --output out/shear   # 60 x 30 x 20 nm, ~12 min
    PYTHONPATH=build/python /usr/bin/python3 examples/sheared_suspension.py --quick --output out/shear          # 24 x 24 x 12 nm, seconds
    python3 -m openmmselm.sweep examples/sweeps/sheared_suspension_quick.toml                                 # the same as a sweep

Writes sheared_suspension.png, .csv (a row per density) and _profile.csv (a row per level); prints the table and the
run time.
"""
import dataclasses

import numpy as np
import openmm as mm

from openmmselm.paper import rods
from openmmselm.physics.mobility import batchMean

from figure_common import ExampleOutput, optionParser, plt

DENSITIES = ('fluid', 'dilute', 'dense')
FULL = dict(gridSize=(60, 30, 20), trimers={'fluid': 0, 'dilute': 100, 'dense': 1050}, wallSpeed=0.6, equilibrate=1000, steps=10000,
            profileInterval=50)
# The quick size of rods_channel.py: the two number densities in a 24 x 24 x 12 nm channel (dilute doubled, so that 40 rods are there).
QUICK = dict(gridSize=(24, 24, 12), trimers={'fluid': 0, 'dilute': 40, 'dense': 200}, wallSpeed=0.36, equilibrate=200, steps=1000,
             profileInterval=20)


def sceneParameters(density, gridSize, trimers):
    base = rods.denseParameters() if density == 'dense' else rods.diluteParameters()
    return dataclasses.replace(base, gridSize=tuple(gridSize), numTrimers=trimers, fieldForce=0.0)


def buildScene(params):
    """The System, positions and velocities of the rods (a fixed particle alone when there are none), and the integrator."""
    if params.numTrimers == 0:
        system = mm.System()
        system.setDefaultPeriodicBoxVectors(*params.boxVectors)
        system.addParticle(0.0)  # fixed: neither coupled nor moved
        positions, velocities = np.array([[1.0, 1.0, params.channelSize[2] / 2]]), np.zeros((1, 3))
    else:
        system, trimers, positions = rods.buildRodSystem(params)
        velocities = rods.maxwellVelocities(params, len(positions))
    return system, positions, velocities, rods.buildSELMIntegrator(params)


def shearPoint(density, gridSize, trimers, wallSpeed, equilibrate, steps, profileInterval, platform='Reference', seed=None):
    """One scan point (openmmselm.sweep): the sheared scene's wall stresses over the production steps, the effective
    viscosity with its standard error, and the mean profiles."""
    params = sceneParameters(density, gridSize, trimers)
    system, positions, velocities, integrator = buildScene(params)
    if seed is not None:
        integrator.setRandomNumberSeed(seed)
    integrator.setWallVelocities((-wallSpeed / 2, 0, 0), (wallSpeed / 2, 0, 0))
    properties = {'Threads': '1'} if platform == 'CPU' else {}
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform), properties)
    nz, h = params.gridSize[2], params.gridSpacing
    H, mu = nz * h, params.fluidViscosity
    # Fluid and beads start on the Couette line (plus their thermal velocities): the beads' excess mass (2.8 times the
    # fluid's, dense) would otherwise take (1 + M_beads/M_fluid) H^2/(pi^2 nu) to spin up, the walls paying for it.
    velocities = velocities + np.outer(wallSpeed * (positions[:, 2] / H - 0.5), [1.0, 0.0, 0.0])
    context.setPositions(positions)
    context.setVelocities(velocities)
    u, v, w = integrator.getFluidVelocity()
    integrator.setFluidVelocity(u + wallSpeed * ((np.arange(nz) + 0.5) * h / H - 0.5), v, w)
    integrator.step(equilibrate)
    bins = np.arange(nz + 1) * h
    shear, total = [], []
    fluidProfile, beadSums, beadCounts = np.zeros(nz), np.zeros(nz), np.zeros(nz)
    profiles = 0
    for n in range(steps):
        if steps >= 5000 and n % (steps // 10) == 0:
            print('  %s: step %d of %d' % (density, n, steps), flush=True)
        integrator.step(1)
        tau = integrator.getWallShearStress()
        shear.append(0.5 * (tau[0, 0] - tau[1, 0]))
        total.append(tau[0, 0] + tau[1, 0])
        if (n + 1) % profileInterval == 0:
            profiles += 1
            fluidProfile += np.asarray(integrator.getFluidVelocity()[0]).mean(axis=(0, 1))
            if params.numTrimers:
                z = context.getState(getPositions=True).getPositions(asNumpy=True)._value[:, 2]
                vx = integrator.getStepAveragedVelocities()[:, 0]
                index = np.clip(np.digitize(z, bins) - 1, 0, nz - 1)
                beadSums += np.bincount(index, weights=vx, minlength=nz)
                beadCounts += np.bincount(index, minlength=nz)
    stress, balance = batchMean(np.array(shear)), batchMean(np.array(total))
    viscosity = stress.value * H / (wallSpeed * mu)
    # The rods' stress relaxes from their random placement: the viscosity over ten successive blocks and over the
    # second half alone show how far the production steps are from it.
    blocks = np.array(shear[:steps - steps % 10]).reshape(10, -1).mean(axis=1) * H / (wallSpeed * mu)
    late = batchMean(np.array(shear[steps // 2:]))
    with np.errstate(invalid='ignore'):
        beads = beadSums / beadCounts
    return dict(density=density, trimers=params.numTrimers, volume_fraction_beads=3 * params.numTrimers * np.pi / 6 / np.prod(params.channelSize),
                shear_rate=wallSpeed / H, stress=stress.value, stress_se=stress.standardError, eta_over_mu=viscosity,
                eta_over_mu_se=stress.standardError * H / (wallSpeed * mu), eta_over_mu_second_half=late.value * H / (wallSpeed * mu),
                eta_over_mu_second_half_se=late.standardError * H / (wallSpeed * mu), stress_sum=balance.value, stress_sum_se=balance.standardError,
                steps=steps, block_ps=steps // 10 * params.trimer.stepSize, eta_blocks=[float(b) for b in blocks], levels=list((np.arange(nz) + 0.5) * h), fluid_profile=list(fluidProfile / profiles),
                bead_profile=[float(b) for b in beads], bead_counts=[float(c) / profiles for c in beadCounts])


def report(output, points, wallSpeed, gridSize):
    """Table, CSV and PNG from the scan points {density: shearPoint}."""
    rows = []
    print('\nSheared suspension: %s nm channel, walls at -+%.3g nm/ps, shear rate %.4g /ps'
          % (' x '.join(str(n) for n in gridSize), wallSpeed / 2, points[DENSITIES[0]]['shear_rate']))
    print('%8s %7s | %10s %9s | %8s %8s %6s | %13s | %10s %9s' % ('density', 'trimers', 'stress', 'SE', 'eta/mu', 'SE', 'z(1)', '2nd half', 'sum', 'SE'))
    for density in DENSITIES:
        p = points[density]
        z = (p['eta_over_mu'] - 1) / p['eta_over_mu_se']
        print('%8s %7d | %10.5f %9.2e | %8.4f %8.4f %6.1f | %6.4f %6.4f | %10.2e %9.2e' % (
            density, p['trimers'], p['stress'], p['stress_se'], p['eta_over_mu'], p['eta_over_mu_se'], z, p['eta_over_mu_second_half'],
            p['eta_over_mu_second_half_se'], p['stress_sum'], p['stress_sum_se']))
        rows.append({k: v for k, v in p.items() if not isinstance(v, list)} | dict(z_eta_vs_mu=z))
    csvPath = output.writeCsv('sheared_suspension.csv', rows)
    levels = points[DENSITIES[0]]['levels']
    profile = [dict(z=z, **{'%s_%s' % (what, d): points[d][what + '_profile'][k] for d in DENSITIES for what in ('fluid', 'bead')})
               for k, z in enumerate(levels)]
    output.writeCsv('sheared_suspension_profile.csv', profile)
    plot(points, wallSpeed, output)
    print('\nwrote %s, sheared_suspension_profile.csv and sheared_suspension.png' % csvPath)
    return rows


def plot(points, wallSpeed, output):
    fig, (left, right, blocks) = plt.subplots(1, 3, figsize=(15, 4.2))
    fluid = points['fluid']
    H = fluid['levels'][-1] + fluid['levels'][0]

    def line(z):
        return wallSpeed * (np.asarray(z) / H - 0.5)
    left.axvline(0, color='k', lw=0.8)
    for density, colour in zip(DENSITIES, ('k', 'C0', 'C3')):
        p = points[density]
        left.plot(np.array(p['fluid_profile']) - line(p['levels']), p['levels'], '-', color=colour, label='fluid, %s' % density)
        if p['trimers']:
            # The slabs the wall's WCA leaves nearly empty (under one bead on average) are left out.
            kept = np.array(p['bead_counts']) >= 1
            left.plot((np.array(p['bead_profile']) - line(p['levels']))[kept], np.array(p['levels'])[kept], 'o', color=colour, ms=3,
                      label='beads, %s' % density)
    left.set_xlabel('mean velocity along x less the walls\' line U (z/H - 1/2) (nm/ps)')
    left.set_ylabel('height z (nm)')
    left.legend(fontsize=7)
    left.set_title('velocity profile (walls at -+%.3g nm/ps)' % (wallSpeed / 2))
    x = np.arange(len(DENSITIES))
    right.errorbar(x, [points[d]['eta_over_mu'] for d in DENSITIES], yerr=[points[d]['eta_over_mu_se'] for d in DENSITIES], fmt='o', capsize=4)
    right.axhline(1, color='k', lw=0.8)
    right.set_xticks(x)
    right.set_xticklabels(['%s\n(%d rods)' % (d, points[d]['trimers']) for d in DENSITIES])
    right.set_ylabel('effective viscosity / mu (wall stress)')
    right.set_title('shear rate %.3g /ps' % fluid['shear_rate'])
    for density, colour in zip(DENSITIES, ('k', 'C0', 'C3')):
        p = points[density]
        t = (np.arange(len(p['eta_blocks'])) + 0.5) * p['block_ps']
        blocks.plot(t, p['eta_blocks'], 'o-', color=colour, ms=3, label=density)
    blocks.axhline(1, color='k', lw=0.8)
    blocks.set_xlabel('production time (ps)')
    blocks.set_ylabel('eta / mu over blocks of %g ps' % fluid['block_ps'])
    blocks.legend(fontsize=7)
    blocks.set_title('the viscosity over the run')
    output.savePlot(fig, 'sheared_suspension.png')


def options():
    parser = optionParser(__doc__, 'sheared_suspension_output', '24 x 24 x 12 nm channel, 40 and 200 rods, 1000 steps')
    args = parser.parse_args()
    args.protocol = QUICK if args.quick else FULL
    return args


def main():
    args = options()
    p = args.protocol
    output = ExampleOutput(args.output)
    points = {}
    for density in DENSITIES:
        points[density] = shearPoint(density, p['gridSize'], p['trimers'][density], p['wallSpeed'], p['equilibrate'], p['steps'], p['profileInterval'],
                                     args.platform)
        print('%s: eta/mu = %.4f +- %.4f  [%.0f s]' % (density, points[density]['eta_over_mu'], points[density]['eta_over_mu_se'], output.seconds()),
              flush=True)
    report(output, points, p['wallSpeed'], p['gridSize'])
    print('run time %.0f s' % output.seconds())


def sweepReport(table, output, wallSpeed, gridSize):
    """The figure from a sweep's table (examples/sweeps/sheared_suspension_*.toml): one row per density."""
    points = {row['density']: row['result'] for row in table if row['status'] == 'done'}
    report(ExampleOutput(output), points, wallSpeed, gridSize)


if __name__ == '__main__':
    main()
