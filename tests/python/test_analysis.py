"""Known-answer tests of openmmselm.paper.analysis (Figs. 12-16 of the paper's Section 5.5) and of the HTML
report builder, on synthetic trajectories with fixed seeds.

Neither module needs OpenMM or the compiled plugin (test_without_openmm.py checks that they import without it).
Statistical tolerances are 4 standard errors (the SE each test compares with is named where it is
used), so with fixed seeds a correct estimator passes and a biased one fails.
    PYTHONPATH=build/python /usr/bin/python3 -m pytest tests/python/test_analysis.py -q
(add --noconftest where OpenMM is missing: this file does not need it, but conftest.py imports it).
"""

import numpy as np
import pytest

from openmmselm.paper import analysis as an
from openmmselm.paper import report

LZ = 20.0   # channel height of the paper, nm


# ----------------------------------------------------------------------------------------------
# Synthetic trajectories
# ----------------------------------------------------------------------------------------------

def reflected(z, Lz):
    """Fold an unbounded walk into [0, Lz] with reflecting walls."""
    y = np.mod(z, 2 * Lz)
    return np.where(y > Lz, 2 * Lz - y, y)


def driven_beads(velocity_of_z, nFrames=2000, nBeads=300, dt=0.1, D=0.5, seed=1):
    """Beads whose z diffuses between reflecting walls and whose x advances by V(z) dt (z at the
    start of the step) plus diffusion; returns positions (frames, beads, 3) and times."""
    rng = np.random.default_rng(seed)
    step = np.sqrt(2 * D * dt)
    z = reflected(rng.uniform(0, LZ, nBeads) + np.cumsum(step * rng.standard_normal((nFrames, nBeads)), 0), LZ)
    dx = velocity_of_z(z[:-1]) * dt + step * rng.standard_normal((nFrames - 1, nBeads))
    X = np.zeros((nFrames, nBeads, 3))
    X[1:, :, 0] = np.cumsum(dx, axis=0)
    X[:, :, 2] = z
    return X, np.arange(nFrames) * dt


def ar1(phi, n, n_series, rng, sigma=1.0):
    """Stationary AR(1) x_t = phi x_{t-1} + e_t with Var(x) = sigma^2, columns independent."""
    x = np.empty((n, n_series))
    x[0] = sigma * rng.standard_normal(n_series)
    noise = sigma * np.sqrt(1 - phi ** 2) * rng.standard_normal((n, n_series))
    for t in range(1, n):
        x[t] = phi * x[t - 1] + noise[t]
    return x


def brownian(nFrames, n_particles, dt, D, rng, drift=(0.0, 0.0, 0.0)):
    steps = np.sqrt(2 * D * dt) * rng.standard_normal((nFrames, n_particles, 3)) + np.asarray(drift) * dt
    steps[0] = 0
    return np.cumsum(steps, axis=0)


def rotational_diffusion(nFrames, n_rods, dt, Dr, rng):
    """Unit axes turned each step by an exact angle |w| about the axis, w ~ N(0, 2 Dr dt) in the
    plane normal to u, so each step's squared angle has mean 4 Dr dt exactly."""
    u = np.empty((nFrames, n_rods, 3))
    u[0] = an.unitVectors(rng.standard_normal((n_rods, 3)))
    for t in range(1, nFrames):
        w = np.sqrt(2 * Dr * dt) * rng.standard_normal((n_rods, 3))
        w -= np.sum(w * u[t - 1], axis=1, keepdims=True) * u[t - 1]
        angle = np.linalg.norm(w, axis=1, keepdims=True)
        u[t] = an.unitVectors(np.cos(angle) * u[t - 1] + np.sin(angle) * w / angle)
    return u


def rods_from(centres, axes, bond=1.0):
    """Bead positions of straight trimers (start, middle, end) along unit axes, and their triples."""
    u = an.unitVectors(axes)
    beads = np.stack([centres - bond * u, centres, centres + bond * u], axis=2)   # (F, n, 3, 3)
    F, n = centres.shape[:2]
    return beads.reshape(F, 3 * n, 3), np.arange(3 * n).reshape(n, 3)


# ----------------------------------------------------------------------------------------------
# Rod geometry and batch means
# ----------------------------------------------------------------------------------------------

def test_trimer_centres_and_axes_of_straight_rods():
    rng = np.random.default_rng(0)
    centres, axes = rng.normal(size=(4, 7, 3)), an.unitVectors(rng.normal(size=(4, 7, 3)))
    X, trimers = rods_from(centres, axes, bond=0.8)
    np.testing.assert_allclose(an.trimerCentres(X, trimers), centres, atol=1e-12)
    np.testing.assert_allclose(an.trimerAxes(X, trimers), 1.6 * axes, atol=1e-12)


def test_batch_means_error_sees_time_correlation():
    """Velocities with AR(1) time correlation phi = 0.8 at fixed z: the variance of a bin mean is
    Var/(nSamples) (1 + phi)/(1 - phi), 9 times the naive value.  The batch-means SE^2 over 20
    blocks scatters by sqrt(2/19) per bin, so its mean ratio to the truth over 10 independent bins
    has SE sqrt(2/19/10) = 0.10; the check is 1 within 4 SE (and the naive 1/9 is far outside)."""
    rng = np.random.default_rng(2)
    phi, nFrames, per_bin, nBins = 0.8, 4000, 20, 10
    z = np.repeat((np.arange(nBins) + 0.5) * LZ / nBins, per_bin)[None, :].repeat(nFrames, 0)
    vx = ar1(phi, nFrames, per_bin * nBins, rng)
    profile = an.velocityProfile(z, vx, LZ, nBins=nBins, nBlocks=20)
    true_se2 = (1 + phi) / (1 - phi) / (per_bin * nFrames)
    ratio = np.mean(profile.sem ** 2 / true_se2)
    assert abs(ratio - 1) < 4 * 0.10, ratio


# ----------------------------------------------------------------------------------------------
# Fig. 12: Poiseuille profile and flatness
# ----------------------------------------------------------------------------------------------

def test_poiseuille_profile_recovered_with_slip():
    a, s = 0.008, 0.2          # 1/(nm ps), nm/ps: centre velocity 1.0, 20 % slip
    X, t = driven_beads(lambda z: a * z * (LZ - z) + s)
    profile = an.velocityProfileFromTrajectory(X, t, LZ, nBins=20, lag=1, nBlocks=10)
    fit = an.fitPoiseuille(profile)
    # SEs are the fit's own, from the batch-means bin errors (about 1.3e-4 and 0.010 here).
    assert abs(fit.a - a) < 4 * fit.aErr, (fit.a, fit.aErr)
    assert abs(fit.s - s) < 4 * fit.sErr, (fit.s, fit.sErr)
    assert fit.pValue > 1e-3, fit.summary()   # the right model fits
    assert not an.flatnessTest(fit).isFlat
    assert abs(profile.normalised).max() == pytest.approx(1.0)


def test_flat_profile_passes_flatness_test():
    X, t = driven_beads(lambda z: np.full_like(z, 0.5), seed=3)
    profile = an.velocityProfileFromTrajectory(X, t, LZ)
    fit = an.fitPoiseuille(profile)
    assert an.flatnessTest(fit, nSigma=4).isFlat, fit.summary()
    assert abs(fit.s - 0.5) < 4 * fit.sErr


# ----------------------------------------------------------------------------------------------
# Fig. 13: centre-of-mass density and pair angles
# ----------------------------------------------------------------------------------------------

def test_uniform_centres_give_flat_normalised_density():
    """Independent uniform centres: each bin within 4 of its batch-means SE of 1/Lz."""
    z = np.random.default_rng(4).uniform(0, LZ, (200, 500))
    density = an.centreOfMassDensity(z, LZ, nBins=40)
    assert np.sum(density.density * np.diff(density.edges)) == pytest.approx(1.0)
    assert np.all(np.abs(density.density - 1 / LZ) < 4 * density.sem)


def test_isotropic_rods_pass_and_aligned_rods_fail_isotropy():
    rng = np.random.default_rng(5)
    F, n = 40, 400
    X, trimers = rods_from(rng.uniform(0, LZ, (F, n, 3)), rng.normal(size=(F, n, 3)))
    axes = an.trimerAxes(X, trimers)
    test = an.isotropyTest(axes, nBins=18)
    assert test.isIsotropic and test.nPairs == F * n // 2, test.summary()
    # All-pairs density: each bin within 4 of its batch-means SE of (1/2) sin(theta).
    dist = an.pairAngleDistribution(axes, nBins=36, nBlocks=10)
    assert np.sum(dist.density * np.diff(dist.edges)) == pytest.approx(1.0)
    expected = 0.5 * (np.cos(dist.edges[:-1]) - np.cos(dist.edges[1:])) / np.diff(dist.edges)
    assert np.all(np.abs(dist.density - expected) < 4 * dist.sem)
    # Rods biased towards x (a nematic-like order) are clearly not isotropic.
    aligned = np.array([1.0, 0, 0]) + 0.7 * rng.normal(size=(F, n, 3))
    assert an.isotropyTest(aligned).pValue < 1e-6


# ----------------------------------------------------------------------------------------------
# Fig. 14: MSD and MSA
# ----------------------------------------------------------------------------------------------

def test_brownian_msd_slope_is_2D_and_linear():
    rng = np.random.default_rng(6)
    D, dt = 0.3, 0.1
    X = brownian(3000, 200, dt, D, rng)
    t = np.arange(3000) * dt
    lags = an.logSpacedLags(3000, 30, maxLag=300)
    for axis in (0, 2):
        msd = an.translationalMsd(X, t, lags, axis=axis)
        fit = an.fitLinearGrowth(msd)
        d, d_err = an.diffusionCoefficient(fit)
        # d_err: batch-means SE of the block fits over [7.5, 30] ps (about 3 % of D).
        assert abs(d - D) < 4 * d_err, (axis, d, d_err)
        assert an.linearityCheck(msd, fit).isLinear


def test_drift_is_removed_from_driven_msd():
    rng = np.random.default_rng(7)
    D, dt, v = 0.3, 0.1, 0.5
    X = brownian(2000, 200, dt, D, rng, drift=(v, 0, 0))
    t = np.arange(2000) * dt
    msd = an.translationalMsd(X, t, an.logSpacedLags(2000, 20, 200), axis=0, removeDrift=True)
    d, d_err = an.diffusionCoefficient(an.fitLinearGrowth(msd))
    assert abs(d - D) < 4 * d_err, (d, d_err)


def test_trapped_motion_fails_linearity():
    """Rods in harmonic traps (AR(1), relaxation 20 ps) bend the MSD over the fit window."""
    rng = np.random.default_rng(8)
    dt, tau = 0.1, 20.0
    X = np.zeros((4000, 100, 3))
    X[:, :, 0] = ar1(np.exp(-dt / tau), 4000, 100, rng)
    t = np.arange(4000) * dt
    msd = an.translationalMsd(X, t, an.logSpacedLags(4000, 30, 500), axis=0)
    check = an.linearityCheck(msd, an.fitLinearGrowth(msd))
    assert not check.isLinear and check.lateSlope < check.earlySlope, check.summary()


def test_angular_msd_is_4_Dr_tau_at_short_times():
    """Over tau <= 0.5 ps, D_r tau <= 0.005, so the sphere's curvature correction -(1/3) D_r tau
    (< 0.2 % at the longest lag) is below the SE of D_r (about 0.3 %)."""
    rng = np.random.default_rng(9)
    Dr, dt = 0.01, 0.1
    u = rotational_diffusion(2000, 300, dt, Dr, rng)
    t = np.arange(2000) * dt
    msa = an.angularMsd(3.0 * u, t, np.arange(1, 6))   # axes need not be unit length
    dr, dr_err = an.rotationalDiffusionCoefficient(an.fitLinearGrowth(msa, tMin=0.1, tMax=0.5))
    assert abs(dr - Dr) < 4 * dr_err, (dr, dr_err)
    np.testing.assert_array_less(np.abs(msa.mean - 4 * Dr * msa.lagTimes), 4 * msa.sem)


# ----------------------------------------------------------------------------------------------
# Fig. 15: velocity autocorrelation
# ----------------------------------------------------------------------------------------------

def test_fft_autocovariance_equals_direct_sum():
    u = np.random.default_rng(10).normal(size=(257, 3))
    d = u - u.mean(axis=0)
    direct = np.array([np.mean(d[: len(d) - k] * d[k:], axis=0) for k in range(40)])
    np.testing.assert_allclose(an.autocovarianceFft(u, 39), direct, rtol=1e-10, atol=1e-12)


def test_ar1_autocorrelation_is_phi_to_the_lag():
    rng = np.random.default_rng(11)
    phis = np.array([0.5, 0.8, 0.95])
    n = 50000
    u = np.column_stack([ar1(p, n, 1, rng, sigma=1.5)[:, 0] for p in phis])
    acf = an.velocityAutocorrelation(u, np.arange(n) * 0.01, [1.0, 5.0, 10.0], maxLag=60, nBlocks=20)
    k = np.arange(61)
    truth = phis[None, :] ** k[:, None]
    # sem: batch-means SE over 20 blocks; it must also be the size Bartlett's formula gives for
    # AR(1), (1/N)[(1+phi^2)(1-phi^2k)/(1-phi^2) - 2k phi^2k], within a factor 2.
    assert np.all(np.abs(acf.normalised[1:21] - truth[1:21]) < 4 * acf.sem[1:21])
    bartlett = np.sqrt(((1 + phis ** 2) * (1 - phis ** 10) / (1 - phis ** 2) - 10 * phis ** 10) / n)
    assert np.all((acf.sem[5] > bartlett / 2) & (acf.sem[5] < 2 * bartlett)), (acf.sem[5], bartlett)
    assert np.all(np.abs(acf.c0 - 1.5 ** 2) < 4 * acf.c0Sem)
    # Integrated time dt (1/(1-phi) - 1/2); Sokal's SE ~ tau sqrt(2(2M+1)/N) is about 5 % for a
    # window M of ~30 lags, so 4 SE = 20 %.
    expected = 0.01 * (1 / (1 - phis) - 0.5)
    np.testing.assert_allclose(an.correlationTime(acf), expected, rtol=0.2)


# ----------------------------------------------------------------------------------------------
# Fig. 16: displacement correlation across slabs
# ----------------------------------------------------------------------------------------------

def correlated_rods(g, drift, nFrames=3000, n_rods=400, sigma=1.0, seed=12):
    """Rods at fixed z; per step dx_a = g[k(a)] xi_t + sigma eta_a,t + drift[k(a)] (xi shared by
    all rods), dy independent: Cov(dx_a over tau steps, dx_b) = tau g_k0 g_k for a != b."""
    rng = np.random.default_rng(seed)
    ns = len(g)
    z = rng.uniform(0, LZ, n_rods)
    k = np.minimum((z / LZ * ns).astype(int), ns - 1)
    dx = (np.asarray(g)[k] * rng.standard_normal((nFrames, 1)) + sigma * rng.standard_normal((nFrames, n_rods))
          + np.asarray(drift)[k])
    X = np.zeros((nFrames, n_rods, 3))
    X[:, :, 0] = np.cumsum(dx, axis=0)
    X[:, :, 1] = np.cumsum(sigma * rng.standard_normal((nFrames, n_rods)), axis=0)
    X[:, :, 2] = z
    return X, np.arange(nFrames) * 0.05, k


def test_displacement_correlation_recovers_known_covariance():
    g, drift, lag = np.array([0.2, 1.0, 0.6, -0.3]), np.array([0.1, 0.5, 0.5, 0.1]), 5
    X, t, _ = correlated_rods(g, drift)
    phi = an.displacementCorrelation(X, t, LZ, nSlabs=4, lag=lag, nBlocks=10)
    # SE: batch-means error per (z0, z) entry, about 2.5 % of the largest entry.
    assert np.all(np.abs(phi.xx - lag * np.outer(g, g)) < 4 * phi.sem[:, :, 0, 0])
    assert np.all(np.abs(phi.phi[:, :, 0, 1]) < 4 * phi.sem[:, :, 0, 1])
    assert np.all(np.abs(phi.phi[:, :, 1, 1]) < 4 * phi.sem[:, :, 1, 1])
    assert phi.lagTime == pytest.approx(0.25)
    # Single rods: <dx^2> = lag (g_k^2 + sigma^2) per slab. Its error, from the per-origin slab mean
    # g^2 G^2 + 2 g G e_mean + mean(e^2) (G ~ N(0, lag) shared, n_k rods), is
    # lag sqrt(2 (g^4 + (2 g^2 + 1)/n_k) c / N_o), c = (2 lag^2 + 1)/(3 lag) for origins overlapping by lag - s.
    nOrigins = len(t) - lag
    overlap = (2 * lag ** 2 + 1) / (3 * lag)
    se = lag * np.sqrt(2 * (g ** 4 + (2 * g ** 2 + 1) / (phi.rods / nOrigins)) * overlap / nOrigins)
    assert np.all(np.abs(phi.selfMsd[:, 0, 0] - lag * (g ** 2 + 1)) < 4 * se), (phi.selfMsd[:, 0, 0], se)
    assert np.all(np.abs(phi.selfMsd[:, 1, 1] - lag) < 4 * lag * np.sqrt(2 * (2 * lag ** 2 + 1) / (3 * lag) / phi.rods))
    # The coefficient g_k0 g_k / sqrt((g_k0^2 + 1)(g_k^2 + 1)): within 4 errors of xx plus 4 relative errors of
    # the MSDs it is divided by.
    coefficient, coefficient_sem = phi.xxCoefficient()
    expected = np.outer(g, g) / np.sqrt(np.outer(g ** 2 + 1, g ** 2 + 1))
    msd_relative = np.max(se / (lag * (g ** 2 + 1)))
    assert np.all(np.abs(coefficient - expected) < 4 * coefficient_sem + 4 * np.abs(expected) * msd_relative)
    # The MSD over all rods, sum n_k lag (g_k^2 + 1) / sum n_k.
    truth = np.sum(phi.rods * lag * (g ** 2 + 1)) / np.sum(phi.rods)
    assert abs(phi.msdX - truth) < 4 * msd_relative * truth


def test_pair_diffusion_is_the_growth_rate_of_the_shared_displacement():
    # Phi_xx(lag) = lag g_k0 g_k for frames of 0.05 ps: the slope is g_k0 g_k / 0.05 whatever the lags, once a
    # drift is removed (it biases the slope by -(lag1 + lag2)/3000, under 1 %). SE: batch means over 20 blocks of
    # the pairs' ratio estimator, about 3-10 % of the entries.
    g = np.array([0.2, 1.0, 0.6, -0.3])
    for drift, lags in (([0.1, 0.5, 0.5, 0.1], (2, 6)), ([0.0] * 4, (5, 20))):
        X, t, _ = correlated_rods(g, drift)
        d = an.pairDiffusion(X, t, LZ, nSlabs=4, lags=lags, nBlocks=20, removeSlabDrift=any(drift))
        assert d.lagTimes == pytest.approx((0.05 * lags[0], 0.05 * lags[1]))
        assert np.all(np.abs(d.slope - np.outer(g, g) / 0.05) < 4 * d.sem), (d.slope, d.sem)
        assert np.all(d.sem < 0.25 * np.abs(np.outer(g, g)).max() / 0.05)
        # Rods at fixed heights: the pairs' mean z< (Lz - z>) equals the brute-force mean over the pairs.
        z = X[0, :, 2]
        k = an.slabLabels(z, LZ, 4)
        for k0, k1 in ((0, 0), (1, 3), (2, 2)):
            a, b = np.nonzero(k == k0)[0], np.nonzero(k == k1)[0]
            za, zb = np.meshgrid(z[a], z[b], indexing='ij')
            distinct = a[:, None] != b[None, :]
            brute = (np.minimum(za, zb) * (LZ - np.maximum(za, zb)))[distinct].mean()
            assert d.tent[k0, k1] == pytest.approx(brute, rel=1e-12)
            assert d.tent[k1, k0] == pytest.approx(brute, rel=1e-12)
    with pytest.raises(ValueError, match='lags'):
        an.pairDiffusion(X, t, LZ, lags=(6, 6))
    with pytest.raises(ValueError, match='lags'):
        an.pairDiffusion(X, t, LZ, lags=(6, len(t) - 5), nBlocks=10)


def test_pair_tent_sums_match_brute_force_with_moving_rods_and_rods_outside():
    rng = np.random.default_rng(21)
    Z = rng.uniform(-0.5, LZ + 0.5, size=(7, 40))
    Z[:, :5] = Z[:, 5:10]  # equal heights
    slabs = an.slabLabels(Z, LZ, 5)
    total = an._pairTentSums(Z, slabs, 5, LZ)
    brute = np.zeros((5, 5))
    for o in range(len(Z)):
        for a in range(Z.shape[1]):
            for b in range(Z.shape[1]):
                if a != b and 0 <= slabs[o, a] < 5 and 0 <= slabs[o, b] < 5:
                    lo, hi = sorted((Z[o, a], Z[o, b]))
                    brute[slabs[o, a], slabs[o, b]] += lo * (LZ - hi)
    np.testing.assert_allclose(total, brute, rtol=1e-12, atol=1e-9)


def test_displacement_correlation_self_pairs_add_the_msd():
    g = np.array([0.5, 1.0])
    X, t, k = correlated_rods(g, [0.0, 0.0], nFrames=1500, n_rods=100, seed=13)
    phi = an.displacementCorrelation(X, t, LZ, nSlabs=2, lag=5, includeSelf=True)
    n = np.bincount(k, minlength=2)
    # Among n^2 ordered pairs of a slab, n are a rod with itself, adding 5 sigma^2 / n.
    expected = 5 * g ** 2 + 5 * 1.0 / n
    diag = np.diagonal(phi.xx)
    assert np.all(np.abs(diag - expected) < 4 * np.diagonal(phi.sem[:, :, 0, 0])), (diag, expected)


# ----------------------------------------------------------------------------------------------
# Output: CSV, figures and the report page
# ----------------------------------------------------------------------------------------------

def test_csv_round_trip_and_figures_and_report(tmp_path):
    rng = np.random.default_rng(14)
    X, t = driven_beads(lambda z: 0.008 * z * (LZ - z) + 0.2, nFrames=300, nBeads=100)
    profile = an.velocityProfileFromTrajectory(X, t, LZ, nBins=10)
    fit = an.fitPoiseuille(profile)
    csv_path = an.saveCsv(tmp_path / 'fig12.csv', profile)
    back = np.genfromtxt(csv_path, delimiter=',', names=True)
    np.testing.assert_allclose(back['vx_nm_per_ps'], profile.vx, rtol=1e-9)

    figs = tmp_path / 'figs'
    figs.mkdir()
    msd = an.translationalMsd(X, t, an.logSpacedLags(300, 10), axis=0, removeDrift=True)
    u = rotational_diffusion(100, 20, 0.1, 0.05, rng)
    acf = an.velocityAutocorrelation(ar1(0.7, 2000, 3, rng), np.arange(2000) * 0.1, [1, 5, 10], 30)
    Xc, tc, _ = correlated_rods([0.5, 1.0, 0.2], [0, 0, 0], nFrames=200, n_rods=60)
    pngs = [
        an.plotVelocityProfile(figs / 'fig12.png', [profile], [fit], ['SELM']),
        an.plotComDensity(figs / 'fig13a.png', an.centreOfMassDensity(X[:, :, 2], LZ)),
        an.plotPairAngleDistribution(figs / 'fig13b.png', an.pairAngleDistribution(u, nBlocks=5),
                                     an.isotropyTest(u, nBins=6)),
        an.plotMsd(figs / 'fig14.png', {'MSD x': {'dense': msd}, 'MSA': {'dense': an.angularMsd(u, t[:100], [1, 2, 4, 8])}},
                   {'MSD x': {'dense': an.fitLinearGrowth(msd)}}),
        an.plotVelocityAutocorrelation(figs / 'fig15.png', acf),
        an.plotDisplacementCorrelation(figs / 'fig16.png', an.displacementCorrelation(Xc, tc, LZ, 3), [0, 1]),
    ]
    for png in pngs:
        with open(png, 'rb') as f:
            assert f.read(8) == b'\x89PNG\r\n\x1a\n'

    page = report.buildReport(str(tmp_path / 'report.html'), [
        report.ReportSection('Fig. 12 <velocity>', images=[pngs[0], str(figs / 'absent.png')],
                             caption='Vx(z)/Vx0 & fit', numbers={'SELM': fit.summary()},
                             csvFiles=[csv_path]),
        report.ReportSection('Fig. 14', images=pngs[3:4], numbers={'D (nm^2/ps)': (0.2994, 0.0061)}),
    ])
    text = open(page, encoding='utf-8').read()
    assert '<img src="figs/fig12.png"' in text          # relative to the page
    assert 'Fig. 12 &lt;velocity&gt;' in text and 'Vx(z)/Vx0 &amp; fit' in text
    assert 'missing figure' in text
    assert '%.4g' % fit.a in text and '0.2994 ± 0.0061' in text
    assert text.count('<tr>') >= 1 + 10 + 2             # fit row and header, CSV rows, D row
