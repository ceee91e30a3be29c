"""From recorded rod runs to Figs. 12-16 of Section 5.5 and one HTML report page.

    python3 -m openmmselm.paper.rodreport --output report \\
        --run dilute-selm-driven=runs/dilute_selm_driven --run dilute-langevin-driven=runs/dilute_langevin_driven \\
        --run dense-selm-equilibrium=runs/dense_selm_eq ...

A run is a recording of openmmselm.tools.recorder (python3 -m openmmselm.tools.run ... --record PREFIX), named by a label
DENSITY-INTEGRATOR-MODE: DENSITY is any word (dilute, dense, ...), INTEGRATOR 'selm' or 'langevin', MODE
'driven' (the field on: Fig. 12) or 'equilibrium' (fieldForce=0: Figs. 13-16). The scene (trimer indices,
channel) comes from scene.json next to the run's system.xml (rods.writeSceneXml), or from the System itself.

What each figure uses
    Fig. 12  driven runs: Vx(z) of beads and of trimer centres from displacements over one frame interval
             (analysis.velocityProfileFromTrajectory), SELM against Langevin; Poiseuille fit a z(Lz - z) + s
             over the bins the beads reach (bins with under 5% of the median count are left out of the fit:
             the wall WCA keeps bead centres about 1 nm off the walls), flatness test at 4 sigma; the mean
             drift against M0 F (what every Langevin bead has exactly).
    Fig. 13  equilibrium runs: centre-of-mass density across the channel; the distribution of the angle
             between the axes of all pairs of rods, per frame, pooled, against (1/2) sin(theta) (the paper's
             (pi/2) sin(theta) for theta/pi), with the standard error of independent isotropic rods: the
             pair-angle indicators of independent isotropic rods are pairwise uncorrelated even when pairs
             share a rod, so a bin's count over all n(n-1)/2 pairs of one frame has the binomial variance
             N p (1 - p); pooling correlated frames can only lower it, so it bounds the error of the pooled
             histogram (pairAngleZScores).
    Fig. 14  equilibrium runs: MSD along x and z of trimer centres and the mean-squared angle of their axes,
             fits over the long-time window [max lag / 4, max lag], linearity check at 4 sigma.
    Fig. 15  equilibrium SELM runs: C(tau)/C(0) of the slab-averaged fluid u_x in each cell layer; C(0)
             against the equipartition value kT / (rho h^3 Nx Ny) (the mode of zero horizontal wave number of
             each layer carries kT/2; for the paper's 60 x 30 slab it is 2.29e-6 nm^2/ps^2, the 2.29 nm^2/ns^2
             of Figs. 15-16 in the water reading); integrated correlation time per layer.
    Fig. 16  equilibrium runs with lagged frames: Phi_xx(z; z0) of the displacements of pairs of distinct rods
             over tau = 5 steps, divided by C(0) tau^2 (what two rods carried by the same slab-averaged fluid
             velocity would give); and, from the frames, over one and five frame intervals as a correlation
             coefficient of the two rods' x displacements (frameLagCorrelations); and its growth rate at lags
             of 3 to 9 relaxation times of the channel's slowest shear mode against 2 kT z< (H - z>)/(mu A H),
             the pair mobility averaged over the lateral separation (pairDiffusionAnalysis).
"""
import argparse
import dataclasses
import os
from typing import NamedTuple

import numpy as np

from . import analysis as A
from ..physics.constants import BOLTZMANN
from ..tools.recorder import loadTrajectory
from .report import ReportSection, buildReport

__all__ = ['RodRun', 'loadRun', 'parseLabel', 'trimmedProfile', 'velocityProfileAnalysis', 'structureAnalysis',
           'pairAngleZScores', 'diffusionAnalysis', 'fluidAutocorrelationAnalysis', 'displacementCorrelationAnalysis',
           'frameLagCorrelations', 'pairDiffusionLags', 'pairDiffusionAnalysis', 'slabEquipartitionVariance',
           'drivingForce', 'wallShearForce', 'momentumBalance', 'fig12VelocityProfiles', 'fig13Structure',
           'fig14Diffusion', 'fig15FluidAutocorrelation', 'fig16DisplacementCorrelation', 'fig16FrameLags',
           'fig16PairDiffusion', 'FIGURES', 'buildRodReport', 'main']

KT_PER_KELVIN = BOLTZMANN
#: The slab pairs whose Fig. 16 values the report lists.
FIG16_SLAB_PAIRS = (('centre', 'centre'), ('wall', 'wall'), ('wall', 'centre'))


class RodRun(NamedTuple):
    """A recorded run with its scene.

    label: DENSITY-INTEGRATOR-MODE; density, integrator ('selm' or 'langevin'), mode ('driven' or 'equilibrium')
    trajectory: the recorder's arrays (recorder.Trajectory, .meta its metadata)
    scene: the scene.json dict (rods.readSceneMetadata) or what the System gives
    trimers: (n, 3) bead indices; channel: (Lx, Ly, Lz) nm; stepSize: ps
    """
    label: str
    density: str
    integrator: str
    mode: str
    trajectory: dict
    scene: dict
    trimers: np.ndarray
    channel: tuple
    stepSize: float

    @property
    def times(self):
        return self.trajectory['times']

    @property
    def positions(self):
        return self.trajectory['positions']

    @property
    def centres(self):
        return A.trimerCentres(self.positions, self.trimers)

    @property
    def axes(self):
        return A.trimerAxes(self.positions, self.trimers)

    @property
    def Lz(self):
        return self.channel[2]

    @property
    def title(self):
        return '%s %s (%s)' % (self.density, 'SELM' if self.integrator == 'selm' else 'Langevin', self.mode)


def parseLabel(label):
    """'dense-selm-equilibrium' -> ('dense', 'selm', 'equilibrium'); ValueError for anything else."""
    parts = label.split('-')
    if len(parts) != 3 or parts[1] not in ('selm', 'langevin') or parts[2] not in ('driven', 'equilibrium'):
        raise ValueError("run label %r must be DENSITY-{selm,langevin}-{driven,equilibrium}" % label)
    return tuple(parts)


def loadRun(label, prefix, scene=None):
    """Load a recording into a RodRun. scene: a scene directory or scene.json; default the scene.json beside
    the system.xml named in the recording's metadata, else the trimers and channel read from that System."""
    from . import rods
    density, integrator, mode = parseLabel(label)
    trajectory = loadTrajectory(prefix)
    meta = trajectory.meta
    if scene is None and 'system' in meta:
        candidate = os.path.join(os.path.dirname(meta['system']), 'scene.json')
        scene = candidate if os.path.exists(candidate) else None
    if scene is not None:
        sceneMeta = rods.readSceneMetadata(scene)
        trimers, channel = sceneMeta['trimers'], tuple(sceneMeta['channelSize'])
    else:
        import openmm as mm
        import openmm.unit as unit
        with open(meta['system']) as f:
            system = mm.XmlSerializer.deserialize(f.read())
        trimers = rods.trimersFromSystem(system)
        box = system.getDefaultPeriodicBoxVectors()
        channel = (box[0][0].value_in_unit(unit.nanometer), box[1][1].value_in_unit(unit.nanometer),
                   rods.channelHeightFromSystem(system))
        sceneMeta = {'trimers': trimers, 'channelSize': list(channel)}
    return RodRun(label, density, integrator, mode, trajectory, sceneMeta, trimers, channel, float(meta['stepSize']))


# ----------------------------------------------------------------------------------------------
# Fig. 12
# ----------------------------------------------------------------------------------------------

def trimmedProfile(profile, minFraction=0.05):
    """The profile without the bins holding under minFraction of the median bin count (their vx and sem set to
    NaN, vx0 taken over the rest): the wall WCA keeps bead centres about 1 nm off the walls, and the few samples
    that reach the outermost layers give neither a mean nor a batch-means error worth fitting or plotting."""
    filled = profile.count[profile.count > 0]
    threshold = max(minFraction * (np.median(filled) if len(filled) else 0.0), 1.0)
    sparse = profile.count < threshold
    vx, sem = profile.vx.copy(), profile.sem.copy()
    vx[sparse], sem[sparse] = np.nan, np.nan
    finite = np.isfinite(vx)
    vx0 = vx[finite][np.argmax(np.abs(vx[finite]))] if finite.any() else profile.vx0
    return dataclasses.replace(profile, vx=vx, sem=sem, vx0=float(vx0))


def velocityProfileAnalysis(run, nBins=None, lag=1, nBlocks=10, nSigma=4.0):
    """Fig. 12 for one driven run: {'beads': (profile, fit, flatness), 'centres': (...), 'meanDrift': (v, sem),
    'drivingForce': N F, and with fluid records 'wallForce': (mean, sem) of wallShearForce}.

    nBins: default one bin per nm of channel. Velocities are displacements over `lag` frames divided by the
    time, attributed to the z where the interval starts; profiles are trimmedProfile's, the Poiseuille fit is
    weighted by their errors, flatness is |a| < nSigma aErr. meanDrift is the mean x velocity of all beads
    with its batch-means error (nm/ps)."""
    nBins = int(round(run.Lz)) if nBins is None else nBins
    result = {}
    for name, positions in (('beads', run.positions), ('centres', run.centres)):
        profile = trimmedProfile(A.velocityProfileFromTrajectory(positions, run.times, run.Lz, nBins, lag, nBlocks))
        fit = A.fitPoiseuille(profile)
        result[name] = (profile, fit, A.flatnessTest(fit, nSigma))
    _, vx = A.xVelocities(run.positions, run.times, lag)
    result['meanDrift'] = _batchMean(vx.mean(axis=1), nBlocks)
    result['drivingForce'] = drivingForce(run)
    if 'fluid_ux' in run.trajectory:
        result['wallForce'] = wallShearForce(run, nBlocks)
        result['momentumBalance'] = momentumBalance(run, nBlocks)
    return result


def _batchMean(series, nBlocks):
    """(mean, batch-means standard error) of a time series split into nBlocks contiguous blocks."""
    means = np.array([b.mean() for b in np.array_split(np.asarray(series, dtype=float), nBlocks)])
    return float(np.mean(series)), float(np.std(means, ddof=1) / np.sqrt(nBlocks))


def drivingForce(run):
    """N F (kJ/mol/nm): the total driving force on the beads, F the run's fieldForce."""
    meta = run.trajectory.meta
    field = meta.get('parameters', {}).get('fieldForce', run.scene.get('parameters', {}).get('fieldForce', np.nan))
    return float(meta.get('numParticles', run.positions.shape[1]) * field)


def wallShearForce(run, nBlocks=10):
    """(mean, sem) of the total x force (kJ/mol/nm) between the fluid and the two walls, mu (2/h) (U_0 + U_last)
    Lx Ly, with U_0, U_last the x-y averaged u_x of the cell layers next to the walls, whose centres lie h/2
    from the no-slip walls (the discrete wall shear rate is U/(h/2)). In a steady driven state the fluid's
    momentum balance makes it equal the total driving force N F: every bead's force ends up in the fluid
    and leaves it through the walls. Read from end-of-step fields it is low by O(dt): the Crank-Nicolson step's
    wall flux averages the post-exchange and the end-of-step fields, and the exchange has just put the beads'
    force into the wall layers (0.64 % at dt = 0.1 ps in the CI scene at temperature 0, half that at 0.05 ps;
    tests/python/test_rods.py)."""
    p = run.scene['parameters']
    h = p['gridSpacing']
    lx, ly, _ = run.channel
    ux = run.trajectory['fluid_ux']
    return _batchMean(p['fluidViscosity'] * (2.0 / h) * (ux[:, 0] + ux[:, -1]) * lx * ly, nBlocks)


def momentumBalance(run, nBlocks=10):
    """(mean, sem) of (wall impulse + increase of the total x momentum) / time over nBlocks stretches of the run,
    in kJ/mol/nm: by momentum conservation it equals the total driving force N F whether or not the flow has
    reached its steady state (the driven flow spins up over (1 + M_beads/M_fluid) Lz^2/(pi^2 nu), tens to
    hundreds of ps).

    Wall impulse: wallShearForce's integrand summed over the fluid records of the stretch, each standing for its
    fluid interval. Momentum: fluid rho h^3 Nx Ny sum_k U_k (U_k the layer averages of u_x) plus beads m sum v_x
    (the recorded step-averaged velocities), at frames that have a fluid record. What is left is the random
    momentum exchange with the walls, fast compared with a stretch; the increases of the momentum telescope
    over stretches, so the batch-means error over them is an upper bound."""
    tr, p = run.trajectory, run.scene['parameters']
    h = p['gridSpacing']
    nx, ny, _ = p['gridSize']
    ux, fluidSteps = tr['fluid_ux'], tr['fluid_steps']
    wall = p['fluidViscosity'] * (2.0 / h) * (ux[:, 0] + ux[:, -1]) * nx * ny * h * h
    fluidMomentum = p['fluidDensity'] * h ** 3 * nx * ny * ux.sum(axis=1)
    beadMomentum = p['trimer']['beadMass'] * tr['velocities'][:, :, 0].sum(axis=1)
    where = np.searchsorted(fluidSteps, tr['steps'])
    shared = np.nonzero((where < len(fluidSteps)) & (fluidSteps[np.minimum(where, len(fluidSteps) - 1)] == tr['steps']))[0]
    if len(shared) < nBlocks + 1:
        raise ValueError('momentumBalance: too few frames with a fluid record at the same step')
    fluidInterval = (fluidSteps[1] - fluidSteps[0]) * run.stepSize
    momentum = fluidMomentum[where[shared]] + beadMomentum[shared]
    cuts = np.round(np.linspace(0, len(shared) - 1, nBlocks + 1)).astype(int)
    values = []
    for k in range(nBlocks):
        first, last = tr['steps'][shared[cuts[k]]], tr['steps'][shared[cuts[k + 1]]]
        inside = (fluidSteps > first) & (fluidSteps <= last)
        values.append((wall[inside].sum() * fluidInterval + momentum[cuts[k + 1]] - momentum[cuts[k]])
                      / ((last - first) * run.stepSize))
    values = np.array(values)
    return float(values.mean()), float(np.std(values, ddof=1) / np.sqrt(nBlocks))


# ----------------------------------------------------------------------------------------------
# Fig. 13
# ----------------------------------------------------------------------------------------------

def pairAngleZScores(axes, nBins=9, frameStride=1):
    """Pair-angle counts over all pairs of rods, averaged over frames, against (1/2) sin(theta).

    Returns (edges, mean counts per frame, expected counts, z-scores): z = (count - N p) / sqrt(N p (1 - p))
    with N = n(n-1)/2 pairs of one frame and p the bin's isotropic probability, the exact standard error of
    one frame of independent isotropic rods (an upper bound for the average of correlated frames)."""
    a = np.asarray(axes, dtype=float)[::frameStride]
    n = a.shape[1]
    pairs = n * (n - 1) // 2
    edges = np.linspace(0.0, np.pi, nBins + 1)
    p = 0.5 * (np.cos(edges[:-1]) - np.cos(edges[1:]))
    counts = np.mean([np.histogram(A.pairAngles(frame), edges)[0] for frame in a], axis=0)
    return edges, counts, pairs * p, (counts - pairs * p) / np.sqrt(pairs * p * (1 - p))


def structureAnalysis(run, nBinsDensity=None, nBinsAngle=18, frameStride=None):
    """Fig. 13 for one equilibrium run: {'density': Histogram, 'angles': Histogram (all pairs, batch-means
    errors), 'zscores': pairAngleZScores(..., 9 bins), 'isotropy': analysis.isotropyTest or None}.

    frameStride: frames between those used for the pair angles; default so that at most 500 frames are used
    (all n(n-1)/2 pairs of 1050 rods in each; orientations decorrelate over thousands of ps anyway)."""
    nBinsDensity = 2 * int(round(run.Lz)) if nBinsDensity is None else nBinsDensity
    frameStride = max(1, len(run.times) // 500) if frameStride is None else frameStride
    axes = run.axes
    result = {'density': A.centreOfMassDensity(run.centres[:, :, 2], run.Lz, nBinsDensity),
              'angles': A.pairAngleDistribution(axes, nBinsAngle, frameStride=frameStride),
              'zscores': pairAngleZScores(axes, 9, frameStride)}
    try:
        # Disjoint pairs of frames a rotational correlation time apart; the stride is a guess at 1/(2 D_r)
        # of about 5000 ps, so short runs give one or two frames and often too few pairs.
        stride = max(1, int(5000.0 / (run.times[1] - run.times[0])))
        result['isotropy'] = A.isotropyTest(axes, nBins=6, frameStride=stride)
    except ValueError:
        result['isotropy'] = None
    return result


def _middleHalf(values):
    n = len(values)
    return values[n // 4: n - n // 4]


# ----------------------------------------------------------------------------------------------
# Fig. 14
# ----------------------------------------------------------------------------------------------

# <theta^2> = 4 D_r tau holds while the axis has not yet felt the sphere's curvature: at 0.3 rad^2 the exact
# curve of rotational diffusion lies 2.6% below the line (0.8% at 0.1; it saturates at pi^2/2 - 2 for random
# axes), so a slope fitted up to there is a few percent low instead of meaningless.
SMALL_ANGLE_MSA = 0.3


def smallAngleLimit(curve):
    """The longest lag (ps) for the MSA fit: the whole curve, or the last lag with <theta^2> <= SMALL_ANGLE_MSA
    if that leaves at least 4 lags in the window [tMax/4, tMax]."""
    small = curve.lagTimes[curve.mean <= SMALL_ANGLE_MSA]
    if len(small) == 0 or small.max() >= curve.lagTimes.max():
        return None
    tMax = small.max()
    return tMax if ((curve.lagTimes >= tMax / 4) & (curve.lagTimes <= tMax)).sum() >= 4 else None


def diffusionAnalysis(run, nLags=30, nSigma=4.0):
    """Fig. 14 for one run: {'msd_x' | 'msd_z' | 'msa': (LagCurve, SlopeFit, LinearityCheck)} over lags up to
    a quarter of the run, and 'D_x', 'D_z' (nm^2/ps), 'D_r' (1/ps) as (value, error). A driven run's drift is
    removed (analysis.translationalMsd removeDrift). The MSA is fitted where the angles are still small
    (smallAngleLimit), the MSDs over the last quarter of the lags."""
    lags = A.logSpacedLags(len(run.times), nLags)
    centres, drift = run.centres, run.mode == 'driven'
    result = {}
    for key, curve in (('msd_x', A.translationalMsd(centres, run.times, lags, 0, removeDrift=drift)),
                       ('msd_z', A.translationalMsd(centres, run.times, lags, 2, removeDrift=drift)),
                       ('msa', A.angularMsd(run.axes, run.times, lags))):
        fit = A.fitLinearGrowth(curve, tMax=smallAngleLimit(curve) if key == 'msa' else None)
        result[key] = (curve, fit, A.linearityCheck(curve, fit, nSigma))
    result['D_x'] = A.diffusionCoefficient(result['msd_x'][1])
    result['D_z'] = A.diffusionCoefficient(result['msd_z'][1])
    result['D_r'] = A.rotationalDiffusionCoefficient(result['msa'][1])
    return result


# ----------------------------------------------------------------------------------------------
# Fig. 15
# ----------------------------------------------------------------------------------------------

def slabEquipartitionVariance(run):
    """kT / (rho h^3 Nx Ny) (nm^2/ps^2): the equilibrium variance of a layer's x-y averaged fluid velocity."""
    p = run.scene['parameters']
    nx, ny, _ = p['gridSize']
    kT = KT_PER_KELVIN * p['trimer']['temperature']
    return kT / (p['fluidDensity'] * p['gridSpacing'] ** 3 * nx * ny)


def fluidAutocorrelationAnalysis(run, maxLagTime=None, nBlocks=10):
    """Fig. 15 for an equilibrium SELM run with fluid records: {'acf': Autocorrelation of the layer averages of
    u_x, 'acf_y': the same for u_y, 'tau': integrated correlation times (ps) per layer, 'equipartition':
    kT/(rho h^3 Nx Ny)}. maxLagTime (ps): default a fifth of a time block."""
    tr = run.trajectory
    times = tr['fluid_times']
    dt = times[1] - times[0]
    block = len(times) // nBlocks
    maxLag = max(1, min(block - 1, int(round(maxLagTime / dt)) if maxLagTime else block // 5))
    z = (np.arange(tr['fluid_ux'].shape[1]) + 0.5) * run.scene['parameters']['gridSpacing']
    acf = A.velocityAutocorrelation(tr['fluid_ux'], times, z, maxLag, nBlocks)
    acfY = A.velocityAutocorrelation(tr['fluid_uy'], times, z, maxLag, nBlocks)
    return {'acf': acf, 'acf_y': acfY, 'tau': A.correlationTime(acf), 'equipartition': slabEquipartitionVariance(run)}


# ----------------------------------------------------------------------------------------------
# Fig. 16
# ----------------------------------------------------------------------------------------------

def _defaultSlabs(run):
    """Slabs about 2 nm thick across the channel (10 for the paper's 20 nm)."""
    return max(2, int(round(run.Lz / 2)))


def displacementCorrelationAnalysis(run, lagSteps=5, nSlabs=None, nBlocks=10, includeSelf=False):
    """Fig. 16: analysis.displacementCorrelation of trimer-centre displacements over lagSteps steps, of distinct rods
    (default) or with each rod's pair with itself included (includeSelf: self plus distinct).

    Uses the lagged partner frames (recorded lagSteps after each frame) when the recording has them, else
    frames a whole number of intervals apart. With partners the frames and partners are interleaved into one
    trajectory A0, B0, A1, B1, ... on a uniform time axis of step tau, and origins are taken every second frame,
    so each displacement is exactly B_i - A_i (the times enter only as the lag time tau)."""
    nSlabs = _defaultSlabs(run) if nSlabs is None else nSlabs
    tr, meta = run.trajectory, run.trajectory.meta
    tau = lagSteps * run.stepSize
    if 'lag_positions' in tr and meta.get('lag') == lagSteps:
        start = run.centres
        end = A.trimerCentres(tr['lag_positions'], run.trimers)
        frames = np.empty((2 * len(start),) + start.shape[1:])
        frames[0::2], frames[1::2] = start, end
        return A.displacementCorrelation(frames, np.arange(len(frames)) * tau, run.Lz, nSlabs, 1, nBlocks,
                                         originStride=2, includeSelf=includeSelf)
    interval = meta['interval']
    if lagSteps % interval:
        raise ValueError('displacementCorrelationAnalysis: the run has neither lagged frames of %d steps nor a frame '
                         'interval (%d) dividing it' % (lagSteps, interval))
    return A.displacementCorrelation(run.centres, run.times, run.Lz, nSlabs, lagSteps // interval, nBlocks,
                                     includeSelf=includeSelf)


def fig16Readings(run, lagSteps=5, nSlabs=None, nBlocks=10):
    """Fig. 16's two readings at lagSteps on the diagonal slab pairs (z = z0), each divided by C(0) tau^2 with C(0)
    the layer variance kT/(rho h^3 Nx Ny): {'z': slab centres, 'distinct', 'distinctSem': distinct rods only,
    'selfPlusDistinct', 'selfPlusDistinctSem': pairs of a rod with itself counted too (per pair, as distinct),
    'selfMsd': a rod's own <dx^2> by slab, 'rodsPerOrigin': the mean number of rods in the slab, 'scale'}.
    Off the diagonal the two readings are the same numbers."""
    distinct = displacementCorrelationAnalysis(run, lagSteps, nSlabs, nBlocks)
    both = displacementCorrelationAnalysis(run, lagSteps, nSlabs, nBlocks, includeSelf=True)
    scale = slabEquipartitionVariance(run) * distinct.lagTime ** 2
    k = np.arange(len(distinct.z))
    origins = (len(run.times) if 'lag_positions' in run.trajectory else len(run.times) - lagSteps // run.trajectory.meta['interval'])
    return {'z': distinct.z, 'distinct': distinct.xx[k, k] / scale, 'distinctSem': distinct.sem[k, k, 0, 0] / scale,
            'selfPlusDistinct': both.xx[k, k] / scale, 'selfPlusDistinctSem': both.sem[k, k, 0, 0] / scale,
            'selfMsd': distinct.selfMsd[:, 0, 0] / scale, 'rodsPerOrigin': distinct.rods / origins, 'scale': scale,
            'lagTime': distinct.lagTime}


def pairDiffusionLags(run):
    """(relaxation time (ps), (lag1, lag2) in frames) for pairDiffusionAnalysis: the slowest shear mode's
    (1 + M_beads/M_fluid) H^2/(pi^2 nu), and the whole frames just past 3 of it and three times as many."""
    p = run.scene['parameters']
    Lx, Ly, H = run.channel
    beads = 3 * len(run.trimers) * p['trimer']['beadMass']
    fluid = p['fluidDensity'] * Lx * Ly * H
    relaxation = (1 + beads / fluid) * H ** 2 / (np.pi ** 2 * p['fluidViscosity'] / p['fluidDensity'])
    lag1 = max(1, int(np.ceil(3 * relaxation / (run.times[1] - run.times[0]))))
    return relaxation, (lag1, 3 * lag1)


def pairDiffusionAnalysis(run, nSlabs=None, nBlocks=10):
    """Fig. 16 at long lags: analysis.pairDiffusion between lags of 3 and 9 relaxation times of the channel's
    slowest shear mode, (1 + M_beads/M_fluid) H^2/(pi^2 nu) (the beads follow the fluid, so the suspension's
    inertia slows it), against 2 kT hydrodynamics.planeAveragedPairMobility averaged over the same pairs at
    their own heights (PairDiffusion.tent). Returns {'diffusion', 'theory' (nSlabs, nSlabs), 'curve'
    (z0, z) -> 2 kT M(z; z0), 'relaxation' (ps)}. Raises ValueError when a time block holds fewer than 5 of
    the longer lag (consecutive blocks share that many frames of displacement, which the error does not see)."""
    from ..physics import hydrodynamics
    p = run.scene['parameters']
    nSlabs = _defaultSlabs(run) if nSlabs is None else nSlabs
    Lx, Ly, H = run.channel
    relaxation, (lag1, lag2) = pairDiffusionLags(run)
    frame = run.times[1] - run.times[0]
    if (len(run.times) - lag2) // nBlocks < 5 * lag2:
        raise ValueError('pairDiffusionAnalysis: %d frames of %g ps make %d time blocks shorter than 5 times the lag '
                         'of %d frames (%g ps, 9 relaxation times)'
                         % (len(run.times), frame, nBlocks, lag2, lag2 * frame))
    diffusion = A.pairDiffusion(run.centres, run.times, H, nSlabs, (lag1, lag2), nBlocks,
                                removeSlabDrift=(run.mode == 'driven'))
    kT = KT_PER_KELVIN * p['trimer']['temperature']

    def curve(z0, z):
        return 2 * kT * hydrodynamics.planeAveragedPairMobility(z0, z, H, p['fluidViscosity'], Lx * Ly)
    theory = 2 * kT * diffusion.tent / (p['fluidViscosity'] * Lx * Ly * H)
    return {'diffusion': diffusion, 'theory': theory, 'curve': curve, 'relaxation': relaxation}


def frameLagCorrelations(run, lagFrames=(1, 5), nSlabs=None, nBlocks=10):
    """Fig. 16 at lags of whole frame intervals (run.centres), where the hydrodynamic correlation of distinct
    rods has had time to build: the coupling carries a rod's momentum into the fluid within m/Upsilon (0.34 ps for
    Table 2's bead) and the fluid hands it on, so over the 5 steps of Fig. 16 rods have barely begun to move
    together. Returns {lag in steps: analysis.DisplacementCorrelation} for the lags the recording holds."""
    interval = run.trajectory.meta['interval']
    return {k * interval: displacementCorrelationAnalysis(run, k * interval, nSlabs, nBlocks)
            for k in lagFrames if k < len(run.centres) // nBlocks}


# ----------------------------------------------------------------------------------------------
# The report
# ----------------------------------------------------------------------------------------------

def _pm(valueError):
    return (float(valueError[0]), float(valueError[1]))


def _slabPairs(nSlabs, names):
    """(name, (k0, k)) for the named slab pairs among 'wall', 'quarter' and 'centre' (slabs 0, n/4 and n/2)."""
    index = {'wall': 0, 'quarter': nSlabs // 4, 'centre': nSlabs // 2}
    return [('%s, %s' % pair, (index[pair[0]], index[pair[1]])) for pair in names]


def _slabPairNumbers(template, values, errors, pairs):
    """{template % name: value +- error} of (nSlabs, nSlabs) arrays at the slab pairs of _slabPairs."""
    return {template % name: _pm((values[i, j], errors[i, j])) for name, (i, j) in pairs}


def _inFolder(output):
    """name -> output/name."""
    return lambda name: os.path.join(output, name)


def _speedNote(runs):
    notes = []
    for run in runs:
        meta = run.trajectory.meta
        if 'secondsPerStep' in meta:
            # A stopped or resumed run knows the step it recorded through; its clock skips each sitting's set-up.
            recorded = (meta['recordedThrough'] - meta['firstStep'] if 'recordedThrough' in meta and 'firstStep' in meta
                        else meta['timedSteps'])
            sittings = 1 + len(meta.get('resumedAtSteps', []))
            notes.append('%s: %.2f ms/step over %d recorded steps%s (%d particles, %s).' % (
                run.label, 1e3 * meta['secondsPerStep'], recorded,
                ' in %d sittings' % sittings if sittings > 1 else '', meta['numParticles'], meta['integrator']))
    return notes


def fig12VelocityProfiles(driven, output):
    """Fig. 12 from the driven runs: per density, Vx(z) of beads and centres, SELM against Langevin.
    Writes its PNG and CSV files into output/; returns (report sections, {run label: key numbers})."""
    out = _inFolder(output)
    sections = []
    fig12 = {}
    for density in sorted({r.density for r in driven}):
        group = sorted([r for r in driven if r.density == density], key=lambda r: r.integrator)
        results = {r.label: velocityProfileAnalysis(r) for r in group}
        images, csvs = [], []
        for which in ('beads', 'centres'):
            path = A.plotVelocityProfile(out('fig12_%s_%s.png' % (density, which)),
                                         [results[r.label][which][0] for r in group],
                                         [results[r.label][which][1] for r in group],
                                         ['%s: %s' % (r.title, which) for r in group])
            images.append(path)
            for r in group:
                csvs.append(A.saveCsv(out('fig12_%s_%s.csv' % (r.label, which)), results[r.label][which][0]))
        for r in group:
            res = results[r.label]
            row = {'bead a (1/(nm ps))': _pm((res['beads'][1].a, res['beads'][1].aErr)),
                   'bead a/err': res['beads'][2].zScore, 'bead flat (4 sigma)': res['beads'][2].isFlat,
                   'bead slip s (nm/ps)': _pm((res['beads'][1].s, res['beads'][1].sErr)),
                   'bead slip/centre': res['beads'][1].summary()['slip_fraction'],
                   'centre a/err': res['centres'][2].zScore,
                   'mean drift (nm/ps)': _pm(res['meanDrift']),
                   'M0 F (nm/ps)': r.scene.get('beadMobility', np.nan) * r.scene['parameters']['fieldForce']
                   if 'parameters' in r.scene else np.nan,
                   'Vx0 beads (nm/ps)': res['beads'][0].vx0}
            if 'wallForce' in res:
                row['wall force / N F'] = _pm(np.array(res['wallForce']) / res['drivingForce'])
                row['(wall impulse + momentum gain)/(N F t)'] = _pm(np.array(res['momentumBalance']) / res['drivingForce'])
            fig12[r.label] = row
        sections.append(ReportSection(
            'Fig. 12: velocity across the channel, %s' % density, images=images, numbers={k: v for k, v in fig12.items()
                                                                                          if k.startswith(density + '-')},
            caption='Vx(z)/Vx0 of beads and of trimer centres under the driving field, Langevin (no hydrodynamics) '
                    'against SELM, with the fit a z (Lz - z) + s over the bins the beads reach. Langevin: every bead '
                    'drifts at M0 F whatever its z, a flat profile. SELM: the beads push the fluid, which flows as '
                    'a Poiseuille profile between the no-slip walls; s is the slip at the walls.', csvFiles=csvs[:1]))
    return sections, fig12


def fig13Structure(equilibrium, output):
    """Fig. 13 from the equilibrium runs: centre-of-mass density and pair angles, a section per run.
    Writes its PNG and CSV files into output/; returns (report sections, {run label: key numbers})."""
    out = _inFolder(output)
    sections = []
    fig13 = {}
    for r in equilibrium:
        res = structureAnalysis(r)
        edges, counts, expected, z = res['zscores']
        images = [A.plotComDensity(out('fig13_%s_density.png' % r.label), res['density'], r.title),
                  A.plotPairAngleDistribution(out('fig13_%s_angles.png' % r.label), res['angles'], res['isotropy'],
                                              r.title)]
        csvs = [A.saveCsv(out('fig13_%s_density.csv' % r.label), res['density']),
                A.saveCsv(out('fig13_%s_angles.csv' % r.label), res['angles'])]
        row = {'rods': len(r.trimers), 'frames': len(r.times), 'pair-angle max |z| (9 bins)': float(np.max(np.abs(z))),
               'pair-angle sum z^2 (9 bins)': float(np.sum(z ** 2)),
               'COM density, middle half / uniform': float(np.mean(_middleHalf(res['density'].density)) * r.Lz)}
        if res['isotropy'] is not None:
            row.update({'isotropy chi2/dof': '%.1f/%d' % (res['isotropy'].chi2, res['isotropy'].dof),
                        'isotropy p': res['isotropy'].pValue})
        fig13[r.label] = row
        sections.append(ReportSection('Fig. 13: centre-of-mass density and pair angles, %s' % r.title, images=images,
                                      numbers={r.label: row}, csvFiles=csvs[1:],
                                      caption='Left: density of rod centres across the channel (uniform 1/Lz dashed). '
                                              'Right: density of the angle between the axes of pairs of rods against '
                                              '(1/2) sin(theta) (isotropic rods). z: per-bin deviation in units of the '
                                              'standard error of independent isotropic rods (see rodreport).'))
    return sections, fig13


def fig14Diffusion(equilibrium, output):
    """Fig. 14 from the equilibrium runs: MSD along x and z and the mean-squared angle, one section.
    Writes its PNG and CSV files into output/; returns (report sections, {run label: key numbers})."""
    out = _inFolder(output)
    sections = []
    fig14, panels, fits = {}, {'MSD x (drift removed if driven)': {}, 'MSD z': {}, 'MSA': {}}, {}
    for r in equilibrium:
        res = diffusionAnalysis(r)
        for panel, key in zip(panels, ('msd_x', 'msd_z', 'msa')):
            panels[panel][r.title] = res[key][0]
            fits.setdefault(panel, {})[r.title] = res[key][1]
            A.saveCsv(out('fig14_%s_%s.csv' % (r.label, key)), res[key][0])
        fig14[r.label] = {'D_x (nm^2/ps)': _pm(res['D_x']), 'D_z (nm^2/ps)': _pm(res['D_z']),
                          'D_r (1/ps)': _pm(res['D_r']), 'MSD x linear': res['msd_x'][2].isLinear,
                          'MSD z linear': res['msd_z'][2].isLinear, 'MSA linear': res['msa'][2].isLinear,
                          'fit window (ps)': '%.3g-%.3g' % (res['msd_x'][1].tMin, res['msd_x'][1].tMax)}
        if r.integrator == 'langevin' and 'langevinFriction' in r.scene:
            p = r.scene['parameters']
            fig14[r.label]['kT/(3 m gamma) (nm^2/ps)'] = KT_PER_KELVIN * p['trimer']['temperature'] / (
                3 * p['trimer']['beadMass'] * r.scene['langevinFriction'])
    if equilibrium:
        sections.append(ReportSection('Fig. 14: MSD along x and z, mean-squared angle', numbers=fig14,
                                      images=[A.plotMsd(out('fig14_msd.png'), panels, fits)],
                                      caption='Translational MSD of trimer centres along the channel (x) and across '
                                              'it (z), and the mean-squared angle of the rod axes; lines: linear fits '
                                              'over the long-time window. D = slope/2, D_r = slope/4.'))
    return sections, fig14


def fig15FluidAutocorrelation(equilibrium, output):
    """Fig. 15 from the equilibrium runs with fluid records: C(tau)/C(0) of layer-averaged u_x.
    Writes its PNG and CSV files into output/; returns (report sections, {run label: key numbers})."""
    out = _inFolder(output)
    sections = []
    fig15 = {}
    for r in [r for r in equilibrium if 'fluid_ux' in r.trajectory]:
        res = fluidAutocorrelationAnalysis(r)
        acf = res['acf']
        nz = len(acf.z)
        slabs = sorted({0, nz // 4, nz // 2 - 1})
        image = A.plotVelocityAutocorrelation(out('fig15_%s.png' % r.label), acf, slabs, r.title)
        csv = A.saveCsv(out('fig15_%s.csv' % r.label), acf)
        row = {'kT/(rho h^3 Nx Ny) (nm^2/ps^2)': res['equipartition'],
               'C(0) mean over layers': float(acf.c0.mean()),
               'C(0) wall layer': _pm((acf.c0[0], acf.c0Sem[0])),
               'C(0) centre layer': _pm((acf.c0[nz // 2], acf.c0Sem[nz // 2])),
               'tau_c wall layer (ps)': float(res['tau'][0]), 'tau_c centre layer (ps)': float(res['tau'][nz // 2])}
        for t in (0.5, 2.0):
            # The nearest recorded lag after 0 (0.5 ps may fall between records), named by its own time.
            lag = max(1, int(round(t / (acf.lagTimes[1] - acf.lagTimes[0]))))
            if lag < len(acf.lagTimes):
                for name, k in (('wall', 0), ('centre', nz // 2)):
                    row['C(%.3g ps)/C(0) %s layer' % (acf.lagTimes[lag], name)] = _pm((acf.normalised[lag, k], acf.sem[lag, k]))
        fig15[r.label] = row
        sections.append(ReportSection('Fig. 15: fluid velocity autocorrelation across the channel, %s' % r.title,
                                      images=[image], numbers={r.label: row}, csvFiles=[csv], csvMaxRows=12,
                                      caption='C(tau)/C(0) of the x-y average of u_x in cell layers near the wall, at '
                                              'a quarter and at the centre. The centre decorrelates more slowly: there '
                                              'shear acts against other fluid, at the wall against the no-slip wall.'))
    return sections, fig15


def fig16DisplacementCorrelation(equilibrium, output):
    """Fig. 16 from the equilibrium runs with lagged frames: Phi_xx of distinct rods, tau = 5 steps.
    Writes its PNG and CSV files into output/; returns (report sections, {run label: key numbers})."""
    out = _inFolder(output)
    sections = []
    fig16, fig16images = {}, []
    for r in equilibrium:
        try:
            dc = displacementCorrelationAnalysis(r)
        except ValueError:
            continue
        ns = len(dc.z)
        scale = slabEquipartitionVariance(r) * dc.lagTime ** 2 if 'parameters' in r.scene else 1.0
        fig16images.append(A.plotDisplacementCorrelation(out('fig16_%s.png' % r.label), dc, sorted({0, ns // 2}),
                                                         scale, r.title))
        A.saveCsv(out('fig16_%s.csv' % r.label), dc)
        fig16[r.label] = {'tau (ps)': dc.lagTime, 'scale C0 tau^2 (nm^2)': scale}
        fig16[r.label].update(_slabPairNumbers('Phi_xx(%s)/scale', dc.xx / scale, dc.sem[:, :, 0, 0] / scale,
                                               _slabPairs(ns, FIG16_SLAB_PAIRS)))
    if fig16:
        sections.append(ReportSection('Fig. 16: displacement correlation of distinct rods across the channel',
                                      images=fig16images, numbers=fig16,
                                      caption='e1^T Phi(z; z0) e1 for rods starting in the wall slab and the centre slab, '
                                              'tau = 5 steps, divided by C(0) tau^2. Without hydrodynamics (Langevin) '
                                              'distinct rods move independently and Phi is zero within its error. '
                                              'Equal-time velocities of distinct rods are independent in the Gibbs-'
                                              'Boltzmann distribution with hydrodynamics too, and 0.5 ps is about the '
                                              'bead\'s drag time m/Upsilon, too short for momentum to pass from one rod '
                                              'through the fluid to others; the sections below show the correlation '
                                              'at longer lags.'))
    return sections, fig16


def fig16FrameLags(equilibrium, output):
    """Fig. 16 at lags of whole frames: the correlation coefficient of distinct rods' x displacements.
    Writes its PNG and CSV files into output/; returns (report sections, {run label: key numbers})."""
    out = _inFolder(output)
    sections = []
    fig16f, fig16fImages = {}, []
    for r in equilibrium:
        correlations = frameLagCorrelations(r)
        if not correlations:
            continue
        row = {}
        for lagSteps, dc in correlations.items():
            tag = 'tau %g ps' % dc.lagTime
            row['%s: <dx^2> (nm^2)' % tag] = dc.msdX
            row.update(_slabPairNumbers(tag + ': coefficient(%s)', *dc.xxCoefficient(),
                                        _slabPairs(len(dc.z), FIG16_SLAB_PAIRS)))
            A.saveCsv(out('fig16_%s_lag%d.csv' % (r.label, lagSteps)), dc)
        lagSteps, dc = max(correlations.items())
        fig16fImages.append(A.plotDisplacementCorrelation(out('fig16_%s_lag%d.png' % (r.label, lagSteps)), dc,
                                                          sorted({0, len(dc.z) // 2}), dc.msdX, r.title,
                                                          ylabel='Φxx(z; z0) / <dx²>'))
        fig16f[r.label] = row
    if fig16f:
        sections.append(ReportSection('Fig. 16 at lags of whole frames: distinct rods move together with hydrodynamics',
                                      images=fig16fImages, numbers=fig16f,
                                      caption='Phi_xx of distinct rods over one and five frame intervals, as a '
                                              'correlation coefficient Phi_xx(z; z0) / sqrt(<dx^2>(z0) <dx^2>(z)) '
                                              '(the plot divides by the mean <dx^2>). With hydrodynamics a rod\'s '
                                              'momentum passes through the fluid to the other rods, so their '
                                              'displacements correlate; the coupling needs longer than the 5 steps '
                                              'of Fig. 16 to build it. Without (Langevin) the coefficient is zero '
                                              'within its error.'))
    return sections, fig16f


def fig16PairDiffusion(equilibrium, output):
    """Fig. 16 at long lags: the pair diffusion of distinct rods against the channel's mean flow.
    Writes its PNG and CSV files into output/; returns (report sections, {run label: key numbers})."""
    out = _inFolder(output)
    sections = []
    fig16d, fig16dImages = {}, []
    for r in equilibrium:
        try:
            result = pairDiffusionAnalysis(r)
        except ValueError:
            continue
        d, theory = result['diffusion'], result['theory']
        ns = len(d.z)
        c, q = ns // 2, ns // 4
        fig16dImages.append(A.plotPairDiffusion(out('fig16_%s_pairdiffusion.png' % r.label), d, sorted({0, q, c}),
                                                r.Lz, result['curve'], r.title))
        A.saveCsv(out('fig16_%s_pairdiffusion.csv' % r.label), d)
        row = {'relaxation time (ps)': result['relaxation'], 'lags (ps)': '%g, %g' % d.lagTimes}
        pairs = _slabPairs(ns, (('centre', 'centre'), ('quarter', 'centre'), ('quarter', 'quarter'),
                                ('wall', 'centre'), ('wall', 'wall')))
        for pair in pairs:
            row.update(_slabPairNumbers('slope(%s) (nm^2/ps)', d.slope, d.sem, [pair]))
            row.update(_slabPairNumbers('slope/theory(%s)', d.slope / theory, d.sem / theory, [pair]))
        fig16d[r.label] = row
    if fig16d:
        sections.append(ReportSection('Fig. 16 at long lags: pair diffusion against the channel\'s mean flow',
                                      images=fig16dImages, numbers=fig16d,
                                      caption='The growth rate of Phi_xx(z; z0) of distinct rods between lags of 3 and '
                                              '9 relaxation times of the slowest shear mode, with the lines 2 kT '
                                              'z< (H - z>)/(mu A H): the x-x pair mobility averaged over the pairs\' '
                                              'lateral separation (the k = 0 mode, a tent peaked at z0; the numbers\' '
                                              'theory averages it over the same pairs at their own heights). With '
                                              'hydrodynamics the rods move with the channel\'s mean flow, which every '
                                              'rod\'s force drives; without (Langevin) the slope is zero. The tent '
                                              'takes pairs as spread evenly over the plane and the rods as points: '
                                              'near contact (excluded volume) and within a kernel\'s reach of z0 (the '
                                              'rounded peak) it overestimates the pair mobility.'))
    return sections, fig16d


#: The report's figures in their order: (key of their numbers, the function, the mode of the runs it reads).
FIGURES = (('fig12', fig12VelocityProfiles, 'driven'), ('fig13', fig13Structure, 'equilibrium'),
           ('fig14', fig14Diffusion, 'equilibrium'), ('fig15', fig15FluidAutocorrelation, 'equilibrium'),
           ('fig16', fig16DisplacementCorrelation, 'equilibrium'), ('fig16frames', fig16FrameLags, 'equilibrium'),
           ('fig16pairs', fig16PairDiffusion, 'equilibrium'))


def buildRodReport(runs, output, title='Collective drift-diffusion of rods (Sec. 5.5)', intro=''):
    """Analyse RodRuns (or {label: prefix}) into output/: fig12_*.png ... fig16_*.png, CSV tables and
    report.html. Returns (path of report.html, {figure: {run label: key numbers}})."""
    if isinstance(runs, dict):
        runs = [loadRun(label, prefix) for label, prefix in runs.items()]
    os.makedirs(output, exist_ok=True)
    sections, numbers = [], {}
    for key, figure, mode in FIGURES:
        figureSections, numbers[key] = figure([r for r in runs if r.mode == mode], output)
        sections += figureSections
    notes = _speedNote(runs)
    if notes:
        sections.append(ReportSection('Run times', notes=notes))
    return buildReport(os.path.join(output, 'report.html'), sections, title, intro), numbers


def main(argv=None):
    parser = argparse.ArgumentParser(description='Figs. 12-16 of Sec. 5.5 and report.html from recorded rod runs.')
    parser.add_argument('--run', action='append', required=True, metavar='LABEL=PREFIX',
                        help='DENSITY-{selm,langevin}-{driven,equilibrium}=recording prefix (repeatable)')
    parser.add_argument('--output', default='rod_report')
    parser.add_argument('--fig16-readings', action='store_true',
                        help="print Fig. 16's two readings (distinct rods; self plus distinct) on the diagonal slabs of "
                             'each equilibrium run with lagged frames, instead of writing the report')
    args = parser.parse_args(argv)
    runs = {}
    for item in args.run:
        label, sep, prefix = item.partition('=')
        if not sep:
            raise SystemExit('--run needs LABEL=PREFIX, not %r' % item)
        runs[label] = prefix
    if args.fig16_readings:
        table = {}
        for label, prefix in runs.items():
            run = loadRun(label, prefix)
            if run.mode != 'equilibrium':
                continue
            table[label] = r = fig16Readings(run)
            print('%s: tau = %g ps, divided by C(0) tau^2 = %.4g nm^2' % (label, r['lagTime'], r['scale']))
            print('  z0 (nm)  rods  self <dx^2>  distinct          self plus distinct')
            for i, z in enumerate(r['z']):
                print('  %6.2f %6.1f %10.3f  %7.4f +- %.4f  %7.4f +- %.4f'
                      % (z, r['rodsPerOrigin'][i], r['selfMsd'][i], r['distinct'][i], r['distinctSem'][i],
                         r['selfPlusDistinct'][i], r['selfPlusDistinctSem'][i]))
        return table
    path, numbers = buildRodReport(runs, args.output)
    for figure, rows in numbers.items():
        for label, row in rows.items():
            print(figure, label, '; '.join('%s: %s' % (k, v) for k, v in row.items()))
    print('wrote', path)
    return path, numbers


if __name__ == '__main__':
    main()
