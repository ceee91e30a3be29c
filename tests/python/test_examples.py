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


def test_harmonic_trap_demo_short_run(tmp_path):
    out = run('harmonic_trap.py', '--steps', '300', '--equilibration', '10', '--output', str(tmp_path))
    assert 'position std' in out and 'velocity std' in out and 'explicit exchange is refused' in out
    assert (tmp_path / 'harmonic_trap.png').exists() and (tmp_path / 'harmonic_trap.csv').exists()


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


# --- Fig. 8 ----------------------------------------------------------------------------------------------

def test_fig08_quick_rotation_follows_the_far_field_theory(tmp_path):
    """--quick: level-3 ellipsoid, period 48 nm (full: level 4, 90 nm). At the largest gap, d = 10 nm, both
    rotations follow the far-field rotlet theory (the walls' -(5/16), -(1/8) / (8 pi mu l^3), superposed) to
    1% of M, in the quick and in the full run (found <= 0.3% in both): the wall effect there is 0.3-2% of M
    and the theory's neglected terms are higher powers of 1/l. The quick translations are not asserted: their
    unbounded reference, extrapolated from H <= 48 nm with one wall term, is off by ~4% (fig05's quick shows the
    same)."""
    out = run('fig08_ellipsoid_near_wall.py', '--quick', '--output', str(tmp_path))
    assert 'run time' in out
    quick, full = readCsv(tmp_path / 'fig08_ellipsoid_near_wall.csv'), committed('fig08_ellipsoid_near_wall')
    for rows in (quick, full):
        for orientation in ('parallel', 'perpendicular'):
            r = rowWhere(rows, orientation=orientation, gap=10.0)
            assert abs(r['rel_Mrot_x']) < 0.01 and abs(r['rel_Mrot_z']) < 0.01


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
    4 combined SE (quick SE 0.015-0.12, full 0.004-0.02); the inertial factor chi(dt)/(dt M) of the step responses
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


# --- grid convergence --------------------------------------------------------------------------------------

def test_convergence_quick_effective_radius_shrinks_with_h(tmp_path):
    """--quick: the r = 3 nm shell at h = 1, 0.75 (level 3) and 0.5 nm (level 4) in an 18 nm slit, its
    translational radius from Faxen's midplane series. The thickness delta = a - r that the kernel adds
    shrinks at least as fast as h (first order would give ratios 0.75 and 0.67; found 0.67 and 0.60), and at
    h = 1 it is the blob's ~h/2 to 3/4 h (found 0.69 h, the unbounded extrapolation 0.67 h)."""
    out = run('convergence_h.py', '--quick', '--output', str(tmp_path))
    assert 'run time' in out
    rows = {r['h']: r for r in readCsv(tmp_path / 'convergence_h.csv')}
    delta = {h: rows[h]['a_T_faxen'] - 3.0 for h in (1.0, 0.75, 0.5)}
    assert 0.4 < delta[1.0] < 0.8
    assert delta[0.75] < 0.8 * delta[1.0]
    assert delta[0.5] < 0.8 * delta[0.75]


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
