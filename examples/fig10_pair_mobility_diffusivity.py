"""The paper's Fig. 10 (Sec. 5.4): pair mobility M11, M12 and pair diffusivity D11, D12 of two trimers against
their separation, at z = 2 nm and z = 10 nm from a wall, with the Stokes-Einstein check D = 2 kT M.

The trimers are Table 2's (water reading of docs/paper-notes.md: three beads 1 nm apart, drag
6 pi mu (5 nm), m = 19 200 Da, dt = 0.1 ps, T = 298.15 K), lying side by side along y, their centres
separated by s along x, at height z0 above the wall z = 0 of a channel 20 nm wide (Table 2; walls z = 0, 20).
The paper's conventions: M_ab is the mean velocity of trimer a's beads per unit force split over trimer b's
(Eq. 65; openmmselm.physics.mobility.centroidMobility), D = <dX dX^T>/dt over dt = 50 steps (Eq. 66), and
Stokes-Einstein reads D = 2 kT M (Eq. 64). Components are along the line of centres (xx), along the trimers
(yy) and normal to the wall (zz).

Deterministic part: the direct steady probe in Table 2's 60 x 60 x 20 nm box; the periodic images' exact
excess (a uniform mean flow, hydrodynamics.lateralPeriodicCorrection, the same for M11 and M12) is removed
from the xx and yy components, so the curves are those of the unbounded slit.

Stochastic part: default schemes (Crank-Nicolson fluid, midpoint exchange), in a smaller box (default
32 x 32 x 20 nm, for speed) with its own probe; weak harmonic tethers hold each trimer's centroid near its
place (k = 5 kJ/mol/nm^2 along the wall, 10 across; their effect on dX over dt, k M dt, is below 1e-3) and a
soft bead wall at z < 0.5 nm guards the channel (the lowest bead height is printed). The trimers rotate
freely; 2 kT M is averaged along the trajectory (the probe at the start of every interval), and so is the
step response chi (12 configurations of the run, each by a +-load pair of temperature-0 runs from it).
Standard errors are batch means over time (20 batches).

What to expect: the fluid is water, with viscous time a^2/nu of a few ps and the
channel's H^2/(pi^2 nu) = 40 ps, so at dt = 5 ps the steady Stokes flow has not formed and D is well below
2 kT M. The fluctuation-dissipation theorem gives the finite-lag relation exactly: <dX_a dX_b>(t) = 2 kT
chi_ab(t), chi the mean displacement at time t per unit force switched on at 0 (openmmselm.physics.mobility.stepResponse);
that generalised Stokes-Einstein relation, 2 kT chi(dt)/dt, is the prediction the measured D must meet, and
2 kT M is its limit for dt >> 40 ps. --scheme steady-stokes runs quasi-steady Brownian dynamics instead,
where chi(dt)/dt = M up to the trimer's internal relaxation.

    PYTHONPATH=build/python /usr/bin/python3 examples/fig10_pair_mobility_diffusivity.py --output out/fig10          # ~15 min
    PYTHONPATH=build/python /usr/bin/python3 examples/fig10_pair_mobility_diffusivity.py --quick --output out/fig10  # seconds

Writes fig10_pair_mobility.csv (deterministic curves), fig10_pair_diffusivity.csv (stochastic runs) and
fig10_pair_mobility_diffusivity.png; prints the numbers and the run time.
"""
import argparse
import time

import numpy as np
import openmm as mm
import openmm.unit as unit

from openmmselm.physics import hydrodynamics as hd
from openmmselm.physics.mobility import SteadyProbe, batchMean, centroidMobility, stepResponse
from openmmselm.physics.constants import BOLTZMANN
from openmmselm.physics.models import WATER_VISCOSITY, TrimerParameters, addTrimers, channelSystem, waterIntegrator

from figure_common import ExampleOutput, optionParser, plt

MU = WATER_VISCOSITY
WIDTH = 20
PARAMS = TrimerParameters()
KT = BOLTZMANN * PARAMS.temperature
LAG = 50                      # Table 2: dt = 50 steps
STRIDE = 10                   # frames every 10 steps; intervals start at every frame (overlapping windows)
AXES = 'xyz'


def options():
    parser = optionParser(__doc__, 'fig10_output', 'a 24 x 24 x 20 box, one stochastic run of 2000 steps')
    parser.add_argument('--heights', type=float, nargs='+', help='trimer heights z0 (nm); default 2 10 (--quick: 10)')
    parser.add_argument('--separations', type=float, nargs='+', help='separations of the stochastic runs (nm)')
    parser.add_argument('--steps', type=int, help='steps per stochastic run (default 24000)')
    parser.add_argument('--box', type=int, help='x and y cells of the stochastic runs (default 32)')
    parser.add_argument('--scheme', default='crank-nicolson', help='fluid scheme of the stochastic runs')
    parser.add_argument('--seed', type=int, default=2018)
    args = parser.parse_args()
    if args.quick:
        args.deterministic_box = 24
        args.curve = [3.0, 5.0, 8.0]
        args.separations = args.separations or [4.0]
        args.heights = args.heights or [10.0]
        args.steps = args.steps or 2000
        args.box = args.box or 24
    else:
        args.deterministic_box = 60
        args.curve = [2.5, 3.0, 3.5, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0, 15.0, 20.0]
    args.heights = args.heights or [2.0, 10.0]
    args.separations = args.separations or [3.0, 5.0, 8.0]
    args.steps = args.steps or 24000
    args.box = args.box or 32
    return args


def pairSystem(box, z0, separation, tethered=False):
    """Two trimers along y at (L/2 -+ s/2, L/2, z0) in a box x box x 20 channel; optionally tethered."""
    system = channelSystem((box, box, WIDTH))
    centres = np.array([[box / 2 - separation / 2, box / 2, z0], [box / 2 + separation / 2, box / 2, z0]])
    trimers = addTrimers(system, centres, [(0, 1, 0), (0, 1, 0)])
    if tethered:
        # Weak centroid tethers: they hold the configuration over the run, and change dX over dt by k M dt < 1e-3.
        tether = mm.CustomCentroidBondForce(1, '0.5*kxy*((x1-x0)^2+(y1-y0)^2) + 0.5*kz*(z1-z0)^2')
        tether.addGlobalParameter('kxy', 5.0)
        tether.addGlobalParameter('kz', 10.0)
        for name in ('x0', 'y0', 'z0'):
            tether.addPerBondParameter(name)
        for n, beads in enumerate(trimers.indices):
            tether.addGroup([int(i) for i in beads])
            tether.addBond([n], [float(c) for c in centres[n]])
        system.addForce(tether)
        # A soft floor for the beads: only a guard (the integrator refuses particles outside 0 < z < H).
        floor = mm.CustomExternalForce('kw*step(zw - z)*(zw - z)^2')
        floor.addGlobalParameter('kw', 1000.0)
        floor.addGlobalParameter('zw', 0.5)
        for i in trimers.indices.ravel():
            floor.addParticle(int(i), [])
        system.addForce(floor)
    return system, trimers


def pairMobility(probe, trimers):
    """(M11, M12) as 3x3 blocks: self (trimer 1 on itself, averaged with trimer 2 on itself) and pair."""
    m = centroidMobility(probe, [trimers.indices[0], trimers.indices[1]])
    return (m[:3, :3] + m[3:, 3:]) / 2, (m[:3, 3:] + m[3:, :3]) / 2


def curvePoint(z0, separation, box, scheme='crank-nicolson', platform='Reference'):
    """One scan point (openmmselm.sweep): M11, M12 at height z0 and separation s in the deterministic box (cells),
    lateral images removed."""
    excess = hd.lateralPeriodicCorrection(z0, WIDTH, box, MU)
    system, trimers = pairSystem(box, z0, separation)
    integrator = waterIntegrator((box, box, WIDTH), PARAMS.stepSize, PARAMS.drag, 0)
    integrator.setFluidScheme(scheme)      # 'steady-stokes' has no slip: its M lacks the F/drag term
    probe = SteadyProbe(system, trimers.positions.reshape(-1, 3), integrator, platform)
    M11, M12 = pairMobility(probe, trimers)
    row = dict(z0=z0, separation=separation, box=box, lateral_excess=excess)
    for k, axis in enumerate(AXES):
        correction = excess if axis != 'z' else 0.0
        row['M11_' + axis * 2] = M11[k, k] - correction
        row['M12_' + axis * 2] = M12[k, k] - correction
    return row


def deterministicCurves(args):
    """M11, M12 against s at each height in the deterministic box, lateral images removed."""
    return [curvePoint(z0, s, args.deterministic_box, args.scheme, args.platform) for z0 in args.heights for s in args.curve]


def inertialResponse(system, positions, trimers, integrator, platform):
    """chi_ab(dt) at the given positions (mean displacement of trimer a after LAG steps per unit force on trimer 1,
    per axis), shape (2, 3): a = 1 (self) and a = 2 (pair)."""
    chi = np.empty((2, 3))
    for k, direction in enumerate(np.eye(3)):
        response = stepResponse(system, positions, [trimers.indices[0], trimers.indices[1]], integrator, direction, LAG,
                                platform=platform)
        chi[:, k] = response[LAG - 1, :, k]
    return chi


def stochasticRun(z0, separation, args, seed, chiSamples=12):
    """One tethered pair: D11, D12 (paper convention) with SEs, and along the run 2 kT <M> (the probe at the start
    of every interval) and 2 kT <chi(dt)>/dt (the step response from chiSamples configurations of the run)."""
    box = args.box
    system, trimers = pairSystem(box, z0, separation, tethered=True)
    integrator = waterIntegrator((box, box, WIDTH), PARAMS.stepSize, PARAMS.drag, PARAMS.temperature)
    integrator.setFluidScheme(args.scheme)
    integrator.setRandomNumberSeed(seed)
    deltaT = LAG * PARAMS.stepSize

    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(args.platform))
    context.setPositions(trimers.positions.reshape(-1, 3))
    context.setVelocitiesToTemperature(PARAMS.temperature, seed)
    probe = SteadyProbe.ofContext(context, integrator)
    integrator.step(1000)                 # the fluid starts in equilibrium; let the trimers' velocities settle too
    frames, selfMobility, pairMobilityAlong, chis, lowest = [], [], [], [], np.inf
    chiEvery = max(LAG, (args.steps // chiSamples) // LAG * LAG)
    start = time.time()
    for step in range(0, args.steps, STRIDE):
        if step % LAG == 0:
            M11, M12 = pairMobility(probe, trimers)
            selfMobility.append(np.diag(M11))
            pairMobilityAlong.append(np.diag(M12))
        if step % chiEvery == 0:
            chis.append(inertialResponse(system, probe.positions, trimers, integrator, args.platform))
        integrator.step(STRIDE)
        x = context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        frames.append([x[trimers.indices[0]].mean(axis=0), x[trimers.indices[1]].mean(axis=0)])
        lowest = min(lowest, x[:, 2].min())
    seconds = time.time() - start
    frames = np.array(frames)
    lag = LAG // STRIDE
    d = frames[lag:] - frames[:-lag]                      # (intervals, 2 trimers, 3)
    selfSamples = (d[:, 0] ** 2 + d[:, 1] ** 2) / (2 * deltaT)
    pairSamples = d[:, 0] * d[:, 1] / deltaT
    D11, D12 = batchMean(selfSamples, 20), batchMean(pairSamples, 20)
    meanM11, meanM12 = np.mean(selfMobility, axis=0), np.mean(pairMobilityAlong, axis=0)
    # Paired differences D - 2 kT M, M probed at (or just before) each interval's start: the trimers' slow
    # rotation changes both alike, so the difference's batch-means SE is the honest one for D = 2 kT M.
    probed = np.arange(len(d)) * STRIDE // LAG
    excess11 = batchMean(selfSamples - 2 * KT * np.asarray(selfMobility)[probed], 20)
    excess12 = batchMean(pairSamples - 2 * KT * np.asarray(pairMobilityAlong)[probed], 20)
    chi = np.mean(chis, axis=0)
    return dict(D11=D11, D12=D12, twoKTM11=2 * KT * meanM11, twoKTM12=2 * KT * meanM12,
                twoKTchi11=2 * KT * chi[0] / deltaT, twoKTchi12=2 * KT * chi[1] / deltaT,
                inertialFactor11=chi[0] / (deltaT * meanM11), inertialFactor12=chi[1] / (deltaT * meanM12),
                excess11=excess11, excess12=excess12,
                seconds=seconds, lowestBead=lowest, intervals=len(d), chiSamples=len(chis))


def diffusivityPoint(z0, separation, box, steps, scheme, seed, platform='Reference'):
    """One scan point (openmmselm.sweep): the stochastic run of a tethered pair (stochasticRun) as its CSV row."""
    result = stochasticRun(z0, separation, argparse.Namespace(box=box, steps=steps, scheme=scheme, platform=platform), seed)
    row = dict(z0=z0, separation=separation, box=box, scheme=scheme, steps=steps, seed=seed,
               intervals=result['intervals'], seconds=result['seconds'], lowest_bead_z=result['lowestBead'])
    for k, axis in enumerate(AXES):
        c = axis * 2
        for name in ('11', '12'):
            D = result['D' + name]
            row['D%s_%s' % (name, c)] = D.value[k]
            row['SE_D%s_%s' % (name, c)] = D.standardError[k]
            row['2kTM%s_%s' % (name, c)] = result['twoKTM' + name][k]
            row['2kTchi%s_%s' % (name, c)] = result['twoKTchi' + name][k]
            row['z_vs_chi_D%s_%s' % (name, c)] = (D.value[k] - result['twoKTchi' + name][k]) / D.standardError[k]
            row['D%s_over_2kTM_%s' % (name, c)] = D.value[k] / result['twoKTM' + name][k]
            excess = result['excess' + name]
            row['z_vs_M_D%s_%s' % (name, c)] = excess.value[k] / excess.standardError[k]
            row['inertial_factor%s_%s' % (name, c)] = result['inertialFactor' + name][k]
    return row


def main():
    args = options()
    output = ExampleOutput(args.output)
    curves = deterministicCurves(args)
    print('(%.0f s)' % output.seconds(), flush=True)
    runs = []
    seed = args.seed
    for z0 in args.heights:
        for s in args.separations:
            seed += 1
            runs.append(diffusivityPoint(z0, s, args.box, args.steps, args.scheme, seed, args.platform))
    report(output, curves, runs, args.heights, args.deterministic_box, args.box, args.scheme)
    print('run time %.0f s' % output.seconds())


def sweepReport(table, output, heights, deterministicBox, box, scheme='crank-nicolson'):
    """The figure from a sweep's table (examples/sweeps/fig10_*.toml): rows with what = curve or diffusivity."""
    rows = [row for row in table if row['status'] == 'done']
    report(ExampleOutput(output), [r['result'] for r in rows if r['what'] == 'curve'], [r['result'] for r in rows if r['what'] == 'diffusivity'],
           heights, deterministicBox, box, scheme)


def report(output, curves, runs, heights, deterministicBox, box, scheme):
    """Tables, CSVs and PNG from curvePoint's rows (curves) and diffusivityPoint's (runs)."""
    print('Pair mobility (deterministic, %d x %d x %d nm box, lateral images removed), ps/Da:' % (
        deterministicBox, deterministicBox, WIDTH))
    print('%5s %6s | %10s %10s %10s | %10s %10s %10s' % ('z0', 's', 'M11_xx', 'M11_yy', 'M11_zz', 'M12_xx', 'M12_yy', 'M12_zz'))
    for r in curves:
        print('%5.1f %6.2f | %10.4e %10.4e %10.4e | %10.4e %10.4e %10.4e' % (
            r['z0'], r['separation'], r['M11_xx'], r['M11_yy'], r['M11_zz'], r['M12_xx'], r['M12_yy'], r['M12_zz']))
    output.writeCsv('fig10_pair_mobility.csv', curves)

    for row in runs:
        print('\nz0 = %.0f nm, s = %.1f nm: %d steps of %s in %.0f s (lowest bead z = %.2f nm)' % (
            row['z0'], row['separation'], row['steps'], row['scheme'], row['seconds'], row['lowest_bead_z']))
        print('   %4s  %11s %9s  %10s  %10s %13s  %7s %12s' % ('', 'D (nm^2/ps)', 'SE', '2kT chi/dt', '2kT M',
                                                              '(D-2kTchi)/SE', 'D/2kTM', '(D-2kTM)/SE'))
        for k, axis in enumerate(AXES):
            for name in ('11', '12'):
                c = axis * 2
                print('   D%s_%s  %11.4e %9.2e  %10.4e  %10.4e %+13.2f  %7.3f %+12.2f' % (
                    name, c, row['D%s_%s' % (name, c)], row['SE_D%s_%s' % (name, c)], row['2kTchi%s_%s' % (name, c)],
                    row['2kTM%s_%s' % (name, c)], row['z_vs_chi_D%s_%s' % (name, c)], row['D%s_over_2kTM_%s' % (name, c)],
                    row['z_vs_M_D%s_%s' % (name, c)]))
        print(flush=True)
    output.writeCsv('fig10_pair_diffusivity.csv', runs)
    worst = max((abs(r['z_vs_chi_D%s_%s' % (n, a * 2)]) for r in runs for n in ('11', '12') for a in AXES))
    print('Generalised Stokes-Einstein D = 2 kT chi(dt)/dt: largest deviation %.2f standard errors over %d components' % (
        worst, 6 * len(runs)))
    zM = np.array([r['z_vs_M_D%s_%s' % (n, a * 2)] for r in runs for n in ('11', '12') for a in AXES])
    zChi = np.array([r['z_vs_chi_D%s_%s' % (n, a * 2)] for r in runs for n in ('11', '12') for a in AXES])
    print('  (rms %.2f, mean %+.2f standard errors)' % (np.sqrt(np.mean(zChi ** 2)), zChi.mean()))
    print('Stokes-Einstein with the steady mobility, D/(2kT M) at dt = %g ps: self xx %s; paired (D - 2kT M)/SE: '
          'rms %.2f, mean %+.2f, largest %.2f' % (LAG * PARAMS.stepSize, ', '.join('%.2f' % r['D11_over_2kTM_xx'] for r in runs),
                                                  np.sqrt(np.mean(zM ** 2)), zM.mean(), np.abs(zM).max()))
    plot(curves, runs, argparse.Namespace(heights=heights, deterministic_box=deterministicBox, box=box, scheme=scheme),
         output)
    print('\nwrote fig10_pair_mobility.csv, fig10_pair_diffusivity.csv and fig10_pair_mobility_diffusivity.png in %s' % output.folder)


def plot(curves, runs, args, output):
    fig, axes = plt.subplots(1, len(args.heights), figsize=(5.5 * len(args.heights), 4.3), squeeze=False)
    for ax, z0 in zip(axes[0], args.heights):
        sub = [r for r in curves if r['z0'] == z0]
        s = [r['separation'] for r in sub]
        for name, colour in (('11', 'C0'), ('12', 'C3')):
            ax.plot(s, [r['M%s_xx' % name] * 1e5 for r in sub], '-', color=colour, label='M%s_xx (probe, %d nm box)' % (name, args.deterministic_box))
            ax.plot(s, [r['M%s_zz' % name] * 1e5 for r in sub], ':', color=colour, label='M%s_zz' % name)
            stochastic = [r for r in runs if r['z0'] == z0]
            if stochastic:
                sep = [r['separation'] for r in stochastic]
                ax.errorbar(sep, [r['D%s_xx' % name] / (2 * KT) * 1e5 for r in stochastic],
                            [r['SE_D%s_xx' % name] / (2 * KT) * 1e5 for r in stochastic], fmt='o', color=colour,
                            capsize=3, label='D%s_xx / 2kT (%s, %d nm box)' % (name, args.scheme, args.box))
                ax.plot(sep, [r['2kTchi%s_xx' % name] / (2 * KT) * 1e5 for r in stochastic], 'x', color=colour, ms=8,
                        label='chi%s_xx(dt)/dt' % name)
                ax.plot(sep, [r['2kTM%s_xx' % name] / (2 * KT) * 1e5 for r in stochastic], 's', color=colour, mfc='none',
                        label='M%s_xx (%d nm box)' % (name, args.box))
        ax.set_xlabel('separation s (nm)')
        ax.set_ylabel('mobility (1e-5 ps/Da)')
        ax.set_title('trimers at z0 = %g nm (wall z = 0, channel %d nm)' % (z0, WIDTH))
        ax.legend(fontsize=6)
    output.savePlot(fig, 'fig10_pair_mobility_diffusivity.png')


if __name__ == '__main__':
    main()
