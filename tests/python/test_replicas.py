"""Figs. 13 and 16 from independent replicas (openmmselm.paper.replicas) and the equilibrium of ideal rods in the
channel that the dilute profile is compared with (rods.idealRodCentreDensity, idealRodOrderParameters). The
analysis is checked on rods drawn exactly from the ideal-rod distribution; the committed replicas of the paper's
dilute scene (examples/results/sec55_dilute_replicas) are checked against that theory, against isotropy, SELM
against Langevin, and Fig. 16's readings. All fast: no simulation."""
import json
import os
from dataclasses import replace

import numpy as np
import pytest

from openmmselm.paper import replicas as R
from openmmselm.paper import rods

RESULTS = os.path.join(os.path.dirname(__file__), '..', '..', 'examples', 'results', 'sec55_dilute_replicas')


def test_ideal_rod_profile_is_normalised_symmetric_and_a_bead_profile_for_a_point_rod():
    """Normalised over the channel and symmetric about its midplane; flat (to 1e-12) more than 2 nm + the WCA
    cutoff from either wall, where no bead of any orientation reaches a wall's WCA; zero where the centre bead is
    0.7 nm from a wall (its WCA there is 42 kT). With the bead spacing 0 the three beads sit together and the
    profile is exp(-3 U(z)/kT) normalised, exactly."""
    params = rods.diluteParameters()
    z = np.linspace(0, 20, 8001)
    density = rods.idealRodCentreDensity(z, params)
    assert np.trapz(density, z) == pytest.approx(1.0, abs=1e-6)
    assert density == pytest.approx(density[::-1], rel=1e-9, abs=1e-300)
    middle = density[(z > 3.2) & (z < 16.8)]
    assert np.ptp(middle) < 1e-12 * middle.mean()
    assert rods.idealRodCentreDensity([0.7], params)[0] < 1e-15
    point = replace(params, trimer=replace(params.trimer, beadSpacing=0.0))
    kT = rods.BOLTZMANN * params.trimer.temperature
    weight = np.exp(-3 * rods.wallEnergy(np.clip(z, 0.2, 19.8), params) / kT)
    assert rods.idealRodCentreDensity(z[1:-1], point) == pytest.approx(weight[1:-1] / np.trapz(weight, z), rel=1e-6)
    assert all(abs(v) < 1e-12 for v in rods.idealRodOrderParameters(point).values())


def test_ideal_rods_lie_flat_at_the_walls_and_their_pair_angles_are_isotropic_to_a_thousandth():
    """Rods whose centre is within a rod's half-length of a wall cannot stand up, so <P_2> over the channel is
    negative (found -0.0147 for the 20 nm channel: a 1.5% bias towards lying flat); the pair angles of independent
    rods then deviate from (1/2) sin(theta) by 5 <P_2>^2 P_2 = 1.1e-3 at most, far below what 24 replicas resolve."""
    params = rods.diluteParameters()
    order = rods.idealRodOrderParameters(params)
    assert -0.02 < order[2] < -0.01
    gamma = np.linspace(0.01, np.pi - 0.01, 200)
    ratio = rods.idealPairAngleDensity(gamma, params) / (0.5 * np.sin(gamma))
    assert np.max(np.abs(ratio - 1)) == pytest.approx(5 * order[2] ** 2, rel=0.1)


class _Rods:
    """A stand-in for RodRun with the attributes the replica analysis reads: centres, axes, times, Lz."""

    def __init__(self, centres, axes):
        self.centres, self.axes, self.times, self.Lz = centres, axes, np.arange(len(centres)), 20.0


def _idealReplica(rng, params, frames, rodsPerFrame, wall=True):
    """Rods drawn from the ideal-rod distribution (rejection from uniform centres and isotropic axes); without the
    wall, uniform centres."""
    kT = rods.BOLTZMANN * params.trimer.temperature
    need = frames * rodsPerFrame
    z = rng.uniform(0, 20, 3 * need)
    u = rng.normal(size=(3 * need, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    if wall:
        energy = sum(rods.wallEnergy(np.clip(z + i * u[:, 2], 0.2, 19.8), params) for i in (-1, 0, 1))
        keep = rng.random(len(z)) < np.exp(-energy / kT)
        z, u = z[keep], u[keep]
    centres = np.zeros((frames, rodsPerFrame, 3))
    centres[:, :, 2] = z[:need].reshape(frames, rodsPerFrame)
    return _Rods(centres, u[:need].reshape(frames, rodsPerFrame, 3))


def test_replica_profiles_of_ideal_rods_match_the_theory_and_uniform_rods_fail_it():
    """20 replicas of 4000 independent ideal rods (seed 3): the replica-averaged density in 0.5 nm bins has chi^2 per
    dof near 1 against the bin-averaged ideal-rod profile (p > 1e-3), and its pair angles against (1/2) sin(theta);
    rods that do not see the walls (uniform centres) fail the profile by far (p < 1e-10: the 1 nm next to each
    wall is empty in the theory). replicaMean skips the replicas where an entry is NaN."""
    params = rods.diluteParameters()
    rng = np.random.default_rng(3)
    runs = [_idealReplica(rng, params, 40, 100) for _ in range(20)]
    edges, perReplica = R.densityProfiles(runs)
    mean, sem, count = R.replicaMean(perReplica)
    assert count == 20 and np.sum(mean * np.diff(edges)) == pytest.approx(1.0)
    theory = R.idealDensityInBins(edges, params)
    chi2, dof, p = R.compare(mean, sem, theory, 0)
    assert p > 1e-3, (chi2, dof)
    angleEdges, perAngles = R.pairAngleDensities(runs)
    amean, asem, _ = R.replicaMean(perAngles)
    isotropic = 0.5 * (np.cos(angleEdges[:-1]) - np.cos(angleEdges[1:])) / np.diff(angleEdges)
    assert R.compare(amean, asem, isotropic, 0)[2] > 1e-3
    flat = [_idealReplica(rng, params, 40, 100, wall=False) for _ in range(20)]
    fmean, fsem, _ = R.replicaMean(R.densityProfiles(flat)[1])
    assert R.compare(fmean, fsem, theory, 0)[2] < 1e-10
    values = np.array([[1.0, np.nan], [3.0, 2.0], [5.0, 4.0]])
    m, e, _ = R.replicaMean(values)
    assert m == pytest.approx([3.0, 3.0]) and e == pytest.approx([2 / np.sqrt(3), 1.0])


# ----------------------------------------------------------------------------------------------
# The committed replicas of the paper's dilute scene
# ----------------------------------------------------------------------------------------------

def _committed(name):
    return np.genfromtxt(os.path.join(RESULTS, name), delimiter=',', names=True)


def _summary():
    with open(os.path.join(RESULTS, 'summary.json')) as f:
        return json.load(f)


def test_committed_dilute_replicas_density_is_the_ideal_rods_and_the_same_with_and_without_hydrodynamics():
    """Fig. 13's dilute profile from the committed replicas (examples/results/sec55_dilute_replicas: 100 trimers in
    the paper's channel, each replica its own placement, errors sd/sqrt(R) between replicas). Against the ideal
    rigid rods in the walls' WCA (rods.idealRodCentreDensity, bin-averaged; the rods' mutual WCA left out, a second
    virial effect of a few percent at this density): every bin within 4 errors, for SELM and Langevin. Both integrators
    sample the same Gibbs-Boltzmann distribution, so the profiles agree (paired replica by replica, both start from
    the same placements: chi^2 p > 1e-3). The lower half holds half the rods within 4 errors (the single paper-length
    run's 59-62% was its one placement). Rods that did not feel the walls (a uniform 1/Lz) fail: the bins within 1 nm
    of a wall, empty in the theory, would hold 1/Lz per nm."""
    d = _committed('fig13_dilute_replicas_density.csv')
    summary = _summary()
    theory = d['ideal_rods']
    for integrator in ('selm', 'langevin'):
        mean, sem = d[integrator], d[integrator + '_sem']
        used = sem > 0
        assert np.all(np.abs(mean - theory)[used] < 4 * sem[used]), integrator
        # Where no replica has a rod the theory is zero too (below 1e-3 of the middle).
        assert np.all(theory[~used] < 1e-3 * theory.max()), integrator
        fraction, fractionSem = summary[integrator]['lower-half fraction']
        assert abs(fraction - 0.5) < 4 * fractionSem, integrator
        assert not np.all(np.abs(mean - 1 / 20.0)[used] < 4 * sem[used]), integrator
    assert summary['selm vs langevin, paired']['density p'] > 1e-3


def test_committed_dilute_replicas_pair_angles_are_isotropic():
    """The pair-angle density (all pairs of a frame, pooled over a replica) within 4 errors of (1/2) sin(theta) in every
    bin for SELM and Langevin: the ideal rods' flat-lying bias at the walls changes it by 1e-3 at most, below the
    errors (about 2e-3 of the peak)."""
    a = _committed('fig13_dilute_replicas_angles.csv')
    for integrator in ('selm', 'langevin'):
        assert np.all(np.abs(a[integrator] - a['isotropic']) < 4 * a[integrator + '_sem']), integrator


def test_committed_dilute_replicas_fig16_only_the_self_plus_distinct_reading_has_a_signal():
    """Fig. 16 at the paper's lag (5 steps) on the diagonal slabs, from the committed replicas, in units of C(0) tau^2:
    distinct rods within 4 errors of zero in every slab, SELM and Langevin alike (equal-time velocities of distinct rods
    are independent at equilibrium, and 0.5 ps is too short for momentum to pass between rods); the self plus distinct
    reading far above zero (more than 4 errors) wherever rods are; and a rod's own <dx^2> the same in every slab within
    4 errors of its mean (the wall slabs' depleted occupancy is what makes the per-pair reading larger there)."""
    f = _committed('fig16_dilute_replicas.csv')
    for integrator in ('selm', 'langevin'):
        distinct, distinctSem = f[integrator + '_distinct'], f[integrator + '_distinct_sem']
        ok = np.isfinite(distinct) & (distinctSem > 0)
        assert ok.sum() >= 8
        assert np.all(np.abs(distinct[ok]) < 4 * distinctSem[ok]), integrator
        both, bothSem = f[integrator + '_selfPlusDistinct'], f[integrator + '_selfPlusDistinct_sem']
        assert np.all(both[ok] > 4 * bothSem[ok]), integrator
        own, ownSem = f[integrator + '_selfMsd'], f[integrator + '_selfMsd_sem']
        assert np.all(np.abs(own - np.mean(own)) < 4 * ownSem), integrator


def test_report_only_reads_the_runs_of_both_result_formats(tmp_path):
    """examples/sec55_dilute_replicas.py --report-only takes each run's integrator and replica from its result.json:
    the run's settings' params (with its seed, as the sweep's table keys it) where the key is a hash (openmmselm.sweep),
    the key itself in a sweep's folder from
    before run keys were hashes (the committed replicas 0-12 were run so)."""
    import importlib.util
    path = os.path.join(os.path.dirname(__file__), '..', '..', 'examples', 'sec55_dilute_replicas.py')
    spec = importlib.util.spec_from_file_location('sec55_dilute_replicas', path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    runs = tmp_path / 'runs'
    records = {'integrator=selm_replica=0': {'key': {'integrator': 'selm', 'replica': 0}, 'settings': {}},
               'integrator=selm_replica=13': {'key': 'c0ffee', 'settings': {'params': {'integrator': 'selm', 'replica': 13},
                                                                            'seed': None}},
               'integrator=selm_replica=14': {'key': 'f00d', 'settings': {'params': {'integrator': 'selm', 'replica': 14},
                                                                          'seed': 7}}}
    for name, record in records.items():
        (runs / name).mkdir(parents=True)
        (runs / name / 'result.json').write_text(json.dumps(dict(record, status='done', seconds=1.0, result={'frames': 3})))
    rows = example.finishedRuns(str(tmp_path))
    assert [(r['integrator'], r['replica'], r.get('seed'), r['status'], r['result']) for r in rows] == \
        [('selm', 0, None, 'done', {'frames': 3}), ('selm', 13, None, 'done', {'frames': 3}), ('selm', 14, 7, 'done', {'frames': 3})]
