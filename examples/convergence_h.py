"""Grid convergence of the shell models (issue: validation, part 1): the r = 5 nm shell sphere and the prolate
ellipsoid shells of Fig. 5 (a = 5 nm, p = c/a = 0.5 and 0.3) at grid spacings h = 1, 0.75 and 0.5 nm, and the
sphere's slit mobilities of Fig. 7 at the same spacings.

The icosphere's node spacing is about 0.31 h at level 4 for h = 1 nm (Table 1); level 5 halves it, so
h = 0.5 nm uses level 5 (the same 0.31 h) and h = 0.75 nm is run with both levels (0.42 h and 0.21 h), which
brackets the scaled spacing and measures how much the node density matters at a fixed h (the sphere at h = 1
with level 5 measures the same); the ellipsoids run at h = 0.75 with level 4 only.

Unbounded quantities, all in one box at every h: the body at the centre of a slit of width H = 24 nm, square
period 2 H = 48 nm (cells 24, 32, 48 across the gap), the periodic images' exact excess subtracted from the
wall-parallel translations (hydrodynamics.lateralPeriodicCorrection).
  sphere:    the translational radius a_T from Faxen's midplane series, M = (1 - 1.004 x + 0.418 x^3
             + 0.21 x^4 - 0.169 x^5) / (6 pi mu a_T), x = 2 a_T / H (exact theory for the walls up to O(x^6)
             and the images' screened modes, both continuum effects that are the same at every h; the h = 1
             value is compared with fig05's extrapolation over H = 24 ... 64 to show their size), and the
             rotational radius (8 pi mu M_rot)^(-1/3) about the axis along the walls, shifted by the box's
             continuum correction taken from the h = 1 run (--reference-radii), a 1/H^3 effect.
  ellipsoid: the axial (x) and transverse (y, along the walls) translations and the spin in the box, plus the continuum finite-size shift M_unb - M_box of fig05's h = 1
             level-4 result (the wall reflections of a body's Stokeslet and rotlet do not depend on its size
             to leading order; what does is O(a^2/H^3), 2e-3 of the correction here); then Perrin's mean and
             Chwang-Wu's spin against theory with the sphere's thickness delta = a_eff - 5 nm at the same h
             and level added to both semi-axes, as fig05 does.
Slit (Fig. 7 geometry, 30 nm wide, period 45 nm: the images' screened modes, ~1e-2 of M_par here, are a
continuum effect, the same at every h): M_par and M_perp at l = 7, 10, 15 nm over M0 = 1/(6 pi mu a_T)
of the same h and level, against the LSA with Brenner's series and a = a_T.

The effective radius a(h) = 5 nm + delta(h) tends to the nodes' 5 nm as h -> 0; delta(h) = C h^q is fitted to
the three h (observed order q) and a Richardson extrapolation in h with that order is printed.

    PYTHONPATH=build/python /usr/bin/python3 examples/convergence_h.py --output examples/results/convergence_h   # ~40 min
    PYTHONPATH=build/python /usr/bin/python3 examples/convergence_h.py --quick --output out/conv                # ~20 s

--quick (CI): the r = 3 nm level-3 shell (as tests/python/test_hydrodynamics.py) at h = 1 and 0.75 in a
12 nm slit of period 24 nm.  Writes convergence_h.csv (one row per case, appended as it goes),
convergence_slit.csv, convergence_h.png; prints the tables and the run time.

--fine: Fig. 5 at small p with one level at every h: the sphere and the p = 0.5 and 0.3 ellipsoids with the level-6
icosphere (node spacing 0.078 nm: 0.16, 0.20, 0.23 and 0.31 h) at h = 0.5, 0.4, 1/3 and 0.25 nm in the same box.
The node density matters for the thin body (p = 0.3 at h = 0.5: M_x 1.3% apart between levels 5 and 6), so a level
change inside the series would masquerade as grid convergence. Writes convergence_fine.csv (resumable: rows are
appended as they finish) and, from it, convergence_fine_summary.csv and convergence_fine.png: each mobility against
Perrin and Chwang-Wu (nominal, and with the sphere's thickness at the same h: both tend to the same limit), the
observed order q of delta(h) = delta0 + C h^q through each three consecutive h (it should settle), and the limit
from the last three (with q from them) and from a least-squares fit of all four.

    PYTHONPATH=build/python OPENMM_CPU_THREADS=1 /usr/bin/python3 examples/convergence_h.py --fine --platform CPU \
        --output examples/results/convergence_h                                          # ~3 h of one core
"""
import argparse
import csv
import os
import time

from scipy import optimize

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt

from openmmselm.paper import shellconvergence as sc
from openmmselm.paper.shellconvergence import observedOrder
from openmmselm.physics import hydrodynamics as hd
from openmmselm.physics.mobility import SteadyProbe, rigidBodyMobility
from openmmselm.physics.models import WATER_VISCOSITY, ShellParameters, addShell, channelSystem, waterIntegrator

MU = WATER_VISCOSITY
SEMI_MAJOR = 5.0
# fig05's full-size (h = 1 nm, level 4, H = 24 ... 64 nm) unbounded mobilities are read from its committed CSV.
HERE = os.path.dirname(os.path.abspath(__file__))
FIG05_CSV = os.path.join(HERE, 'results', 'fig05_ellipsoid_mobility', 'fig05_ellipsoid_mobility.csv')


def options():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--output', default='convergence_output')
    parser.add_argument('--platform', default='Reference')
    parser.add_argument('--quick', action='store_true', help='CI size: r = 3 nm level-3 sphere, h = 1 and 0.75, 12 nm slit')
    parser.add_argument('--fine', action='store_true', help='level 6 at h = 0.5, 0.4, 1/3, 0.25 (convergence_fine.csv)')
    parser.add_argument('--analyse-only', action='store_true', help='tables and plots from the CSV files, no solves')
    parser.add_argument('--parts', nargs='+', default=['sphere', 'slit', 'ellipsoid'],
                        help='which parts to run (sphere, slit, ellipsoid)')
    args = parser.parse_args()
    if args.quick:
        args.radius, args.width, args.period = 3.0, 18.0, 36.0
        args.sphereCases = [(1.0, 3), (0.75, 3), (0.5, 4)]
        args.parts = ['sphere']
    else:
        args.radius, args.width, args.period = SEMI_MAJOR, 24.0, 48.0
        args.sphereCases = [(1.0, 4), (1.0, 5), (0.75, 4), (0.75, 5), (0.5, 5)]
    args.slitCases = [(1.0, 4), (0.75, 4), (0.75, 5), (0.5, 5)]
    args.csvName = 'convergence_h.csv'
    args.slitHeights = [7.0, 10.0, 15.0]
    args.ellipsoidCases = [(1.0, 4), (0.75, 4), (0.5, 5)]
    if args.fine:
        args.parts = ['fine']
        args.csvName = 'convergence_fine.csv'
    return args


#: --fine: the grid spacings (nm) and the one icosphere level used at all of them.
FINE_SPACINGS = (0.5, 0.4, 1 / 3, 0.25)
FINE_LEVEL = 6


def cells(length, h):
    n = length / h
    if abs(n - round(n)) > 1e-9:
        raise ValueError('%g nm is not a whole number of cells of %g nm' % (length, h))
    return int(round(n))


def boxMobility(semiAxes, level, h, width, period, center, columns, platform):
    """The rigid shell's 6x6 mobility (the computed columns) in a slit of `width`, square `period` (nm), grid h,
    with the lateral images' excess subtracted from the wall-parallel translations; and the CG iterations."""
    size = (cells(period, h), cells(period, h), cells(width, h))
    params = ShellParameters(level=level)
    system = channelSystem(size, h)
    shell = addShell(system, center, semiAxes=semiAxes, params=params)
    probe = SteadyProbe(system, shell.positions, waterIntegrator(size, 0.01, params.drag, 0, h), platform)
    mobility, iterations = rigidBodyMobility(probe, [shell.indices], columns)
    excess = hd.lateralPeriodicCorrection(shell.positions[:, 2], width, period, MU)
    for axis in (0, 1):
        mobility[axis, axis] -= excess
    return mobility, iterations


def faxenRadius(mobility, width):
    """The radius a with mobility = faxenMidplaneParallel(2 a / width) / (6 pi mu a)."""
    return optimize.brentq(lambda a: hd.faxenMidplaneParallel(2 * a / width) * hd.stokesMobility(a, MU) - mobility,
                           0.1, width / 2 * 0.99, xtol=1e-12)


def append(path, row):
    """Adds row to the CSV at path, widening its header when the row has columns the file lacks (the sphere's and
    the ellipsoids' rows share one file); a run stopped midway keeps the rows it wrote."""
    rows = _rawRows(path) + [{k: str(v) for k, v in row.items()}]
    fields = list(dict.fromkeys(k for r in rows for k in r))
    with open(path, 'w', newline='') as handle:
        writer = csv.DictWriter(handle, fieldnames=fields, restval='')
        writer.writeheader()
        writer.writerows(rows)


def _rawRows(path):
    if not os.path.exists(path):
        return []
    with open(path) as handle:
        return list(csv.DictReader(handle))


def readRows(path):
    """The rows of a CSV that append wrote, numbers as floats; a column a row does not have is left out."""
    return [{k: (float(v) if k != 'part' else v) for k, v in r.items() if v != ''} for r in _rawRows(path)]


def runSphere(args, out):
    path = os.path.join(out, args.csvName)
    done = {(r['h'], r['level'], r['p']) for r in readRows(path)}
    center = (args.period / 2, args.period / 2, args.width / 2)
    for h, level in args.sphereCases:
        if (h, level, 1.0) not in done:
            append(path, sphereRow(args, h, level, center))


def sphereRow(args, h, level, center):
    start = time.time()
    m, its = boxMobility((args.radius,) * 3, level, h, args.width, args.period, center, (0, 3), args.platform)
    row = dict(part='sphere', p=1.0, h=h, level=level, node_spacing_over_h=args.radius / 2 ** level / h,
               M_x_box=m[0, 0], Mrot_x_box=m[3, 3], a_T_faxen=faxenRadius(m[0, 0], args.width),
               a_R_box=hd.rotationalRadius(m[3, 3], MU), iterations=its[0] + its[3], seconds=time.time() - start)
    print('sphere h = %.3f level %d: a_T (Faxen midplane) %.4f nm, a_R (box) %.4f nm  [%d CG iterations, %.0f s]'
          % (h, level, row['a_T_faxen'], row['a_R_box'], row['iterations'], row['seconds']), flush=True)
    return row


def runSlit(args, out):
    path = os.path.join(out, 'convergence_slit.csv')
    done = {(r['h'], r['level'], r['l']) for r in readRows(path)}
    width, period = 30.0, 45.0
    for h, level in args.slitCases:
        for l in args.slitHeights:
            if (h, level, l) in done:
                continue
            start = time.time()
            m, its = boxMobility((args.radius,) * 3, level, h, width, period, (period / 2, period / 2, l), (0, 2),
                                 args.platform)
            row = dict(part='slit', h=h, level=level, l=l, M_par=m[0, 0], M_perp=m[2, 2], iterations=its[0] + its[2],
                       seconds=time.time() - start)
            append(path, row)
            print('slit h = %.2f level %d l = %5.2f: M_par %.5e M_perp %.5e  [%d CG iterations, %.0f s]'
                  % (h, level, l, row['M_par'], row['M_perp'], row['iterations'], row['seconds']), flush=True)


def runEllipsoid(args, out):
    path = os.path.join(out, args.csvName)
    done = {(r['h'], r['level'], r['p']) for r in readRows(path)}
    center = (args.period / 2, args.period / 2, args.width / 2)
    # p = 0.3 first: the thinnest body is the question (is Fig. 5's deviation resolution?).
    for p in (0.3, 0.5):
        for h, level in args.ellipsoidCases:
            if (h, level, p) not in done:
                append(path, ellipsoidRow(args, p, h, level, center))


def ellipsoidRow(args, p, h, level, center):
    start = time.time()
    m, its = boxMobility((SEMI_MAJOR, SEMI_MAJOR * p, SEMI_MAJOR * p), level, h, args.width, args.period,
                         center, (0, 1, 3), args.platform)
    row = dict(part='ellipsoid', p=p, h=h, level=level, node_spacing_over_h=SEMI_MAJOR / 2 ** level / h,
               M_x_box=m[0, 0], M_y_box=m[1, 1], Mrot_x_box=m[3, 3],
               iterations=sum(its.values()), seconds=time.time() - start)
    print('ellipsoid p = %.1f h = %.3f level %d: M_x %.5e M_y %.5e Mrot_x %.5e  [%d CG iterations, %.0f s]'
          % (p, h, level, row['M_x_box'], row['M_y_box'], row['Mrot_x_box'], row['iterations'],
             row['seconds']), flush=True)
    return row


def runFine(args, out):
    """--fine: at each h in turn (coarsest first, so that a stopped run leaves whole spacings), the sphere and the
    p = 0.3 and 0.5 ellipsoids at FINE_LEVEL."""
    path = os.path.join(out, args.csvName)
    done = {(r['h'], r['level'], r['p']) for r in readRows(path)}
    center = (args.period / 2, args.period / 2, args.width / 2)
    for h in FINE_SPACINGS:
        if (h, FINE_LEVEL, 1.0) not in done:
            append(path, sphereRow(args, h, FINE_LEVEL, center))
        for p in (0.3, 0.5):
            if (h, FINE_LEVEL, p) not in done:
                append(path, ellipsoidRow(args, p, h, FINE_LEVEL, center))


def fig05Reference():
    """fig05's full-size unbounded mobilities by p (h = 1, level 4), or None if its CSV is missing."""
    if not os.path.exists(FIG05_CSV):
        return None
    with open(FIG05_CSV) as handle:
        return {float(r['p']): {k: float(v) for k, v in r.items()} for r in csv.DictReader(handle)}


def analyse(args, out):
    rows = readRows(os.path.join(out, 'convergence_h.csv'))
    spheres = {(r['h'], int(r['level'])): r for r in rows if r['part'] == 'sphere'}
    reference = fig05Reference()
    summary = {}
    if (1.0, 4) in spheres and reference is not None and not args.quick:
        # The box's continuum correction of the rotational radius, from the h = 1 level-4 pair.
        unboundedRot = reference[1.0]['Mrot_axial']
        rotShift = unboundedRot - spheres[(1.0, 4)]['Mrot_x_box']
        faxenBias = spheres[(1.0, 4)]['a_T_faxen'] - hd.stokesRadius(
            (reference[1.0]['M_axial'] + reference[1.0]['M_transverse_y'] + reference[1.0]['M_transverse_z']) / 3, MU)
        print('\nh = 1, level 4: Faxen-midplane radius in the 24 nm box minus fig05\'s extrapolated radius: %+.4f nm '
              '(the continuum bias of the box, the same at every h)' % faxenBias)
    else:
        rotShift, faxenBias = 0.0, 0.0
    print('\nSphere r = %g nm: effective radii against h (a_R with the box\'s rotational correction %s)'
          % (args.radius, 'from h = 1' if rotShift else 'not applied'))
    print('%6s %5s %9s %10s %10s %10s' % ('h', 'level', 'spacing/h', 'a_T', 'a_R', 'delta_T/h'))
    for (h, level), r in sorted(spheres.items(), key=lambda kv: (-kv[0][0], kv[0][1])):
        r['a_R'] = hd.rotationalRadius(r['Mrot_x_box'] + rotShift, MU)
        r['a_T'] = r['a_T_faxen'] - faxenBias
        print('%6.2f %5d %9.3f %10.4f %10.4f %10.4f' % (h, level, r['node_spacing_over_h'], r['a_T'], r['a_R'],
                                                      (r['a_T'] - args.radius) / h))
    scaled = [spheres[k] for k in ((1.0, 4), (0.75, 4), (0.5, 5)) if k in spheres]
    scaled5 = [spheres[k] for k in ((1.0, 4), (0.75, 5), (0.5, 5)) if k in spheres]
    for label, series in (('level 4, 4, 5 (spacing 0.31, 0.42, 0.31 h)', scaled),
                          ('level 4, 5, 5 (spacing 0.31, 0.21, 0.31 h)', scaled5)):
        if len(series) == 3:
            hs = [r['h'] for r in series]
            for key in ('a_T', 'a_R'):
                q, C, d0 = observedOrder(hs, [r[key] - args.radius for r in series])
                summary[(label, key)] = (q, C, d0)
                print('  %s, %s: delta = %.4f, %.4f, %.4f nm; observed order %.2f, Richardson limit delta(0) = %+.4f nm'
                      % (label, key, *[r[key] - args.radius for r in series], q, d0))
    if not args.quick and reference is not None:
        ellipsoidTable(rows, spheres, reference, out)
    slitTable(args, out, spheres)
    plot(args, out, spheres, rows, reference)
    return spheres, summary


def ellipsoidTable(rows, spheres, reference, out):
    ellipsoids = [r for r in rows if r['part'] == 'ellipsoid']
    if not ellipsoids:
        return
    base = {r['p']: r for r in ellipsoids if r['h'] == 1.0 and int(r['level']) == 4}
    print('\nEllipsoids: box mobilities shifted by fig05\'s h = 1 finite-size correction; theory with the sphere\'s '
          'thickness at the same h and level')
    print('%5s %6s %5s %10s %10s %12s %12s %10s %10s' % ('p', 'h', 'level', 'delta_T', 'delta_R', 'mean/Perrin-1',
                                                       'spin/CW-1', 'Perrin_nom', 'CW_nom'))
    table = []
    for r in sorted(ellipsoids, key=lambda r: (-r['p'], -r['h'], r['level'])):
        key = (r['h'], int(r['level']))
        if r['p'] not in base or key not in spheres:
            continue
        ref, b = reference[r['p']], base[r['p']]
        mx = r['M_x_box'] + ref['M_axial'] - b['M_x_box']
        # The transverse mobility along the walls (y); unbounded, y and z are the same (fig05's y/z check).
        my = r['M_y_box'] + ref['M_transverse_y'] - b['M_y_box']
        spin = r['Mrot_x_box'] + ref['Mrot_axial'] - b['Mrot_x_box']
        mean = (mx + 2 * my) / 3
        dT, dR = spheres[key]['a_T'] - SEMI_MAJOR, spheres[key]['a_R'] - SEMI_MAJOR
        a, c = SEMI_MAJOR, SEMI_MAJOR * r['p']
        perrin = float(hd.perrinMobility(a + dT, (c + dT) / (a + dT), MU))
        cw = float(hd.chwangWuRotationalMobility(a + dR, c + dR, MU))
        row = dict(p=r['p'], h=r['h'], level=int(r['level']), delta_T=dT, delta_R=dR, M_mean=mean, M_spin=spin,
                   rel_mean_vs_perrin_effective=mean / perrin - 1, rel_spin_vs_chwangWu_effective=spin / cw - 1,
                   rel_mean_vs_perrin_nominal=mean / float(hd.perrinMobility(a, r['p'], MU)) - 1,
                   rel_spin_vs_chwangWu_nominal=spin / float(hd.chwangWuRotationalMobility(a, c, MU)) - 1)
        table.append(row)
        print('%5.2f %6.2f %5d %10.4f %10.4f %+12.4f %+12.4f %+10.4f %+10.4f' % (
            r['p'], r['h'], r['level'], dT, dR, row['rel_mean_vs_perrin_effective'], row['rel_spin_vs_chwangWu_effective'],
            row['rel_mean_vs_perrin_nominal'], row['rel_spin_vs_chwangWu_nominal']))
    with open(os.path.join(out, 'convergence_ellipsoid_summary.csv'), 'w', newline='') as handle:
        writer = csv.DictWriter(handle, fieldnames=list(table[0]))
        writer.writeheader()
        writer.writerows(table)


def slitTable(args, out, spheres):
    rows = readRows(os.path.join(out, 'convergence_slit.csv'))
    if not rows:
        return
    print('\nSphere in the 30 nm slit (period 45 nm): M / M0 with M0 = 1/(6 pi mu a_T) of the same h and level, '
          'against the LSA (Brenner) and the two-wall mobility exact to O(x^3), with a = a_T')
    print('%6s %5s %6s %9s %9s %10s %10s %10s %10s' % ('h', 'level', 'l', 'M_par/M0', 'M_perp/M0', 'par/LSA-1',
                                                      'perp/LSA-1', 'par/O3-1', 'perp/O3-1'))
    for r in sorted(rows, key=lambda r: (r['l'], -r['h'], r['level'])):
        key = (r['h'], int(r['level']))
        if key not in spheres or 'a_T' not in spheres[key]:
            continue
        a = spheres[key]['a_T']
        M0 = hd.stokesMobility(a, MU)
        par = float(hd.lsaMobility(M0, a, r['l'], 30.0, 'parallel', 'higher-order'))
        perp = float(hd.lsaMobility(M0, a, r['l'], 30.0, 'perpendicular', 'higher-order'))
        exactPar = float(hd.twoWallMobility(M0, a, r['l'], 30.0, 'parallel'))
        exactPerp = float(hd.twoWallMobility(M0, a, r['l'], 30.0, 'perpendicular'))
        r.update(M_par_over_M0=r['M_par'] / M0, M_perp_over_M0=r['M_perp'] / M0, rel_par=r['M_par'] / par - 1,
                 rel_perp=r['M_perp'] / perp - 1, rel_par_exact3=r['M_par'] / exactPar - 1,
                 rel_perp_exact3=r['M_perp'] / exactPerp - 1)
        print('%6.2f %5d %6.2f %9.4f %9.4f %+10.4f %+10.4f %+10.4f %+10.4f' % (
            r['h'], r['level'], r['l'], r['M_par_over_M0'], r['M_perp_over_M0'], r['rel_par'], r['rel_perp'],
            r['rel_par_exact3'], r['rel_perp_exact3']))


def plot(args, out, spheres, rows, reference):
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    for level, marker in ((3, 'd'), (4, 'o'), (5, 's')):
        pts = sorted((h, r) for (h, lev), r in spheres.items() if lev == level)
        if pts:
            left.plot([h for h, _ in pts], [r['a_T'] - args.radius for _, r in pts], marker + '-', color='C0',
                      label='translation, level %d' % level)
            left.plot([h for h, _ in pts], [r['a_R'] - args.radius for _, r in pts], marker + '--', color='C3',
                      label='rotation, level %d' % level)
    left.set_xlim(0, 1.1)
    left.set_ylim(bottom=0)
    left.set_xlabel('grid spacing h (nm)')
    left.set_ylabel('a_eff - r (nm)')
    left.set_title('shell sphere r = %g nm: effective radius' % args.radius)
    left.legend(fontsize=8)
    summary = os.path.join(out, 'convergence_ellipsoid_summary.csv')
    if os.path.exists(summary):
        with open(summary) as handle:
            table = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(handle)]
        for p, colour in ((0.5, 'C1'), (0.3, 'C2')):
            pts = sorted((r['h'], r) for r in table if r['p'] == p)
            right.plot([h for h, _ in pts], [r['rel_mean_vs_perrin_effective'] for _, r in pts], 'o-', color=colour,
                       label='p = %.1f, mean / Perrin(+delta) - 1' % p)
            right.plot([h for h, _ in pts], [r['rel_spin_vs_chwangWu_effective'] for _, r in pts], 's--', color=colour,
                       label='p = %.1f, spin / Chwang-Wu(+delta) - 1' % p)
        right.axhline(0, color='k', lw=0.5)
        right.set_xlim(0, 1.1)
        right.set_xlabel('grid spacing h (nm)')
        right.set_ylabel('relative deviation')
        right.set_title('ellipsoids against theory with the sphere\'s thickness')
        right.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, 'convergence_h.png'), dpi=120)
    plt.close(fig)


COMMITTED_CONVERGENCE_CSV = os.path.join(HERE, 'results', 'convergence_h', 'convergence_h.csv')
FINE_QUANTITIES = ('mean_nominal', 'spin_nominal', 'mean_effective', 'spin_effective')


def fineAnalysis(out):
    """Tables, convergence_fine_summary.csv, convergence_fine_extrapolation.csv and convergence_fine.png from
    convergence_fine.csv; returns the extrapolation rows."""
    reference = fig05Reference()
    fineRows = readRows(os.path.join(out, 'convergence_fine.csv'))
    hs, spheres, bodies = sc.convergenceTable(fineRows, readRows(COMMITTED_CONVERGENCE_CSV), reference)
    print('\nLevel %d at every h (box H = 24 nm, period 48 nm; continuum shifts from h = 1, level 4, and fig05)' % FINE_LEVEL)
    print('%7s %8s %8s | %-41s | %-41s' % ('h', 'a_T-5', 'a_R-5', 'p = 0.5: mean, spin nominal; effective',
                                          'p = 0.3: mean, spin nominal; effective'))
    summary = []
    for h in hs:
        cells = []
        for p in (0.5, 0.3):
            d = bodies.get((p, h))
            cells.append(' '.join('%+9.4f' % d[k] for k in FINE_QUANTITIES) if d else '(not run)')
            if d:
                summary.append(dict(p=p, h=h, level=FINE_LEVEL, delta_T=spheres[h][0] - SEMI_MAJOR,
                                    delta_R=spheres[h][1] - SEMI_MAJOR, **d))
        print('%7.4f %8.4f %8.4f | %s | %s' % (h, spheres[h][0] - SEMI_MAJOR, spheres[h][1] - SEMI_MAJOR, *cells))
    extrapolation = []
    series = {('sphere', 'delta_T'): [spheres[h][0] - SEMI_MAJOR for h in hs],
              ('sphere', 'delta_R'): [spheres[h][1] - SEMI_MAJOR for h in hs]}
    for p in (0.5, 0.3):
        have = [h for h in hs if (p, h) in bodies]
        if have == hs:
            for k in FINE_QUANTITIES:
                series[('p=%g' % p, k)] = [bodies[(p, h)][k] for h in hs]
    print('\nObserved order q and limit v0 of v = v0 + C h^q: each three consecutive h, and a least-squares fit of all')
    for (body, name), values in series.items():
        cells = []
        if len(hs) >= 3:
            for triplet, q, v0 in sc.orderSequence(hs, values):
                extrapolation.append(dict(body=body, quantity=name, fit='h=' + '/'.join('%.4g' % h for h in triplet),
                                          order=q, limit=v0, rms=0.0))
                cells.append('q %5.2f -> %+8.4f' % (q, v0))
        if len(hs) >= 4:
            v0, C, q, rms = sc.powerLawFit(hs, values)
            extrapolation.append(dict(body=body, quantity=name, fit='least-squares', order=q, limit=v0, rms=rms))
            cells.append('fit q %5.2f -> %+8.4f (rms %.1e)' % (q, v0, rms))
        print('  %-7s %-15s %s' % (body, name, ' | '.join(cells)))
    for name, rows in (('convergence_fine_summary.csv', summary), ('convergence_fine_extrapolation.csv', extrapolation)):
        if rows:
            with open(os.path.join(out, name), 'w', newline='') as handle:
                writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
                writer.writeheader()
                writer.writerows(rows)
    plotFine(out, hs, spheres, bodies, extrapolation)
    return extrapolation


def plotFine(out, hs, spheres, bodies, extrapolation):
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    left.plot(hs, [spheres[h][0] - SEMI_MAJOR for h in hs], 'o-', color='C0', label='translation, a_T - 5 nm')
    left.plot(hs, [spheres[h][1] - SEMI_MAJOR for h in hs], 's--', color='C3', label='rotation, a_R - 5 nm')
    left.set_xlim(0, 0.55)
    left.set_ylim(bottom=0)
    left.set_xlabel('grid spacing h (nm)')
    left.set_ylabel('thickness (nm)')
    left.set_title('sphere, level %d: hydrodynamic thickness' % FINE_LEVEL)
    left.legend(fontsize=8)
    limits = {(r['body'], r['quantity']): r['limit'] for r in extrapolation if r['fit'] == 'least-squares'}
    for p, colour in ((0.5, 'C1'), (0.3, 'C2')):
        pts = [h for h in hs if (p, h) in bodies]
        for key, marker, label in (('mean_nominal', 'o-', 'mean / Perrin - 1'), ('spin_nominal', 's--', 'spin / Chwang-Wu - 1'),
                                   ('mean_effective', 'o:', 'mean, with thickness'), ('spin_effective', 's:', 'spin, with thickness')):
            right.plot(pts, [bodies[(p, h)][key] for h in pts], marker, color=colour, ms=4,
                       label='p = %.1f, %s' % (p, label), alpha=1.0 if 'nominal' in key else 0.6)
            if ('p=%g' % p, key) in limits:
                right.plot([0], [limits[('p=%g' % p, key)]], marker[0], color=colour, mfc='none', ms=8)
    right.axhspan(-0.03, 0.03, color='0.9', zorder=0)
    right.axhline(0, color='k', lw=0.5)
    right.set_xlim(-0.02, 0.55)
    right.set_xlabel('grid spacing h (nm)')
    right.set_ylabel('relative deviation')
    right.set_title('ellipsoids, level %d (open: limit h -> 0; band: 3%%)' % FINE_LEVEL)
    right.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(os.path.join(out, 'convergence_fine.png'), dpi=120)
    plt.close(fig)


def main():
    args = options()
    os.makedirs(args.output, exist_ok=True)
    start = time.time()
    if args.fine:
        if not args.analyse_only:
            runFine(args, args.output)
        fineAnalysis(args.output)
        print('\nwrote %s/convergence_fine.csv, convergence_fine_summary.csv and convergence_fine.png; run time %.0f s'
              % (args.output, time.time() - start))
        return
    if not args.analyse_only:
        if 'sphere' in args.parts:
            runSphere(args, args.output)
        if 'slit' in args.parts:
            runSlit(args, args.output)
        if 'ellipsoid' in args.parts:
            runEllipsoid(args, args.output)
    analyse(args, args.output)
    print('\nwrote %s/convergence_h.csv and convergence_h.png; run time %.0f s' % (args.output, time.time() - start))


if __name__ == '__main__':
    main()
