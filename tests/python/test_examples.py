"""The examples run and their numbers hold: the figure examples at reduced size (--quick), asserted against
theory or against the full-size results committed in examples/results, with tolerances set by what the
reduced size changes (stated in each test)."""
import csv
import os
import subprocess
import sys

import numpy as np
import pytest

from openmmselm.physics import hydrodynamics as hd
from openmmselm.physics.constants import BOLTZMANN
from openmmselm.physics.models import WATER_VISCOSITY as MU

EXAMPLES = os.path.join(os.path.dirname(__file__), '..', '..', 'examples')
RESULTS = os.path.join(EXAMPLES, 'results')


def run(script, *args, cwd=None):
    result = subprocess.run([sys.executable, os.path.join(EXAMPLES, script), *args], capture_output=True, text=True, cwd=cwd, env=os.environ)
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


def _number(text):
    try:
        return float(text)
    except ValueError:
        return text


def readCsv(path):
    with open(path) as handle:
        return [{k: _number(v) for k, v in row.items()} for row in csv.DictReader(handle)]


def committed(example, name=None):
    """The full-size result of an example, as committed in examples/results/<example>/<name>.csv."""
    return readCsv(os.path.join(RESULTS, example, (name or example) + '.csv'))


def rowWhere(rows, **match):
    found = [r for r in rows if all(r[k] == v for k, v in match.items())]
    assert len(found) == 1, (match, len(found))
    return found[0]


def test_xml_files_written_by_one_example_run_in_the_other(tmp_path):
    run('write_channel_xml.py', '--output', str(tmp_path))
    for name in ('system.xml', 'integrator.xml', 'state.xml'):
        assert (tmp_path / name).exists()
    out = run('run_from_xml.py', 'system.xml', 'integrator.xml', 'state.xml', '--steps', '50', '--report-interval', '10',
              '--final-state', 'final.xml', cwd=str(tmp_path))
    assert 'ran SELMChannelIntegrator' in out and '100.0%' in out
    assert (tmp_path / 'final.xml').exists()


def test_harmonic_trap_quick_run_samples_gibbs_boltzmann_and_the_full_runs_dynamics(tmp_path):
    """The main demo (Fig. 3, the paper's step, omega0 dt = 1.70) --quick: 600 steps after 100, errors from 20 batch
    means. (i) The position, kept-velocity and full-step-velocity standard deviations within 4 standard errors of
    Gibbs-Boltzmann, Maxwell and BAOAB's sqrt(kT/m (1 - omega0^2 dt^2 / 4)) (the full run, 30 000 steps, gives
    -0.4, 0.0 and +0.7 SE); the SE about 2% of each (quick: 0.023 nm, 0.00026 and 0.00021 nm/ps). (ii) The dynamics,
    which is the fluid's: the position autocorrelation C(s dt)/C(0) at s = 1-4 within 4 combined SE of the committed
    full run (examples/results/harmonic_trap: +0.230, -0.442, -0.381, -0.067, SE 0.002-0.004; quick +0.224, -0.420,
    -0.374, -0.105, SE 0.015-0.028). The particle with the fluid removed, overdamped with the bead's drag alone, has
    C(s dt) = exp(-K s dt/Upsilon) = 0.9935^s: 50 combined SE away at s = 1. (iii) The explicit exchange is refused at this step."""
    out = run('harmonic_trap.py', '--quick', '--output', str(tmp_path))
    assert 'explicit exchange is refused' in out
    quick = {r['quantity']: r for r in readCsv(tmp_path / 'harmonic_trap.csv')}
    full = {r['quantity']: r for r in committed('harmonic_trap')}
    for name in ('position_std_nm', 'velocity_std_nm_per_ps', 'full_step_velocity_std_nm_per_ps'):
        row = quick[name]
        assert row['standard_error'] < 0.04 * row['theory'], name
        assert abs(row['measured'] - row['theory']) < 4 * row['standard_error'], name
        assert abs(full[name]['measured'] - full[name]['theory']) < 4 * full[name]['standard_error'], name
    kT = BOLTZMANN * 298.15
    noFluid = np.exp(-kT * 150.0 / 56760.0)
    for lag in (1, 2, 3, 4):
        q, f = quick['position_autocorrelation_lag%d' % lag], full['position_autocorrelation_lag%d' % lag]
        combined = np.hypot(q['standard_error'], f['standard_error'])
        assert abs(q['measured'] - f['measured']) < 4 * combined, lag
        assert abs(noFluid ** lag - f['measured']) > 4 * combined, lag


# --- Fig. 5 ----------------------------------------------------------------------------------------------

def test_fig05_quick_rotation_agrees_with_the_full_run(tmp_path):
    """--quick: level-3 shells in channels H = 16, 24, 32 nm; the full run: level 4, H = 24 ... 64 nm.
    Rotation is what the quick size resolves: the walls' rotlet images go as 1/H^3, and the sphere's
    thickness delta_R, taken from the same level, absorbs most of the node density. (i) The sphere's rotational
    radius agrees with the full run's to 0.02 nm (found 0.0071 nm between levels 3 and 4 in the same quick
    boxes, 0.0078 nm between levels 4 and 5 at h = 1 in examples/convergence_h.py; the box sizes add < 0.005).
    (ii) The p = 0.5 spin against Chwang-Wu with that thickness agrees with the full run's to 5e-3 (found
    1.6e-3 from the level, 1.7e-3 from the boxes), and both show the thin body's deficit (below -5%).
    The quick translation is not asserted: from H <= 32 nm the 1/H wall series misses ~8% (its y/z check is
    13%); examples/convergence_h.py --quick checks the translational radius instead."""
    out = run('fig05_ellipsoid_mobility.py', '--quick', '--output', str(tmp_path))
    assert 'run time' in out
    quick, full = readCsv(tmp_path / 'fig05_ellipsoid_mobility.csv'), committed('fig05_ellipsoid_mobility')

    def rotationalRadius(rows):
        sphere = rowWhere(rows, p=1.0)
        return hd.rotationalRadius(np.mean([sphere[k] for k in ('Mrot_axial', 'Mrot_transverse_y', 'Mrot_transverse_z')]), MU)

    assert rotationalRadius(quick) == pytest.approx(rotationalRadius(full), abs=0.02)
    spinQuick = rowWhere(quick, p=0.5)['rel_spin_vs_chwangWu_effective']
    spinFull = rowWhere(full, p=0.5)['rel_spin_vs_chwangWu_effective']
    assert spinQuick == pytest.approx(spinFull, abs=5e-3)
    assert spinQuick < -0.05 and spinFull < -0.05


def test_fig05_full_run_in_the_papers_reading_and_with_the_shells_own_thickness():
    """The committed full run (level 4, h = 1 nm, unbounded by extrapolation) in both readings, the theory
    recomputed here. The paper's: the shell scaled to the prolate spheroid of its effective radius, a_eff and
    c = a_eff p (the paper takes a_eff = 5.45 nm for both; the shell's own are 5.557 nm translating and 5.461 nm
    rotating): the orientation-averaged translation against Perrin is -1.0% at p = 0.9, -9.9% at 0.5 and -21.4% at
    0.3, the spin against Chwang-Wu -2.6%, -23.5% and -52.1% (with 5.45 nm for both: -2.9%, -11.6%, -22.9% and
    -3.2%, -24.0%, -52.4%). The stricter: the shell's own hydrodynamic thickness (5.557 and 5.461 nm minus 5 nm)
    added to both semi-axes: -0.3%, -5.0%, -13.1% and -0.4%, -8.3%, -29.5%. Both readings find the paper's
    agreement near p = 1 and not at small p; convergence_fine.csv shows that the small-p deficit is resolution."""
    full = {r['p']: r for r in committed('fig05_ellipsoid_mobility')}
    sphere = full[1.0]
    aT = hd.stokesRadius(sphere['M_mean'], MU)
    aR = hd.rotationalRadius(sphere['Mrot_axial'], MU)
    assert (aT, aR) == (pytest.approx(5.557, abs=5e-4), pytest.approx(5.461, abs=5e-4))
    expected = {0.9: (-0.010, -0.026, -0.029, -0.032, -0.003, -0.004), 0.5: (-0.099, -0.235, -0.116, -0.240, -0.050, -0.083),
                0.3: (-0.214, -0.521, -0.229, -0.524, -0.131, -0.295)}
    for p, numbers in expected.items():
        r = full[p]

        def against(aMean, cMean, aSpin, cSpin):
            return (r['M_mean'] / float(hd.perrinMobility(aMean, cMean / aMean, MU)) - 1,
                    r['Mrot_axial'] / float(hd.chwangWuRotationalMobility(aSpin, cSpin, MU)) - 1)
        scaled = against(aT, aT * p, aR, aR * p)
        literal = against(5.45, 5.45 * p, 5.45, 5.45 * p)
        own = against(aT, 5.0 * p + aT - 5.0, aR, 5.0 * p + aR - 5.0)
        assert scaled == (pytest.approx(r['rel_mean_vs_perrin_scaled'], abs=2e-4), pytest.approx(r['rel_spin_vs_chwangWu_scaled'], abs=2e-4))
        assert own == (pytest.approx(r['rel_mean_vs_perrin_effective'], abs=2e-4), pytest.approx(r['rel_spin_vs_chwangWu_effective'], abs=2e-4))
        assert scaled + literal + own == tuple(pytest.approx(v, abs=6e-4) for v in numbers[:2] + numbers[2:4] + numbers[4:])


# --- Fig. 7 ----------------------------------------------------------------------------------------------

@pytest.fixture(scope='module')
def fig07(tmp_path_factory):
    """--quick with the full run's radius: the same level-4 shell at l = 10 and 15 nm, period 60 nm (full: 120)."""
    out = tmp_path_factory.mktemp('fig07')
    full = committed('fig07_sphere_in_slit')
    radius = full[0]['a_eff']
    stdout = run('fig07_sphere_in_slit.py', '--quick', '--effective-radius', repr(radius), '--output', str(out))
    assert 'run time' in stdout
    return readCsv(out / 'fig07_sphere_in_slit.csv'), full, radius


def test_fig07_quick_parallel_mobility_agrees_with_the_full_run_and_the_LSA(fig07):
    """The parallel mobility against the first-order LSA at l = 10 nm, and against Faxen's exact midplane series
    at l = 15 nm: the quick run (period 60 nm) agrees with the full (120 nm) to 5e-3, twice what the full run's
    own --check-period shows between these periods (2.4e-3 at l = 10, 1.5e-3 at l = 15, after the exact
    lateral-image correction); and at l = 10 the LSA holds to 1%."""
    quick, full, radius = fig07
    q, f = rowWhere(quick, l=10.0), rowWhere(full, l=10.0)
    assert q['rel_parallel_first-order'] == pytest.approx(f['rel_parallel_first-order'], abs=5e-3)
    assert abs(q['rel_parallel_first-order']) < 0.01
    M0 = hd.stokesMobility(radius, MU)
    for rows in (quick, full):
        midplane = rowWhere(rows, l=15.0)
        rows_rel = midplane['M_parallel'] / (M0 * hd.faxenMidplaneParallel(radius / 15.0)) - 1
        midplane['rel_faxen'] = rows_rel
    assert rowWhere(quick, l=15.0)['rel_faxen'] == pytest.approx(rowWhere(full, l=15.0)['rel_faxen'], abs=5e-3)


def test_fig07_perpendicular_gap_is_the_LSAs(fig07):
    """Mid-channel (l = 15 nm, x = a/l = 0.37): the perpendicular mobility agrees with the two-wall result exact to
    O(x^3) (hydrodynamics.twoWallMobility) within x^4 = 0.019 (its truncation, with a coefficient below 1: one
    wall's is -0.53 perpendicular, Faxen's midplane +0.21 parallel), in the quick and the full run, while it
    exceeds the LSA with Brenner's series by more than 10%: the LSA's first-order coefficient there is 9/4
    against the exact 1.45."""
    quick, full, radius = fig07
    x4 = (radius / 15.0) ** 4
    for rows in (quick, full):
        r = rowWhere(rows, l=15.0)
        assert abs(r['rel_perpendicular_twoWall_O3']) < x4
        assert r['rel_perpendicular_higher-order'] > 0.10


def test_fig07_full_run_perpendicular_within_the_fifth_order_two_wall_series():
    """The committed full run (period 120 nm) against the two-wall series exact to O(x^5) (recomputed here from its
    mobilities and radius). The series' own truncation next to the near wall is estimated by one wall's: Brenner's
    exact perpendicular mobility over the one-wall O(x^5) series, R = +3.2% at l = 10 nm, +1.0% at 12, +0.2% at 15;
    the exact two-wall mobility should lie between the series and the series times 1 + R. The model may differ from
    it by its own 2% (its parallel mobility is within 0.25% of the series here, and h = 1 to 0.5 nm moves its
    perpendicular deviation by 0.8%, examples/results/convergence_h): at l = 10-15 nm (x <= 0.56) the perpendicular
    M/M0 lies in [-2%, R + 2%] of the series (found +2.0%, +0.7%, +0.1%, -0.3%, -0.4%) and the parallel within 1%
    (found -0.09% to -0.24%). A model without the walls (M/M0 = 1) fails by 100%, and so does the two-wall LSA put
    in its place (-9.6% at l = 10 nm, -14.6% at 15), so the LSA's 13-17% gap is the LSA's."""
    full = committed('fig07_sphere_in_slit')
    radius = full[0]['a_eff']
    M0 = hd.stokesMobility(radius, MU)
    for l in (10.0, 11.0, 12.0, 13.5, 15.0):
        r = rowWhere(full, l=l)
        x = radius / l
        oneWall = 1 - 9 / 8 * x + x ** 3 / 2 - 135 / 256 * x ** 4 - x ** 5 / 8
        remainder = hd.brennerPerpendicular(x) / oneWall - 1
        assert 0 < remainder < 0.035
        perp = r['M_perpendicular'] / float(hd.twoWallMobility(M0, radius, l, 30.0, 'perpendicular', order=5)) - 1
        assert -0.02 < perp < remainder + 0.02, (l, perp, remainder)
        par = r['M_parallel'] / float(hd.twoWallMobility(M0, radius, l, 30.0, 'parallel', order=5)) - 1
        assert abs(par) < 0.01, (l, par)
        lsa = float(hd.lsaMobility(M0, radius, l, 30.0, 'perpendicular', 'higher-order'))
        assert not -0.02 < lsa / float(hd.twoWallMobility(M0, radius, l, 30.0, 'perpendicular', order=5)) - 1 < remainder + 0.02
        assert not -0.02 < 1 / float(hd.twoWallMobility(1.0, radius, l, 30.0, 'perpendicular', order=5)) - 1 < remainder + 0.02


def test_fig07_full_run_in_the_papers_reading():
    """The paper normalises by the simulated mid-channel mobility and compares with the LSA normalised the same way
    (Sec. 5.2.1; first-order LSA, coefficients assigned correctly). Recomputed from the committed mobilities, that
    reading agrees closely, as the paper says: within 1.3% parallel from l = 7.5 nm on and within 2.4%
    perpendicular from l = 10 nm on (+2.4% at 10, +0.4% at 12), while M/M0 itself is 13-17% above the LSA
    perpendicular: the normalisation hides the LSA's error, which is nearly the same factor at l and at the
    centre."""
    full = committed('fig07_sphere_in_slit')
    radius = full[0]['a_eff']
    M0 = hd.stokesMobility(radius, MU)
    centre = rowWhere(full, l=15.0)
    for direction, key in (('parallel', 'M_parallel'), ('perpendicular', 'M_perpendicular')):
        lsaCentre = float(hd.lsaMobility(M0, radius, 15.0, 30.0, direction, 'first-order'))
        for r in full:
            paper = (r[key] / centre[key]) / (float(hd.lsaMobility(M0, radius, r['l'], 30.0, direction, 'first-order')) / lsaCentre) - 1
            assert paper == pytest.approx(r['rel_%s_paper_normalisation' % direction], abs=1e-12)
            if direction == 'parallel' and r['l'] >= 7.5:
                assert abs(paper) < 0.013, (r['l'], paper)
            if direction == 'perpendicular' and r['l'] >= 10.0:
                assert abs(paper) < 0.025, (r['l'], paper)
    assert rowWhere(full, l=10.0)['rel_perpendicular_higher-order'] > 0.12


# --- Fig. 8 ----------------------------------------------------------------------------------------------

def test_fig08_quick_translations_agree_with_the_full_run_and_rotations_with_the_far_field_theory(tmp_path):
    """--quick: the level-3 ellipsoid, period 48 nm, gaps d = 2, 4, 10 nm (full: level 4, 90 nm). (i) The figure's
    point, the translations: M_xx and M_zz of both orientations agree with the committed full run within 3% at
    d = 4 and 10 nm and 6.5% at d = 2 nm. What the quick size changes was measured: the level-3 shell against level 4
    in the quick box is 1.0-2.3% faster at d >= 4 nm and up to 5.7% at d = 2 nm (M_zz standing, in the lubrication
    gap); the 48 nm box against the 90 nm one changes level 4 by under 0.9% (images removed exactly). A model without
    the walls (M = the unbounded M_inf) is 25-40% faster at d = 10 nm and 80-420% at d = 2 nm, and fails. (ii) At
    d = 10 nm both rotations follow the far-field rotlet theory (the walls' -(5/16), -(1/8) / (8 pi mu l^3),
    superposed) to 1% of M, in the quick and the full run (found <= 0.3% in both)."""
    out = run('fig08_ellipsoid_near_wall.py', '--quick', '--output', str(tmp_path))
    assert 'run time' in out
    quick, full = readCsv(tmp_path / 'fig08_ellipsoid_near_wall.csv'), committed('fig08_ellipsoid_near_wall')
    for orientation in ('parallel', 'perpendicular'):
        for gap in (2.0, 4.0, 10.0):
            q, f = rowWhere(quick, orientation=orientation, gap=gap), rowWhere(full, orientation=orientation, gap=gap)
            for key in ('M_xx', 'M_zz'):
                assert abs(q[key] / f[key] - 1) < (0.065 if gap == 2.0 else 0.03), (orientation, gap, key)
                unbounded = f[key] / f[key + '_over_unbounded']
                assert abs(unbounded / f[key] - 1) > 0.2, (orientation, gap, key)
    for rows in (quick, full):
        for orientation in ('parallel', 'perpendicular'):
            r = rowWhere(rows, orientation=orientation, gap=10.0)
            assert abs(r['rel_Mrot_x']) < 0.01 and abs(r['rel_Mrot_z']) < 0.01


def test_fig08_full_run_translations_converge_to_the_exact_first_reflection():
    """The committed full run against the slit's exact first reflection of the body's Stokeslet (no superposition;
    the unbounded M_inf from fig05's extrapolation): the far field holds when the gap is large against the body.
    Standing on the wall, M_xx and M_zz are within 1% of it from d = 6 nm on (found -0.65% to +0.45%) but not at
    d = 4 nm (M_zz -3.0%) or below (lubrication); lying along it, M_xx comes down to it monotonically, to within 2%
    at d = 8-10 nm (found +8.4% at 2 nm, +1.6% at 10), while M_zz, whose gap is the 2.5 nm semi-axis away from the
    centre's, is +5.1% at 10 nm. A model without walls (M = M_inf) is 28-40% above the reference at d >= 6 nm."""
    full = committed('fig08_ellipsoid_near_wall')
    standing = {r['gap']: r for r in full if r['orientation'] == 'perpendicular'}
    lying = {r['gap']: r for r in full if r['orientation'] == 'parallel'}
    for gap in (6.0, 8.0, 10.0):
        for key in ('M_xx', 'M_zz'):
            r = standing[gap]
            assert abs(r['rel_exact_' + key]) < 0.01, (gap, key)
            reference = r[key] / (1 + r['rel_exact_' + key])
            assert r[key] / r[key + '_over_unbounded'] / reference - 1 > 0.2
    assert standing[4.0]['rel_exact_M_zz'] < -0.02
    gaps = sorted(lying)
    assert all(lying[a]['rel_exact_M_xx'] > lying[b]['rel_exact_M_xx'] > 0 for a, b in zip(gaps, gaps[1:]))
    assert lying[8.0]['rel_exact_M_xx'] < 0.02 and lying[10.0]['rel_exact_M_xx'] < 0.02
    assert 0.04 < lying[10.0]['rel_exact_M_zz'] < 0.06


# --- Sec. 5.3 --------------------------------------------------------------------------------------------

def test_sec53_trimer_equivalent_aspect_ratio_full_size(tmp_path):
    """Full size (seconds): the rigid trimer's anisotropy M_axial/M_transverse gives the equivalent prolate
    spheroid p = 0.63, the paper's 0.6 to its one digit (0.55 < p < 0.65), and the run reproduces the committed
    result to 1e-6 (deterministic, up to the summation order of the platform)."""
    out = run('sec53_trimer_aspect_ratio.py', '--output', str(tmp_path))
    assert 'run time' in out
    rows, full = readCsv(tmp_path / 'sec53_trimer_aspect_ratio.csv'), committed('sec53_trimer_aspect_ratio')
    p = rowWhere(rows, model='rigid', inversion='anisotropy')['p']
    assert 0.55 < p < 0.65
    assert p == pytest.approx(rowWhere(full, model='rigid', inversion='anisotropy')['p'], rel=1e-6)


# --- Fig. 10 ---------------------------------------------------------------------------------------------

def test_fig10_quick_generalised_stokes_einstein(tmp_path):
    """--quick: one stochastic run (2000 steps, seed fixed) of two trimers at z0 = 10 nm, s = 4 nm. Every
    component of D11 and D12 meets the generalised relation D = 2 kT chi(dt)/dt within 4 standard errors (batch
    means over 20 batches; SE about 15% of D11), and the self terms lie far below 2 kT M (inertia: the steady
    flow has not formed at dt = 5 ps; D11/(2 kT M) = 0.3 in the full run)."""
    out = run('fig10_pair_mobility_diffusivity.py', '--quick', '--output', str(tmp_path))
    assert 'run time' in out
    row = readCsv(tmp_path / 'fig10_pair_diffusivity.csv')[0]
    for pair in ('11', '12'):
        for axis in ('xx', 'yy', 'zz'):
            assert abs(row['z_vs_chi_D%s_%s' % (pair, axis)]) < 4
    for axis in ('xx', 'yy', 'zz'):
        assert row['D11_over_2kTM_%s' % axis] < 0.6



def test_fig10_lag_quick_generalised_relation_at_every_lag_and_the_full_runs_D(tmp_path):
    """--quick: one run of the weakly tethered pair (z0 = 10 nm, s = 4 nm, 16 x 16 x 20 box, default schemes,
    12000 steps, seed fixed), lags 5, 10 and 25 ps. At every lag D11 and D12 (xx, zz) meet the generalised relation
    D = 2 kT chi(dt)/dt within 4 standard errors (12 blocks; SE of D11 6-15%, combined with the spread of chi over
    the 2 configurations); D11/(2 kT M11) (xx, yy, zz) agrees with the committed full run at the same lag within
    4 combined SE (quick SE 0.015-0.12, full 0.003-0.009); the inertial factor chi(dt)/(dt M) of the step responses
    (deterministic) rises with the lag from below 0.5 at 5 ps, where D11_xx is below 0.5 x 2 kT M by more than
    4 SE (found 0.29 +- 0.02): the steady flow has not formed."""
    out = run('fig10_lag_dependence.py', '--quick', '--output', str(tmp_path))
    assert 'run time' in out
    rows = sorted(readCsv(tmp_path / 'fig10_lag_dependence.csv'), key=lambda r: r['lag_ps'])
    full = committed('fig10_lag_dependence')
    assert [r['lag_ps'] for r in rows] == [5.0, 10.0, 25.0]
    for row in rows:
        for c in ('11_xx', '11_zz', '12_xx', '12_zz'):
            assert abs(row['z_vs_chi_D' + c]) < 4, (row['lag_ps'], c, row['z_vs_chi_D' + c])
        ref = rowWhere(full, scheme='crank-nicolson', z0=10.0, lag_ps=row['lag_ps'])
        for c in ('11_xx', '11_yy', '11_zz'):
            key = 'D%s_over_2kTM' % c
            assert abs(row[key] - ref[key]) < 4 * np.hypot(row['SE_' + key], ref['SE_' + key]), (row['lag_ps'], c)
    for c in ('11_xx', '11_zz'):
        phi = [r['phi' + c] for r in rows]
        assert phi[0] < 0.5 and phi[0] < phi[1] < phi[2], (c, phi)
    assert rows[0]['D11_xx_over_2kTM'] + 4 * rows[0]['SE_D11_xx_over_2kTM'] < 0.5


def test_fig10_lag_full_run_generalised_relation_errors_and_the_near_wall_drop():
    """The committed full runs (examples/results/fig10_lag_dependence: 2 x 10^6 steps each;
    default schemes and steady-stokes, z0 = 2 and 10 nm). (i) The generalised relation D = 2 kT chi(dt)/dt within 4 SE
    at every lag for D11 and D12 along x and z (128 values; found 2.8 at most, rms 1.01). (ii) At 1000 ps the self
    terms' SE is below 10% of D in every run and component (found 4.6-8.9%). (iii) Near the wall, steady-stokes at z0 = 2 nm: D11_zz/(2 kT M) at 1000 ps is within
    4 SE of the one-dimensional confinement model (overdamped diffusion at the run's mean M_zz in the potential whose
    equilibrium is the run's own distribution of centroid heights, times the trimer's shape relaxation
    phi/tether): the drop below 2 kT M is accounted for by the confinement across the wall (tether and floor) and
    the shape relaxation. The floor itself is touched rarely (a bead below z = 0.5 nm in under 2% of the
    frames). A model with no wall would not pass (iii): the run's M_zz is the near-wall one, 0.60 of M_xx."""
    full = committed('fig10_lag_dependence')
    z = [r['z_vs_chi_D' + c] for r in full for c in ('11_xx', '11_zz', '12_xx', '12_zz')]
    assert len(z) == 128 and np.max(np.abs(z)) < 4
    for r in full:
        if r['lag_ps'] == 1000.0:
            for c in ('xx', 'yy', 'zz'):
                assert r['SE_D11_' + c] < 0.10 * r['D11_' + c], (r['scheme'], r['z0'], c)
    near = rowWhere(full, scheme='steady-stokes', z0=2.0, lag_ps=1000.0)
    assert abs(near['D11_zz_over_2kTM'] - near['prediction_confined11_zz']) < 4 * near['SE_D11_zz_over_2kTM']
    assert near['floor_contact_fraction'] < 0.02
    assert near['2kTM11_zz'] < 0.7 * near['2kTM11_xx']


def test_fig10_lag_stiff_tether_the_drop_across_the_wall_follows_the_confinement():
    """The committed stiff-tether run (examples/results/fig10_lag_dependence/stiff_tether: steady-stokes, z0 = 2 nm,
    the tether across the wall k_z = 20 kJ/mol/nm^2, ten times the full runs', 1.8e6 steps, step responses at 12
    configurations). The heights are now the tether's: the centroid's spread within 5% of sqrt(kT/k_z) = 0.352 nm
    (found 0.3519), where the soft tether's run is cut by the floor to 0.63 nm against its 1.11; a bead inside the
    floor in under 1% of the frames (found 0.24%). So the confinement model from the sampled heights is within 4% of
    the Gaussian tether's own at every lag (found 1% at most), where for the soft tether the floor's cut is worth more
    than 6% at 1000 ps (found 7.6%). D11_zz/(2 kT M) follows the confinement model at every lag within 4 SE of D
    (found 2.6 at most; 0.732 +- 0.048 against 0.692 at 1000 ps) and within 3 combined SE (D's and the model's, from
    the spread of phi over the configurations; found 1.6 at most), the stiffer tether predicting the larger drop
    (0.69 against the soft tether's 0.80 at 1000 ps, more than 2 of the stiff run's SE apart)."""
    stiff = readCsv(os.path.join(RESULTS, 'fig10_lag_dependence', 'stiff_tether', 'fig10_lag_dependence.csv'))
    assert len(stiff) == 8
    kz = stiff[0]['tether_kz']
    assert kz == 20.0
    for r in stiff:
        assert r['centroid_z_sd'] == pytest.approx(np.sqrt(BOLTZMANN * 298.15 / kz), rel=0.05)
        assert r['floor_contact_fraction'] < 0.01
        gaussian = r['confinement_gaussian11_zz'] * r['phi11_zz'] / r['tether_factor11_zz']
        assert r['prediction_confined11_zz'] == pytest.approx(gaussian, rel=0.04), r['lag_ps']
        assert abs(r['D11_zz_over_2kTM'] - r['prediction_confined11_zz']) < 4 * r['SE_D11_zz_over_2kTM'], r['lag_ps']
        modelSe = r['prediction_confined11_zz'] * r['SE_phi11_zz'] / r['phi11_zz']
        assert abs(r['D11_zz_over_2kTM'] - r['prediction_confined11_zz']) < 3 * np.hypot(r['SE_D11_zz_over_2kTM'], modelSe)
    soft = rowWhere(committed('fig10_lag_dependence'), scheme='steady-stokes', z0=2.0, lag_ps=1000.0)
    assert soft['confinement_gaussian11_zz'] / soft['confinement11_zz'] > 1.06
    last = rowWhere(stiff, lag_ps=1000.0)
    assert soft['prediction_confined11_zz'] - last['prediction_confined11_zz'] > 2 * last['SE_D11_zz_over_2kTM']


# --- grid convergence --------------------------------------------------------------------------------------

def test_convergence_quick_effective_radius_tends_to_the_shells_radius(tmp_path):
    """--quick: the r = 3 nm shell at h = 1, 0.75 (level 3) and 0.5 nm (level 4) in an 18 nm slit of period 36 nm,
    its translational radius from Faxen's midplane series (walls and images accounted for) and its rotational
    radius in the box. The blob's thickness delta = a - r shrinks with h at an observed order between 1 and 2 and
    extrapolates (delta = delta0 + C h^q through the three) to the nodes' surface: |delta0| < 0.15 nm, 5% of r
    (found q = 1.60 and delta0 = +0.075 nm for translation, 1.47 and +0.083 for rotation; the committed r = 5 nm
    run gives +0.013 and +0.048, and changing the level at fixed h moves delta0 by 0.04 nm there). Read without
    the walls (the box mobility taken as 1/(6 pi mu a)), the same mobilities extrapolate to delta0 = +1.58 nm."""
    from openmmselm.paper import shellconvergence as sc
    out = run('convergence_h.py', '--quick', '--output', str(tmp_path))
    assert 'run time' in out
    rows = sorted(readCsv(tmp_path / 'convergence_h.csv'), key=lambda r: -r['h'])
    hs = [r['h'] for r in rows]
    assert hs == [1.0, 0.75, 0.5]
    for key in ('a_T_faxen', 'a_R_box'):
        q, C, delta0 = sc.observedOrder(hs, [r[key] - 3.0 for r in rows])
        assert 1.0 < q < 2.0 and abs(delta0) < 0.15, (key, q, delta0)
    q, C, delta0 = sc.observedOrder(hs, [hd.stokesRadius(r['M_x_box'], MU) - 3.0 for r in rows])
    assert delta0 > 1.0


# --- Flows (setFluidBodyForce, setWallVelocities, getWallShearStress; not in the paper) -----------------------------

def test_colloid_poiseuille_quick_drift_spin_and_cross_stream_diffusion(tmp_path):
    """--quick: the level-3 shell (a = 5.557 nm) in a 24 nm Poiseuille channel of period 32 nm. The rigid shell's
    steady motion is deterministic: (i) it drifts along the flow only (Stokes flow is reversible and the scene
    mirror-symmetric in x: |drift_z| < 1e-9 drift_x at every height, found 2e-12 of it), and does not spin at
    mid-channel; (ii) at mid-channel (gap 6.4 nm) its drift is Faxen's u + (a^2/6) u'' within 2% (found 0.991: the
    walls' and the images' lag); (iii) the lag grows as the gap closes, the ratio falling to below 0.93 at a 1.9 nm
    gap (found 0.905; Goldman, Cox & Brenner's far field in shear near one wall, 1 - (5/16)(a/z)^3, gives 0.87
    there), and the walls slow the spin below half the local vorticity (found 0.93 and 0.88 of it). (iv) With the
    flow on, the cross-stream D_zz at mid-channel (100 Brownian windows of 0.5 ps) is kT M_zz of the rigid shell and
    of the node cloud within 4 standard errors (SE 14%)."""
    out = run('colloid_poiseuille.py', '--quick', '--output', str(tmp_path))
    assert 'run time' in out
    rows = sorted(readCsv(tmp_path / 'colloid_poiseuille.csv'), key=lambda r: -r['gap'])
    assert [r['height'] for r in rows] == [12.0, 9.0, 7.5]
    for r in rows:
        assert abs(r['drift_z']) < 1e-9 * r['drift_x']
    mid = rows[0]
    assert abs(mid['spin_y']) < 1e-9 * mid['drift_x'] / 5.557
    assert abs(mid['ratio'] - 1) < 0.02
    assert rows[0]['ratio'] > rows[1]['ratio'] > rows[2]['ratio'] and rows[2]['ratio'] < 0.93
    for r in rows[1:]:
        assert 0.8 < r['spin_ratio'] < 1.0
    for key in ('kT_Mzz_rigid', 'kT_Mzz_cloud'):
        assert abs(mid['D_zz'] - mid[key]) < 4 * mid['D_zz_se'], key
    assert mid['D_zz_se'] < 0.2 * mid['kT_Mzz_rigid']


def test_sheared_suspension_quick_effective_viscosities_from_the_wall_stress(tmp_path):
    """--quick: the Sec. 5.5 rods in a 24 x 24 x 12 nm channel, shear rate 0.03/ps, 1000 steps after 200. The fluid alone
    gives eta = mu within 4 standard errors (SE 0.6%, batch means: the estimator's noise, mostly the walls' uniform
    stress), and its mean profile is the walls' line within 0.005 nm/ps (1.4% of the wall speed; the slab means' noise
    is about 1e-3); the rods raise eta, the dilute (40) by more than 4 SE (found 1.052 +- 0.007) and the dense (200) by
    more than 4 SE beyond the dilute (found 1.231 +- 0.008); at every density the two walls' stresses sum to 0 within
    4 SE (no body force). These 100 ps follow the rods' random placement by 20 ps, and their stress is still
    relaxing: after 1000 and 3000 steps instead of 200 the dense scene gives 1.15 and 1.07 (docs/validation.md)."""
    out = run('sheared_suspension.py', '--quick', '--platform', 'CPU', '--output', str(tmp_path))
    assert 'run time' in out
    rows = {r['density']: r for r in readCsv(tmp_path / 'sheared_suspension.csv')}
    fluid, dilute, dense = rows['fluid'], rows['dilute'], rows['dense']
    assert abs(fluid['eta_over_mu'] - 1) < 4 * fluid['eta_over_mu_se'] and fluid['eta_over_mu_se'] < 0.01
    assert dilute['eta_over_mu'] - 1 > 4 * dilute['eta_over_mu_se']
    assert dense['eta_over_mu'] - dilute['eta_over_mu'] > 4 * np.hypot(dense['eta_over_mu_se'], dilute['eta_over_mu_se'])
    for r in rows.values():
        assert abs(r['stress_sum']) < 4 * r['stress_sum_se']
    profile = readCsv(tmp_path / 'sheared_suspension_profile.csv')
    wallSpeed, H = 0.36, 12.0
    for level in profile:
        assert abs(level['fluid_fluid'] - wallSpeed * (level['z'] / H - 0.5)) < 0.005
