"""Figs. 13 and 16 from independent replicas of an equilibrium rod run (examples/sec55_dilute_replicas.py): each
replica starts from its own random placement, so their spread is the error bar of what one placement cannot
average out in a run much shorter than the time a rod takes to cross the channel.

Every number is computed per replica (all its frames pooled) and then averaged over the replicas, with the standard
error sd/sqrt(R) of the R replicas (replicaMean). The replicas are independent (own placement, own integrator
seed), so that error needs no assumption about correlations in time within a run.

    densityProfiles(runs)        centre density across the channel, per replica (R, nBins), and the bin edges
    lowerHalfFractions(runs)     the fraction of rods below the midplane, per replica
    pairAngleDensities(runs)     pair-angle density (all pairs of a frame, pooled), per replica (R, nBins)
    fig16Replicas(runs)          Fig. 16's two readings at 5 steps on the diagonal (rodreport.fig16Readings), per replica
    compare(a, aSem, b, bSem)    chi^2 of two profiles' difference with their combined errors
    replicaReport(table, output, parametersOf)   the CSV, PNG and summary files, from a sweep's table
Theory: rods.idealRodCentreDensity (bin-averaged: idealDensityInBins) and the isotropic (1/2) sin(theta), with
rods.idealPairAngleDensity's correction for rods lying flat at the walls (about 1e-3 here).
"""
import csv
import dataclasses
import json
import os

import numpy as np
from scipy import stats

from . import analysis as A
from . import rodreport

__all__ = ['replicaMean', 'densityProfiles', 'idealDensityInBins', 'lowerHalfFractions', 'pairAngleDensities',
           'fig16Replicas', 'compare', 'loadReplicaRuns', 'replicaReport']


def replicaMean(values):
    """(mean, standard error, R) over the first axis, the replicas; an entry that is NaN in some replicas (a slab
    without two rods in it) is averaged over the others, and is NaN where fewer than two have it."""
    values = np.asarray(values, dtype=float)
    count = len(values)
    if count < 2:
        raise ValueError('replicaMean: need at least 2 replicas for an error, not %d' % count)
    finite = np.isfinite(values).sum(axis=0)
    with np.errstate(invalid='ignore', divide='ignore'):
        mean = np.where(finite >= 2, np.nansum(values, axis=0) / np.maximum(finite, 1), np.nan)
        deviations = np.where(np.isfinite(values), values - mean, 0.0)
        sem = np.where(finite >= 2, np.sqrt(np.sum(deviations ** 2, axis=0) / np.maximum(finite - 1, 1) / np.maximum(finite, 1)), np.nan)
    return mean, sem, count


def densityProfiles(runs, nBins=None):
    """(edges, (R, nBins) centre densities in 1/nm): one histogram per replica over all its frames."""
    Lz = runs[0].Lz
    nBins = 2 * int(round(Lz)) if nBins is None else nBins
    edges = np.linspace(0.0, Lz, nBins + 1)
    profiles = []
    for r in runs:
        z = np.clip(r.centres[:, :, 2].ravel(), 0.0, Lz)
        profiles.append(np.histogram(z, edges)[0] / (z.size * np.diff(edges)))
    return edges, np.array(profiles)


def idealDensityInBins(edges, params, samples=50):
    """rods.idealRodCentreDensity averaged over each bin (what a histogram of ideal rods would show)."""
    from . import rods
    edges = np.asarray(edges, dtype=float)
    fractions = (np.arange(samples) + 0.5) / samples
    z = (edges[:-1, None] + fractions[None, :] * np.diff(edges)[:, None]).ravel()
    return rods.idealRodCentreDensity(z, params).reshape(len(edges) - 1, samples).mean(axis=1)


def lowerHalfFractions(runs):
    """The fraction of rod centres below Lz/2 over all frames, per replica."""
    return np.array([np.mean(r.centres[:, :, 2] < r.Lz / 2) for r in runs])


def pairAngleDensities(runs, nBins=18, maxFrames=100):
    """(edges, (R, nBins)): the density of the angle between the axes of all pairs of rods of a frame, pooled over
    at most maxFrames frames evenly spread over each replica."""
    edges = np.linspace(0.0, np.pi, nBins + 1)
    out = []
    for r in runs:
        axes = r.axes[::max(1, len(r.times) // maxFrames)]
        counts = sum(np.histogram(A.pairAngles(frame), edges)[0] for frame in axes)
        out.append(counts / (counts.sum() * np.diff(edges)))
    return edges, np.array(out)


def fig16Replicas(runs, lagSteps=5):
    """{'z': slab centres, and (R, nSlabs) arrays 'distinct', 'selfPlusDistinct', 'selfMsd', 'rodsPerOrigin'} from
    rodreport.fig16Readings of each replica (in units of C(0) tau^2)."""
    readings = [rodreport.fig16Readings(r, lagSteps, nBlocks=2) for r in runs]
    keys = ('distinct', 'selfPlusDistinct', 'selfMsd', 'rodsPerOrigin')
    result = {k: np.array([reading[k] for reading in readings]) for k in keys}
    result['z'] = readings[0]['z']
    result['lagTime'] = readings[0]['lagTime']
    return result


def compare(a, aSem, b, bSem):
    """(chi^2, dof, p): sum over bins of (a - b)^2 / (aSem^2 + bSem^2), over the bins where both errors are
    positive; a profile and a theory: pass 0 for the theory's error."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    variance = np.asarray(aSem, dtype=float) ** 2 + np.asarray(bSem, dtype=float) ** 2
    use = variance > 0
    chi2 = float(np.sum((a[use] - b[use]) ** 2 / variance[use]))
    dof = int(use.sum())
    return chi2, dof, float(stats.chi2.sf(chi2, dof))


def loadReplicaRuns(table, parametersOf, density='dilute'):
    """{integrator: (replicas, [RodRun])} from a sweep table's finished rows (keys integrator, replica and the
    recording), in replica order; parametersOf(replica) -> RodSceneParameters gives each run's scene numbers."""
    runs = {}
    for row in sorted((r for r in table if r.get('status') == 'done'), key=lambda r: (r['integrator'], int(r['replica']))):
        result = row.get('result', row)
        label = '%s-%s-equilibrium' % (density, row['integrator'])
        run = rodreport.loadRun(label, result['recording'])
        scene = dict(run.scene, parameters=dataclasses.asdict(parametersOf(int(row['replica']))))
        run = run._replace(scene=scene)
        replicas, members = runs.setdefault(row['integrator'], ([], []))
        replicas.append(int(row['replica']))
        members.append(run)
    return runs


def replicaReport(table, output, parametersOf, density='dilute'):
    """Figs. 13 and 16 from the replicas of a sweep (see the module docstring) into output/: the CSV and PNG files,
    replicas.csv and summary.json; returns the summary (a dict of the numbers docs/validation.md quotes)."""
    os.makedirs(output, exist_ok=True)
    groups = loadReplicaRuns(table, parametersOf, density)
    rows = [r for r in table if r.get('status') == 'done']
    params = parametersOf(0)
    summary = {'replicas': {k: len(v[0]) for k, v in groups.items()},
               'missing': sorted('%s replica %s' % (r.get('integrator'), r.get('replica'))
                                 for r in table if r.get('status') != 'done')}
    density_cols, angle_cols, fig16_cols = {}, {}, {}
    profiles, angles, readings, perReplicaDensity, perReplicaAngles = {}, {}, {}, {}, {}
    for integrator, (replicas, runs) in groups.items():
        if len(runs) < 2:
            continue
        edges, perReplica = densityProfiles(runs)
        perReplicaDensity[integrator] = perReplica
        profiles[integrator] = replicaMean(perReplica)
        Lz = runs[0].Lz
        centres = 0.5 * (edges[1:] + edges[:-1])
        middle = (centres > Lz / 4) & (centres < 3 * Lz / 4)
        middleMean, middleSem, _ = replicaMean(perReplica[:, middle].mean(axis=1) * Lz)
        angleEdges, perReplicaAngles[integrator] = pairAngleDensities(runs)
        angles[integrator] = replicaMean(perReplicaAngles[integrator])
        readings[integrator] = fig16Replicas(runs)
        fractions = lowerHalfFractions(runs)
        mean, sem, count = replicaMean(fractions)
        summary[integrator] = {'replicas': count, 'frames per replica': int(len(runs[0].times)),
                               'density, middle half / uniform': [float(middleMean), float(middleSem)],
                               'lower-half fraction': [float(mean), float(sem)],
                               'lower-half fraction, extremes of the replicas': [float(fractions.min()), float(fractions.max())]}
    if not profiles:
        raise ValueError('replicaReport: fewer than 2 finished replicas of every integrator')
    centres = 0.5 * (edges[1:] + edges[:-1])
    theory = idealDensityInBins(edges, params)
    density_cols['z_nm'] = centres
    density_cols['ideal_rods'] = theory
    angleCentres = 0.5 * (angleEdges[1:] + angleEdges[:-1])
    isotropic = 0.5 * (np.cos(angleEdges[:-1]) - np.cos(angleEdges[1:])) / np.diff(angleEdges)
    angle_cols['theta_rad'] = angleCentres
    angle_cols['isotropic'] = isotropic
    first = next(iter(readings.values()))
    fig16_cols['z0_nm'] = first['z']
    Lz = params.channelSize[2]
    middle = (centres > Lz / 4) & (centres < 3 * Lz / 4)
    for integrator in profiles:
        mean, sem, _ = profiles[integrator]
        density_cols[integrator] = mean
        density_cols[integrator + '_sem'] = sem
        chi2, dof, p = compare(mean, sem, theory, 0)
        amean, asem, _ = angles[integrator]
        angle_cols[integrator] = amean
        angle_cols[integrator + '_sem'] = asem
        achi2, adof, ap = compare(amean, asem, isotropic, 0)
        # The bins sum to 1 (times the width): one constraint on the chi^2.
        summary[integrator].update({
            'density vs ideal rods chi2/dof': [chi2, dof - 1], 'density vs ideal rods p': float(stats.chi2.sf(chi2, dof - 1)),
            'ideal rods, middle half / uniform': float(np.mean(theory[middle]) * Lz),
            'density, largest |deviation| / sem': float(np.max(np.abs(mean - theory)[sem > 0] / sem[sem > 0])),
            'pair angles vs isotropic chi2/dof': [achi2, adof - 1], 'pair angles vs isotropic p': float(stats.chi2.sf(achi2, adof - 1)),
            'pair angles, largest |deviation| / sem': float(np.max(np.abs(amean - isotropic) / asem))})
        reading = readings[integrator]
        for key in ('distinct', 'selfPlusDistinct', 'selfMsd', 'rodsPerOrigin'):
            m, e, _ = replicaMean(reading[key])
            fig16_cols['%s_%s' % (integrator, key)] = m
            fig16_cols['%s_%s_sem' % (integrator, key)] = e
        dm, de, _ = replicaMean(reading['distinct'])
        sm, se, _ = replicaMean(reading['selfPlusDistinct'])
        summary[integrator].update({
            'fig16 distinct, largest |value| / sem': float(np.nanmax(np.abs(dm) / de)),
            'fig16 self plus distinct, smallest value / sem': float(np.nanmin(sm / se)),
            'fig16 tau (ps)': float(reading['lagTime'])})
    if 'selm' in profiles and 'langevin' in profiles:
        # Replica r of SELM and of Langevin start from the same placement: compare them pair by pair (the difference's
        # spread over the common replicas), which cancels the placement that both still carry.
        common = sorted(set(groups['selm'][0]) & set(groups['langevin'][0]))
        if len(common) >= 2:
            pick = lambda k, perReplica: perReplica[[groups[k][0].index(r) for r in common]]
            for name, table_ in (('density', perReplicaDensity), ('pair angles', perReplicaAngles)):
                d, dSem, _ = replicaMean(pick('selm', table_['selm']) - pick('langevin', table_['langevin']))
                chi2, dof, p = compare(d, dSem, np.zeros_like(d), 0)
                summary.setdefault('selm vs langevin, paired', {'replicas': len(common)})
                summary['selm vs langevin, paired'].update({name + ' chi2/dof': [chi2, dof - 1],
                                                             name + ' p': float(stats.chi2.sf(chi2, dof - 1))})
    A.saveCsv(os.path.join(output, 'fig13_%s_replicas_density.csv' % density), density_cols)
    A.saveCsv(os.path.join(output, 'fig13_%s_replicas_angles.csv' % density), angle_cols)
    A.saveCsv(os.path.join(output, 'fig16_%s_replicas.csv' % density), fig16_cols)
    _writeReplicaTable(os.path.join(output, 'replicas.csv'), rows, groups, parametersOf)
    _plot(output, density, centres, theory, profiles, angleCentres, isotropic, angles, readings, params)
    with open(os.path.join(output, 'summary.json'), 'w') as f:
        json.dump(summary, f, indent=1)
    return summary


def _writeReplicaTable(path, rows, groups, parametersOf):
    fractions = {}
    for integrator, (replicas, runs) in groups.items():
        for replica, f in zip(replicas, lowerHalfFractions(runs)):
            fractions[(integrator, replica)] = f
    with open(path, 'w', newline='') as handle:
        writer = csv.writer(handle)
        writer.writerow(['integrator', 'replica', 'placementSeed', 'integratorSeed', 'frames', 'recorded_steps',
                         'lower_half_fraction', 'seconds', 'seconds_per_step'])
        for row in sorted(rows, key=lambda r: (r['integrator'], int(r['replica']))):
            result = row.get('result', row)
            params = parametersOf(int(row['replica']))
            writer.writerow([row['integrator'], row['replica'], params.placementSeed, params.integratorSeed,
                             result.get('frames'), result.get('steps'),
                             '%.6f' % fractions[(row['integrator'], int(row['replica']))],
                             '%.1f' % float(row.get('seconds') or 0.0), '%.6g' % float(result.get('secondsPerStep') or 0.0)])


def _plot(output, density, centres, theory, profiles, angleCentres, isotropic, angles, readings, params):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    colours = {'selm': 'C0', 'langevin': 'C3'}
    names = {'selm': 'SELM', 'langevin': 'Langevin'}
    offsets = {'selm': -0.06, 'langevin': 0.06}

    def figure():
        fig = Figure(figsize=(6.4, 4.2))
        FigureCanvasAgg(fig)
        return fig, fig.add_subplot(111)

    fig, ax = figure()
    z = np.linspace(0, params.channelSize[2], 801)
    from . import rods
    ax.plot(z, rods.idealRodCentreDensity(z, params), 'k-', lw=1, label='ideal rigid rods (wall WCA only)')
    for k, (mean, sem, count) in profiles.items():
        ax.errorbar(centres + offsets[k], mean, sem, fmt='o', ms=3, capsize=2, color=colours[k],
                    label='%s, %d replicas' % (names[k], count))
    ax.axhline(1 / params.channelSize[2], ls=':', color='0.5', label='uniform 1/Lz')
    ax.set_xlabel('z of the rod centre (nm, wall at 0)')
    ax.set_ylabel('probability density (1/nm)')
    ax.set_title('Fig. 13, %s: centre density, errors between replicas' % density)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(output, 'fig13_%s_replicas_density.png' % density), dpi=120)

    fig, ax = figure()
    theta = np.linspace(0, np.pi, 200)
    ax.plot(theta, 0.5 * np.sin(theta), 'k--', lw=1, label='isotropic (1/2) sin θ')
    for k, (mean, sem, count) in angles.items():
        ax.errorbar(angleCentres + offsets[k] / 4, mean, sem, fmt='o', ms=3, capsize=2, color=colours[k],
                    label='%s, %d replicas' % (names[k], count))
    ax.set_xlim(0, np.pi)
    ax.set_xlabel('angle between the axes of two rods θ (rad)')
    ax.set_ylabel('ρ(θ) (1/rad)')
    ax.set_title('Fig. 13, %s: pair angles, errors between replicas' % density)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(output, 'fig13_%s_replicas_angles.png' % density), dpi=120)

    fig = Figure(figsize=(10, 4.2))
    FigureCanvasAgg(fig)
    left, right = fig.add_subplot(121), fig.add_subplot(122)
    for k, reading in readings.items():
        z0 = reading['z']
        for key, ax, marker in (('distinct', left, 'o'), ('selfPlusDistinct', right, 's')):
            mean, sem, count = replicaMean(reading[key])
            ax.errorbar(z0 + offsets[k] * 3, mean, sem, fmt=marker, ms=4, capsize=2, color=colours[k],
                        label='%s, %d replicas' % (names[k], count))
    left.axhline(0, color='k', lw=0.5)
    left.set_title('distinct rods, Φxx(z0; z0) at τ = 5 steps')
    right.set_title('self plus distinct, per pair')
    for ax in (left, right):
        ax.set_xlabel('slab centre z0 (nm)')
        ax.set_ylabel('Φxx / (C(0) τ²)')
        ax.legend(fontsize=7)
    fig.suptitle('Fig. 16, %s: errors between replicas' % density)
    fig.tight_layout()
    fig.savefig(os.path.join(output, 'fig16_%s_replicas.png' % density), dpi=120)
