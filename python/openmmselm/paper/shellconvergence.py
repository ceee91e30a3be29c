"""Grid convergence of the shell bodies of Figs. 5 and 7 (examples/convergence_h.py): from the rows that example
writes to the effective radii, the ellipsoids' deviations from Perrin and Chwang-Wu, and their extrapolation in h.

Every body sits at the centre of one box at every h (a slit of width H = 24 nm, square period 48 nm). The box's
continuum effects (the walls' reflections, the periodic images) do not depend on h; they are taken from the h = 1
nm, level-4 rows and fig05's extrapolation to an unbounded fluid at the same h and level
(examples/results/fig05_ellipsoid_mobility), and added to every h:
    sphere      a_T = the Faxen-midplane radius in the box minus its bias at h = 1 (fig05's unbounded radius against the
                box's); a_R from the rotational mobility plus the box's rotational shift at h = 1;
    ellipsoid   M_unbounded(h) = M_box(h) + (M_fig05 - M_box(h = 1)) for the axial and transverse translation and
                the spin, then the orientation average (M_axial + 2 M_transverse)/3 against Perrin's Eq. (60) and the
                spin against Chwang-Wu's Eq. (61), with the nominal semi-axes (5 nm and 5p nm) and with the sphere's
                thickness delta = a_eff - 5 nm at the same h and level added to both (the paper's reading of an
                effective radius).
As h -> 0 the thickness vanishes and both readings tend to the same limit, which is what the extrapolation tests.

    observedOrder(h, v)     v = v0 + C h^q through three spacings: (q, C, v0)
    orderSequence(h, v)     observedOrder over each three consecutive spacings (h descending)
    powerLawFit(h, v)       least squares v0 + C h^q through three or more spacings: (v0, C, q, rms residual)
    boxShifts(baseRows, fig05), sphereRadii(row, shifts), ellipsoidDeviations(row, radii, shifts): the steps above
    convergenceTable(rows, baseRows, fig05): all of them for the rows of one series (spacings, radii, deviations)
    readRows(path), readFig05(path): the CSV files those rows come from
"""
import csv

import numpy as np
from scipy import optimize

from ..physics import hydrodynamics as hd
from ..physics.models import WATER_VISCOSITY as MU

__all__ = ['SEMI_MAJOR', 'observedOrder', 'orderSequence', 'powerLawFit', 'boxShifts', 'sphereRadii',
           'ellipsoidDeviations', 'convergenceTable', 'readRows', 'readFig05']

#: The shells' nominal semi-major axis (nm): the sphere's radius and the ellipsoids' a (c = p a).
SEMI_MAJOR = 5.0


def observedOrder(h, values):
    """(q, C, v0) with values = v0 + C h^q through three points, h descending; NaNs when the three are not monotone
    (no positive order fits)."""
    (h1, h2, h3), (d1, d2, d3) = h, values
    if (d1 - d2) * (d2 - d3) <= 0:
        return float('nan'), float('nan'), float('nan')
    ratio = (d1 - d2) / (d2 - d3)
    f = lambda q: (h1 ** q - h2 ** q) / (h2 ** q - h3 ** q) - ratio
    try:
        q = optimize.brentq(f, 0.05, 8.0)
    except ValueError:
        return float('nan'), float('nan'), float('nan')
    C = (d1 - d2) / (h1 ** q - h2 ** q)
    return q, C, d1 - C * h1 ** q


def orderSequence(h, values):
    """[(h of the triplet, q, v0)] for each three consecutive spacings (h descending): settled orders and limits
    show that the values are in the asymptotic range."""
    return [(tuple(h[i:i + 3]), *observedOrder(h[i:i + 3], values[i:i + 3])[::2]) for i in range(len(h) - 2)]


def powerLawFit(h, values):
    """(v0, C, q, rms residual): least squares values = v0 + C h^q (the order found by a 1-D search, v0 and C
    linear). With three spacings it is observedOrder's exact fit (residual 0); with more, the residual says how well
    one power describes them all."""
    h, values = np.asarray(h, dtype=float), np.asarray(values, dtype=float)
    if len(h) < 3:
        raise ValueError('powerLawFit: need three or more spacings, not %d' % len(h))

    def solve(q):
        design = np.column_stack([np.ones_like(h), h ** q])
        coefficients, *_ = np.linalg.lstsq(design, values, rcond=None)
        return coefficients, values - design @ coefficients

    result = optimize.minimize_scalar(lambda q: np.sum(solve(q)[1] ** 2), bounds=(0.1, 6.0), method='bounded',
                                      options={'xatol': 1e-10})
    (v0, C), residual = solve(result.x)
    return float(v0), float(C), float(result.x), float(np.sqrt(np.mean(residual ** 2)))


def boxShifts(baseRows, fig05):
    """The box's continuum shifts from the h = 1, level-4 rows of examples/convergence_h.py (baseRows: the sphere
    and ellipsoid rows of that case, dicts) and fig05's unbounded mobilities (fig05: {p: its CSV row}):
    {'faxenBias' (nm), 'rotation' (the sphere's rotational mobility), p: {'M_x', 'M_y', 'Mrot_x'} for each p}."""
    base = {r['p']: r for r in baseRows if r['h'] == 1.0 and int(r['level']) == 4}
    if 1.0 not in base:
        raise ValueError('boxShifts: no h = 1, level-4 sphere row among the base rows')
    sphere, reference = base[1.0], fig05[1.0]
    unboundedRadius = hd.stokesRadius((reference['M_axial'] + reference['M_transverse_y'] + reference['M_transverse_z']) / 3, MU)
    shifts = {'faxenBias': sphere['a_T_faxen'] - unboundedRadius, 'rotation': reference['Mrot_axial'] - sphere['Mrot_x_box']}
    for p, row in base.items():
        if p != 1.0 and p in fig05:
            shifts[p] = {'M_x': fig05[p]['M_axial'] - row['M_x_box'], 'M_y': fig05[p]['M_transverse_y'] - row['M_y_box'],
                         'Mrot_x': fig05[p]['Mrot_axial'] - row['Mrot_x_box']}
    return shifts


def sphereRadii(row, shifts):
    """(a_T, a_R) in nm of a sphere row: its unbounded translational and rotational radii."""
    return row['a_T_faxen'] - shifts['faxenBias'], hd.rotationalRadius(row['Mrot_x_box'] + shifts['rotation'], MU)


def ellipsoidDeviations(row, radii, shifts):
    """An ellipsoid row against theory: {'M_mean', 'M_spin' (unbounded), 'mean_nominal', 'spin_nominal' (over Perrin
    and Chwang-Wu with the nominal semi-axes, minus 1), 'mean_effective', 'spin_effective' (with the sphere's
    thicknesses radii - 5 nm at the same h and level added to both semi-axes)}."""
    p = row['p']
    shift = shifts[p]
    mx, my = row['M_x_box'] + shift['M_x'], row['M_y_box'] + shift['M_y']
    spin = row['Mrot_x_box'] + shift['Mrot_x']
    mean = (mx + 2 * my) / 3
    a, c = SEMI_MAJOR, SEMI_MAJOR * p
    dT, dR = radii[0] - SEMI_MAJOR, radii[1] - SEMI_MAJOR
    return {'M_mean': mean, 'M_spin': spin,
            'mean_nominal': mean / float(hd.perrinMobility(a, p, MU)) - 1,
            'spin_nominal': spin / float(hd.chwangWuRotationalMobility(a, c, MU)) - 1,
            'mean_effective': mean / float(hd.perrinMobility(a + dT, (c + dT) / (a + dT), MU)) - 1,
            'spin_effective': spin / float(hd.chwangWuRotationalMobility(a + dR, c + dR, MU)) - 1}


def convergenceTable(rows, baseRows, fig05):
    """(spacings descending, {h: (a_T, a_R)}, {(p, h): ellipsoidDeviations}) of the rows of one series (sphere and
    ellipsoid rows, one level), with the box's shifts from the h = 1 level-4 base rows and fig05's reference."""
    shifts = boxShifts(baseRows, fig05)
    spheres = {r['h']: sphereRadii(r, shifts) for r in rows if r['part'] == 'sphere'}
    bodies = {(r['p'], r['h']): ellipsoidDeviations(r, spheres[r['h']], shifts)
              for r in rows if r['part'] == 'ellipsoid' and r['h'] in spheres}
    return sorted(spheres, reverse=True), spheres, bodies


def readRows(path):
    """The rows of a CSV that examples/convergence_h.py wrote, numbers as floats; empty cells left out."""
    with open(path) as handle:
        return [{k: (float(v) if k != 'part' else v) for k, v in r.items() if v != ''} for r in csv.DictReader(handle)]


def readFig05(path):
    """fig05's committed unbounded mobilities by p ({p: row of floats})."""
    with open(path) as handle:
        return {float(r['p']): {k: float(v) for k, v in r.items()} for r in csv.DictReader(handle)}
