"""Fig. 5 at small p: the level-6 series of examples/convergence_h.py --fine (h = 0.5, 0.4, 1/3, 0.25 nm, one icosphere
level at every h), committed in examples/results/convergence_h/convergence_fine.csv. The deviations from Perrin and
Chwang-Wu and their extrapolation in h are recomputed here from the committed mobilities
(openmmselm.paper.shellconvergence), with the box's continuum shift from the committed h = 1 run and fig05. No live
solve: the cheapest case of the series (h = 0.5 nm) takes minutes."""
import os

import numpy as np
import pytest

from openmmselm.paper import shellconvergence as sc
from openmmselm.physics import hydrodynamics as hd
from openmmselm.physics.models import WATER_VISCOSITY as MU

RESULTS = os.path.join(os.path.dirname(__file__), '..', '..', 'examples', 'results')
QUANTITIES = ('mean_nominal', 'spin_nominal', 'mean_effective', 'spin_effective')


@pytest.fixture(scope='module')
def series():
    rows = sc.readRows(os.path.join(RESULTS, 'convergence_h', 'convergence_fine.csv'))
    base = sc.readRows(os.path.join(RESULTS, 'convergence_h', 'convergence_h.csv'))
    fig05 = sc.readFig05(os.path.join(RESULTS, 'fig05_ellipsoid_mobility', 'fig05_ellipsoid_mobility.csv'))
    return rows, base, fig05, sc.convergenceTable(rows, base, fig05)


def test_the_fine_series_is_one_level_at_four_spacings(series):
    rows, _, _, (hs, spheres, bodies) = series
    assert hs == pytest.approx([0.5, 0.4, 1 / 3, 0.25])
    assert {int(r['level']) for r in rows} == {6}
    assert set(bodies) == {(p, h) for p in (0.5, 0.3) for h in hs}


def test_fig05_at_small_p_extrapolates_to_perrin_and_chwang_wu_within_3_percent(series):
    """For p = 0.5 and 0.3, the orientation-averaged translation against Perrin and the spin against Chwang-Wu, each
    with the nominal semi-axes and with the sphere's thickness at the same h added: v(h) = v0 + C h^q through each
    three consecutive spacings (0.5, 0.4, 1/3 and 0.4, 1/3, 0.25 nm) and a least-squares fit of all four (v0, C, q;
    rms residual below 3e-4, a tenth of the smallest step between spacings). Every limit lies within 3% of theory
    and the two ways agree within 1.5%: nominal, p = 0.5 -0.7% and -1.2% (last triplet; fit -0.8%, -0.1%), p = 0.3
    -0.7% and -1.6% (fit -0.4%, -0.7%); with the thickness -1.9%, -0.3%, -2.3%, -0.7%. The nominal readings, a
    plain convergence of the mobility, show an observed order that settles: the two triplets' orders within 0.4 of
    each other and between 0.9 and 2.5 (found 1.33/1.26, 0.95/1.14, 1.25/1.37, 1.05/1.15). (With the thickness the
    deviation mixes the body's convergence with the sphere's and is small: the p = 0.5 spin is within 1.5% of theory
    from h = 1/3 on and its triplet orders, 1.39 and 2.60, say nothing.) At h = 0.25 nm itself the p = 0.3 spin is
    still 17% below Chwang-Wu, so the extrapolation closes the gap. The same extrapolation of the box's raw
    mobilities (walls and images left in) misses theory by more than 10%: the box's continuum shift matters."""
    rows, base, fig05, (hs, spheres, bodies) = series
    raw = {(r['p'], r['h']): r for r in rows if r['part'] == 'ellipsoid'}
    for p in (0.5, 0.3):
        for key in QUANTITIES:
            values = [bodies[(p, h)][key] for h in hs]
            (_, q1, v1), (_, q2, v2) = sc.orderSequence(hs, values)
            v0, C, q, rms = sc.powerLawFit(hs, values)
            print('p = %.1f %-15s orders %.2f, %.2f; limits %+.4f, %+.4f; fit q %.2f, v0 %+.4f, rms %.1e'
                  % (p, key, q1, q2, v1, v2, q, v0, rms))
            if 'nominal' in key:
                assert 0.9 < q1 < 2.5 and 0.9 < q2 < 2.5 and abs(q1 - q2) < 0.4, (p, key)
            assert abs(v2) < 0.03 and abs(v0) < 0.03 and abs(v2 - v0) < 0.015 and rms < 3e-4, (p, key)
        assert bodies[(0.3, 0.25)]['spin_nominal'] < -0.15
        a, c = sc.SEMI_MAJOR, sc.SEMI_MAJOR * p
        boxMean = [(raw[(p, h)]['M_x_box'] + 2 * raw[(p, h)]['M_y_box']) / 3 / float(hd.perrinMobility(a, p, MU)) - 1
                   for h in hs]
        assert abs(sc.powerLawFit(hs, boxMean)[0]) > 0.10


def test_the_spheres_thickness_tends_to_the_nodes_surface(series):
    """The level-6 sphere: its translational and rotational thickness a - 5 nm falls with h at an observed order that
    settles (1.33 and 1.23 translating, 1.19 and 1.13 rotating, over the two triplets) to a limit within 0.05 nm of
    the nodes' 5 nm (1% of the radius; the box's continuum shift from h = 1 carries an error of that size)."""
    _, _, _, (hs, spheres, _) = series
    for k in (0, 1):
        values = [spheres[h][k] - sc.SEMI_MAJOR for h in hs]
        assert all(a > b > 0 for a, b in zip(values, values[1:]))
        (_, q1, v1), (_, q2, v2) = sc.orderSequence(hs, values)
        assert 1.0 < q2 < 1.5 and abs(q1 - q2) < 0.2 and abs(v2) < 0.05, (k, q1, q2, v2)


def test_power_law_fit_and_observed_order_are_exact_on_a_power_law():
    h = np.array([0.5, 0.4, 1 / 3, 0.25])
    values = -0.02 + 0.3 * h ** 1.4
    q, C, v0 = sc.observedOrder(h[:3], values[:3])
    assert (q, C, v0) == (pytest.approx(1.4), pytest.approx(0.3), pytest.approx(-0.02))
    v0, C, q, rms = sc.powerLawFit(h, values)
    assert (v0, C, q) == (pytest.approx(-0.02, abs=1e-7), pytest.approx(0.3, rel=1e-6), pytest.approx(1.4, rel=1e-6))
    assert rms < 1e-10
    assert np.isnan(sc.observedOrder(h[:3], [1.0, 2.0, 1.5])[0])
    with pytest.raises(ValueError, match='three or more spacings, not 2'):
        sc.powerLawFit(h[:2], values[:2])
