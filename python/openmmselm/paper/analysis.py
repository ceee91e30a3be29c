"""Analysis of rod (trimer) trajectories in a slit channel: the measurements behind Figs. 12-16 of
Section 5.5 ("Collective drift-diffusion of rods") of the SELM channel paper.

Conventions
    Lengths in nm, times in ps, velocities in nm/ps.  The channel is periodic in x and y with no-slip
    walls at z = 0 and z = Lz; z is measured from the wall at 0 (the paper plots z from the channel
    centre, so its z0 = 0 is our Lz/2 and its z0 = -9.5 nm is our 0.5 nm for Lz = 20 nm).
    positions: (frames, beads, 3), unwrapped in x and y (no periodic jumps).
    times:     (frames,), in ps.
    trimers:   (n_trimers, 3) bead indices ordered start, middle, end along each rod.

Errors
    Frames of a trajectory are correlated in time, so every standard error here is a batch-means
    error: the frames (or time origins) are split into nBlocks contiguous blocks, the estimate is
    formed in each block, and the spread of the block estimates gives the error.  The blocks must be
    much longer than the correlation time of the quantity averaged for the error to be right.

Every measurement returns a dataclass of numpy arrays with a columns() method, which saveCsv
writes, and has a plot* companion writing a PNG.  Figures are drawn on matplotlib's Agg canvas
without pyplot, so nothing here touches a display or global matplotlib state.  The module imports
only numpy, scipy and matplotlib, so it loads without OpenMM or the compiled plugin.
"""
from dataclasses import dataclass

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from scipy import stats

__all__ = [
    'trimerCentres', 'trimerAxes', 'unitVectors', 'blockLabels', 'ratioBatchMean',
    'Histogram', 'VelocityProfile', 'PoiseuilleFit', 'FlatnessTest', 'IsotropyTest', 'LagCurve',
    'SlopeFit', 'LinearityCheck', 'Autocorrelation', 'DisplacementCorrelation',
    'xVelocities', 'velocityProfile', 'velocityProfileFromTrajectory', 'fitPoiseuille',
    'flatnessTest', 'centreOfMassDensity', 'pairAngles', 'isotropicPairAngleDensity',
    'pairAngleDistribution', 'isotropyTest', 'logSpacedLags', 'translationalMsd',
    'angularMsd', 'fitLinearGrowth', 'diffusionCoefficient', 'rotationalDiffusionCoefficient',
    'linearityCheck', 'autocovarianceFft', 'velocityAutocorrelation', 'correlationTime',
    'slabLabels', 'displacementCorrelation', 'PairDiffusion', 'pairDiffusion', 'saveCsv', 'plotVelocityProfile',
    'plotComDensity', 'plotPairAngleDistribution', 'plotMsd', 'plotVelocityAutocorrelation',
    'plotDisplacementCorrelation', 'plotPairDiffusion',
]


# ----------------------------------------------------------------------------------------------
# Input checks and rod geometry
# ----------------------------------------------------------------------------------------------

def _trajectory(positions):
    X = np.asarray(positions, dtype=float)
    if X.ndim != 3 or X.shape[2] != 3:
        raise ValueError('positions must have shape (frames, particles, 3), got %s' % (X.shape,))
    return X


def _uniformTimes(times, nFrames):
    """Frame interval (ps) of a uniformly sampled trajectory; lag estimators average over time
    origins, which only makes sense when every origin sees the same lag time."""
    t = np.asarray(times, dtype=float)
    if t.shape != (nFrames,):
        raise ValueError('times must have shape (%d,), got %s' % (nFrames, t.shape))
    dt = np.diff(t)
    if nFrames < 2 or not np.allclose(dt, dt[0], rtol=1e-6, atol=0) or dt[0] <= 0:
        raise ValueError('times must be uniformly spaced and increasing')
    return dt[0]


def _trimerIndices(trimers, nBeads):
    T = np.asarray(trimers, dtype=int)
    if T.ndim != 2 or T.shape[1] != 3:
        raise ValueError('trimers must have shape (n_trimers, 3), got %s' % (T.shape,))
    if T.min() < 0 or T.max() >= nBeads:
        raise ValueError('trimer bead index out of range 0..%d' % (nBeads - 1))
    return T


def trimerCentres(positions, trimers):
    """Centres of mass (frames, n_trimers, 3), nm, of equal-mass three-bead rods."""
    X = _trajectory(positions)
    return X[:, _trimerIndices(trimers, X.shape[1]), :].mean(axis=2)


def trimerAxes(positions, trimers):
    """Rod axes a = X_end - X_start (frames, n_trimers, 3), nm (not normalised)."""
    X = _trajectory(positions)
    T = _trimerIndices(trimers, X.shape[1])
    return X[:, T[:, 2], :] - X[:, T[:, 0], :]


def unitVectors(vectors):
    """Vectors divided by their length along the last axis."""
    v = np.asarray(vectors, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


# ----------------------------------------------------------------------------------------------
# Batch means
# ----------------------------------------------------------------------------------------------

def blockLabels(nFrames, nBlocks):
    """Index 0..nBlocks-1 of the contiguous time block that holds each of nFrames frames."""
    if not 2 <= nBlocks <= nFrames:
        raise ValueError('need 2 <= nBlocks <= %d frames, got nBlocks = %d' % (nFrames, nBlocks))
    return np.arange(nFrames) * nBlocks // nFrames


def ratioBatchMean(blockSums, blockCounts):
    """Pooled mean sum(s_b)/sum(n_b) over blocks b (axis 0) and its batch-means standard error.

    The error is the linearised variance of a ratio estimator, k/(k-1) sum_b (s_b - m n_b)^2 /
    (sum_b n_b)^2 over the k blocks with data: each block contributes the excess of its sum over
    what the pooled mean predicts, so blocks holding more samples weigh more.  For equal counts it is
    the textbook std(block means)/sqrt(k).  Entries with data in fewer than 2 blocks get NaN.
    """
    s = np.asarray(blockSums, dtype=float)
    n = np.broadcast_to(np.asarray(blockCounts, dtype=float), s.shape)
    total = n.sum(axis=0)
    k = (n > 0).sum(axis=0)
    with np.errstate(invalid='ignore', divide='ignore'):
        mean = s.sum(axis=0) / total
        var = k / (k - 1.0) * ((s - mean * n) ** 2).sum(axis=0) / total ** 2
    var = np.where(k >= 2, var, np.nan)
    return mean, np.sqrt(var)


def _blockBinSums(values, bins, blocks, nBins, nBlocks):
    """Per-(block, bin) sums of values and sample counts; entries with bin outside 0..nBins-1 are
    dropped."""
    inside = (bins >= 0) & (bins < nBins)
    index = (blocks * nBins + bins)[inside]
    size = nBlocks * nBins
    sums = np.bincount(index, weights=values[inside], minlength=size).reshape(nBlocks, nBins)
    counts = np.bincount(index, minlength=size).reshape(nBlocks, nBins).astype(float)
    return sums, counts


def _zBins(z, Lz, nBins):
    """Bin index of each z for nBins equal slabs of [0, Lz]; z == Lz goes in the top slab."""
    bins = np.floor(np.asarray(z, dtype=float) / Lz * nBins).astype(int)
    return np.where(np.asarray(z) == Lz, nBins - 1, bins)


@dataclass
class Histogram:
    """A probability density over bins with batch-means errors.

    edges: (nBins+1,) bin edges; density, sem: (nBins,) in 1/(unit of edges); nSamples: samples in range."""
    edges: np.ndarray
    density: np.ndarray
    sem: np.ndarray
    nSamples: int
    name: str = 'x'

    @property
    def centres(self):
        return 0.5 * (self.edges[1:] + self.edges[:-1])

    def columns(self):
        return {self.name: self.centres, 'density': self.density, 'density_sem': self.sem}


def _blockedDensity(blockCounts, edges, name):
    """Histogram from per-block counts (nBlocks, nBins): counts/(total in range x width)."""
    width = np.diff(edges)
    perBlockTotal = blockCounts.sum(axis=1, keepdims=True)
    density, sem = ratioBatchMean(blockCounts / width, perBlockTotal)
    return Histogram(edges, density, sem, int(perBlockTotal.sum()), name)


# ----------------------------------------------------------------------------------------------
# Fig. 12: velocity profile across the channel, Poiseuille fit, flatness
# ----------------------------------------------------------------------------------------------

@dataclass
class VelocityProfile:
    """Mean x-velocity of particles binned by z.

    z: bin centres (nm); edges: (nBins+1,) nm; vx, sem: mean and batch-means error (nm/ps);
    count: samples per bin; vx0: the bin mean of largest magnitude (nm/ps), the normalisation of Fig. 12."""
    z: np.ndarray
    edges: np.ndarray
    vx: np.ndarray
    sem: np.ndarray
    count: np.ndarray
    vx0: float
    Lz: float

    @property
    def normalised(self):
        return self.vx / self.vx0

    @property
    def normalisedSem(self):
        # The error of vx0 itself is left out: it rescales the whole curve and not its shape.
        return self.sem / abs(self.vx0)

    def columns(self):
        return {'z_nm': self.z, 'count': self.count, 'vx_nm_per_ps': self.vx,
                'vx_sem_nm_per_ps': self.sem, 'vx_over_vx0': self.normalised,
                'vx_over_vx0_sem': self.normalisedSem}


def xVelocities(positions, times, lag=1):
    """Finite-displacement x-velocities (nm/ps) over `lag` frames, and the z (nm) where each
    interval starts; each (frames - lag, particles).

    The velocity is attributed to where the particle was when the interval began, so for a lag short
    compared with the time to diffuse across a bin it is the local drift velocity at that z.
    """
    X = _trajectory(positions)
    t = np.asarray(times, dtype=float)
    if not 1 <= lag < len(X):
        raise ValueError('lag must be in 1..%d frames' % (len(X) - 1))
    dt = t[lag:] - t[:-lag]
    vx = (X[lag:, :, 0] - X[:-lag, :, 0]) / dt[:, None]
    return X[:-lag, :, 2], vx


def velocityProfile(z, vx, Lz, nBins=20, nBlocks=10):
    """Profile Vx(z) from samples z, vx of shape (frames, particles) (nm, nm/ps), e.g. from
    xVelocities or from given velocities; frames are blocked in time for the errors."""
    z = np.asarray(z, dtype=float)
    vx = np.asarray(vx, dtype=float)
    if z.shape != vx.shape or z.ndim != 2:
        raise ValueError('z and vx must both have shape (frames, particles)')
    blocks = np.broadcast_to(blockLabels(len(z), nBlocks)[:, None], z.shape)
    sums, counts = _blockBinSums(vx.ravel(), _zBins(z, Lz, nBins).ravel(), blocks.ravel(),
                                 nBins, nBlocks)
    mean, sem = ratioBatchMean(sums, counts)
    edges = np.linspace(0.0, Lz, nBins + 1)
    finite = np.isfinite(mean)
    if not finite.any():
        raise ValueError('no samples inside [0, Lz]')
    vx0 = mean[finite][np.argmax(np.abs(mean[finite]))]
    return VelocityProfile(0.5 * (edges[1:] + edges[:-1]), edges, mean, sem, counts.sum(axis=0),
                           float(vx0), float(Lz))


def velocityProfileFromTrajectory(positions, times, Lz, nBins=20, lag=1, nBlocks=10):
    """Vx(z) of the particles in positions (beads, or trimerCentres for the rods' centres)."""
    z, vx = xVelocities(positions, times, lag)
    return velocityProfile(z, vx, Lz, nBins, nBlocks)


@dataclass
class PoiseuilleFit:
    """Weighted least-squares fit V(z) = a z (Lz - z) + s.

    a: curvature (1/(nm ps)); s: slip velocity at the walls (nm/ps); *_err: 1-sigma errors from the
    bin errors; covAs: their covariance; chi2, dof, pValue: goodness of fit."""
    a: float
    aErr: float
    s: float
    sErr: float
    covAs: float
    chi2: float
    dof: int
    pValue: float
    Lz: float

    @property
    def centreVelocity(self):
        """V at the channel centre, a Lz^2/4 + s (nm/ps)."""
        return self.a * self.Lz ** 2 / 4 + self.s

    def __call__(self, z):
        z = np.asarray(z, dtype=float)
        return self.a * z * (self.Lz - z) + self.s

    def summary(self):
        return {'a_per_nm_ps': self.a, 'a_err': self.aErr, 's_nm_per_ps': self.s,
                's_err': self.sErr, 'centre_velocity_nm_per_ps': self.centreVelocity,
                'slip_fraction': self.s / self.centreVelocity, 'chi2': self.chi2, 'dof': self.dof,
                'p_value': self.pValue}

    def columns(self):
        return {k: np.atleast_1d(v) for k, v in self.summary().items()}


def fitPoiseuille(profile):
    """Fit a Poiseuille profile with wall slip to a VelocityProfile, weighting bins by 1/sem^2.
    Bins without a finite positive error are left out."""
    use = np.isfinite(profile.vx) & np.isfinite(profile.sem) & (profile.sem > 0)
    if use.sum() < 3:
        raise ValueError('need at least 3 bins with errors to fit 2 parameters')
    z, v, w = profile.z[use], profile.vx[use], profile.sem[use] ** -2.0
    design = np.column_stack([z * (profile.Lz - z), np.ones_like(z)])
    cov = np.linalg.inv(design.T @ (w[:, None] * design))
    a, s = cov @ design.T @ (w * v)
    chi2 = float(np.sum(w * (v - design @ np.array([a, s])) ** 2))
    dof = int(use.sum() - 2)
    return PoiseuilleFit(float(a), float(np.sqrt(cov[0, 0])), float(s), float(np.sqrt(cov[1, 1])),
                         float(cov[0, 1]), chi2, dof, float(stats.chi2.sf(chi2, dof)), profile.Lz)


@dataclass
class FlatnessTest:
    """Is the Poiseuille curvature a zero within its error?  zScore = a/aErr; pValue two-sided."""
    a: float
    aErr: float
    zScore: float
    pValue: float
    nSigma: float
    isFlat: bool

    def summary(self):
        return {'a_per_nm_ps': self.a, 'a_err': self.aErr, 'z_score': self.zScore,
                'p_value': self.pValue, 'n_sigma': self.nSigma, 'is_flat': self.isFlat}


def flatnessTest(fit, nSigma=3.0):
    """Flat (no hydrodynamic shear, as for Langevin dynamics) when |a| < nSigma aErr."""
    z = fit.a / fit.aErr
    return FlatnessTest(fit.a, fit.aErr, float(z), float(2 * stats.norm.sf(abs(z))), nSigma,
                        bool(abs(z) < nSigma))


# ----------------------------------------------------------------------------------------------
# Fig. 13: centre-of-mass density and pair-angle distribution
# ----------------------------------------------------------------------------------------------

def centreOfMassDensity(zCom, Lz, nBins=40, nBlocks=10):
    """Probability density (1/nm) of rod centres over [0, Lz]; zCom (frames, n_trimers), nm.
    It integrates to 1 over the channel; a uniform suspension gives 1/Lz."""
    z = np.asarray(zCom, dtype=float)
    if z.ndim != 2:
        raise ValueError('zCom must have shape (frames, n_trimers)')
    blocks = np.broadcast_to(blockLabels(len(z), nBlocks)[:, None], z.shape)
    _, counts = _blockBinSums(np.zeros(z.size), _zBins(z, Lz, nBins).ravel(), blocks.ravel(),
                              nBins, nBlocks)
    return _blockedDensity(counts, np.linspace(0.0, Lz, nBins + 1), 'z_nm')


def pairAngles(axes):
    """Angles theta_ij = arccos(a_i.a_j/|a_i||a_j|) in [0, pi] for all pairs i < j of the rods of
    one frame; axes (n_trimers, 3)."""
    u = unitVectors(axes)
    i, j = np.triu_indices(len(u), 1)
    return np.arccos(np.clip(np.einsum('pk,pk->p', u[i], u[j]), -1.0, 1.0))


def isotropicPairAngleDensity(theta):
    """Density (1/rad) of the angle between two independent isotropic axes: (1/2) sin(theta),
    normalised on [0, pi].  The paper's (pi/2) sin(theta) is the same law for theta/pi on [0, 1]."""
    return 0.5 * np.sin(theta)


def pairAngleDistribution(axes, nBins=36, nBlocks=10, frameStride=1):
    """Density (1/rad) of the angle between the axes of all pairs of rods, per frame pooled over
    frames; axes (frames, n_trimers, 3).  Errors by batch means over frame blocks, which accounts
    for pairs sharing a rod and for time correlation."""
    a = np.asarray(axes, dtype=float)[::frameStride]
    edges = np.linspace(0.0, np.pi, nBins + 1)
    blocks = blockLabels(len(a), nBlocks)
    counts = np.zeros((nBlocks, nBins))
    for frame, block in zip(a, blocks):
        counts[block] += np.histogram(pairAngles(frame), edges)[0]
    return _blockedDensity(counts, edges, 'theta_rad')


@dataclass
class IsotropyTest:
    """Pearson chi-square test of pair angles against (1/2) sin(theta) on independent pairs.

    observed, expected: counts per bin (edges in rad); nPairs: pairs used; isIsotropic: pValue > alpha."""
    chi2: float
    dof: int
    pValue: float
    nPairs: int
    alpha: float
    isIsotropic: bool
    edges: np.ndarray
    observed: np.ndarray
    expected: np.ndarray

    def summary(self):
        return {'chi2': self.chi2, 'dof': self.dof, 'p_value': self.pValue,
                'n_pairs': self.nPairs, 'alpha': self.alpha, 'is_isotropic': self.isIsotropic}


def _disjointPairAngles(frameAxes, rng):
    """Angles of n//2 pairs of rods that share no rod, paired at random; under isotropy these are
    independent samples, unlike all n(n-1)/2 pairs of a frame."""
    order = rng.permutation(len(frameAxes))
    half = len(order) // 2
    u = unitVectors(frameAxes)
    first, second = u[order[:half]], u[order[half:2 * half]]
    return np.arccos(np.clip(np.einsum('pk,pk->p', first, second), -1.0, 1.0))


def isotropyTest(axes, nBins=18, frameStride=1, alpha=0.01, seed=0):
    """Chi-square goodness of fit of pair angles to (1/2) sin(theta), dof = nBins - 1.

    Only one independent subset of pairs is used: in each frame the rods are split into disjoint
    pairs, and frames are taken every frameStride frames, which must exceed the orientational
    correlation time (about 1/(2 D_r), from angularMsd) for the frames to be independent too.
    """
    a = np.asarray(axes, dtype=float)[::frameStride]
    rng = np.random.default_rng(seed)
    theta = np.concatenate([_disjointPairAngles(frame, rng) for frame in a])
    edges = np.linspace(0.0, np.pi, nBins + 1)
    observed = np.histogram(theta, edges)[0].astype(float)
    # Probability of a bin under (1/2) sin(theta): (cos(lo) - cos(hi)) / 2.
    expected = len(theta) * 0.5 * (np.cos(edges[:-1]) - np.cos(edges[1:]))
    if expected.min() < 5:
        raise ValueError('too few pairs (%d) for %d bins: expected counts must be >= 5'
                         % (len(theta), nBins))
    chi2 = float(np.sum((observed - expected) ** 2 / expected))
    p = float(stats.chi2.sf(chi2, nBins - 1))
    return IsotropyTest(chi2, nBins - 1, p, len(theta), alpha, p > alpha, edges, observed, expected)


# ----------------------------------------------------------------------------------------------
# Fig. 14: translational MSD and rotational mean-squared angle
# ----------------------------------------------------------------------------------------------

@dataclass
class LagCurve:
    """A mean-squared displacement against lag time.

    lags: frames; lagTimes: ps; mean, sem: (nLags,); blocks: (nBlocks, nLags) per-block values,
    kept so that fits can take their errors from the spread of block fits (values at different lags
    are strongly correlated, so per-lag errors alone would understate a slope's error)."""
    lags: np.ndarray
    lagTimes: np.ndarray
    mean: np.ndarray
    sem: np.ndarray
    blocks: np.ndarray
    quantity: str

    def columns(self):
        return {'lag_ps': self.lagTimes, self.quantity: self.mean, self.quantity + '_sem': self.sem}


def logSpacedLags(nFrames, nLags=30, maxLag=None):
    """Distinct integer lags (frames) from 1 to maxLag (default nFrames // 4), log-spaced."""
    maxLag = nFrames // 4 if maxLag is None else maxLag
    if not 1 <= maxLag < nFrames:
        raise ValueError('maxLag must be in 1..%d' % (nFrames - 1))
    return np.unique(np.round(np.geomspace(1, maxLag, nLags)).astype(int))


def _lagCurve(perOriginMean, nFrames, dt, lags, nBlocks, quantity):
    """Block the time origins 0..nFrames - max(lags) - 1, common to all lags so that each block is
    the same stretch of trajectory at every lag; perOriginMean(lag, nOrigins) gives the mean over
    particles for each origin."""
    lags = np.asarray(lags, dtype=int)
    if lags.min() < 1 or lags.max() >= nFrames:
        raise ValueError('lags must be in 1..%d frames' % (nFrames - 1))
    nOrigins = nFrames - lags.max()
    labels = blockLabels(nOrigins, nBlocks)
    counts = np.bincount(labels, minlength=nBlocks).astype(float)
    sums = np.stack([np.bincount(labels, weights=perOriginMean(lag, nOrigins),
                                 minlength=nBlocks) for lag in lags], axis=1)
    mean, sem = ratioBatchMean(sums, counts[:, None])
    return LagCurve(lags, lags * dt, mean, sem, sums / counts[:, None], quantity)


def translationalMsd(centres, times, lags, axis=0, nBlocks=10, removeDrift=False):
    """MSD <(x_axis(t + tau) - x_axis(t))^2> (nm^2) of one Cartesian component (0 = x along the
    channel, 2 = z across it) of unwrapped rod centres (frames, n_trimers, 3).

    removeDrift subtracts, at each lag, the mean displacement over all rods and origins, giving the
    displacement variance; use it for driven runs, where the drift V tau would otherwise add V^2 tau^2.
    """
    X = _trajectory(centres)[:, :, axis]
    dt = _uniformTimes(times, len(X))

    def perOrigin(lag, nOrigins):
        d = X[lag:lag + nOrigins] - X[:nOrigins]
        if removeDrift:
            d = d - d.mean()
        return (d ** 2).mean(axis=1)

    return _lagCurve(perOrigin, len(X), dt, lags, nBlocks, 'msd_%s_nm2' % 'xyz'[axis])


def angularMsd(axes, times, lags, nBlocks=10):
    """Mean-squared angle <theta(tau)^2> (rad^2) swept by each rod's unit axis, theta =
    arccos(u(t).u(t + tau)); axes (frames, n_trimers, 3).  For rotational diffusion on the sphere it
    is 4 D_r tau at short times."""
    u = unitVectors(_trajectory(axes))
    dt = _uniformTimes(times, len(u))

    def perOrigin(lag, nOrigins):
        a, b = u[:nOrigins], u[lag:lag + nOrigins]
        # atan2(|a x b|, a.b) is the same angle as arccos(a.b) but keeps full precision for the
        # small angles of short lags, where arccos of a number near 1 loses half its digits.
        theta = np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.einsum('tpk,tpk->tp', a, b))
        return (theta ** 2).mean(axis=1)

    return _lagCurve(perOrigin, len(u), dt, lags, nBlocks, 'msa_rad2')


@dataclass
class SlopeFit:
    """Straight-line fit curve = slope tau + intercept over tMin <= tau <= tMax (ps).

    Errors are batch-means errors of the same fit made in each time block (blockSlopes)."""
    slope: float
    slopeErr: float
    intercept: float
    interceptErr: float
    tMin: float
    tMax: float
    blockSlopes: np.ndarray

    def summary(self):
        return {'slope': self.slope, 'slope_err': self.slopeErr, 'intercept': self.intercept,
                'intercept_err': self.interceptErr, 't_min_ps': self.tMin, 't_max_ps': self.tMax}


def _window(curve, tMin, tMax):
    use = (curve.lagTimes >= tMin) & (curve.lagTimes <= tMax)
    if use.sum() < 2:
        raise ValueError('need at least 2 lags in [%g, %g] ps' % (tMin, tMax))
    return use


def _lineFits(tau, values):
    """Least-squares (slope, intercept) of each row of values (n_rows, nLags) against tau."""
    return np.polyfit(tau, np.asarray(values).T, 1)


def fitLinearGrowth(curve, tMin=None, tMax=None):
    """Fit curve.mean = slope tau + intercept over lags in [tMin, tMax]; by default the long-time
    window [max lag/4, max lag].  For an MSD along one axis slope = 2 D; for the MSA slope = 4 D_r."""
    tMax = curve.lagTimes.max() if tMax is None else tMax
    tMin = tMax / 4 if tMin is None else tMin
    use = _window(curve, tMin, tMax)
    tau = curve.lagTimes[use]
    slope, intercept = _lineFits(tau, curve.mean[use][None, :])[:, 0]
    blockSlope, blockIntercept = _lineFits(tau, curve.blocks[:, use])
    k = len(blockSlope)
    return SlopeFit(float(slope), float(np.std(blockSlope, ddof=1) / np.sqrt(k)),
                    float(intercept), float(np.std(blockIntercept, ddof=1) / np.sqrt(k)),
                    float(tMin), float(tMax), blockSlope)


def diffusionCoefficient(fit):
    """(D, error) in nm^2/ps from a fit to a one-component MSD: MSD = 2 D tau + c."""
    return fit.slope / 2, fit.slopeErr / 2


def rotationalDiffusionCoefficient(fit):
    """(D_r, error) in 1/ps from a fit to the mean-squared angle: MSA = 4 D_r tau + c."""
    return fit.slope / 4, fit.slopeErr / 4


@dataclass
class LinearityCheck:
    """Do the early and late halves of a fit window have the same slope?

    earlySlope, lateSlope: per-half fits; difference = late - early and its batch-means error."""
    earlySlope: float
    lateSlope: float
    difference: float
    differenceErr: float
    zScore: float
    nSigma: float
    isLinear: bool

    def summary(self):
        return {'early_slope': self.earlySlope, 'late_slope': self.lateSlope,
                'difference': self.difference, 'difference_err': self.differenceErr,
                'z_score': self.zScore, 'is_linear': self.isLinear}


def linearityCheck(curve, fit, nSigma=3.0):
    """Compare the local slope at the longest lags (upper half of the fit window, in log tau) with
    that of the lower half.  The difference is formed block by block so that its error includes the
    correlation between the two halves; linear when |difference| < nSigma error."""
    split = np.sqrt(fit.tMin * fit.tMax)
    slopes = []
    for lo, hi in ((fit.tMin, split), (split, fit.tMax)):
        use = _window(curve, lo, hi)
        slopes.append(_lineFits(curve.lagTimes[use], curve.blocks[:, use])[0])
    early, late = slopes
    diff = late - early
    err = np.std(diff, ddof=1) / np.sqrt(len(diff))
    z = diff.mean() / err
    return LinearityCheck(float(early.mean()), float(late.mean()), float(diff.mean()), float(err),
                          float(z), nSigma, bool(abs(z) < nSigma))


# ----------------------------------------------------------------------------------------------
# Fig. 15: temporal autocorrelation of slab-averaged fluid velocity
# ----------------------------------------------------------------------------------------------

def autocovarianceFft(series, maxLag):
    """Autocovariance C(k) = <(u_t - mean)(u_{t+k} - mean)>, averaged over the N - k available
    pairs, for k = 0..maxLag, of each column of series (frames, n); computed by FFT in O(N log N).
    """
    u = np.asarray(series, dtype=float)
    u = u[:, None] if u.ndim == 1 else u
    n = len(u)
    if not 0 <= maxLag < n:
        raise ValueError('maxLag must be in 0..%d' % (n - 1))
    d = u - u.mean(axis=0)
    # Zero-padding to >= 2N turns the FFT's circular correlation into the ordinary one.
    size = 1 << int(np.ceil(np.log2(2 * n)))
    f = np.fft.rfft(d, size, axis=0)
    acov = np.fft.irfft(f * np.conj(f), size, axis=0)[:maxLag + 1]
    return acov / (n - np.arange(maxLag + 1))[:, None]


@dataclass
class Autocorrelation:
    """Normalised autocorrelation C(tau)/C(0) of slab-averaged velocity.

    lagTimes: (nLags,) ps; z: (nSlabs,) slab centres (nm); c0, c0Sem: C(0) per slab (nm^2/ps^2);
    normalised, sem: (nLags, nSlabs)."""
    lagTimes: np.ndarray
    z: np.ndarray
    c0: np.ndarray
    c0Sem: np.ndarray
    normalised: np.ndarray
    sem: np.ndarray

    def columns(self):
        cols = {'lag_ps': self.lagTimes}
        for j, z in enumerate(self.z):
            cols['C_over_C0_z%.3g' % z] = self.normalised[:, j]
            cols['sem_z%.3g' % z] = self.sem[:, j]
        return cols


def velocityAutocorrelation(u, times, zSlabs, maxLag, nBlocks=10):
    """C(tau)/C(0) of each column of u (frames, nSlabs), the slab-averaged u_x (nm/ps) at slab
    centres zSlabs (nm).  Values from the whole series; errors from the spread of the same
    estimator applied to nBlocks contiguous blocks, each of which must be much longer than maxLag."""
    u = np.asarray(u, dtype=float)
    u = u[:, None] if u.ndim == 1 else u
    dt = _uniformTimes(times, len(u))
    whole = autocovarianceFft(u, maxLag)
    labels = blockLabels(len(u), nBlocks)
    perBlock = np.stack([autocovarianceFft(u[labels == b], maxLag) for b in range(nBlocks)])
    normBlocks = perBlock / perBlock[:, :1]
    sem = np.std(normBlocks, axis=0, ddof=1) / np.sqrt(nBlocks)
    c0Sem = np.std(perBlock[:, 0], axis=0, ddof=1) / np.sqrt(nBlocks)
    return Autocorrelation(np.arange(maxLag + 1) * dt, np.asarray(zSlabs, dtype=float),
                           whole[0], c0Sem, whole / whole[:1], sem)


def correlationTime(acf):
    """Integrated correlation time (ps) per slab: trapezoid integral of C(tau)/C(0) from 0 up to its
    first zero crossing (or the last lag), past which the estimate is noise."""
    times = []
    for c in acf.normalised.T:
        below = np.nonzero(c <= 0)[0]
        end = below[0] + 1 if len(below) else len(c)
        c, t = c[:end], acf.lagTimes[:end]
        times.append(np.sum(0.5 * (c[1:] + c[:-1]) * np.diff(t)))
    return np.array(times)


# ----------------------------------------------------------------------------------------------
# Fig. 16: spatial correlation of rod displacements across the channel
# ----------------------------------------------------------------------------------------------

@dataclass
class DisplacementCorrelation:
    """Phi(z; z0) = <dX_a dX_b^T> (nm^2) over pairs of rods a in slab z0, b in slab z at time 0.

    z: (nSlabs,) slab centres (nm); phi, sem: (nSlabs, nSlabs, 3, 3) indexed [z0, z, i, j];
    pairs: (nSlabs, nSlabs) pair samples; lagTime: ps; selfMsd: (nSlabs, 3, 3) <dX_a dX_a^T> of
    single rods by slab at time 0 (the same displacements); rods: (nSlabs,) their samples."""
    z: np.ndarray
    phi: np.ndarray
    sem: np.ndarray
    pairs: np.ndarray
    lagTime: float
    selfMsd: np.ndarray
    rods: np.ndarray

    @property
    def xx(self):
        """e1^T Phi e1: the along-channel component of Fig. 16, (nSlabs, nSlabs) [z0, z]."""
        return self.phi[:, :, 0, 0]

    @property
    def msdX(self):
        """<dx^2> of single rods over all slabs (nm^2): the scale of xx for rods that move as one."""
        held = self.rods > 0
        return float(np.sum(self.rods[held] * self.selfMsd[held, 0, 0]) / np.sum(self.rods[held]))

    def xxCoefficient(self):
        """The correlation coefficient of two distinct rods' x displacements, xx / sqrt(<dx^2>(z0) <dx^2>(z)),
        and its error (that of xx; the MSDs are far better known), both (nSlabs, nSlabs) [z0, z]."""
        norm = np.sqrt(np.outer(self.selfMsd[:, 0, 0], self.selfMsd[:, 0, 0]))
        return self.xx / norm, self.sem[:, :, 0, 0] / norm

    def columns(self):
        z0, z = np.meshgrid(self.z, self.z, indexing='ij')
        cols = {'z0_nm': z0.ravel(), 'z_nm': z.ravel(), 'pairs': self.pairs.ravel(),
                'self_msd_xx_z0_nm2': np.repeat(self.selfMsd[:, 0, 0], len(self.z))}
        for i, j in ((0, 0), (1, 1), (2, 2), (0, 2)):
            name = 'phi_%s%s_nm2' % ('xyz'[i], 'xyz'[j])
            cols[name] = self.phi[:, :, i, j].ravel()
            cols[name + '_sem'] = self.sem[:, :, i, j].ravel()
        return cols


def slabLabels(z, Lz, nSlabs):
    """Slab index 0..nSlabs-1 of each z in [0, Lz] (out-of-channel values get indices outside)."""
    return _zBins(z, Lz, nSlabs)


def _perOriginSlabSums(d, slabs, nSlabs):
    """For each origin o: S[o, k] = sum of d over rods in slab k (3-vector), Q[o, k] = sum of the
    outer products d d^T over those rods, and n[o, k] = how many rods."""
    nO, nP, _ = d.shape
    index = (np.arange(nO)[:, None] * nSlabs + slabs).ravel()
    inside = ((slabs >= 0) & (slabs < nSlabs)).ravel()
    index, flat = index[inside], d.reshape(-1, 3)[inside]
    size = nO * nSlabs

    def total(weights):
        return np.bincount(index, weights=weights, minlength=size).reshape(nO, nSlabs)

    S = np.stack([total(flat[:, i]) for i in range(3)], axis=-1)
    Q = np.stack([np.stack([total(flat[:, i] * flat[:, j]) for j in range(3)], -1)
                  for i in range(3)], -2)
    n = np.bincount(index, minlength=size).reshape(nO, nSlabs).astype(float)
    return S, Q, n


def _removeSlabDrift(d, slabs, nSlabs):
    """Subtract from each displacement the mean displacement of its slab over all origins, so that
    a driven flow V(z) tau does not add V(z0) V(z) tau^2 to Phi."""
    S, _, n = _perOriginSlabSums(d, slabs, nSlabs)
    mean = S.sum(axis=0) / np.maximum(n.sum(axis=0), 1)[:, None]
    return d - mean[np.clip(slabs, 0, nSlabs - 1)]


def _pairSums(S, Q, includeSelf):
    """Sum over origins and pairs (a in slab k0, b in slab k) of d_a d_b^T, (nSlabs, nSlabs, 3, 3):
    per origin it is S_k0 S_k^T, less the a = b terms Q_k0 when k0 = k; one matrix product sums the
    outer products over origins."""
    nO, nSlabs, _ = S.shape
    flat = S.reshape(nO, nSlabs * 3)
    total = (flat.T @ flat).reshape(nSlabs, 3, nSlabs, 3).transpose(0, 2, 1, 3)
    if not includeSelf:
        k = np.arange(nSlabs)
        total[k, k] -= Q.sum(axis=0)
    return total


def _pairCounts(n, includeSelf):
    """Number of pairs (a in k0, b in k) summed over origins, (nSlabs, nSlabs)."""
    total = n.T @ n
    if not includeSelf:
        total -= np.diag(n.sum(axis=0))
    return total


def _pairBlockSums(X, origins, slabs, lag, nSlabs, nBlocks, includeSelf, removeSlabDrift):
    """Per time block: the pair sums of d_a d_b^T by slab pair, the pair counts, and per origin the single-rod
    sums Q and counts n of the displacements over lag frames from the given origins (rods in the slabs given,
    (origins, rods))."""
    d = X[origins + lag] - X[origins]
    if removeSlabDrift:
        d = _removeSlabDrift(d, slabs, nSlabs)
    S, Q, n = _perOriginSlabSums(d, slabs, nSlabs)
    labels = blockLabels(len(origins), nBlocks)
    blockNum = np.stack([_pairSums(S[labels == b], Q[labels == b], includeSelf)
                         for b in range(nBlocks)])
    blockPairs = np.stack([_pairCounts(n[labels == b], includeSelf) for b in range(nBlocks)])
    return blockNum, blockPairs, Q, n


def _slabCentres(Lz, nSlabs):
    edges = np.linspace(0.0, Lz, nSlabs + 1)
    return 0.5 * (edges[1:] + edges[:-1])


def displacementCorrelation(centres, times, Lz, nSlabs=10, lag=5, nBlocks=10, originStride=1,
                            includeSelf=False, removeSlabDrift=True):
    """Phi(z; z0) of rod-centre displacements dX = X(t + lag) - X(t) (lag in frames; 5 steps in
    the paper), rods assigned to slabs by their z at t.

    Each pair of rods at each origin counts once; pairs of a rod with itself (its MSD) are left out
    unless includeSelf.  Origins every originStride frames, blocked in time for the errors.
    """
    X = _trajectory(centres)
    dt = _uniformTimes(times, len(X))
    if not 1 <= lag < len(X):
        raise ValueError('lag must be in 1..%d frames' % (len(X) - 1))
    origins = np.arange(0, len(X) - lag, originStride)
    slabs = slabLabels(X[origins, :, 2], Lz, nSlabs)
    blockNum, blockPairs, Q, n = _pairBlockSums(X, origins, slabs, lag, nSlabs, nBlocks, includeSelf,
                                                removeSlabDrift)
    phi, sem = ratioBatchMean(blockNum, blockPairs[..., None, None])
    rods = n.sum(axis=0)
    with np.errstate(invalid='ignore', divide='ignore'):
        selfMsd = Q.sum(axis=0) / rods[:, None, None]
    return DisplacementCorrelation(_slabCentres(Lz, nSlabs), phi, sem, blockPairs.sum(0),
                                   float(lag * dt), selfMsd, rods)


@dataclass
class PairDiffusion:
    """The growth rate at long lags d Phi_xx(z; z0) / d tau of distinct rods' displacement covariance (nm^2/ps),
    measured between two lags: 2 kT times the pair mobility averaged over the pairs (generalised
    Stokes-Einstein). z: slab centres (nm); slope, sem: (nSlabs, nSlabs) [z0, z]; lagTimes: the two lags (ps);
    tent: (nSlabs, nSlabs) the mean over the same pairs and origins of z< (Lz - z>) (nm^2), z< and z> the lower
    and the higher of the two rods' heights at the origin."""
    z: np.ndarray
    slope: np.ndarray
    sem: np.ndarray
    lagTimes: tuple
    tent: np.ndarray

    def columns(self):
        z0, z = np.meshgrid(self.z, self.z, indexing='ij')
        return {'z0_nm': z0.ravel(), 'z_nm': z.ravel(), 'slope_xx_nm2_per_ps': self.slope.ravel(),
                'slope_xx_sem': self.sem.ravel()}


def _pairTentSums(Z, slabs, nSlabs, Lz):
    """Sum over origins and ordered pairs of distinct rods (a in slab k0, b in slab k) of z< (Lz - z>), with z< and
    z> the lower and the higher height, (nSlabs, nSlabs). Slabs are ordered in z, so across two slabs the lower
    rod is the lower slab's and the sum factorises; within a slab, once the rods are sorted by height, a rod is
    the lower one of every pair it forms with the rods above it in its slab."""
    nO, nP = Z.shape
    order = np.argsort(Z, axis=1, kind='stable')
    Zs, labels = np.take_along_axis(Z, order, 1), np.take_along_axis(slabs, order, 1)
    shifted = np.clip(labels + 1, 0, nSlabs + 1)  # 0: below the channel, nSlabs + 1: above
    rows = np.arange(nO)[:, None] * (nSlabs + 2)
    counts = np.bincount((rows + shifted).ravel(), minlength=nO * (nSlabs + 2)).reshape(nO, nSlabs + 2)
    last = np.take_along_axis(np.cumsum(counts, axis=1), shifted, 1) - 1  # last sorted index of each rod's slab
    above = last - np.arange(nP)[None, :]  # rods of the same slab higher up

    def perSlab(weights):
        return np.bincount((rows + shifted).ravel(), weights=weights.ravel(),
                           minlength=nO * (nSlabs + 2)).reshape(nO, nSlabs + 2)[:, 1:-1]
    n, S, Q, lower = counts[:, 1:-1], perSlab(Zs), perSlab(Zs ** 2), perSlab(Zs * above)
    across = np.einsum('ok,ol->kl', S, Lz * n - S)
    total = np.triu(across, 1)
    total = total + total.T
    k = np.arange(nSlabs)
    # Within a slab, over ordered pairs: Lz * 2 sum(z_a * above_a) - sum_{a != b} z_a z_b.
    total[k, k] = Lz * 2 * lower.sum(axis=0) - (S ** 2 - Q).sum(axis=0)
    return total


def pairDiffusion(centres, times, Lz, nSlabs=10, lags=(10, 30), nBlocks=10, removeSlabDrift=False):
    """(Phi_xx(lag2) - Phi_xx(lag1)) / (tau2 - tau1) of distinct rods, both lags from the same origins and slab
    assignments, so the pair counts are common and the slope is one ratio estimator with a batch-means error.
    removeSlabDrift (for driven runs) subtracts each slab's time-mean displacement, which biases the slope
    by about -(lag1 + lag2)/frames relative; at equilibrium leave it off. The time blocks should hold several
    lag2 (consecutive blocks share lag2 frames of displacement, which the error does not see)."""
    X = _trajectory(centres)
    dt = _uniformTimes(times, len(X))
    lag1, lag2 = lags
    if not 1 <= lag1 < lag2 <= len(X) - nBlocks:
        raise ValueError('lags must satisfy 1 <= lag1 < lag2 <= %d frames (frames - nBlocks), got %s'
                         % (len(X) - nBlocks, lags))
    origins = np.arange(0, len(X) - lag2)
    Z = X[origins, :, 2]
    slabs = slabLabels(Z, Lz, nSlabs)
    num1, pairs, _, _ = _pairBlockSums(X, origins, slabs, lag1, nSlabs, nBlocks, False, removeSlabDrift)
    num2, _, _, _ = _pairBlockSums(X, origins, slabs, lag2, nSlabs, nBlocks, False, removeSlabDrift)
    span = (lag2 - lag1) * dt
    slope, sem = ratioBatchMean((num2 - num1)[..., 0, 0] / span, pairs)
    with np.errstate(invalid='ignore', divide='ignore'):
        tent = _pairTentSums(Z, slabs, nSlabs, Lz) / pairs.sum(axis=0)
    return PairDiffusion(_slabCentres(Lz, nSlabs), slope, sem, (float(lag1 * dt), float(lag2 * dt)), tent)


# ----------------------------------------------------------------------------------------------
# Output: CSV and figures
# ----------------------------------------------------------------------------------------------

def saveCsv(path, table):
    """Write a table as CSV with one header row of column names (units in the names).

    table: an object with columns() (the results above) or a mapping name -> 1-D values (scalars
    become one-row columns).  Returns the path as a string."""
    cols = table.columns() if hasattr(table, 'columns') else table
    arrays = [np.atleast_1d(np.asarray(v, dtype=float)) for v in cols.values()]
    if len({len(a) for a in arrays}) != 1:
        raise ValueError('all columns must have the same length')
    np.savetxt(str(path), np.column_stack(arrays), delimiter=',', header=','.join(cols),
               comments='', fmt='%.10g')
    return str(path)


def _figure(nPanels=1, width=4.6, height=3.6):
    fig = Figure(figsize=(width * nPanels, height), layout='constrained')
    FigureCanvasAgg(fig)
    return fig, fig.subplots(1, nPanels, squeeze=False)[0]


def _save(fig, path):
    fig.savefig(str(path), dpi=120)
    return str(path)


def plotVelocityProfile(path, profiles, fits=None, titles=None):
    """Fig. 12: one panel per VelocityProfile, Vx/Vx0 against z with errors and, when given, the
    Poiseuille fit (same normalisation).  Returns the PNG path."""
    fits = fits or [None] * len(profiles)
    titles = titles or [''] * len(profiles)
    fig, axes = _figure(len(profiles))
    for ax, profile, fit, title in zip(axes, profiles, fits, titles):
        ax.errorbar(profile.z, profile.normalised, profile.normalisedSem, fmt='o', ms=3,
                    capsize=2, label='data')
        if fit is not None:
            zz = np.linspace(0, profile.Lz, 200)
            ax.plot(zz, fit(zz) / profile.vx0, '-',
                    label='a z(Lz-z)+s\na=%.3g±%.2g, s=%.3g±%.2g' % (fit.a, fit.aErr, fit.s, fit.sErr))
        ax.set_xlim(0, profile.Lz)
        ax.set_xlabel('z (nm, wall at 0)')
        ax.set_ylabel('Vx / Vx0  (Vx0 = %.3g nm/ps)' % profile.vx0)
        ax.set_title(title)
        ax.legend(fontsize=7)
    return _save(fig, path)


def plotComDensity(path, density, title=''):
    """Fig. 13 (left): centre-of-mass density across the channel, with the uniform 1/Lz."""
    fig, (ax,) = _figure()
    ax.errorbar(density.centres, density.density, density.sem, fmt='o-', ms=3, capsize=2)
    Lz = density.edges[-1] - density.edges[0]
    ax.axhline(1 / Lz, ls='--', color='k', label='uniform 1/Lz')
    ax.set_xlabel('z (nm, wall at 0)')
    ax.set_ylabel('probability density (1/nm)')
    ax.set_title(title)
    ax.legend(fontsize=7)
    return _save(fig, path)


def plotPairAngleDistribution(path, distribution, test=None, title=''):
    """Fig. 13 (right): pair-angle density with the isotropic (1/2) sin(theta)."""
    fig, (ax,) = _figure()
    ax.errorbar(distribution.centres, distribution.density, distribution.sem, fmt='o', ms=3,
                capsize=2, label='pairs of rods')
    theta = np.linspace(0, np.pi, 200)
    label = 'isotropic (1/2) sin θ'
    if test is not None:
        label += '\nχ²=%.1f/%d, p=%.3g' % (test.chi2, test.dof, test.pValue)
    ax.plot(theta, isotropicPairAngleDensity(theta), 'k--', label=label)
    ax.set_xlim(0, np.pi)
    ax.set_xlabel('θ (rad)')
    ax.set_ylabel('ρ(θ) (1/rad)')
    ax.set_title(title)
    ax.legend(fontsize=7)
    return _save(fig, path)


def plotMsd(path, panels, fits=None):
    """Fig. 14: one log-log panel per entry of panels, a mapping panel title -> {label: LagCurve};
    fits, if given, is the same nesting of SlopeFit, drawn over their windows."""
    fits = fits or {}
    fig, axes = _figure(len(panels))
    for ax, (title, curves) in zip(axes, panels.items()):
        for label, curve in curves.items():
            line = ax.errorbar(curve.lagTimes, curve.mean, curve.sem, fmt='o', ms=3, capsize=2,
                               label=label)
            fit = fits.get(title, {}).get(label)
            if fit is not None:
                tt = np.geomspace(fit.tMin, fit.tMax, 50)
                ax.plot(tt, fit.slope * tt + fit.intercept, '-', color=line[0].get_color(),
                        label='slope %.3g±%.2g' % (fit.slope, fit.slopeErr))
        ax.set_xscale('log')
        ax.set_yscale('log')
        ax.set_xlabel('τ (ps)')
        ax.set_ylabel(next(iter(curves.values())).quantity)
        ax.set_title(title)
        ax.legend(fontsize=7)
    return _save(fig, path)


def plotVelocityAutocorrelation(path, acf, slabs=None, title=''):
    """Fig. 15: C(tau)/C(0) for the chosen slab indices (default all), with error bands."""
    slabs = range(len(acf.z)) if slabs is None else slabs
    fig, (ax,) = _figure()
    for j in slabs:
        c, e = acf.normalised[:, j], acf.sem[:, j]
        line, = ax.plot(acf.lagTimes, c, label='z = %.3g nm' % acf.z[j])
        ax.fill_between(acf.lagTimes, c - e, c + e, color=line.get_color(), alpha=0.25, lw=0)
    ax.axhline(0, color='k', lw=0.5)
    ax.set_xlabel('τ (ps)')
    ax.set_ylabel('C(τ)/C(0)')
    ax.set_title(title)
    ax.legend(fontsize=7)
    return _save(fig, path)


def plotPairDiffusion(path, diffusion, z0Slabs, Lz, theory=None, title=''):
    """Fig. 16's long-lag companion: d Phi_xx(z; z0)/d tau against z for the z0 slab indices, with theory(z0, z)
    (nm^2/ps, vectorised in z) drawn as lines over [0, Lz] when given."""
    fig, (ax,) = _figure()
    fine = np.linspace(0.0, Lz, 200)
    for k in z0Slabs:
        line = ax.errorbar(diffusion.z, diffusion.slope[k], diffusion.sem[k], fmt='o', ms=3, capsize=2,
                           label='z0 = %.3g nm' % diffusion.z[k])
        if theory is not None:
            ax.plot(fine, theory(diffusion.z[k], fine), '-', lw=1, color=line[0].get_color())
    ax.axhline(0, color='k', lw=0.5)
    ax.set_xlabel('z (nm, wall at 0)')
    ax.set_ylabel('dΦxx(z; z0)/dτ (nm²/ps)')
    ax.set_title(title + (' ' if title else '') + '(τ %.3g to %.3g ps)' % diffusion.lagTimes)
    ax.legend(fontsize=7)
    return _save(fig, path)


def plotDisplacementCorrelation(path, correlation, z0Slabs=None, scale=1.0, title='', ylabel=None):
    """Fig. 16: e1^T Phi(z; z0) e1 against z for the chosen z0 slab indices (default all), divided
    by scale (e.g. a <v v> normalisation as in the paper); ylabel names what that gives."""
    z0Slabs = range(len(correlation.z)) if z0Slabs is None else z0Slabs
    fig, (ax,) = _figure()
    for k in z0Slabs:
        ax.errorbar(correlation.z, correlation.xx[k] / scale, correlation.sem[k, :, 0, 0] / scale,
                    fmt='o-', ms=3, capsize=2, label='z0 = %.3g nm' % correlation.z[k])
    ax.axhline(0, color='k', lw=0.5)
    ax.set_xlabel('z (nm, wall at 0)')
    if ylabel is None:
        ylabel = 'Φxx(z; z0) (nm²)' if scale == 1.0 else 'Φxx(z; z0) / %.3g' % scale
    ax.set_ylabel(ylabel)
    ax.set_title(title + (' ' if title else '') + '(τ = %.3g ps)' % correlation.lagTime)
    ax.legend(fontsize=7)
    return _save(fig, path)
