"""Fig. 10 over lag time: the pair diffusivities D11, D12 of two trimers near a wall against the lag dt, from
5 ps to 1000 ps, against Stokes-Einstein with the steady mobility (D = 2 kT M) and the generalised relation
D = 2 kT chi(dt)/dt, for the default inertial schemes and for --scheme steady-stokes.

The pair is fig10_pair_mobility_diffusivity.py's (its pairSystem, pairMobility and constants are imported):
two Table 2 trimers lying along y, centres s = 4 nm apart along x, at z0 = 2 and 10 nm above the wall z = 0 of a
20 nm channel. The box is 16 x 16 x 20 nm (--box; fig10's stochastic runs use 32): the runs are long and a step
here costs a third of one at 24. M is probed in the same box, so D and 2 kT M are compared like for like; the
periodic images make M12 that of a periodic array, and the lateral mean-flow mode, which relaxes over the
channel's H^2/(pi^2 nu) = 40 ps, carries a larger share of M_xx, M_yy than in a wide box (hydrodynamics.
lateralPeriodicCorrection: 17% at z0 = 10 nm, 3% at 2 nm). D_ab = <dX_a dX_b>/dt (the paper's Eq. 66; self terms
averaged over the two trimers), components xx (along the line of centres), yy and zz (normal to the wall).
All lags come from the same trajectory: the trimer centroids every 5 ps, the displacement over every window
of dt that starts at a frame.

The tether, and what limits the longest lag. fig10 holds each trimer's centroid near its place with harmonic
tethers (k = 5 kJ/mol/nm^2 along the wall, 10 across). A tethered particle is an Ornstein-Uhlenbeck process:
its MSD is 2 kT/k (1 - exp(-t/tau)), tau = 1/(k M), and saturates at kT/k; its apparent D(dt) falls below
2 kT M by the factor (1 - exp(-x))/x, x = dt/tau, about 1 - x/2. fig10's tethers have tau = 1/(5 x 5.5e-5
ps/Da) = 3.6 ns along the wall, which would pull D(1000 ps) 13% below 2 kT M. Here the tethers are weak
enough that tau exceeds the longest lag by far: k = 0.5 kJ/mol/nm^2 along the wall (tau = 28-50 ns) and
across it k = 2 at z0 = 2 nm and 1 at z0 = 10 nm (M_zz is half as large near the wall; tau about 20 ns at
both). At dt = 1000 ps that costs 1-3% (the "tether" column: the quasi-steady pair, modes M11 +- M12 relaxing
at rate k (M11 +- M12)), well inside the standard errors. The price: the pair wanders (the centroids'
equilibrium spread is sqrt(kT/k) = 2.2 nm along the wall, 1.1-1.6 nm across), so the configuration is an
ensemble around s = 4 nm and z0, and 2 kT M is the average along the trajectory of the steady probe
(SteadyProbe on the running Context, every 50 ps), not its value at the start. The longest lag is then
limited by the run length: block errors at lag dt over a run of T go as sqrt(dt/T): the default
--steps 2000000 (200 ns, the committed runs) puts the self terms' SE at 1000 ps at 4.6-8.9% of D (the table gives
them).

Errors. The run is cut into 12 consecutive blocks; at each lag a block's estimate uses only the windows that
lie inside it, so the blocks are independent and SE = std(block estimates)/sqrt(12). D/(2 kT M) is given with
the SE of the paired difference D - 2 kT M(start of each window) (the pair's wandering changes both alike).

chi(dt). The step response (openmmselm.physics.mobility.stepResponse: the mean displacement of each trimer at
time dt per unit force switched on at 0 on trimer 1, from a +-load pair of temperature-0 runs, so it includes
the tether and the trimer's bonds) is computed along x and z from --chi-configs configurations of the run, up
to the longest lag. The pair's wandering changes M by tens of % between configurations, which a few step
responses would average poorly, so the self prediction is factored: 2 kT chi11(dt)/dt = 2 kT <M11> phi(dt),
phi = chi_c(dt)/(dt M_c) averaged over the configurations c (M_c the probe there, of trimer 1 on itself, as
chi_c: the two trimers sit at different heights, and near the wall M changes with height). M12 changes sign with the
pair's geometry, so the pair prediction is the plain mean of chi12 over the configurations, reported as
phi12 = <chi12>/(dt <M12>). The spread over configurations gives the prediction's SE, which enters the
z-score (D - 2 kT chi/dt)/SE with D's.

The probe's M is the instantaneous centroid mobility (mean bead velocity per uniform force, the bonds
unrelaxed: centroidMobility). Under a steady load the trimer's shape relaxes (the straight trimer's bending
has no linear stiffness), so its sustained centroid velocity is a few % below M: with steady-stokes (no
fluid inertia) phi is 0.97-0.99 at 5 ps and 0.86-0.92 at 1000 ps (tether included), and the default schemes'
phi reaches 0.93-0.96 at 1000 ps: that, not 1, is where D/(2 kT M) is headed.

What to expect: with the inertial schemes D11(5 ps) is 0.28-0.54 x 2 kT M (the steady flow has not formed)
and approaches its limit phi x 2 kT M as the channel's shear modes (40 ps and faster) relax, over 100-250 ps;
with steady-stokes D is at its limit from the shortest lag. The generalised relation holds at every lag in both
(committed runs: rms 1.01 SE, 2.84 SE at most).

Across the wall near it (z0 = 2 nm) D11_zz falls further below 2 kT M at long lags: the centroid diffuses in a
potential, the tether and the soft bead floor (FLOOR_HEIGHT), whose heights are not the tether's Gaussian. The
columns confinement11_zz and prediction_confined11_zz give overdamped diffusion in the potential whose
equilibrium is the run's own height distribution (confinementFactor), times the shape relaxation; the
confinement_gaussian11_zz column the same for the tether's Gaussian alone, floor_contact_fraction how often a
bead is inside the floor. --tether-z K sets the tether across the wall to K at every height (a stiff one holds
the heights to the tether's: --heights 2 --scheme steady-stokes --tether-z 20 is the committed stiff_tether/).

    PYTHONPATH=build/python /usr/bin/python3 examples/fig10_lag_dependence.py --output out/fig10_lag          # ~1.7 h
    PYTHONPATH=build/python /usr/bin/python3 examples/fig10_lag_dependence.py --quick --output out/fig10_lag  # seconds

Writes fig10_lag_dependence.csv (one row per scheme, height and lag) and fig10_lag_dependence.png (D/(2 kT M)
against the lag, log axis, with the generalised relation's 2 kT chi(dt)/dt/(2 kT M) = phi drawn); prints the
tables and the run time.
"""
import argparse
import sys
import time

import numpy as np
import openmm as mm
import openmm.unit as unit

from openmmselm.physics.mobility import SteadyProbe, centroidMobility, stepResponse
from openmmselm.physics.models import waterIntegrator

from figure_common import ExampleOutput, optionParser, plt
from fig10_pair_mobility_diffusivity import AXES, KT, PARAMS, WIDTH, pairMobility, pairSystem

SEPARATION = 4.0
FRAME = 50                              # steps between recorded frames (5 ps): the shortest lag
LAGS_PS = (5, 10, 25, 50, 100, 250, 500, 1000)
QUICK_LAGS_PS = (5, 10, 25)
PROBE_EVERY = 10                        # frames between steady probes (50 ps)
BLOCKS = 12
TETHER_XY = 0.5                         # kJ/mol/nm^2
TETHER_Z = {2.0: 2.0, 10.0: 1.0}        # kJ/mol/nm^2, by height; others: 1
CHI_AXES = (0, 2)                       # x and z
FLOOR_HEIGHT = 0.5                      # nm: fig10's soft bead floor (zw), a guard for the integrator's 0 < z


def options():
    parser = optionParser(__doc__, 'fig10_lag_output', 'z0 = 10 nm, default schemes, 12000 steps, lags 5, 10, 25 ps')
    parser.add_argument('--heights', type=float, nargs='+', help='trimer heights z0 (nm); default 2 10 (--quick: 10)')
    parser.add_argument('--scheme', nargs='+', help='fluid schemes; default crank-nicolson steady-stokes '
                                                    '(--quick: crank-nicolson)')
    parser.add_argument('--steps', type=int, help='steps per stochastic run after 1000 of equilibration '
                                                  '(default 2000000; --quick 12000)')
    parser.add_argument('--lags', type=float, nargs='+', help='lags (ps, multiples of 5)')
    parser.add_argument('--box', type=int, default=16, help='x and y cells (nm) of the periodic box')
    parser.add_argument('--chi-configs', type=int, help='configurations of each run with a step response '
                                                        '(default 3; --quick 2)')
    parser.add_argument('--seed', type=int, default=1910)
    parser.add_argument('--tether-z', type=float, help='the tether stiffness across the wall (kJ/mol/nm^2) at every '
                        'height, instead of tetherStiffness (a stiff one keeps the beads off the floor)')
    args = parser.parse_args()
    args.heights = args.heights or ([10.0] if args.quick else [2.0, 10.0])
    args.scheme = args.scheme or (['crank-nicolson'] if args.quick else ['crank-nicolson', 'steady-stokes'])
    args.steps = args.steps or (12000 if args.quick else 2000000)
    args.lags = args.lags or list(QUICK_LAGS_PS if args.quick else LAGS_PS)
    args.chi_configs = args.chi_configs or (2 if args.quick else 3)
    args.lagFrames = [int(round(lag / (FRAME * PARAMS.stepSize))) for lag in args.lags]
    if any(abs(f * FRAME * PARAMS.stepSize - lag) > 1e-9 or f < 1 for f, lag in zip(args.lagFrames, args.lags)):
        parser.error('--lags must be positive multiples of %g ps' % (FRAME * PARAMS.stepSize))
    return args


def tetherStiffness(z0, across=None):
    """(k along the wall, k across it) in kJ/mol/nm^2 for trimers at height z0: tau = 1/(k M) of 20 ns or more;
    across, when given, replaces the second."""
    return TETHER_XY, TETHER_Z.get(float(z0), 1.0) if across is None else float(across)


def weakPairSystem(box, z0, across=None):
    """fig10's tethered pair at separation SEPARATION, with the tethers set to tetherStiffness(z0, across)."""
    system, trimers = pairSystem(box, z0, SEPARATION, tethered=True)
    kxy, kz = tetherStiffness(z0, across)
    for force in system.getForces():
        if isinstance(force, mm.CustomCentroidBondForce):
            for i in range(force.getNumGlobalParameters()):
                force.setGlobalParameterDefaultValue(i, {'kxy': kxy, 'kz': kz}[force.getGlobalParameterName(i)])
    return system, trimers


def blockEstimate(values, frames, lag, blocks=BLOCKS):
    """Mean over windows of length `lag` frames of values(start, end) (arrays over windows), per block of the
    frames with only the windows inside the block; returns (mean of blocks, SE of blocks) per trailing component."""
    length = len(frames) // blocks
    estimates = []
    for b in range(blocks):
        start = np.arange(b * length, (b + 1) * length - lag)
        estimates.append(values(start, start + lag).mean(axis=0))
    estimates = np.array(estimates)
    return estimates.mean(axis=0), estimates.std(axis=0, ddof=1) / np.sqrt(blocks)


def tetherFactor(M11, M12, k, t):
    """D(t)/(2 kT M) of the quasi-steady tethered pair (no fluid inertia) along one axis: self and pair terms.
    The modes X1 +- X2 have mobilities M11 +- M12 and relax at rates k (M11 +- M12); g(x) = (1 - exp(-x))/x."""
    def g(x):
        return 1.0 if x == 0 else -np.expm1(-x) / x
    plus, minus = M11 + M12, M11 - M12
    gp, gm = g(k * plus * t), g(k * minus * t)
    return (plus * gp + minus * gm) / (2 * M11), (plus * gp - minus * gm) / (2 * M12)


def confinementFactor(samples, mobility, lagTimes, binWidth=0.05):
    """D_zz(t)/(2 kT M) of overdamped diffusion across the wall, at constant mobility M, in the potential whose
    equilibrium is the sampled distribution of the centroids' heights (the tether, the floor and anything else that
    shapes it): the heights binned at binWidth, the Smoluchowski generator discretised with detailed balance (rate
    i -> i +- 1 = (kT M / dz^2) sqrt(p_j / p_i)), MSD(t) = sum_ij p_i (z_j - z_i)^2 [exp(R t)]_ij, divided by
    2 kT M t. For a Gaussian sample it is the tether's own factor (1 - exp(-x))/x, x = k M t; a hard floor that cuts
    the distribution lowers it further. Only meaningful for a run much longer than the tether's relaxation time
    (the sample must be the equilibrium)."""
    from scipy.linalg import expm
    z = np.asarray(samples, dtype=float).ravel()
    counts, edges = np.histogram(z, np.arange(z.min(), z.max() + binWidth, binWidth))
    # The lattice cannot cross an empty bin: keep the run of occupied bins around the median (a short run's sparse
    # tails beyond its first empty bin are dropped).
    middle = min(np.searchsorted(edges, np.median(z)) - 1, len(counts) - 1)
    empty = np.flatnonzero(counts == 0)
    low = empty[empty < middle].max() + 1 if np.any(empty < middle) else 0
    high = empty[empty > middle].min() if np.any(empty > middle) else len(counts)
    counts, edges = counts[low:high], edges[low:high + 1]
    p = counts / counts.sum()
    centres = 0.5 * (edges[1:] + edges[:-1])
    rate = KT * mobility / binWidth ** 2
    n = len(p)
    R = np.zeros((n, n))
    for i in range(n - 1):
        R[i, i + 1] = rate * np.sqrt(p[i + 1] / p[i])
        R[i + 1, i] = rate * np.sqrt(p[i] / p[i + 1])
    R -= np.diag(R.sum(axis=1))
    square = (centres[None, :] - centres[:, None]) ** 2
    return np.array([p @ (expm(R * t) * square).sum(axis=1) / (2 * KT * mobility * t) for t in lagTimes])


def lagRun(z0, scheme, args, seed):
    """One long tethered-pair run: trajectory of the centroids, the probe along it, configurations for chi."""
    box = args.box
    system, trimers = weakPairSystem(box, z0, args.tether_z)
    integrator = waterIntegrator((box, box, WIDTH), PARAMS.stepSize, PARAMS.drag, PARAMS.temperature)
    integrator.setFluidScheme(scheme)
    integrator.setRandomNumberSeed(seed)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(args.platform))
    context.setPositions(trimers.positions.reshape(-1, 3))
    context.setVelocitiesToTemperature(PARAMS.temperature, seed)
    probe = SteadyProbe.ofContext(context, integrator)
    integrator.step(1000)
    numFrames = args.steps // FRAME
    chiFrames = set(int(f) for f in np.linspace(0, numFrames, args.chi_configs + 2)[1:-1])
    frames, mobility, configs, lowest, onFloor = [], [], [], np.inf, 0
    start = time.time()
    for f in range(numFrames):
        x = context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        frames.append([x[trimers.indices[0]].mean(axis=0), x[trimers.indices[1]].mean(axis=0)])
        lowest = min(lowest, x[:, 2].min())
        onFloor += x[:, 2].min() < FLOOR_HEIGHT
        if f % PROBE_EVERY == 0 or f in chiFrames:
            M11, M12 = pairMobility(probe, trimers)
            if f % PROBE_EVERY == 0:
                mobility.append([np.diag(M11), np.diag(M12)])
            if f in chiFrames:
                # chi is trimer 1's response to its own load: normalised by trimer 1's own mobility there.
                m = centroidMobility(probe, [trimers.indices[0], trimers.indices[1]])
                configs.append((x.copy(), np.diag(m[:3, :3]), np.diag(M12)))
        integrator.step(FRAME)
        if (f + 1) % max(1, numFrames // 20) == 0:
            elapsed = time.time() - start
            print('  %s z0 = %g nm: %3.0f%% of %d steps, %.0f s, about %.0f s left' % (
                scheme, z0, 100.0 * (f + 1) / numFrames, args.steps, elapsed, elapsed * (numFrames / (f + 1) - 1)),
                file=sys.stderr, flush=True)
    runSeconds = time.time() - start
    del context
    # Step responses (temperature 0) from the stored configurations, up to the longest lag: chi[c, lag, a, k],
    # a = self (trimer 1 on itself) or pair (trimer 2 under the load on trimer 1).
    maxSteps = max(args.lagFrames) * FRAME
    chis = np.full((len(configs), len(args.lagFrames), 2, 3), np.nan)
    for c, (positions, _, _) in enumerate(configs):
        for k in CHI_AXES:
            chi = stepResponse(system, positions, [trimers.indices[0], trimers.indices[1]], integrator, np.eye(3)[k],
                               maxSteps, platform=args.platform)
            for n, lag in enumerate(args.lagFrames):
                chis[c, n, :, k] = chi[lag * FRAME - 1, :, k]
    return dict(frames=np.array(frames), mobility=np.array(mobility), chis=chis,
                configMobility=np.array([[m11, m12] for _, m11, m12 in configs]), lowest=lowest,
                runSeconds=runSeconds, chiSeconds=time.time() - start - runSeconds, tether=tetherStiffness(z0, args.tether_z),
                floorFraction=onFloor / numFrames)


def generalisedPrediction(run, lagFrames):
    """From the step responses of lagRun: (phi, its SE), shape (lags, 2, 3), with 2 kT chi(dt)/dt = 2 kT <M> phi.

    Self terms: phi = mean over configurations of chi_c(dt)/(dt M_c), chi_c and M_c both trimer 1's response to a
    load on itself (factored: the pair's wandering changes M_c by tens of %, the fluid's relaxation shape barely). Pair terms: M12 changes sign with the separation and
    height, so no factoring: phi = <chi_12(dt)>/(dt <M12>), the plain mean over configurations. SE: the spread
    over configurations / sqrt(number)."""
    chis, configM, meanM = run['chis'], run['configMobility'], run['mobility'].mean(axis=0)
    t = np.array(lagFrames, dtype=float)[:, None] * FRAME * PARAMS.stepSize
    per = np.empty_like(chis)
    per[:, :, 0] = chis[:, :, 0] / (t[None] * configM[:, None, 0])
    per[:, :, 1] = chis[:, :, 1] / (t[None] * meanM[None, None, 1])
    phi = per.mean(axis=0)
    se = per.std(axis=0, ddof=1) / np.sqrt(len(per)) if len(per) > 1 else np.full_like(phi, np.nan)
    return phi, se


def lagRows(z0, scheme, args, seed):
    """The CSV rows (one per lag) of one run."""
    run = lagRun(z0, scheme, args, seed)
    frames, mobility = run['frames'], run['mobility']          # (F, 2, 3), (P, 2 [11, 12], 3)
    meanM = mobility.mean(axis=0)
    phi, phiSE = generalisedPrediction(run, args.lagFrames)      # (lags, 2 [11, 12], 3)
    kxy, kz = run['tether']
    lagTimes = [lag * FRAME * PARAMS.stepSize for lag in args.lagFrames]
    confinement = confinementFactor(frames[:, :, 2], meanM[0, 2], lagTimes)
    gaussian = confinementFactor(z0 + np.random.default_rng(0).normal(scale=np.sqrt(KT / kz), size=frames[:, :, 2].size),
                                 meanM[0, 2], lagTimes)
    rows = []
    for n, lag in enumerate(args.lagFrames):
        t = lag * FRAME * PARAMS.stepSize

        def samples(i, j):
            d = frames[j] - frames[i]
            return np.stack([(d[:, 0] ** 2 + d[:, 1] ** 2) / (2 * t), d[:, 0] * d[:, 1] / t], axis=1)   # (W, 2, 3)

        def probed(i):
            return 2 * KT * mobility[np.minimum(i // PROBE_EVERY, len(mobility) - 1)]

        D, SE = blockEstimate(samples, frames, lag)
        excess, SEexcess = blockEstimate(lambda i, j: samples(i, j) - probed(i), frames, lag)
        # The generalised relation, paired like the steady one: self terms 2 kT M(start) phi, pair terms 2 kT <chi12>/dt.
        phiN = np.where(np.isnan(phi[n]), 0.0, phi[n])
        chiExcess, SEchi = blockEstimate(
            lambda i, j: samples(i, j) - np.stack([probed(i)[:, 0] * phiN[0], np.broadcast_to(2 * KT * meanM[1] * phiN[1], (len(i), 3))], axis=1),
            frames, lag)
        row = dict(scheme=scheme, z0=z0, separation=SEPARATION, box=args.box, steps=args.steps, seed=seed,
                   tether_kxy=kxy, tether_kz=kz, lag_ps=t, lag_steps=lag * FRAME)
        for p, name in enumerate(('11', '12')):
            for k, axis in enumerate(AXES):
                c = '%s_%s' % (name, axis * 2)
                twoKTM = 2 * KT * meanM[p, k]
                row['M' + c] = meanM[p, k]
                row['2kTM' + c] = twoKTM
                row['D' + c] = D[p, k]
                row['SE_D' + c] = SE[p, k]
                row['D%s_over_2kTM' % c] = D[p, k] / twoKTM
                row['SE_D%s_over_2kTM' % c] = SEexcess[p, k] / abs(twoKTM)
                row['z_vs_M_D' + c] = excess[p, k] / SEexcess[p, k]
                kAxis = kz if axis == 'z' else kxy
                row['tether_factor' + c] = tetherFactor(meanM[0, k], meanM[1, k], kAxis, t)[p]
                if k in CHI_AXES:
                    spread = abs(twoKTM) * phiSE[n, p, k]
                    row['phi' + c] = phi[n, p, k]
                    row['SE_phi' + c] = phiSE[n, p, k]
                    row['2kTchi_over_lag' + c] = twoKTM * phi[n, p, k]
                    row['SE_2kTchi_over_lag' + c] = spread
                    row['z_vs_chi_D' + c] = chiExcess[p, k] / np.hypot(SEchi[p, k], spread)
        row['confinement11_zz'] = confinement[n]
        # The 1-D confinement model times the trimer's own shape relaxation (phi over the tether's share of it).
        row['prediction_confined11_zz'] = confinement[n] * row['phi11_zz'] / row['tether_factor11_zz']
        row['confinement_gaussian11_zz'] = gaussian[n]
        row['centroid_z_sd'] = float(frames[:, :, 2].std())
        row['lowest_bead_z'] = run['lowest']
        row['floor_contact_fraction'] = run['floorFraction']
        row['run_seconds'] = run['runSeconds']
        row['chi_seconds'] = run['chiSeconds']
        rows.append(row)
    return rows


def printTable(rows):
    first = rows[0]
    print('\n%s, z0 = %g nm, s = %g nm, %d x %d x %d box, %d steps (run %.0f s, step responses %.0f s), tethers '
          'k = %g (xy), %g (z) kJ/mol/nm^2, lowest bead z = %.2f nm, a bead inside the floor (z < %g nm) in %.1f%% of '
          'the frames' % (
              first['scheme'], first['z0'], first['separation'], first['box'], first['box'], WIDTH, first['steps'],
              first['run_seconds'], first['chi_seconds'], first['tether_kxy'], first['tether_kz'], first['lowest_bead_z'],
              FLOOR_HEIGHT, 100 * first['floor_contact_fraction']))
    print('  steady probe along the run, 2 kT M (nm^2/ps): ' + ', '.join(
        '%s %.4e' % (c, first['2kTM' + c]) for c in ('11_xx', '11_yy', '11_zz', '12_xx', '12_yy', '12_zz')))
    print('  %7s %-6s %11s %9s %8s %7s %8s %7s %7s %8s' % ('lag ps', 'comp', 'D nm^2/ps', 'SE', 'D/2kTM', 'SE',
                                                             '(D-M)/SE', 'phi', 'tether', '(D-chi)/SE'))
    for row in rows:
        for c in ('11_xx', '11_yy', '11_zz', '12_xx', '12_zz'):
            chi = ('%7.3f %7.3f %+8.2f' % (row['phi' + c], row['tether_factor' + c], row['z_vs_chi_D' + c])
                   if 'phi' + c in row else '%7s %7.3f %8s' % ('', row['tether_factor' + c], ''))
            print('  %7g %-6s %11.4e %9.2e %8.3f %7.3f %+8.2f %s' % (
                row['lag_ps'], c, row['D' + c], row['SE_D' + c], row['D%s_over_2kTM' % c],
                row['SE_D%s_over_2kTM' % c], row['z_vs_M_D' + c], chi))
    print('  across the wall, D11_zz/(2 kT M) against the 1-D confinement model (the sampled heights, constant M) '
          'times the shape relaxation phi/tether: ' + ', '.join(
              '%g ps %.3f +- %.3f vs %.3f (Gaussian tether alone %.3f)' % (
                  r['lag_ps'], r['D11_zz_over_2kTM'], r['SE_D11_zz_over_2kTM'], r['prediction_confined11_zz'],
                  r['confinement_gaussian11_zz'] * r['phi11_zz'] / r['tether_factor11_zz']) for r in rows))
    print(flush=True)


def summary(rows):
    z = np.array([r['z_vs_chi_D' + c] for r in rows for c in ('11_xx', '11_zz', '12_xx', '12_zz')])
    print('Generalised Stokes-Einstein D = 2 kT chi(dt)/dt: largest deviation %.2f standard errors over %d '
          '(scheme, height, lag, component) values (rms %.2f, mean %+.2f)' % (np.abs(z).max(), len(z),
                                                                             np.sqrt(np.mean(z ** 2)), z.mean()))
    print('Steady Stokes-Einstein: the shortest lag from which D11/(2 kT M11) stays within 2 SE of 1 (xx, yy, zz):')
    for scheme in dict.fromkeys(r['scheme'] for r in rows):
        for z0 in dict.fromkeys(r['z0'] for r in rows):
            sub = sorted((r for r in rows if r['scheme'] == scheme and r['z0'] == z0), key=lambda r: r['lag_ps'])
            reached = []
            for axis in AXES:
                c = '11_' + axis * 2
                ok = [abs(r['z_vs_M_D' + c]) < 2 for r in sub]
                first = next((sub[i]['lag_ps'] for i in range(len(sub)) if all(ok[i:])), None)
                reached.append('%s %s' % (axis * 2, 'not reached' if first is None else '%g ps' % first))
            last = sub[-1]
            print('  %-15s z0 = %4g nm: %s; at %g ps D11/(2kTM) = %s' % (
                scheme, z0, ', '.join(reached), last['lag_ps'], ', '.join(
                    '%.3f +- %.3f' % (last['D11_%s_over_2kTM' % (a * 2)], last['SE_D11_%s_over_2kTM' % (a * 2)])
                    for a in AXES)))


def plot(rows, output):
    heights = list(dict.fromkeys(r['z0'] for r in rows))
    schemes = list(dict.fromkeys(r['scheme'] for r in rows))
    fig, axes = plt.subplots(len(heights), 2, figsize=(11, 4.2 * len(heights)), squeeze=False)
    markers = dict(zip(schemes, 'osd^'))
    styles = dict(zip(schemes, ['-', '--', ':', '-.']))
    for i, z0 in enumerate(heights):
        for j, (name, comps) in enumerate((('11', ('xx', 'yy', 'zz')), ('12', ('xx',)))):
            ax = axes[i, j]
            for s, scheme in enumerate(schemes):
                sub = sorted((r for r in rows if r['scheme'] == scheme and r['z0'] == z0), key=lambda r: r['lag_ps'])
                if not sub:
                    continue
                lag = np.array([r['lag_ps'] for r in sub]) * (1 + 0.04 * (s - (len(schemes) - 1) / 2))
                for comp, colour in zip(comps, ('C0', 'C1', 'C2')):
                    c = '%s_%s' % (name, comp)
                    ax.errorbar(lag, [r['D%s_over_2kTM' % c] for r in sub], [r['SE_D%s_over_2kTM' % c] for r in sub],
                                fmt=markers[scheme], color=colour, mfc='none' if s else colour, capsize=3, ms=5,
                                label='D%s/(2kT M) %s' % (c, scheme))
                    if 'phi' + c in sub[0]:
                        ax.plot(lag, [r['phi' + c] for r in sub], styles[scheme], color=colour, lw=1,
                                label='2kT chi%s(dt)/dt / 2kT M, %s' % (c, scheme))
                if s == 0:
                    ax.plot(lag, [r['tether_factor%s_xx' % name] for r in sub], ':', color='grey', lw=1,
                            label='tether alone (quasi-steady), xx')
            ax.axhline(1, color='k', lw=0.5)
            ax.set_xscale('log')
            ax.set_xlabel('lag dt (ps)')
            ax.set_ylabel('D%s / (2 kT M%s)' % (name, name))
            ax.set_title('%s, z0 = %g nm, s = %g nm' % ('self' if name == '11' else 'pair', z0, SEPARATION))
            ax.legend(fontsize=6)
    output.savePlot(fig, 'fig10_lag_dependence.png')


def main():
    args = options()
    output = ExampleOutput(args.output)
    rows = []
    seed = args.seed
    for scheme in args.scheme:
        for z0 in args.heights:
            seed += 1
            sub = lagRows(z0, scheme, args, seed)
            printTable(sub)
            rows += sub
    output.writeCsv('fig10_lag_dependence.csv', rows)
    summary(rows)
    plot(rows, output)
    print('\nwrote fig10_lag_dependence.csv and fig10_lag_dependence.png in %s' % output.folder)
    print('run time %.0f s' % output.seconds())


if __name__ == '__main__':
    main()
