"""The paper's Fig. 8 (Sec. 5.2.2): translational and rotational mobilities of a prolate ellipsoid (a = 5 nm,
b = c = 2.5 nm) in x and z as it approaches a wall, its axis parallel (along x) or perpendicular (along z)
to the wall.

The particle is Table 1's level-4 shell scaled to the ellipsoid (water reading of
docs/paper-notes.md); the channel is 30 nm between the walls (Sec. 5.2.2) and 90 nm periodic in x and y
(the paper's 120 nm costs twice as much; after the correction below the period's effect is ~ exp(-pi L/H),
3e-4 at 90 nm), h = 1 nm. The distance d to the wall is the gap between the ellipsoid's surface and the wall at z = 0, from
2 to 10 nm (its centre at d + 2.5 nm lying along the wall, d + 5 nm standing on it). The four mobilities of
the rigid shell (force only or torque only, the others free: what the Appendix B protocol measures) come
from the direct steady probe: M_xx, M_zz (ps/Da), and the rotational M_rot,x, M_rot,z (ps/(Da nm^2)).

Theory: the first reflection off a wall of a body's far field (its Stokeslet or rotlet) is that of a point
force or torque at its centre, whatever the body's shape, so to leading order in 1/l (l the centre's
distance) a wall changes the unbounded mobility M_inf by -(9/16)/(6 pi mu l) along it, -(9/8)/(6 pi mu l)
across it, -(5/16)/(8 pi mu l^3) for rotation about an axis along it, -(1/8)/(8 pi mu l^3) about its normal
(the sphere's Faxen, Lorentz and rotlet coefficients); the two walls are superposed as resistances (LSA).
M_inf, the shell's unbounded mobility, is extrapolated as in fig05. The superposition misses the walls'
mutual reflections, which matter across the gap; the exact first reflection of the slit (the point force's
Green's function between both walls, hydrodynamics.twoWallReflectionCoefficients) is printed for the
translations too. This far-field theory is expected to
hold when the gap is large against the body; near contact lubrication takes over.

Finite size: the periodic images' exact excess is subtracted from M_xx (hydrodynamics.lateralPeriodicCorrection)
and from M_rot,x (lateralPeriodicRotationCorrection, < 0.2% here); the z responses have none.

    PYTHONPATH=build/python /usr/bin/python3 examples/fig08_ellipsoid_near_wall.py --output out/fig08          # ~4 min
    PYTHONPATH=build/python /usr/bin/python3 examples/fig08_ellipsoid_near_wall.py --quick --output out/fig08  # seconds

Writes fig08_ellipsoid_near_wall.png and .csv; prints the table and the run time.
"""
import argparse

import numpy as np

from openmmselm.physics import hydrodynamics as hd
from openmmselm.physics.mobility import SteadyProbe, rigidBodyResponse
from openmmselm.physics.models import WATER_VISCOSITY, ShellParameters, addShell, channelSystem, waterIntegrator

from figure_common import UNBOUNDED_HEIGHTS, ExampleOutput, optionParser, plt, unboundedShellMobility

MU = WATER_VISCOSITY
SEMI_AXES = (5.0, 2.5, 2.5)
WIDTH = 30
# Body x axis -> lab: along the wall (identity) or standing on it (body x -> lab z).
ORIENTATIONS = {'parallel': np.eye(3), 'perpendicular': np.array([[0.0, 0, -1], [0, 1, 0], [1, 0, 0]])}
QUANTITIES = ('M_xx', 'M_zz', 'Mrot_x', 'Mrot_z')
# The load column (order Fx, Fy, Fz, Tx, Ty, Tz) whose diagonal response each quantity is.
LOADS = {'M_xx': 0, 'M_zz': 2, 'Mrot_x': 3, 'Mrot_z': 5}


def options():
    parser = optionParser(__doc__, 'fig08_output', 'level 3, period 48 nm, gaps 2, 4 and 10 nm')
    parser.add_argument('--period', type=int, help='periodic length in x and y, cells (default 90)')
    parser.add_argument('--gaps', type=float, nargs='+', help='surface-to-wall distances d (nm), default 2 ... 10')
    parser.add_argument('--level', type=int, help='icosphere level (default 4)')
    args = parser.parse_args()
    if args.quick:
        args.period = args.period or 48
        args.gaps = args.gaps or [2.0, 4.0, 10.0]
        args.level = 3 if args.level is None else args.level
    args.period = args.period or 90
    args.gaps = args.gaps or [2.0, 3.0, 4.0, 6.0, 8.0, 10.0]
    args.level = 4 if args.level is None else args.level
    return args


def unboundedMobilities(level, platform, heights):
    """The ellipsoid's unbounded axial/transverse translational and spin/tumble rotational mobilities."""
    result = unboundedShellMobility(level, platform, semiAxes=SEMI_AXES, heights=heights, columns=(0, 2, 3, 5))
    m = result.mobility
    return dict(axial=m[0, 0], transverse=m[2, 2], spin=m[3, 3], tumble=m[5, 5]), result


def unboundedInLab(unbounded, orientation):
    """M_inf of each quantity for the given orientation."""
    if orientation == 'parallel':
        return dict(M_xx=unbounded['axial'], M_zz=unbounded['transverse'], Mrot_x=unbounded['spin'], Mrot_z=unbounded['tumble'])
    return dict(M_xx=unbounded['transverse'], M_zz=unbounded['axial'], Mrot_x=unbounded['tumble'], Mrot_z=unbounded['spin'])


def farFieldTheory(quantity, Minf, l):
    """The two-wall LSA of the first reflections: 1/M = 1/M1(l) + 1/M1(H - l) - 1/M_inf."""
    def single(distance):
        if quantity == 'M_xx':
            return Minf - (9 / 16) / (6 * np.pi * MU * distance)
        if quantity == 'M_zz':
            return Minf - (9 / 8) / (6 * np.pi * MU * distance)
        if quantity == 'Mrot_x':
            return Minf - (5 / 16) / (8 * np.pi * MU * distance ** 3)
        return Minf - (1 / 8) / (8 * np.pi * MU * distance ** 3)
    return 1 / (1 / single(l) + 1 / single(WIDTH - l) - 1 / Minf)


def exactFirstReflection(quantity, Minf, l):
    """M_inf plus the slit's exact point-force reflection at the centre (translations only): the two walls'
    first reflection without superposing them, -c1(l)/(6 pi mu l) (hydrodynamics.twoWallReflectionCoefficients);
    NaN for the rotations."""
    if quantity not in ('M_xx', 'M_zz'):
        return float('nan')
    c1, _ = hd.twoWallReflectionCoefficients(l, WIDTH, 'parallel' if quantity == 'M_xx' else 'perpendicular')
    return Minf - c1 / (6 * np.pi * MU * l)


def wallMobilities(orientation, gap, args):
    """The four mobilities of the rigid ellipsoid shell at the given gap, lateral images removed."""
    params = ShellParameters(level=args.level)
    rotation = ORIENTATIONS[orientation]
    halfHeight = np.abs(rotation @ np.array(SEMI_AXES))[2]
    z0 = gap + halfHeight
    L = args.period
    system = channelSystem((L, L, WIDTH))
    shell = addShell(system, (L / 2, L / 2, z0), semiAxes=SEMI_AXES, orientation=rotation, params=params)
    probe = SteadyProbe(system, shell.positions, waterIntegrator((L, L, WIDTH), 0.01, params.drag, 0), args.platform)
    values, iterations = {}, 0
    for quantity, column in LOADS.items():
        load = np.zeros(6)
        load[column] = 1.0
        response = rigidBodyResponse(probe, [shell.indices], [load])
        values[quantity] = response.velocity[0, column]
        iterations += response.iterations
    values['M_xx'] -= hd.lateralPeriodicCorrection(shell.positions[:, 2], WIDTH, L, MU)
    values['Mrot_x'] -= hd.lateralPeriodicRotationCorrection(z0, WIDTH, L, MU)
    nearest = shell.positions[:, 2].min()
    return z0, values, iterations, nearest


def unboundedPoint(level, heights, platform='Reference'):
    """One scan point (openmmselm.sweep): unboundedMobilities as {'mobilities', 'heights', 'seconds'}."""
    unbounded, result = unboundedMobilities(level, platform, tuple(heights))
    return {'mobilities': unbounded, 'heights': list(result.heights), 'seconds': result.seconds}


def wallPoint(orientation, gap, level, period, platform='Reference'):
    """One scan point (openmmselm.sweep): wallMobilities as {'z0', 'values', 'iterations', 'nearest'}."""
    z0, values, iterations, nearest = wallMobilities(orientation, gap, argparse.Namespace(level=level, period=period, platform=platform))
    return {'z0': z0, 'values': values, 'iterations': iterations, 'nearest': nearest}


def printUnbounded(unbounded):
    u = unbounded['mobilities']
    print('unbounded ellipsoid shell (extrapolated from H = %s, %.0f s): axial %.5e, transverse %.5e ps/Da, '
          'spin %.5e, tumble %.5e ps/(Da nm^2)' % (unbounded['heights'], unbounded['seconds'], u['axial'],
                                                   u['transverse'], u['spin'], u['tumble']))
    exact = hd.spheroidMobilities(*SEMI_AXES[:2], MU)
    print('  (the nominal spheroid: axial %.5e, transverse %.5e, spin %.5e, tumble %.5e)' % (
        exact['axialTranslation'], exact['transverseTranslation'], exact['axialRotation'], exact['transverseRotation']), flush=True)


def printPoint(orientation, gap, point):
    values = point['values']
    print('%-13s d = %4.1f nm (centre %4.1f): M_xx %.4e M_zz %.4e Mrot_x %.4e Mrot_z %.4e [%d CG iterations]'
          % (orientation, gap, point['z0'], values['M_xx'], values['M_zz'], values['Mrot_x'], values['Mrot_z'],
             point['iterations']), flush=True)


def main():
    args = options()
    output = ExampleOutput(args.output)
    unbounded = unboundedPoint(args.level, UNBOUNDED_HEIGHTS[args.quick], args.platform)
    printUnbounded(unbounded)
    points = []
    for orientation in ORIENTATIONS:
        for gap in args.gaps:
            points.append((orientation, gap, wallPoint(orientation, gap, args.level, args.period, args.platform)))
            printPoint(*points[-1])
    report(output, unbounded, points)
    print('run time %.0f s' % output.seconds())


def sweepReport(table, output):
    """The figure from a sweep's table (examples/sweeps/fig08_*.toml): one row with what = unbounded, the others
    what = wall keyed by orientation and gap."""
    rows = [row for row in table if row['status'] == 'done']
    unbounded = next(row['result'] for row in rows if row['what'] == 'unbounded')
    printUnbounded(unbounded)
    points = [(row['orientation'], row['gap'], row['result']) for row in rows if row['what'] == 'wall']
    for point in points:
        printPoint(*point)
    report(ExampleOutput(output), unbounded, points)


def report(output, unbounded, points):
    """Table, CSV and PNG from unboundedPoint's result and [(orientation, gap, wallPoint's result)]."""
    unbounded = unbounded['mobilities']
    rows = []
    for orientation, gap, point in points:
        Minf = unboundedInLab(unbounded, orientation)
        z0, values = point['z0'], point['values']
        row = dict(orientation=orientation, gap=gap, z_centre=z0, z_nearest_node=point['nearest'])
        for q in QUANTITIES:
            theory = farFieldTheory(q, Minf[q], z0)
            row[q] = values[q]
            row[q + '_over_unbounded'] = values[q] / Minf[q]
            row[q + '_farfield_LSA'] = theory
            row['rel_' + q] = values[q] / theory - 1
            exact = exactFirstReflection(q, Minf[q], z0)
            row[q + '_farfield_exact'] = exact
            row['rel_exact_' + q] = values[q] / exact - 1
        rows.append(row)

    print('\nEllipsoid a = 5, b = c = 2.5 nm in a %d nm slit: mobility / unbounded, and simulation / far-field LSA - 1' % WIDTH)
    print('%-13s %5s | %7s %8s | %7s %8s | %7s %8s | %7s %8s' % ('axis', 'd', 'M_xx', 'rel', 'M_zz', 'rel', 'Mrot_x', 'rel',
                                                              'Mrot_z', 'rel'))
    for r in rows:
        print('%-13s %5.1f | %7.4f %+8.4f | %7.4f %+8.4f | %7.4f %+8.4f | %7.4f %+8.4f' % (
            r['orientation'], r['gap'], *[v for q in QUANTITIES for v in (r[q + '_over_unbounded'], r['rel_' + q])]))
    print('\nTranslations against the exact two-wall first reflection (the slit\'s point-force Green\'s function, no '
          'superposition): simulation / theory - 1')
    print('%-13s %5s | %8s %8s' % ('axis', 'd', 'M_xx', 'M_zz'))
    for r in rows:
        print('%-13s %5.1f | %+8.4f %+8.4f' % (r['orientation'], r['gap'], r['rel_exact_M_xx'], r['rel_exact_M_zz']))
    print('\nFinite size: lateral images removed exactly from M_xx and Mrot_x; unbounded reference extrapolated in 1/H.')

    csvPath = output.writeCsv('fig08_ellipsoid_near_wall.csv', rows)
    plot(rows, unbounded, output)
    print('\nwrote %s and fig08_ellipsoid_near_wall.png' % csvPath)


def plot(rows, unbounded, output):
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.3))
    styles = {'M_xx': ('C0', 'translation x'), 'M_zz': ('C3', 'translation z'),
              'Mrot_x': ('C2', 'rotation about x'), 'Mrot_z': ('C1', 'rotation about z')}
    for ax, orientation in zip(axes, ORIENTATIONS):
        Minf = unboundedInLab(unbounded, orientation)
        sub = [r for r in rows if r['orientation'] == orientation]
        gaps = np.array([r['gap'] for r in sub])
        fine = np.linspace(gaps.min(), gaps.max(), 100)
        halfHeight = sub[0]['z_centre'] - sub[0]['gap']
        for q, (colour, label) in styles.items():
            ax.plot(gaps, [r[q + '_over_unbounded'] for r in sub], 'o', color=colour, label=label)
            ax.plot(fine, [farFieldTheory(q, Minf[q], g + halfHeight) / Minf[q] for g in fine], '--', color=colour)
            if q in ('M_xx', 'M_zz'):
                coarse = np.linspace(gaps.min(), gaps.max(), 12)
                ax.plot(coarse, [exactFirstReflection(q, Minf[q], g + halfHeight) / Minf[q] for g in coarse], ':',
                        color=colour, lw=2)
        ax.set_xlabel('gap between the surface and the wall d (nm)')
        ax.set_ylabel('M / M_unbounded')
        ax.set_title('axis %s (dashed: far-field LSA; dotted: exact first reflection)' % orientation, fontsize=10)
        ax.legend(fontsize=8)
    output.savePlot(fig, 'fig08_ellipsoid_near_wall.png')


if __name__ == '__main__':
    main()
