"""The paper's Fig. 7 (Sec. 5.2.1): a sphere (r = 5 nm) in a slit of width 30 nm, its mobility parallel and
perpendicular to the walls against the distance l of its centre to the nearer wall, compared with the
two-wall linear superposition approximation (LSA).

The particle is Table 1's level-4 shell (water reading of docs/paper-notes.md); the channel is 30 nm
between the walls and, as in Sec. 5.2.2, 120 nm periodic in x and y, h = 1 nm. Mobilities are those of the
rigid shell under a force with no torque (what the Appendix B protocol measures: the shell may rotate),
from the direct steady probe (openmmselm.physics.mobility.rigidBodyResponse).

Theory (openmmselm.physics.hydrodynamics.lsaMobility): M = M0 (1/m(a/l) + 1/m(a/(L - l)) - 1)^-1 with the single-wall
m assigned correctly (docs/paper-notes.md: the printed Eqs. 62-63 swap them): parallel 1 - 9/16 a/l (first order) or
Faxen's 5th-order form, perpendicular 1 - 9/8 a/l or Brenner's exact series. The radius a is the shell's
translational hydrodynamic radius and M0 = 1/(6 pi mu a) its unbounded mobility, both extrapolated here
(openmmselm.physics.mobility.unboundedRigidMobility, as in fig05) unless given. The paper instead normalises by the
simulated mobility at mid-channel; that ratio is printed too.

The two-wall references (openmmselm.physics.hydrodynamics.twoWallMobility): the sphere between two walls to O(x^3),
M0 (1 - c1 x + c3 x^3), x = a/l, from the slit's point-force reflection (mid-channel parallel: Faxen's
1.004 and 0.418; perpendicular 1.452 and 0.791, where the LSA's first order is 9/4), and carried to O(x^5) with the
stresslet (x^4) and double-Laplacian (x^5) terms (twoWallSeriesCoefficients). The O(x^5) series' own truncation is
estimated by the one wall's: Brenner's exact perpendicular mobility over the one-wall series to O(x^5) at the same x
(the column oneWall_remainder_O5; the near wall dominates the higher orders), +3% at l = 10 nm.

Finite size: the 120 nm period adds an excess parallel mobility (a mean Poiseuille back-flow of the periodic
images) that is subtracted exactly (hydrodynamics.lateralPeriodicCorrection, 3 <z(H - z)>^2 / (2 mu H^3 L^2),
2-3% here); the perpendicular mobility has none (exponentially small in L/H). --check-period repeats a few
heights with another period to show the corrected values do not depend on it.

    PYTHONPATH=build/python /usr/bin/python3 examples/fig07_sphere_in_slit.py --output out/fig07           # ~3 min
    PYTHONPATH=build/python /usr/bin/python3 examples/fig07_sphere_in_slit.py --quick --output out/fig07   # seconds
    PYTHONPATH=build/python /usr/bin/python3 examples/fig07_sphere_in_slit.py --from-csv \
        examples/results/fig07_sphere_in_slit/fig07_sphere_in_slit.csv --output OUT   # the tables again, no solves

Writes fig07_sphere_in_slit.png and .csv; prints the table and the run time.
"""
import numpy as np

from openmmselm.physics import hydrodynamics as hd
from openmmselm.physics.mobility import SteadyProbe, rigidBodyResponse
from openmmselm.physics.models import WATER_VISCOSITY, ShellParameters, addShell, channelSystem, waterIntegrator

from figure_common import UNBOUNDED_HEIGHTS, ExampleOutput, optionParser, plt, unboundedShellMobility

MU = WATER_VISCOSITY
RADIUS = 5.0
WIDTH = 30


def options():
    parser = optionParser(__doc__, 'fig07_output', 'period 60 nm, l = 10 and 15 nm, check period 45 nm (pass '
                          '--effective-radius to skip the unbounded extrapolation)')
    parser.add_argument('--period', type=int, help='periodic length in x and y, cells (default 120)')
    parser.add_argument('--heights', type=float, nargs='+', help='centre-to-wall distances l (nm)')
    parser.add_argument('--level', type=int, help='icosphere level (default 4)')
    parser.add_argument('--effective-radius', type=float,
                        help='the shell\'s unbounded hydrodynamic radius (nm); default: extrapolated here')
    parser.add_argument('--check-period', type=int, help='a second period (cells) for a few heights (default 60)')
    parser.add_argument('--from-csv', help='a CSV this example wrote: recompute the theory columns and the tables from '
                        'its mobilities (no solves, no period check)')
    args = parser.parse_args()
    if args.quick:
        args.period = args.period or 60
        args.heights = args.heights or [10.0, 15.0]
        args.check_period = args.check_period or 45
    args.period = args.period or 120
    args.heights = args.heights or [5.75, 6.0, 6.5, 7.0, 7.5, 8.0, 9.0, 10.0, 11.0, 12.0, 13.5, 15.0]
    args.level = 4 if args.level is None else args.level
    args.check_period = args.check_period or 60
    return args


def unboundedRadius(level, platform, heights):
    """The shell's translational hydrodynamic radius in an unbounded fluid (nm), from channels of these heights."""
    result = unboundedShellMobility(level, platform, radius=RADIUS, heights=heights, columns=(0, 2))
    mobility = (result.mobility[0, 0] + result.mobility[2, 2]) / 2
    return hd.stokesRadius(mobility, MU), result


def slitMobilities(l, period, params, platform):
    """Parallel (x) and perpendicular (z) mobility (ps/Da) of the rigid shell centred at height l, force only."""
    system = channelSystem((period, period, WIDTH))
    shell = addShell(system, (period / 2, period / 2, l), radius=RADIUS, params=params)
    probe = SteadyProbe(system, shell.positions, waterIntegrator((period, period, WIDTH), 0.01, params.drag, 0), platform)
    parallel = rigidBodyResponse(probe, [shell.indices], [[1, 0, 0, 0, 0, 0]])
    perpendicular = rigidBodyResponse(probe, [shell.indices], [[0, 0, 1, 0, 0, 0]])
    excess = hd.lateralPeriodicCorrection(shell.positions[:, 2], WIDTH, period, MU)
    return dict(parallel=parallel.velocity[0, 0], parallelCorrected=parallel.velocity[0, 0] - excess,
                perpendicular=perpendicular.velocity[0, 2], rotationUnderParallelForce=parallel.velocity[0, 4],
                iterations=parallel.iterations + perpendicular.iterations)


def checkHeights(heights):
    """The heights repeated with the second period."""
    return [h for h in (6.5, 10.0, 15.0) if h in heights] or heights[:1]


def radiusPoint(level, heights, platform='Reference'):
    """One scan point (openmmselm.sweep): the unbounded shell's radius, {'radius', 'how'}."""
    radius, unbounded = unboundedRadius(level, platform, tuple(heights))
    how = 'extrapolated from H = %s (x and z: %.4f / %.4f nm)' % (
        list(unbounded.heights), hd.stokesRadius(unbounded.mobility[0, 0], MU), hd.stokesRadius(unbounded.mobility[2, 2], MU))
    return {'radius': radius, 'how': how}


def slitPoint(l, period, level, platform='Reference'):
    """One scan point (openmmselm.sweep): slitMobilities at height l with the given period (cells) and level."""
    return slitMobilities(l, period, ShellParameters(level=level), platform)


def main():
    args = options()
    output = ExampleOutput(args.output)
    if args.from_csv:
        slit, radius = mobilitiesFromCsv(args.from_csv)
        report(output, {'radius': radius, 'how': 'read from %s' % args.from_csv}, slit, {}, args.period, None)
        return
    if args.effective_radius:
        unbounded = {'radius': args.effective_radius, 'how': 'given'}
    else:
        unbounded = radiusPoint(args.level, UNBOUNDED_HEIGHTS[args.quick], args.platform)
    print('unbounded shell: a = %.4f nm (%s); %.0f s' % (unbounded['radius'], unbounded['how'], output.seconds()), flush=True)
    slit = {}
    for l in args.heights:
        slit[l] = slitPoint(l, args.period, args.level, args.platform)
        print('l = %5.2f nm: M_par %.5e, M_perp %.5e  [%d CG iterations]'
              % (l, slit[l]['parallelCorrected'], slit[l]['perpendicular'], slit[l]['iterations']), flush=True)
    checks = {l: slitPoint(l, args.check_period, args.level, args.platform) for l in checkHeights(args.heights)}
    report(output, unbounded, slit, checks, args.period, args.check_period)
    print('run time %.0f s' % output.seconds())


def mobilitiesFromCsv(path):
    """({l: slitMobilities-like dict}, a) from a CSV that report wrote."""
    import csv
    with open(path) as handle:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(handle)]
    slit = {r['l']: dict(parallel=r['M_parallel_raw'], parallelCorrected=r['M_parallel'], perpendicular=r['M_perpendicular'],
                         rotationUnderParallelForce=r['Omega_y_per_Fx']) for r in rows}
    return slit, rows[0]['a_eff']


def oneWallRemainder(x):
    """Brenner's exact one-wall perpendicular mobility over its series to O(x^5), minus 1: the size of the terms
    beyond x^5 next to one wall (about 0.78 x^6 for small x)."""
    series = 1 - 9 / 8 * x + x ** 3 / 2 - 135 / 256 * x ** 4 - x ** 5 / 8
    return hd.brennerPerpendicular(x) / series - 1


def sweepReport(table, output):
    """The figure from a sweep's table (examples/sweeps/fig07_*.toml): rows with what = radius, slit or check."""
    rows = [row for row in table if row['status'] == 'done']
    unbounded = next(row['result'] for row in rows if row['what'] == 'radius')
    slit = {row['l']: row['result'] for row in rows if row['what'] == 'slit'}
    checks = {row['l']: row['result'] for row in rows if row['what'] == 'check'}
    period = next(row['period'] for row in rows if row['what'] == 'slit')
    checkPeriod = next(row['period'] for row in rows if row['what'] == 'check')
    report(ExampleOutput(output), unbounded, slit, checks, period, checkPeriod)


def report(output, unbounded, slit, checks, period, checkPeriod):
    """Table, CSV and PNG (into output, an ExampleOutput) from the scan points: unbounded {'radius', 'how'}, slit
    and checks {l: slitMobilities}."""
    radius = unbounded['radius']
    M0 = hd.stokesMobility(radius, MU)
    print('unbounded shell: a = %.4f nm (%s), M0 = %.5e ps/Da' % (radius, unbounded['how'], M0))
    rows = []
    for l, m in slit.items():
        row = dict(l=l, a_eff=radius, M_parallel_raw=m['parallel'], M_parallel=m['parallelCorrected'], M_perpendicular=m['perpendicular'],
                   Omega_y_per_Fx=m['rotationUnderParallelForce'])
        for direction, key in (('parallel', 'M_parallel'), ('perpendicular', 'M_perpendicular')):
            for form in ('first-order', 'higher-order'):
                theory = float(hd.lsaMobility(M0, radius, l, WIDTH, direction, form))
                row['LSA_%s_%s' % (direction, form)] = theory
                row['rel_%s_%s' % (direction, form)] = row[key] / theory - 1
        # The two-wall mobility exact to O(x^3) (the slit's point-force reflection): the reference the LSA
        # approximates; x^4 is the size of its truncation.
        for direction, key in (('parallel', 'M_parallel'), ('perpendicular', 'M_perpendicular')):
            exact = float(hd.twoWallMobility(M0, radius, l, WIDTH, direction))
            row['twoWall_O3_%s' % direction] = exact
            row['rel_%s_twoWall_O3' % direction] = row[key] / exact - 1
        row['x4'] = (radius / l) ** 4
        for direction, key in (('parallel', 'M_parallel'), ('perpendicular', 'M_perpendicular')):
            exact = float(hd.twoWallMobility(M0, radius, l, WIDTH, direction, order=5))
            row['twoWall_O5_%s' % direction] = exact
            row['rel_%s_twoWall_O5' % direction] = row[key] / exact - 1
        row['oneWall_remainder_O5'] = oneWallRemainder(radius / l)
        # The printed Eqs. (62)-(63), with the coefficients swapped, for comparison.
        row['LSA_parallel_as_printed'] = float(M0 / (1 / hd.perpendicularSeries(radius / l, 1)
                                                     + 1 / hd.perpendicularSeries(radius / (WIDTH - l), 1) - 1))
        row['LSA_perpendicular_as_printed'] = float(M0 / (1 / hd.faxenParallel(radius / l, 1)
                                                          + 1 / hd.faxenParallel(radius / (WIDTH - l), 1) - 1))
        rows.append(row)

    centre = min(rows, key=lambda r: abs(r['l'] - WIDTH / 2))
    for r in rows:
        for direction, key in (('parallel', 'M_parallel'), ('perpendicular', 'M_perpendicular')):
            lsaCentre = float(hd.lsaMobility(M0, radius, centre['l'], WIDTH, direction, 'first-order'))
            r['rel_%s_paper_normalisation' % direction] = (r[key] / centre[key]) / (r['LSA_%s_first-order' % direction] / lsaCentre) - 1

    checkRows = []
    for l, other in checks.items():
        main_row = next(r for r in rows if r['l'] == l)
        checkRows.append((l, main_row['M_parallel_raw'], other['parallel'], main_row['M_parallel'], other['parallelCorrected'],
                          main_row['M_perpendicular'], other['perpendicular']))

    print('\nSphere r = 5 nm (a = %.3f nm) in a %d nm slit, period %d nm: mobility / M0, and simulation / LSA - 1' % (radius, WIDTH, period))
    print('%6s | %8s %8s %8s %8s %8s | %8s %8s %8s %8s %8s' % ('l', 'M_par', 'LSA1', 'rel1', 'LSAho', 'relho',
                                                            'M_perp', 'LSA1', 'rel1', 'Brenner', 'relho'))
    for r in rows:
        print('%6.2f | %8.4f %8.4f %+8.4f %8.4f %+8.4f | %8.4f %8.4f %+8.4f %8.4f %+8.4f' % (
            r['l'], r['M_parallel'] / M0, r['LSA_parallel_first-order'] / M0, r['rel_parallel_first-order'],
            r['LSA_parallel_higher-order'] / M0, r['rel_parallel_higher-order'],
            r['M_perpendicular'] / M0, r['LSA_perpendicular_first-order'] / M0, r['rel_perpendicular_first-order'],
            r['LSA_perpendicular_higher-order'] / M0, r['rel_perpendicular_higher-order']))
    print('\nAgainst the two-wall mobility exact to O(x^3), x = a/l (hydrodynamics.twoWallMobility; its truncation is '
          'O(x^4)): simulation / exact - 1')
    print('%6s | %8s %8s | %8s %8s | %8s' % ('l', 'par_O3', 'rel', 'perp_O3', 'rel', 'x^4'))
    for r in rows:
        print('%6.2f | %8.4f %+8.4f | %8.4f %+8.4f | %8.4f' % (
            r['l'], r['twoWall_O3_parallel'] / M0, r['rel_parallel_twoWall_O3'], r['twoWall_O3_perpendicular'] / M0,
            r['rel_perpendicular_twoWall_O3'], r['x4']))
    midplane = hd.faxenMidplaneParallel(radius / (WIDTH / 2))
    print('Mid-channel: Faxen\'s series M_par/M0 = %.4f at x = %.3f: a %d nm slit keeps the sphere %.0f%% below its '
          'free-space mobility' % (midplane, radius / (WIDTH / 2), WIDTH, 100 * (1 - midplane)))
    print('With the paper\'s normalisation (M(l)/M(centre) against LSA(l)/LSA(centre)), the largest deviations are '
          '%+.4f (parallel) and %+.4f (perpendicular)' % (
              max((r['rel_parallel_paper_normalisation'] for r in rows), key=abs),
              max((r['rel_perpendicular_paper_normalisation'] for r in rows), key=abs)))
    print('\nAgainst the two-wall mobility exact to O(x^5) (twoWallMobility(order=5)); its truncation estimated by one wall\'s '
          '(Brenner exact / one-wall O(x^5) series - 1)')
    print('%6s | %8s %8s | %8s %8s | %10s' % ('l', 'par_O5', 'rel', 'perp_O5', 'rel', 'remainder'))
    for r in rows:
        print('%6.2f | %8.4f %+8.4f | %8.4f %+8.4f | %+10.4f%s' % (
            r['l'], r['twoWall_O5_parallel'] / M0, r['rel_parallel_twoWall_O5'], r['twoWall_O5_perpendicular'] / M0,
            r['rel_perpendicular_twoWall_O5'], r['oneWall_remainder_O5'],
            '   (x = %.2f: the series is not a reference here)' % (radius / r['l']) if radius / r['l'] > 0.6 else ''))
    print('\nThe paper\'s reading (M(l)/M(centre) against the first-order LSA(l)/LSA(centre), coefficients assigned '
          'correctly) beside the stricter one (M/M0 against the two-wall O(x^5) series): simulation / theory - 1')
    print('%6s | %9s %9s | %9s %9s' % ('l', 'par paper', 'par O5', 'perp paper', 'perp O5'))
    for r in rows:
        print('%6.2f | %+9.4f %+9.4f | %+9.4f %+9.4f' % (r['l'], r['rel_parallel_paper_normalisation'],
              r['rel_parallel_twoWall_O5'], r['rel_perpendicular_paper_normalisation'], r['rel_perpendicular_twoWall_O5']))
    if checkRows:
        print('\nFinite size: the parallel mobility has the periodic images\' excess 3<z(H-z)>^2/(2 mu H^3 L^2) subtracted; '
              'check with period %d nm:' % checkPeriod)
    for l, raw1, raw2, corr1, corr2, perp1, perp2 in checkRows:
        print('  l = %5.2f: parallel raw %.5e vs %.5e (%+.2e), corrected %.5e vs %.5e (%+.2e); perpendicular %+.2e'
              % (l, raw1, raw2, raw2 / raw1 - 1, corr1, corr2, corr2 / corr1 - 1, perp2 / perp1 - 1))

    csvPath = output.writeCsv('fig07_sphere_in_slit.csv', rows)
    plot(rows, radius, M0, output)
    print('\nwrote %s and fig07_sphere_in_slit.png' % csvPath)


def plot(rows, radius, M0, output):
    l = np.array([r['l'] for r in rows])
    grid = np.linspace(radius * 1.02, WIDTH / 2, 200)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for direction, key, colour in (('parallel', 'M_parallel', 'C0'), ('perpendicular', 'M_perpendicular', 'C3')):
        ax.plot(l, [r[key] / M0 for r in rows], 'o', color=colour, label='shell, %s' % direction)
        ax.plot(grid, hd.lsaMobility(M0, radius, grid, WIDTH, direction, 'first-order') / M0, '-', color=colour,
                label='LSA, first order (%s)' % ('9/16' if direction == 'parallel' else '9/8'))
        ax.plot(grid, hd.lsaMobility(M0, radius, grid, WIDTH, direction, 'higher-order') / M0, '--', color=colour,
                label='LSA, %s' % ('Faxen 5th order' if direction == 'parallel' else 'Brenner exact'))
        # Only where its truncation (one wall's, Brenner against the series) is below about 3%: x = a/l < 0.56.
        coarse = np.linspace(max(grid[0], radius / 0.56), grid[-1], 12)
        exact = [hd.twoWallMobility(M0, radius, x, WIDTH, direction, order=5) / M0 for x in coarse]
        ax.plot(coarse, exact, ':', color=colour, lw=2, label='two walls, exact to O(x^5)')
    # (Eqs. 62-63 as printed are these two first-order curves with the labels swapped; the CSV keeps them.)
    ax.set_xlabel('distance of the centre to the wall l (nm)')
    ax.set_ylabel('M / M0')
    ax.set_title('sphere r = 5 nm (a = %.2f nm) in a %d nm slit' % (radius, WIDTH))
    ax.legend(fontsize=7)
    output.savePlot(fig, 'fig07_sphere_in_slit.png')


if __name__ == '__main__':
    main()
