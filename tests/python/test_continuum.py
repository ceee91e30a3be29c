"""Continuum checks of Sec. 5.5 (openmmselm.paper.continuum) against the plugin and the committed full-size results
in examples/results/rods_channel/.

Fig. 15: the plane-averaged mode of u_x obeys the Crank-Nicolson step of the 1D wall Laplacian exactly (one step at
    temperature 0, to round-off); its autocorrelation is then the exact mode sum, checked against a thermal
    fluid-only run (8 x 8 x 12, fixed seed, 4 standard errors of 20 batch means) and compared with the committed
    fig15 CSVs, where the rods speed up the decorrelation at the centre, as a two-fluid estimate of the beads'
    momentum exchange accounts for.
Fig. 12: the measured centre speed of the driven suspensions against the Stokes flow of the measured bead density,
    the dense gap explained by the rods' own drift and an effective viscosity proportional to the rod density.
The tests on the committed CSVs recompute their numbers from fixed data (a regression); the live check runs the
two-fluid explanation of Fig. 15 on a fresh CI-size simulation (conftest.ciEquilibriumRuns, shared with
test_rods.py, so it costs no extra run).
"""
import os

import numpy as np
import openmm as mm
import pytest

import openmmselm
from openmmselm.paper import analysis, continuum, rods

RESULTS = os.path.join(os.path.dirname(__file__), '..', '..', 'examples', 'results', 'rods_channel')
WATER = 602.2
NU = 1.0          # mu / rho (nm^2/ps)
DT = 0.1          # Table 2's step (ps)


def fluidOnly(grid, temperature, seed=7):
    """A Context whose only particle is fixed (mass 0: not coupled), so the fluid evolves alone."""
    nx, ny, nz = grid
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(nx, 0, 0), mm.Vec3(0, ny, 0), mm.Vec3(0, 0, nz + 2))
    system.addParticle(0.0)
    integrator = openmmselm.SELMChannelIntegrator(DT, temperature, grid, 1.0, WATER, WATER, 6 * np.pi * WATER * 5)
    integrator.setRandomNumberSeed(seed)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName('CPU'), {'Threads': '1'})
    context.setPositions([mm.Vec3(nx / 2, ny / 2, nz / 2)])
    return context, integrator


def readColumns(path):
    header = open(path).readline().strip().split(',')
    data = np.loadtxt(path, delimiter=',', skiprows=1)
    return {name: data[:, i] for i, name in enumerate(header)}


# ----------------------------------------------------------------------------------------------
# The plane-averaged mode: operator and Crank-Nicolson step (exact)
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize('nz', [5, 12, 20])
def test_wall_modes_are_the_eigenpairs_of_the_channel_laplacian(nz):
    L = continuum.channelLaplacian(nz, h=0.7)
    lam, phi = continuum.wallModes(nz, h=0.7)
    assert np.abs(L @ phi + phi * lam).max() < 1e-13 * lam.max()
    assert np.abs(phi.T @ phi - np.eye(nz)).max() < 1e-14
    assert np.all(np.diff(lam) > 0) and lam[0] > 0


def test_the_plugins_fluid_step_on_the_plane_averaged_mode_is_crank_nicolson_with_the_wall_laplacian():
    """At temperature 0 and with no coupled particle, one step maps a layer pattern U (u_x uniform in x and y) to
    (1 - nu dt L/2)^-1 (1 + nu dt L/2) U, uniform in x and y again: to round-off, for every layer."""
    grid = (8, 8, 12)
    nx, ny, nz = grid
    context, integrator = fluidOnly(grid, 0.0)
    L = continuum.channelLaplacian(nz)
    a = 0.5 * NU * DT
    A = np.linalg.solve(np.eye(nz) - a * L, np.eye(nz) + a * L)
    zero, zeroW = np.zeros(grid), np.zeros((nx, ny, nz - 1))
    for k in range(nz):
        u = np.zeros(grid)
        u[:, :, k] = 1.0
        integrator.setFluidVelocity(u, zero, zeroW)
        integrator.step(1)
        u1, v1, w1 = integrator.getFluidVelocity()
        assert np.abs(u1 - A[:, k]).max() < 1e-14
        assert np.abs(v1).max() < 1e-14 and np.abs(w1).max() < 1e-14


def test_the_mode_sum_is_the_matrix_power_of_the_crank_nicolson_map():
    """C_k(s)/C0 = (A^s)_kk for A symmetric with stationary covariance C0 I, which the mode sum writes out."""
    nz = 20
    L = continuum.channelLaplacian(nz)
    a = 0.5 * NU * DT
    A = np.linalg.solve(np.eye(nz) - a * L, np.eye(nz) + a * L)
    steps = [0, 1, 10, 100, 1000]
    sums = continuum.fluidLayerAutocorrelation(nz, NU, DT, steps)
    for s, row in zip(steps, sums):
        assert np.abs(np.diag(np.linalg.matrix_power(A, s)) - row).max() < 1e-13
    assert np.abs(sums[0] - 1).max() < 1e-14
    assert np.all(continuum.crankNicolsonFactors(nz, NU, DT) > 0)   # nu dt lam_max / 2 = 0.2 < 1


# ----------------------------------------------------------------------------------------------
# Fig. 15: thermal fluid alone against the mode sum (statistical)
# ----------------------------------------------------------------------------------------------

FLUID_RUN = dict(grid=(8, 8, 12), equilibrate=2000, records=60000, every=2, blocks=20)
FLUID_LAGS = (0, 1, 5, 25)      # in records (every 2 steps): 0, 0.2, 1, 5 ps


def test_fluid_alone_layer_autocorrelation_is_the_mode_sum():
    """8 x 8 x 12 cells, 120 000 steps (12 ns, 820 times the slowest mode's 14.6 ps), fixed seed. C(s) of the layer
    averages of u_x, divided by the exact C0 = kT/(rho h^3 Nx Ny), at the wall layers (0 and 11 pooled) and the
    centre (5 and 6), against sum_m phi_m^2 g_m^s: within 4 standard errors of 20 batch means (printed: 0.004-0.007
    of C0 at the wall and 0.010-0.012 at the centre, against mode sums of 0.092 and 0.308 at 1 ps)."""
    p = FLUID_RUN
    nx, ny, nz = p['grid']
    context, integrator = fluidOnly(p['grid'], 298.15, seed=15)
    integrator.step(p['equilibrate'])
    U = np.empty((p['records'], nz))
    for n in range(p['records']):
        integrator.step(p['every'])
        U[n] = integrator.getFluidVelocity()[0].mean(axis=(0, 1))
    c0 = continuum.layerVariance(rods.KT_298, WATER, 1.0, nx, ny)
    maxLag = max(FLUID_LAGS)
    theory = continuum.fluidLayerAutocorrelation(nz, NU, DT, np.array(FLUID_LAGS) * p['every'])
    labels = analysis.blockLabels(len(U), p['blocks'])
    for name, layers in (('wall', (0, nz - 1)), ('centre', (nz // 2 - 1, nz // 2))):
        blocks = np.array([analysis.autocovarianceFft(U[labels == b][:, list(layers)], maxLag).mean(axis=1)
                           for b in range(p['blocks'])])[:, FLUID_LAGS] / c0
        mean, sem = blocks.mean(axis=0), blocks.std(axis=0, ddof=1) / np.sqrt(p['blocks'])
        expected = theory[:, layers[0]]
        print(name, 'C(s)/C0 measured', np.round(mean, 4), 'sem', np.round(sem, 4), 'mode sum', np.round(expected, 4))
        assert np.all(np.abs(mean - expected) < 4 * sem)
        assert sem.max() < 0.02
    # The test can tell the layers apart: at 1 ps the centre's mode sum exceeds the wall's by far more than 4 sem.
    assert theory[2, nz // 2] - theory[2, 0] > 0.15


# ----------------------------------------------------------------------------------------------
# Fig. 15: the committed full-size runs against the fluid alone
# ----------------------------------------------------------------------------------------------

def fig15(density):
    return readColumns(os.path.join(RESULTS, 'fig15_%s-selm-equilibrium.csv' % density))


def test_committed_fig15_wall_layers_decorrelate_as_the_fluid_alone_and_the_centre_faster():
    """20 layers, dt = 0.1 ps, lags in ps (10 steps each). Errors: the CSVs' own batch-means sem. The wall layers of
    the dilute run follow the fluid-alone mode sum within 4 sem at 1-10 ps; at the centre (layers 9, 10) both runs
    lie below it at 1 ps by more than 4 sem, the dense run (rod beads' excess mass 2.8 times the fluid's) far more
    than the dilute (0.27 of the fluid's): at 1 ps the mode sum gives 0.308, dilute 0.273, dense 0.148."""
    nz = 20
    lags = np.arange(0, 11)
    theory = continuum.fluidLayerAutocorrelation(nz, NU, DT, 10 * lags)
    dilute, dense = fig15('dilute'), fig15('dense')
    assert np.array_equal(dilute['lag_ps'][:11], lags) and np.array_equal(dense['lag_ps'][:11], lags)
    for column, k in (('z0.5', 0), ('z19.5', 19)):
        c, s = dilute['C_over_C0_' + column][1:11], dilute['sem_' + column][1:11]
        assert np.all(np.abs(c - theory[1:, k]) < 4 * s)
    drops = {}
    for name, run in (('dilute', dilute), ('dense', dense)):
        c = np.array([run['C_over_C0_' + z][1] for z in ('z9.5', 'z10.5')])
        s = np.array([run['sem_' + z][1] for z in ('z9.5', 'z10.5')])
        assert np.all(theory[1, 9] - c > 4 * s)
        drops[name] = 1 - c.mean() / theory[1, 9]
    print('centre at 1 ps: mode sum %.4f, relative drop dilute %.3f, dense %.3f' % (theory[1, 9], drops['dilute'], drops['dense']))
    assert 0.05 < drops['dilute'] < 0.2 and 0.4 < drops['dense'] < 0.6


def test_bead_fluid_model_without_beads_is_the_fluid_alone_and_accounts_for_the_committed_fig15_drop():
    """The two-fluid estimate (continuum.beadFluidLayerAutocorrelation: each layer's fluid and beads exchanging
    momentum with the plugin's drag Upsilon = 6 pi mu (5 nm), bead counts per layer from the driven runs' profiles).
    Exact: with no beads it is the fluid alone in continuous time, sum_m phi_m^2 exp(-nu lam_m t). Against the
    committed runs (the CSVs' batch-means sem): the dilute run's wall and centre layers within 4 sem at 1, 2, 5 and
    10 ps; for the dense run at 1 ps it gives 0.128-0.129 at the centre against 0.151 and 0.144 measured: the
    measured drop from the fluid alone's 0.3085 (continuous time) is 0.87 and 0.92 of the model's, asserted between
    0.75 and 1 (the drop's sem is about 2% of it)."""
    nz = 20
    lam, phi = continuum.wallModes(nz)
    t = np.array([0.0, 1.0, 5.0, 20.0])
    alone = continuum.beadFluidLayerAutocorrelation(np.zeros(nz), 19200.0, 1e4, 60, 30, WATER, WATER, t)
    np.testing.assert_allclose(alone, np.exp(-NU * np.outer(t, lam)) @ (phi ** 2).T, rtol=1e-12, atol=1e-15)
    lags = [1, 2, 5, 10]
    fluidAlone = continuum.beadFluidLayerAutocorrelation(np.zeros(nz), 19200.0, 1e4, 60, 30, WATER, WATER, [1.0])[0]
    drag = 6 * np.pi * WATER * 5.0
    for density, trimers in (('dilute', 100), ('dense', 1050)):
        profile = continuum.readProfileCsv(os.path.join(RESULTS, 'fig12_%s-selm-driven_beads.csv' % density))
        beads = profile['count'] / (profile['count'].sum() / (3 * trimers))
        model = continuum.beadFluidLayerAutocorrelation(beads, 19200.0, drag, 60, 30, WATER, WATER, lags)
        run = fig15(density)
        for k in (0, 9, 10, 19):
            c, s = run['C_over_C0_z%.3g' % (k + 0.5)][lags], run['sem_z%.3g' % (k + 0.5)][lags]
            if density == 'dilute':
                assert np.all(np.abs(c - model[:, k]) < 4 * s), (k, c, model[:, k], s)
            elif k in (9, 10):
                share = (fluidAlone[k] - c[0]) / (fluidAlone[k] - model[0, k])
                print('dense layer %d at 1 ps: measured %.4f, model %.4f, fluid alone %.4f: %.2f of the drop'
                      % (k, c[0], model[0, k], fluidAlone[k], share))
                assert 0.75 < share < 1.0


def test_live_ci_run_the_rods_speed_up_the_fluids_decorrelation_by_the_two_fluid_models_amount(ciEquilibriumRuns):
    """Live, the Fig. 15 explanation on a fresh run: the CI equilibrium SELM run (conftest: 40 trimers in 24 x 24 x 12
    nm, beads' excess mass 0.55 of the fluid's, 8000 steps, fluid layers every 0.5 ps, fixed seed). C(1 ps)/C(0) of
    the plane-averaged u_x and u_y pooled over the eight layers 2-9 (more than 2 nm from the walls) and the two
    components: whole-series values, the error from 10 time blocks of each component (20 estimates). The two-fluid
    model (continuum.beadFluidLayerAutocorrelation with the run's own bead counts per layer) predicts 0.231, the
    fluid alone 0.308; measured 0.244 +- 0.008 (+1.8 and -8.3 errors). Asserted: within 4 errors of the model and
    more than 5 from the fluid alone (a fluid that does not feel its rods). C(0) is the fluid's equipartition
    kT/(rho h^3 Nx Ny) within 4 block errors in every layer (found within 2.2): the rods change how fast a
    fluctuation decays, not its size."""
    run = ciEquilibriumRuns['selm']
    params = rods.diluteParameters(gridSize=(24, 24, 12), numTrimers=40)
    tr = run.trajectory
    dt = tr['fluid_times'][1] - tr['fluid_times'][0]
    lag = int(round(1.0 / dt))
    assert lag * dt == pytest.approx(1.0)
    centre = slice(2, 10)
    equipartition = continuum.layerVariance(rods.BOLTZMANN * params.trimer.temperature, WATER, 1.0, 24, 24)
    whole, blocks = [], []
    for key in ('fluid_ux', 'fluid_uy'):
        u = tr[key]
        c = analysis.autocovarianceFft(u, lag)
        whole.append((c[lag] / c[0])[centre].mean())
        labels = analysis.blockLabels(len(u), 10)
        perBlock = np.array([analysis.autocovarianceFft(u[labels == b], lag) for b in range(10)])
        blocks += list((perBlock[:, lag] / perBlock[:, 0])[:, centre].mean(axis=1))
        c0Sem = perBlock[:, 0].std(axis=0, ddof=1) / np.sqrt(10)
        assert np.all(np.abs(c[0] - equipartition) < 4 * c0Sem), key
    measured, error = np.mean(whole), np.std(blocks, ddof=1) / np.sqrt(len(blocks))
    beads = np.histogram(run.positions[:, :, 2].ravel(), np.arange(13.0))[0] / len(run.times)
    model = continuum.beadFluidLayerAutocorrelation(beads, params.trimer.beadMass, params.trimer.drag, 24, 24, WATER,
                                                    WATER, [1.0])[0][centre].mean()
    alone = continuum.beadFluidLayerAutocorrelation(np.zeros(12), params.trimer.beadMass, params.trimer.drag, 24, 24,
                                                    WATER, WATER, [1.0])[0][centre].mean()
    print('centre C(1 ps): measured %.4f +- %.4f, two-fluid model %.4f, fluid alone %.4f' % (measured, error, model, alone))
    assert abs(measured - model) < 4 * error
    assert alone - measured > 5 * error


# ----------------------------------------------------------------------------------------------
# Fig. 12: the Stokes flow of the measured bead density
# ----------------------------------------------------------------------------------------------

def fig12(density):
    params = rods.denseParameters() if density == 'dense' else rods.diluteParameters()
    lx, ly, _ = params.channelSize
    comparison = continuum.fig12Comparison(os.path.join(RESULTS, 'fig12_%s-selm-driven_beads.csv' % density),
                                           3 * params.numTrimers, lx * ly, params.fieldForce, params.fluidViscosity)
    return params, comparison


def test_stokes_channel_flow_balances_the_force_at_the_walls():
    """Momentum balance of the discrete solution: the wall shear force mu (2/h)(U_0 + U_last) A equals the total force."""
    rng = np.random.default_rng(3)
    f = rng.random(20)
    U = continuum.stokesChannelFlow(f, WATER, h=1.0)
    assert WATER * 2.0 * (U[0] + U[-1]) == pytest.approx(f.sum(), rel=1e-12)


def test_committed_fig12_dense_centre_speed_is_15_percent_below_the_stokes_flow_of_the_bead_density():
    """Dense SELM driven run: the centre layers' bead speed 0.01823 nm/ps against 0.02131 nm/ps from mu L U = -n F;
    gap 0.145, sem 0.0055 (the two layers' batch-means errors taken as fully correlated). Asserted: the gap within
    4 sem of 0.145 (the number in docs/validation.md)."""
    _, dense = fig12('dense')
    print(dense.summary())
    assert abs(dense.gap - 0.145) < 4 * dense.ratioSem
    assert dense.ratioSem < 0.01


def test_committed_fig12_dilute_centre_speed_is_the_stokes_flow_plus_the_rods_own_drift():
    """The explanation, tested on the dilute run (10.5 times fewer rods) with nothing fitted to it:
    v = (U_MF + d)/(1 + g) + s, where s = F/drag is the beads' slip, d the rod's own flow beyond its mean field
    (rodSelfDrift: one rod, computeSteadyVelocities, averaged over three axes and 8 positions) and g the
    viscosity excess, which the dense run gives (0.19) and which is taken proportional to the rod density.
    The prediction must lie within 4 sem of the dilute measurement (sem 2.9e-5 nm/ps, 1.3%); the mean-field flow
    alone (U_MF, 13% low) and a density-independent gap (U_MF times the dense ratio, 26% low) must not."""
    _, dense = fig12('dense')
    params, dilute = fig12('dilute')
    selfDrift, spread, slip = continuum.rodSelfDrift(params, numOffsets=8)
    g, predicted, predictedSem = continuum.suspensionViscosityGap(dense, dilute, selfDrift, slip,
                                                                   100.0 / 1050.0)
    sem = np.hypot(dilute.centreSem, predictedSem)
    print('self drift %.4g (spread %.2g, slip %.3g); g dense %.4f; dilute measured %.5g, predicted %.5g, sem %.2g'
          % (selfDrift, spread, slip, g, dilute.centreMeasured, predicted, sem))
    assert abs(dilute.centreMeasured - predicted) < 4 * sem
    assert abs(dilute.centreMeasured - dilute.centrePredicted) > 4 * sem
    assert abs(dilute.centreMeasured - dilute.centrePredicted * dense.ratio) > 4 * sem
    # The self drift: positive, small against the dense centre speed (under 2.5%), 15% of the dilute one.
    assert 0 < selfDrift < 0.025 * dense.centreMeasured and 0.1 < selfDrift / dilute.centrePredicted < 0.25
    assert 0.17 < g < 0.21


def test_committed_fig12_local_viscosity_ratio_exceeds_the_fluids_and_its_shear_dependence_is_not_resolved():
    """The dense SELM driven run: the ratio of the mean-field flow's shear to the beads' measured shear between
    neighbouring layers, mu (U_{k+1} - U_k)/(v_{k+1} - v_k), an apparent viscosity of the suspension in units of mu.
    Its error from the layers' batch-means errors taken as independent (an upper bound: errors of one run's blocks are
    positively correlated between layers, which shrinks the error of a difference). Where the beads' shear rate is
    1.4e-3 to 2.6e-3 per ps (z = 1.5-6.5 and 13.5-18.5 nm) the ratios are 1.18-1.34, pooled (weights 1/SE^2)
    1.256 +- 0.008: the rods make the suspension more viscous than the fluid by far more than 4 SE. Where it is 3e-4
    to 1.1e-3 per ps (z = 6.5-9.5 and 10.5-13.5 nm) they are 1.30-1.49 with errors 0.17-0.77, pooled 1.34 +- 0.11:
    within 1 SE of the high-shear value, so the committed profile does not resolve a shear dependence."""
    params = rods.denseParameters()
    comparison = continuum.fig12Comparison(os.path.join(RESULTS, 'fig12_dense-selm-driven_beads.csv'), 3 * params.numTrimers,
                                           params.channelSize[0] * params.channelSize[1], params.fieldForce,
                                           params.fluidViscosity)
    dv = np.diff(comparison.measured)
    ratio = np.diff(comparison.predicted) / dv
    error = np.abs(ratio) * np.hypot(comparison.measuredSem[1:], comparison.measuredSem[:-1]) / np.abs(dv)
    rate = np.abs(dv)
    for k in range(len(dv)):
        if np.isfinite(ratio[k]):
            print('z %4.1f-%4.1f nm: shear rate %.2e /ps, ratio %.3f +- %.3f' % (comparison.z[k], comparison.z[k + 1],
                                                                           rate[k], ratio[k], error[k]))
    pooled = {}
    for name, chosen in (('high', rate > 1.4e-3), ('low', (rate > 3e-4) & (rate < 1.1e-3))):
        weights = 1 / error[chosen] ** 2
        pooled[name] = (np.sum(weights * ratio[chosen]) / np.sum(weights), 1 / np.sqrt(np.sum(weights)))
        print('%s shear: pooled ratio %.3f +- %.3f over %d interfaces' % (name, *pooled[name], chosen.sum()))
    assert pooled['high'][0] - 1 > 4 * pooled['high'][1]
    assert abs(pooled['low'][0] - pooled['high'][0]) < 4 * np.hypot(pooled['low'][1], pooled['high'][1])
