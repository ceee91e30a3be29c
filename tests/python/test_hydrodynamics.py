"""Tests of openmmselm.physics.hydrodynamics (the theory of Section 5) and of the checks of issue 5 against it:
the finite-size corrections, a low-level shell against Stokes, the Stokes-Einstein relation of a trimer,
and the two-wall references (the figure examples: test_examples.py).

Units: nm, ps, Da, kJ/mol; water (rho = mu = 602.2 in Da/nm^3, Da/(nm ps)).
"""

import numpy as np
import openmm as mm
import openmm.unit as unit
import pytest

from openmmselm.physics import hydrodynamics as hd
from openmmselm.physics.constants import BOLTZMANN
from openmmselm.physics.mobility import (SteadyProbe, batchMean, centroidMobility, rigidBodyResponse, stepResponse,
                                         unboundedRigidMobility)
from openmmselm.physics.models import (WATER_VISCOSITY, ShellParameters, TrimerParameters, addShell, addTrimers,
                                       channelSystem, waterIntegrator)

MU = WATER_VISCOSITY
KT = BOLTZMANN * TrimerParameters().temperature


# --- unbounded spheres and spheroids -------------------------------------------------------------------

@pytest.mark.parametrize('p', [1.0, 0.999, 0.9, 0.6, 0.3, 0.1])
def test_closed_form_spheroid_mobilities_match_jefferys_integrals(p):
    exact = hd.spheroidMobilities(5.0, 5.0 * p, MU)
    translation, rotation = hd.ellipsoidMobilities((5.0, 5.0 * p, 5.0 * p), MU)
    assert exact['axialTranslation'] == pytest.approx(translation[0], rel=1e-10)
    assert exact['transverseTranslation'] == pytest.approx(translation[1], rel=1e-10)
    assert exact['axialRotation'] == pytest.approx(rotation[0], rel=1e-10)
    assert exact['transverseRotation'] == pytest.approx(rotation[1], rel=1e-10)


def test_sphere_limits_are_stokes():
    a = 5.45
    assert hd.perrinMobility(a, 1.0, MU) == pytest.approx(1 / (6 * np.pi * MU * a), rel=1e-14)
    assert hd.chwangWuRotationalMobility(a, a, MU) == pytest.approx(1 / (8 * np.pi * MU * a ** 3), rel=1e-14)
    m = hd.spheroidMobilities(a, a, MU)
    assert m['axialTranslation'] == pytest.approx(hd.stokesMobility(a, MU), rel=1e-14)
    assert m['transverseRotation'] == pytest.approx(hd.stokesRotationalMobility(a, MU), rel=1e-14)
    # Continuity through the switch between the Taylor series and the closed forms (e = 0.02).
    below, above = hd.spheroidMobilities(1.0, np.sqrt(1 - 0.0199 ** 2), 1.0), hd.spheroidMobilities(1.0, np.sqrt(1 - 0.0201 ** 2), 1.0)
    for key in below:
        assert below[key] == pytest.approx(above[key], rel=1e-5)
    assert hd.stokesRadius(hd.stokesMobility(a, MU), MU) == pytest.approx(a)
    assert hd.rotationalRadius(hd.stokesRotationalMobility(a, MU), MU) == pytest.approx(a)


@pytest.mark.parametrize('p', [0.95, 0.6, 0.3])
def test_perrin_is_the_orientation_average_and_chwang_wu_the_spin(p):
    """Eq. (60) is (M_axial + 2 M_transverse)/3; Eq. (61) as printed is the rotation about the symmetry axis."""
    m = hd.spheroidMobilities(5.0, 5.0 * p, MU)
    assert hd.perrinMobility(5.0, p, MU) == pytest.approx((m['axialTranslation'] + 2 * m['transverseTranslation']) / 3, rel=1e-12)
    assert hd.chwangWuRotationalMobility(5.0, 5.0 * p, MU) == pytest.approx(m['axialRotation'], rel=1e-12)
    assert m['axialTranslation'] > m['transverseTranslation'] and m['axialRotation'] > m['transverseRotation']


def test_inversions_recover_the_spheroid():
    m = hd.spheroidMobilities(2.0, 1.2, MU)
    a, p = hd.equivalentSpheroid(m['axialTranslation'], m['transverseTranslation'], MU)
    assert (a, p) == (pytest.approx(2.0, rel=1e-9), pytest.approx(0.6, rel=1e-9))
    assert hd.perrinAspectRatio(hd.perrinMobility(2.0, 0.6, MU), 2.0, MU) == pytest.approx(0.6, rel=1e-9)
    with pytest.raises(ValueError):
        hd.perrinAspectRatio(0.5 * hd.stokesMobility(2.0, MU), 2.0, MU)   # slower than the sphere of that length
    with pytest.raises(ValueError):
        hd.equivalentSpheroid(1.0, 2.0, MU)                               # axial slower: not prolate


# --- walls ---------------------------------------------------------------------------------------------

def test_brenner_series_matches_happel_and_brenner_and_its_expansion():
    """Happel & Brenner's table of Brenner's lambda: l/a = 1.1276 -> 9.25, 1.5431 -> 3.036, 3.7622 -> 1.413;
    far away, 1/lambda = 1 - 9/8 x + 1/2 x^3 + O(x^4)."""
    for distance, lam in ((1.1276, 9.25), (1.5431, 3.036), (3.7622, 1.413)):
        assert 1 / hd.brennerPerpendicular(1 / distance) == pytest.approx(lam, rel=2e-3)
    x = 0.02
    assert hd.brennerPerpendicular(x) == pytest.approx(float(hd.perpendicularSeries(x, order=3)), abs=5 * x ** 4)


def test_wall_coefficients_are_assigned_correctly():
    """docs/paper-notes.md: the printed Eqs. 62-63 swap them; parallel is Faxen's 9/16, perpendicular 9/8."""
    x = 1e-3
    assert (1 - hd.faxenParallel(x)) / x == pytest.approx(9 / 16, rel=1e-5)
    assert (1 - hd.brennerPerpendicular(x)) / x == pytest.approx(9 / 8, rel=1e-5)
    M0, a, width = 1.0, 1.0, 10.0
    for l in (2.0, 5.0):
        assert hd.lsaMobility(M0, a, l, width, 'perpendicular') < hd.lsaMobility(M0, a, l, width, 'parallel') < M0
    # The LSA is symmetric about mid-channel and reduces to the single wall when the other is far away.
    assert hd.lsaMobility(M0, a, 3.0, width, 'parallel', 'higher-order') == pytest.approx(
        hd.lsaMobility(M0, a, 7.0, width, 'parallel', 'higher-order'), rel=1e-14)
    assert hd.lsaMobility(M0, a, 3.0, 1e9, 'perpendicular', 'higher-order') == pytest.approx(hd.brennerPerpendicular(1 / 3), rel=1e-6)


def test_brenner_series_converges_and_has_its_asymptotes():
    """Brenner's (1961) series: converged in its terms (200 against 800 terms to 1e-12 down to a gap of a/20);
    far away 1 - M/M0 = 9/8 x (Lorentz) to O(x^3); near contact lubrication, lambda = a/(l - a) + O(log):
    eps lambda -> 1 with eps = (l - a)/a, and the logarithm's coefficient, from eps = 1e-3 and 3e-4, is 1/5
    (Cox & Brenner's 1967 inner expansion, lambda = 1/eps + ln(1/eps)/5 + const + O(eps ln eps); found 0.19973,
    the O(eps ln eps) remainder ~2e-3 there; 1e-2 and 3e-3 give 0.1979)."""
    for x in (0.2, 0.6, 0.95):
        assert hd.brennerPerpendicular(x) == pytest.approx(hd.brennerPerpendicular(x, terms=800), rel=1e-12)
    x = 1e-4
    assert (1 - hd.brennerPerpendicular(x)) / x == pytest.approx(9 / 8, rel=1e-6)
    remainder = {}
    for eps in (1e-3, 3e-4):
        lam = 1 / hd.brennerPerpendicular(1 / (1 + eps), terms=3000)
        assert eps * lam == pytest.approx(1, rel=0.01)
        remainder[eps] = lam - 1 / eps
    assert (remainder[3e-4] - remainder[1e-3]) / np.log(1e-3 / 3e-4) == pytest.approx(1 / 5, abs=1e-3)


def test_two_wall_reflection_reproduces_faxen_and_the_single_wall_series():
    """The slit's point-force reflection (exact to O(x^3)): one wall far away, the single-wall series 9/16, 1/8
    (Faxen) and 9/8, 1/2 (Lorentz; the expansion of Brenner's series) to 1e-6; mid-channel parallel,
    Faxen's published 1.004 and 0.418 (Happel & Brenner, Eq. 7-4.39; 3 digits, so to 5e-4); symmetric about
    the midplane; and the LSA's first order (9/8 (1 + l/(L - l)), 9/4 at mid-channel) is far above the exact
    1.45 for perpendicular motion there."""
    for direction, (c1, c3) in (('parallel', (9 / 16, 1 / 8)), ('perpendicular', (9 / 8, 1 / 2))):
        got = hd.twoWallReflectionCoefficients(1.0, 1e4, direction)
        assert got == (pytest.approx(c1, rel=1e-6), pytest.approx(c3, rel=1e-6))
    c1, c3 = hd.twoWallReflectionCoefficients(15.0, 30.0, 'parallel')
    assert (c1, c3) == (pytest.approx(1.004, abs=5e-4), pytest.approx(0.418, abs=5e-4))
    c1, c3 = hd.twoWallReflectionCoefficients(15.0, 30.0, 'perpendicular')
    assert 1.4 < c1 < 1.5 < 9 / 4
    # The mobility depends on the distance to each wall only: l and L - l give the same M (x scales with l).
    for direction in ('parallel', 'perpendicular'):
        assert hd.twoWallMobility(1.0, 1.0, 4.0, 30.0, direction) == pytest.approx(
            hd.twoWallMobility(1.0, 1.0, 26.0, 30.0, direction), rel=1e-9)
    with pytest.raises(ValueError, match='direction'):
        hd.twoWallReflectionCoefficients(1.0, 3.0, 'sideways')
    with pytest.raises(ValueError, match='0 < l < width'):
        hd.twoWallReflectionCoefficients(3.0, 3.0)


def test_two_wall_series_to_fifth_order_reproduces_the_single_wall_series_brenner_and_faxen():
    """The stresslet (x^4) and double-Laplacian (x^5) terms of the slit's reflection. One wall far away: Faxen's
    45/256 and 1/16 (parallel) and 135/256 and 1/8 (perpendicular) to 1e-6. Brenner's exact perpendicular series
    minus the fifth-order series is then O(x^6) with the coefficient 0.78 (found 0.7825-0.7779 at x = 0.001-0.008 in
    50-digit arithmetic): asserted in [0.75, 0.80] at x = 0.01, 0.02, 0.04 (an error of 0.005 in c5 would move the
    ratio by 0.5 at x = 0.01). A quarter of the way across (l = L/4, x = a/l), Faxen's published series
    1 - 0.6526 x + 0.1475 x^3 - 0.131 x^4 - 0.0644 x^5 (Happel & Brenner) to its last digit; mid-channel
    the reflected flow is symmetric, so its strain and the x^4 term vanish, and the x^5 term is Faxen's 0.169
    (his midplane series' x^4 term, +0.21, is not a stresslet term: it is not reproduced)."""
    for direction, expected in (('parallel', (45 / 256, 1 / 16)), ('perpendicular', (135 / 256, 1 / 8))):
        c1, c3, c4, c5 = hd.twoWallSeriesCoefficients(1.0, 1e4, direction)
        assert (c4, c5) == (pytest.approx(expected[0], rel=1e-6), pytest.approx(expected[1], rel=1e-6))
    for x in (0.01, 0.02, 0.04):
        series = float(hd.twoWallMobility(1.0, x, 1.0, 1e4, 'perpendicular', order=5))
        # The far wall at 1e4 l adds O(1e-4 x) to c1: compare with the one-wall series' own value instead.
        oneWall = 1 - 9 / 8 * x + x ** 3 / 2 - 135 / 256 * x ** 4 - x ** 5 / 8
        assert series == pytest.approx(oneWall, abs=1e-6 * x)
        assert 0.75 < (hd.brennerPerpendicular(x) - oneWall) / x ** 6 < 0.80
    quarter = hd.twoWallSeriesCoefficients(7.5, 30.0, 'parallel')
    for got, published in zip(quarter, (0.6526, 0.1475, 0.131, 0.0644)):
        assert got == pytest.approx(published, abs=0.6 * 10 ** -(len(repr(published)) - 2))
    c1, c3, c4, c5 = hd.twoWallSeriesCoefficients(15.0, 30.0, 'parallel')
    assert abs(c4) < 1e-12 and c5 == pytest.approx(0.169, abs=5e-4)
    for direction in ('parallel', 'perpendicular'):
        for order in (4, 5):
            assert hd.twoWallMobility(1.0, 1.0, 4.0, 30.0, direction, order) == pytest.approx(
                hd.twoWallMobility(1.0, 1.0, 26.0, 30.0, direction, order), rel=1e-9)
    with pytest.raises(ValueError, match='order must be 3, 4 or 5, not 6'):
        hd.twoWallMobility(1.0, 1.0, 4.0, 30.0, 'parallel', order=6)


def test_hasimoto_and_extrapolation_helpers():
    assert hd.hasimotoCorrection(1.0, 10.0) == pytest.approx(1 - 0.2837297 + 0.00419, rel=1e-12)
    sizes = np.array([16.0, 24.0, 32.0, 48.0])
    value, coefficients, rms = hd.extrapolateInverseSize(sizes, 3.0 - 2.0 / sizes + 5.0 / sizes ** 3)
    assert value == pytest.approx(3.0, rel=1e-12) and coefficients == pytest.approx([-2.0, 5.0], rel=1e-8) and rms < 1e-12


# --- finite size in the channel: the lateral-periodic correction ----------------------------------------

def blobMobilities(period, height, width=16):
    """A single particle's steady mobility along x and along z (ps/Da) in a channel of the given period."""
    system = channelSystem((period, period, width))
    system.addParticle(1e4)
    probe = SteadyProbe(system, [[period / 2, period / 2, height]], waterIntegrator((period, period, width), 0.1, 5.676e4, 0),
                        'Reference')
    return probe.velocities([[1.0, 0, 0]])[0, 0], probe.velocities([[0, 0, 1.0]])[0, 2]


@pytest.mark.parametrize('height', [8.0, 4.0])
def test_lateral_periodic_correction_removes_the_period_dependence(height):
    """A blob in a 16 nm channel, periods 32, 48 and 64 nm: the raw parallel mobilities differ by 1-3%; after
    subtracting 3 z0^2 (H - z0)^2 / (2 mu H^3 L^2) they agree to 1e-3 from L = 2 H and 2e-4 from L = 3 H (what
    remains is the images' screened shear modes, ~ exp(-pi L/H)); the perpendicular mobility has no 1/L^2 term."""
    mobility = {L: blobMobilities(L, height) for L in (32, 48, 64)}
    corrected = {L: m[0] - hd.lateralPeriodicCorrection(height, 16, L, MU) for L, m in mobility.items()}
    assert abs(mobility[32][0] / mobility[64][0] - 1) > 1e-2
    assert corrected[32] == pytest.approx(corrected[64], rel=1e-3)
    assert corrected[48] == pytest.approx(corrected[64], rel=2e-4)
    assert mobility[32][1] == pytest.approx(mobility[64][1], rel=2e-4)


def test_plane_averaged_pair_mobility_is_the_grids_mean_flow():
    """A force along x on one bead at z0 = 6.1 nm in a 8 x 6 x 12 channel; unforced probe beads on every lattice
    shift of the plane (x, y) = (i + 0.37, j + 0.61) at heights more than a kernel's reach (2 nm) from z0 and from
    the walls. Their steady velocities average to the plane mean of the interpolated flow (the kernel's weights
    sum to one over lattice shifts), i.e. the k = 0 mode, which on the grid is the tent
    z< (H - z>)/(mu A H) exactly: one direct steady solve, so the agreement is to round-off."""
    nx, ny, nz, z0 = 8, 6, 12, 6.1
    heights = [2.2, 3.0, 9.0, 9.8]
    probes = [[i + 0.37, j + 0.61, z] for z in heights for i in range(nx) for j in range(ny)]
    system = channelSystem((nx, ny, nz))
    for _ in range(len(probes) + 1):
        system.addParticle(1e4)
    probe = SteadyProbe(system, [[3.2, 2.9, z0]] + probes, waterIntegrator((nx, ny, nz), 0.1, 5.676e4, 0), 'Reference')
    forces = np.zeros((len(probes) + 1, 3))
    forces[0, 0] = 1.0
    v = probe.velocities(forces)[1:, 0].reshape(len(heights), nx * ny)
    theory = hd.planeAveragedPairMobility(z0, heights, nz, MU, nx * ny)
    np.testing.assert_allclose(v.mean(axis=1), theory, rtol=1e-9)
    # The tent: zero at the walls, symmetric, and the jump of its slope at z0 is the force per area over mu.
    assert hd.planeAveragedPairMobility(z0, [0.0, nz], nz, MU, 48) == pytest.approx([0.0, 0.0], abs=1e-20)
    e = 1e-3
    kink = (hd.planeAveragedPairMobility(z0, z0 + e, nz, MU, 48) - 2 * hd.planeAveragedPairMobility(z0, z0, nz, MU, 48)
            + hd.planeAveragedPairMobility(z0, z0 - e, nz, MU, 48)) / e
    assert kink == pytest.approx(-1 / (MU * 48), rel=1e-6)


# --- a low-level shell against Stokes ------------------------------------------------------------------

SMALL_SHELL = ShellParameters(radius=3.0, level=3)      # 642 nodes, bonds 0.33-0.42 nm (about h/2, as Table 1)


@pytest.fixture(scope='module')
def smallShellUnbounded():
    def addBody(system, center):
        shell = addShell(system, center, params=SMALL_SHELL)
        return shell.indices, shell.positions
    return unboundedRigidMobility(addBody, SMALL_SHELL.drag, heights=(16, 24, 32, 48), columns=(0, 2, 3),
                                  translationPowers=(1, 3), rotationPowers=(3, 5), platform='Reference')


def test_small_shell_unbounded_mobility_is_stokes_with_a_blurred_radius(smallShellUnbounded):
    """The r = 3 nm level-3 shell in channels H = 16 ... 48 nm (period 1.5 H): images removed exactly, walls
    extrapolated in 1/H. (i) The along-wall (x) and across-wall (z) extrapolations, whose finite-size
    corrections differ by 30%, agree to 2e-3 (found: 3e-4). (ii) The translational and rotational hydrodynamic
    radii, 1/(6 pi mu M) and (8 pi mu M_rot)^(-1/3), are r + delta with 0.25 h < delta < 0.75 h: the kernel
    spreads each node's force over about 2 h, so the no-slip surface lies about h/2 outside the nodes (found:
    0.67 h and 0.51 h; the r = 5 nm level-4 shell of fig05 gives 0.56 h and 0.46 h, the paper 0.45 h)."""
    m = smallShellUnbounded
    assert m.mobility[0, 0] == pytest.approx(m.mobility[2, 2], rel=2e-3)
    assert abs(m.corrected[0, 0, 0] / m.corrected[0, 2, 2] - 1) > 0.2         # the corrections really differ
    translation = hd.stokesRadius((m.mobility[0, 0] + m.mobility[2, 2]) / 2, MU)
    rotation = hd.rotationalRadius(m.mobility[3, 3], MU)
    for radius in (translation, rotation):
        assert SMALL_SHELL.radius + 0.25 < radius < SMALL_SHELL.radius + 0.75


@pytest.mark.parametrize('cells', [24, 32])
def test_small_shell_in_a_channel_is_stokes_with_faxens_midplane_correction(smallShellUnbounded, cells):
    """At mid-channel of a slit of width H and period 3 H, the parallel mobility minus the images' exact excess is
    M0 (1 - 1.004 x + 0.418 x^3 + 0.21 x^4 - 0.169 x^5), x = 2 a / H (Faxen), with a and M0 = 1/(6 pi mu a) from
    the unbounded extrapolation (x = 0.31 and 0.23). Tolerance 5e-3 (found: 7e-4 and 1.7e-3): the series'
    next terms, O(x^6) ~ 1e-3, the images' screened shear modes at this period, (6 pi a/H) exp(-3 pi) ~ 3e-4,
    and the icosphere's small anisotropy."""
    radius = hd.stokesRadius(smallShellUnbounded.mobility[0, 0], MU)
    period = 3 * cells
    system = channelSystem((period, period, cells))
    shell = addShell(system, (period / 2, period / 2, cells / 2), params=SMALL_SHELL)
    probe = SteadyProbe(system, shell.positions, waterIntegrator((period, period, cells), 0.1, SMALL_SHELL.drag, 0), 'Reference')
    response = rigidBodyResponse(probe, [shell.indices], [[1, 0, 0, 0, 0, 0]])
    excess = hd.lateralPeriodicCorrection(shell.positions[:, 2], cells, period, MU)
    x = 2 * radius / cells
    assert response.velocity[0, 0] - excess == pytest.approx(hd.stokesMobility(radius, MU) * hd.faxenMidplaneParallel(x), rel=5e-3)


# --- Stokes-Einstein for one trimer --------------------------------------------------------------------
#
# One Table 2 trimer (water reading, dt = 0.1 ps, T = 298.15 K) in the middle of a 12^3 nm channel, its centroid
# tethered in z only (k = 2 kJ/mol/nm^2: it stays within ~2 nm of mid-channel; the tether changes dX over dt by
# k M dt / 2 ~ 3e-4). Displacements over dt = 50 steps (5 ps, Table 2), intervals starting every 10 steps;
# D = <dX^2>/(2 dt) per axis (the standard convention; the paper's D = 2 kT M is twice this). Standard errors
# are batch means over 20 blocks of the run, each block ~100 ps, far longer than the 5 ps correlation of the
# overlapping intervals. The trimer rotates freely; the steady mobility M (the centroid's response to a force
# split over the three beads, from the probe) is averaged along the run at the start of every interval.
#
# With the inertial (default) fluid the steady Stokes flow takes the channel's viscous time H^2/(pi^2 nu)
# = 15 ps to form, so at dt = 5 ps the displacement is far from M F dt: the fluctuation-dissipation theorem
# gives instead <dX^2>(t)/2 = kT chi(t), chi the mean displacement per unit force switched on at 0, from rest
# (openmmselm.physics.mobility.stepResponse, from 12 configurations of the run). That generalised Stokes-Einstein
# relation is what the run must meet; chi(dt)/(M dt) = 0.3 here, so kT M itself is far off. The quasi-steady 'steady-stokes' scheme has no
# fluid inertia, and D = kT M up to the trimer's internal (bond) relaxation, chi(dt)/(M dt) - 1 ~ -1%.

SE_CELLS = 12
SE_LAG, SE_STRIDE = 50, 10
SE_STEPS = {'crank-nicolson': 120000, 'steady-stokes': 80000}
_trajectories = {}


def trimerTrajectory(scheme, chiSamples=12):
    """(D per axis as an Estimate, kT <M> per axis, kT <chi(dt)>/dt per axis, <chi>/(<M> dt)), M and chi averaged
    over the run (M at the start of every interval, chi from chiSamples configurations of the run)."""
    if scheme in _trajectories:
        return _trajectories[scheme]
    params = TrimerParameters()
    system = channelSystem((SE_CELLS,) * 3)
    trimer = addTrimers(system, (SE_CELLS / 2,) * 3, (1, 1, 1))
    tether = mm.CustomCentroidBondForce(1, '0.5*kz*(z1-zc)^2')
    tether.addGlobalParameter('kz', 2.0)
    tether.addGlobalParameter('zc', SE_CELLS / 2)
    tether.addGroup([int(i) for i in trimer.indices[0]])
    tether.addBond([0], [])
    system.addForce(tether)
    integrator = waterIntegrator((SE_CELLS,) * 3, params.stepSize, params.drag, params.temperature)
    integrator.setFluidScheme(scheme)
    integrator.setRandomNumberSeed(20180101)
    beads = trimer.indices[0]
    deltaT = SE_LAG * params.stepSize

    context = mm.Context(system, integrator, mm.Platform.getPlatformByName('Reference'))
    context.setPositions(trimer.positions.reshape(-1, 3))
    context.setVelocitiesToTemperature(params.temperature, 7)
    probe = SteadyProbe.ofContext(context, integrator)
    integrator.step(500)
    frames, mobility, chi = [], [], []
    chiEvery = SE_STEPS[scheme] // chiSamples
    for step in range(0, SE_STEPS[scheme], SE_STRIDE):
        if step % SE_LAG == 0:
            mobility.append(centroidMobility(probe, [beads]).diagonal())
        if step % chiEvery == 0:
            here = probe.positions
            chi.append([stepResponse(system, here, [beads], integrator, axis, SE_LAG, platform='Reference')[-1, 0, k]
                        for k, axis in enumerate(np.eye(3))])
        integrator.step(SE_STRIDE)
        x = context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        frames.append(x[beads].mean(axis=0))
    frames = np.array(frames)
    lag = SE_LAG // SE_STRIDE
    D = batchMean((frames[lag:] - frames[:-lag]) ** 2 / (2 * deltaT), batches=20)
    meanM, meanChi = np.mean(mobility, axis=0), np.mean(chi, axis=0)
    _trajectories[scheme] = (D, KT * meanM, KT * meanChi / deltaT, meanChi / (deltaT * meanM))
    return _trajectories[scheme]


def test_trimer_self_diffusion_obeys_the_generalised_stokes_einstein_relation():
    """Default schemes: <dX^2>/(2 dt) = kT chi(dt)/dt within 4 standard errors on each axis and on their mean
    (SE about 3% per axis, 2% for the mean, with 120 000 steps), and far below kT M (inertia: chi/(M dt) < 0.6)."""
    D, kTM, kTchi, factor = trimerTrajectory('crank-nicolson')
    for k in range(3):
        assert abs(D.value[k] - kTchi[k]) < 4 * D.standardError[k], (D, kTchi)
        assert D.standardError[k] < 0.05 * D.value[k]
    meanError = np.sqrt(np.sum(D.standardError ** 2)) / 3
    assert abs(D.value.mean() - kTchi.mean()) < 4 * meanError
    assert np.all(factor < 0.6) and np.all(D.value < 0.7 * kTM)


def test_trimer_self_diffusion_is_kT_M_without_fluid_inertia():
    """Quasi-steady Stokes (Brownian dynamics): <dX^2>/(2 dt) = kT M within 4 standard errors plus the trimer's
    internal relaxation over dt (|chi/(M dt) - 1|, about 1%), per axis and for the mean (SE about 3% per axis)."""
    D, kTM, kTchi, factor = trimerTrajectory('steady-stokes')
    assert np.all(np.abs(factor - 1) < 0.03)
    for k in range(3):
        assert abs(D.value[k] - kTM[k]) < 4 * D.standardError[k] + abs(factor[k] - 1) * kTM[k], (D, kTM)
        assert abs(D.value[k] - kTchi[k]) < 4 * D.standardError[k]
    meanError = np.sqrt(np.sum(D.standardError ** 2)) / 3
    assert abs(D.value.mean() - kTM.mean()) < 4 * meanError + np.abs(factor - 1).max() * kTM.mean()
