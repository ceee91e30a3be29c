"""The paper's Fig. 5 (Sec. 5.1): translational and rotational mobility of prolate ellipsoid shells in an
unbounded fluid against Perrin (Eq. 60) and Chwang-Wu (Eq. 61), aspect ratios p = c/a from 0.3 to 1.

The particle is Table 1's shell (water reading of docs/paper-notes.md: rho = mu = 602.2 in Da/nm^3 and
Da/(nm ps), node drag 6 pi mu (5 nm), h = 1 nm): a level-4 icosphere scaled to semi-axes a = 5 nm,
b = c = 5 p nm, its axis along x. Its rigid-body mobility is computed with the direct steady probe
(openmmselm.physics.mobility.rigidBodyMobility: the node forces that keep the shell rigid, by conjugate gradients;
tests/python/test_mobility.py shows it agrees with the Appendix B protocol).

Finite size: the body sits at the centre of slit channels of width H = 24 ... 64 nm and square period
1.5 H. The periodic images' excess mobility along the walls is subtracted exactly
(hydrodynamics.lateralPeriodicCorrection), and the walls' remaining effect is extrapolated away in 1/H
(M(H) = M_inf + c1/H + c3/H^3 + c4/H^4 for translation, c3/H^3 + c5/H^5 for rotation). The transverse
mobility is measured twice, along the walls (y) and across them (z): two different finite-size corrections
that must extrapolate to the same number (printed as the y/z check).

Theory: Eq. (60) is the orientation average (M_axial + 2 M_transverse)/3, so it is compared with that
average of the measured tensor; Eq. (61) as printed is the rotation about the symmetry axis (Kim & Karrila's
X^C), compared with the axial spin; the transverse rotation is compared with the exact spheroid result. The
shell's hydrodynamic surface lies outside its nodes (the kernel blurs it by about h/2): the sphere's
translational and rotational hydrodynamic radii define a thickness delta = a_eff - 5 nm, and the theory
is evaluated for the spheroid with semi-axes a + delta, c + delta ('effective'), and, as the paper does, for
the radius scaled to a_eff at the nominal aspect ratio ('scaled'); delta_fit is the thickness that would
make the theory match at each aspect ratio.

    PYTHONPATH=build/python /usr/bin/python3 examples/fig05_ellipsoid_mobility.py --output out/fig05          # ~8 min
    PYTHONPATH=build/python /usr/bin/python3 examples/fig05_ellipsoid_mobility.py --quick --output out/fig05  # seconds

--protocol-check 24 first compares the probe's rigid rotation with the Appendix B relaxation of the level-4 shell.

Writes fig05_ellipsoid_mobility.png and .csv; prints the table and the run time.
"""
import argparse
import time

import numpy as np
from scipy import optimize

from openmmselm.physics import hydrodynamics as hd
from openmmselm.physics.mobility import SteadyProbe, measureMobility, rigidBodyResponse, wallSeriesPowers
from openmmselm.physics.models import WATER_VISCOSITY, ShellParameters, addShell, channelSystem, waterIntegrator

from figure_common import ExampleOutput, optionParser, plt, unboundedShellMobility

MU = WATER_VISCOSITY
SEMI_MAJOR = 5.0


def options():
    parser = optionParser(__doc__, 'fig05_output', 'level 3, H = 16, 24, 32, two aspect ratios')
    parser.add_argument('--aspect-ratios', type=float, nargs='+', help='p = c/a values (default 1, 0.9, ..., 0.3)')
    parser.add_argument('--heights', type=int, nargs='+', help='channel widths H in cells (default 24 32 40 48 64)')
    parser.add_argument('--level', type=int, help='icosphere refinement level (default 4, Table 1)')
    parser.add_argument('--protocol-check', type=int, metavar='CELLS',
                        help='also run the Appendix B protocol (bonded shell, T = 0, Table 1 step) for the sphere\'s '
                             'rotation in a CELLS^3 channel and compare it with the rigid probe (30 s at 24)')
    args = parser.parse_args()
    if args.quick:
        args.aspect_ratios = args.aspect_ratios or [1.0, 0.5]
        args.heights = args.heights or [16, 24, 32]
        args.level = 3 if args.level is None else args.level
    args.aspect_ratios = args.aspect_ratios or [1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3]
    args.heights = args.heights or [24, 32, 40, 48, 64]
    args.level = 4 if args.level is None else args.level
    if 1.0 not in args.aspect_ratios:
        args.aspect_ratios = [1.0] + args.aspect_ratios      # the sphere sets the effective thickness
    return args


def ellipsoidMobility(p, args):
    """The unbounded 6x6 rigid mobility of the shell with semi-axes (5, 5p, 5p), axis along x."""
    return unboundedShellMobility(args.level, args.platform, semiAxes=(SEMI_MAJOR, SEMI_MAJOR * p, SEMI_MAJOR * p),
                                  heights=args.heights)


def theory(p, deltaT, deltaR):
    """Perrin's mean and the spheroid's rotational mobilities: nominal, effective (thickness delta added to
    every semi-axis) and scaled (the paper's: the size scaled to the sphere's effective radius)."""
    a, c = SEMI_MAJOR, SEMI_MAJOR * p
    rows = {}
    for label, (aT, cT, aR, cR) in {'nominal': (a, c, a, c),
                                    'effective': (a + deltaT, c + deltaT, a + deltaR, c + deltaR),
                                    'scaled': (a + deltaT, (a + deltaT) * p, a + deltaR, (a + deltaR) * p)}.items():
        rotationExact = hd.spheroidMobilities(aR, cR, MU)
        rows[label] = {'perrin': float(hd.perrinMobility(aT, cT / aT, MU)),
                       'chwangWu': float(hd.chwangWuRotationalMobility(aR, cR, MU)),
                       'transverseRotation': rotationExact['transverseRotation']}
    return rows


def fittedThickness(p, mobility, kind):
    """The thickness delta (nm) that, added to both semi-axes, makes the theory (Perrin's mean for 'translation',
    Chwang-Wu's spin for 'rotation') equal the measured mobility; NaN if none in [0, 3] nm."""
    a, c = SEMI_MAJOR, SEMI_MAJOR * p

    def mismatch(delta):
        if kind == 'translation':
            return hd.perrinMobility(a + delta, (c + delta) / (a + delta), MU) / mobility - 1
        return hd.chwangWuRotationalMobility(a + delta, c + delta, MU) / mobility - 1

    if mismatch(0.0) * mismatch(3.0) > 0:
        return float('nan')
    return optimize.brentq(mismatch, 0.0, 3.0, xtol=1e-10)


def protocolCheck(cells, level, platform):
    """The sphere's rotational mobility about x in a cells^3 channel: the Appendix B relaxation of the bonded
    shell (temperature 0, Table 1's step and bonds, the paper's unit torque and 1e-6 step-to-step stop)
    against the rigid-body solve from the probe."""
    params = ShellParameters(level=level)
    system = channelSystem((cells,) * 3)
    shell = addShell(system, (cells / 2,) * 3, params=params)
    integrator = waterIntegrator((cells,) * 3, params.stepSize, params.drag, 0)
    start = time.time()
    # The paper's unit torque: with 2562 nodes a 1e-3 load puts ~1e-7 kJ/mol/nm on a node, and the bond forces'
    # round-off (1e-16 K d ~ 2e-12 per bond) would then hold the step-to-step change above 1e-6.
    relaxed = measureMobility(system, shell.positions, shell.indices, integrator, (1, 0, 0), kind='rotation', load=1.0,
                              maxSteps=30000, platform=platform)
    seconds = time.time() - start
    probe = SteadyProbe(system, shell.positions, integrator, platform)
    start = time.time()
    rigid = rigidBodyResponse(probe, [shell.indices], [[0, 0, 0, 1, 0, 0]])
    print('Appendix B protocol vs rigid probe (sphere, rotation about x, %d^3 channel): %.6e vs %.6e ps/(Da nm^2), '
          'relative difference %+.1e; protocol %d steps in %.0f s (stopped at a relative change %.1e per step), '
          'probe %d CG iterations in %.1f s' % (cells, relaxed.mobility, rigid.velocity[0, 3],
                                               relaxed.mobility / rigid.velocity[0, 3] - 1, relaxed.steps, seconds,
                                               relaxed.relativeChange, rigid.iterations, time.time() - start))


def aspectPoint(p, level, heights, platform='Reference'):
    """One scan point (openmmselm.sweep): ellipsoidMobility at aspect ratio p as a dict (mobility, residual,
    heights, iterations, seconds)."""
    result = ellipsoidMobility(p, argparse.Namespace(level=level, heights=list(heights), platform=platform))
    return {'mobility': result.mobility, 'residual': result.residual, 'heights': list(result.heights),
            'iterations': [{str(k): v for k, v in i.items()} for i in result.iterations], 'seconds': result.seconds}


def printPoint(p, result):
    print('p = %.2f: extrapolated from H = %s (%.0f s, %d-%d CG iterations per column)'
          % (p, list(result['heights']), result['seconds'], min(min(i.values()) for i in result['iterations']),
             max(max(i.values()) for i in result['iterations'])), flush=True)


def main():
    args = options()
    output = ExampleOutput(args.output)
    if args.protocol_check:
        protocolCheck(args.protocol_check, args.level, args.platform)
    results = {}
    for p in sorted(args.aspect_ratios, reverse=True):
        results[p] = aspectPoint(p, args.level, args.heights, args.platform)
        printPoint(p, results[p])
    report(output, args.level, args.heights, results)
    print('run time %.0f s' % output.seconds())


def sweepReport(table, output, level, heights):
    """The figure from a sweep's table (examples/sweeps/fig05_*.toml): one row per aspect ratio p (1 among them)."""
    results = {row['p']: row['result'] for row in table if row['status'] == 'done'}
    for p in sorted(results, reverse=True):
        printPoint(p, results[p])
    report(ExampleOutput(output), level, heights, results)


def report(output, level, heights, results):
    """Tables, CSV and PNG (into output, an ExampleOutput) from {p: aspectPoint's result}."""
    results = {p: argparse.Namespace(mobility=np.asarray(r['mobility'], dtype=float), residual=np.asarray(r['residual'], dtype=float))
               for p, r in results.items()}
    sphere = results[1.0].mobility
    radiusT = hd.stokesRadius(np.mean(np.diag(sphere)[:3]), MU)
    radiusR = hd.rotationalRadius(np.mean(np.diag(sphere)[3:]), MU)
    deltaT, deltaR = radiusT - SEMI_MAJOR, radiusR - SEMI_MAJOR
    print('\nThe r = 5 nm shell (level %d, h = 1 nm): translational hydrodynamic radius %.4f nm, rotational %.4f nm '
          '(the paper: 5.45 nm)' % (level, radiusT, radiusR))

    rows = []
    for p, result in sorted(results.items()):
        m = result.mobility
        axial, transverseY, transverseZ = m[0, 0], m[1, 1], m[2, 2]
        transverse = (transverseY + transverseZ) / 2
        mean = (axial + 2 * transverse) / 3
        spin, tumbleY, tumbleZ = m[3, 3], m[4, 4], m[5, 5]
        tumble = (tumbleY + tumbleZ) / 2
        t = theory(p, deltaT, deltaR)
        rows.append(dict(p=p, M_axial=axial, M_transverse_y=transverseY, M_transverse_z=transverseZ, M_mean=mean,
                         perrin_nominal=t['nominal']['perrin'], perrin_effective=t['effective']['perrin'],
                         perrin_scaled=t['scaled']['perrin'],
                         rel_mean_vs_perrin_effective=mean / t['effective']['perrin'] - 1,
                         rel_mean_vs_perrin_scaled=mean / t['scaled']['perrin'] - 1,
                         Mrot_axial=spin, Mrot_transverse_y=tumbleY, Mrot_transverse_z=tumbleZ,
                         chwangWu_nominal=t['nominal']['chwangWu'], chwangWu_effective=t['effective']['chwangWu'],
                         chwangWu_scaled=t['scaled']['chwangWu'],
                         rel_spin_vs_chwangWu_effective=spin / t['effective']['chwangWu'] - 1,
                         rel_spin_vs_chwangWu_scaled=spin / t['scaled']['chwangWu'] - 1,
                         transverseRotation_effective=t['effective']['transverseRotation'],
                         rel_tumble_vs_theory_effective=tumble / t['effective']['transverseRotation'] - 1,
                         yz_check_translation=transverseY / transverseZ - 1, yz_check_rotation=tumbleY / tumbleZ - 1,
                         delta_translation_fit=fittedThickness(p, mean, 'translation'),
                         delta_spin_fit=fittedThickness(p, spin, 'rotation'),
                         fit_residual_max=float(np.nanmax(np.diag(result.residual)))))

    print('\nTranslation (ps/Da): the orientation average (M_ax + 2 M_tr)/3 against Perrin, Eq. (60)')
    print('%5s %11s %11s %11s %11s %11s %9s %9s %9s %8s' % ('p', 'M_axial', 'M_transv', 'M_mean', 'Perrin_eff', 'Perrin_scl',
                                                           'rel_eff', 'rel_scl', 'y/z-1', 'delta_fit'))
    for r in rows:
        print('%5.2f %11.4e %11.4e %11.4e %11.4e %11.4e %+9.4f %+9.4f %+9.1e %8.3f' % (
            r['p'], r['M_axial'], (r['M_transverse_y'] + r['M_transverse_z']) / 2, r['M_mean'], r['perrin_effective'],
            r['perrin_scaled'], r['rel_mean_vs_perrin_effective'], r['rel_mean_vs_perrin_scaled'], r['yz_check_translation'],
            r['delta_translation_fit']))
    print('\nRotation (ps/(Da nm^2)): the spin about the axis against Chwang-Wu, Eq. (61); the transverse rotation '
          'against the exact spheroid')
    print('%5s %11s %11s %11s %9s %9s %8s %11s %11s %9s %9s' % ('p', 'M_spin', 'CW_eff', 'CW_scaled', 'rel_eff', 'rel_scl',
                                                               'delta_fit', 'M_tumble', 'exact_eff', 'rel_eff', 'y/z-1'))
    for r in rows:
        tumble = (r['Mrot_transverse_y'] + r['Mrot_transverse_z']) / 2
        print('%5.2f %11.4e %11.4e %11.4e %+9.4f %+9.4f %8.3f %11.4e %11.4e %+9.4f %+9.1e' % (
            r['p'], r['Mrot_axial'], r['chwangWu_effective'], r['chwangWu_scaled'], r['rel_spin_vs_chwangWu_effective'],
            r['rel_spin_vs_chwangWu_scaled'], r['delta_spin_fit'], tumble, r['transverseRotation_effective'],
            r['rel_tumble_vs_theory_effective'], r['yz_check_rotation']))
    print('delta_fit: the thickness added to both semi-axes that makes the theory match; it grows as the body thins '
          '(a line of nodes would have the 4-point blob\'s radius, about 1.25 h).')
    print('\nFinite size: lateral images subtracted exactly, walls extrapolated in 1/H over H = %s nm (powers %s / %s); '
          'largest relative fit residual %.1e' % (list(heights), *wallSeriesPowers(len(heights)),
                                                  max(r['fit_residual_max'] for r in rows)))

    csvPath = output.writeCsv('fig05_ellipsoid_mobility.csv', rows)
    plot(rows, radiusT, radiusR, output)
    print('\nwrote %s and fig05_ellipsoid_mobility.png' % csvPath)


def plot(rows, radiusT, radiusR, output):
    p = np.array([r['p'] for r in rows])
    grid = np.linspace(0.25, 1.0, 76)
    stokes, stokesRot = hd.stokesMobility(SEMI_MAJOR, MU), hd.stokesRotationalMobility(SEMI_MAJOR, MU)
    dT, dR = radiusT - SEMI_MAJOR, radiusR - SEMI_MAJOR
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    left.plot(grid, [hd.perrinMobility(SEMI_MAJOR + dT, (SEMI_MAJOR * q + dT) / (SEMI_MAJOR + dT), MU) / stokes for q in grid],
              'k-', label='Perrin (60), semi-axes + %.2f nm' % dT)
    left.plot(grid, [hd.perrinMobility(radiusT, q, MU) / stokes for q in grid], 'k--', label='Perrin (60), a = %.2f nm' % radiusT)
    left.plot(grid, [hd.perrinMobility(SEMI_MAJOR, q, MU) / stokes for q in grid], 'k:', label='Perrin (60), nominal')
    left.plot(p, [r['M_mean'] / stokes for r in rows], 'o', color='C0', label='shell, (M_ax + 2 M_tr)/3')
    left.plot(p, [r['M_axial'] / stokes for r in rows], '^', color='C1', mfc='none', label='shell, axial')
    left.plot(p, [(r['M_transverse_y'] + r['M_transverse_z']) / 2 / stokes for r in rows], 'v', color='C2', mfc='none',
              label='shell, transverse')
    left.set_xlabel('aspect ratio p = c/a')
    left.set_ylabel('M_trans 6 pi mu (5 nm)')
    left.legend(fontsize=8)
    left.set_title('translation (unbounded, extrapolated)')
    right.plot(grid, [hd.chwangWuRotationalMobility(SEMI_MAJOR + dR, SEMI_MAJOR * q + dR, MU) / stokesRot for q in grid],
               'k-', label='Chwang-Wu (61), + %.2f nm' % dR)
    right.plot(grid, [hd.chwangWuRotationalMobility(radiusR, radiusR * q, MU) / stokesRot for q in grid], 'k--',
               label='Chwang-Wu (61), a = %.2f nm' % radiusR)
    right.plot(grid, [hd.spheroidMobilities(SEMI_MAJOR + dR, SEMI_MAJOR * q + dR, MU)['transverseRotation'] / stokesRot
                      for q in grid], '-', color='0.6', label='transverse rotation, exact, + %.2f nm' % dR)
    right.plot(p, [r['Mrot_axial'] / stokesRot for r in rows], 'o', color='C0', label='shell, spin (axial)')
    right.plot(p, [(r['Mrot_transverse_y'] + r['Mrot_transverse_z']) / 2 / stokesRot for r in rows], 's', color='C3',
               mfc='none', label='shell, transverse')
    right.set_yscale('log')
    right.set_xlabel('aspect ratio p = c/a')
    right.set_ylabel('M_rot 8 pi mu (5 nm)^3')
    right.legend(fontsize=8)
    right.set_title('rotation (unbounded, extrapolated)')
    output.savePlot(fig, 'fig05_ellipsoid_mobility.png')


if __name__ == '__main__':
    main()
