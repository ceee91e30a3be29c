"""A colloid in pressure-driven flow: Table 1's r = 5 nm shell sphere in a Poiseuille flow between the walls
(setFluidBodyForce), its drift against the Faxen-corrected velocity of the flow at its height, at three heights,
and its cross-stream diffusion.

The flow is the discrete steady Poiseuille profile u(z) = f (z (H - z) + h^2/4)/(2 mu) (docs/validation.md), with
a centre speed of 0.05 nm/ps. A force- and torque-free sphere of radius a far from walls moves with Faxen's
U = u(z0) + (a^2/6) u''(z0) = u(z0) - a^2 f/(6 mu) and spins with half the local vorticity; the walls slow it
further, by an amount that grows as the gap closes. a is the shell's hydrodynamic radius, a = 5.557 nm for the
level-4 shell (examples/results/fig07_sphere_in_slit, extrapolated to an unbounded fluid; level 3 differs by
about 0.01 nm, fig05).

The drift is the steady motion of the rigid shell (the stiff-bond limit the paper's shells approximate), exact
for the discretisation and deterministic: the flow interpolated at the nodes (one quasi-steady step at kT = 0,
the shell at rest in its rest shape) plus the mobility of the default schemes (M F + F/drag) acting on the node
forces that keep the shell rigid, force- and torque-free (openmmselm.physics.mobility.rigidBodyResponse with
ambient). The cross-stream diffusion is measured at mid-channel in a Brownian run of the bonded shell
(steady-stokes at 298 K, the flow on): D_zz = <dz^2>/(2 tau) over windows of `lag` steps, with batch-mean
standard errors, against kT M_zz of the rigid shell at that height (the flow does not enter it: Stokes flow is
linear and the cross-stream velocity of the profile is 0) and of the node cloud under a uniform force (the
quasi-steady scheme's M, unrelaxed).

    PYTHONPATH=build/python /usr/bin/python3 examples/colloid_poiseuille.py --platform CPU --output out/colloid  # level 4, ~6 min
    PYTHONPATH=build/python /usr/bin/python3 examples/colloid_poiseuille.py --quick --output out/colloid         # level 3, seconds
    python3 -m openmmselm.sweep examples/sweeps/colloid_poiseuille_quick.toml                          # the same as a sweep

Writes colloid_poiseuille.png and .csv; prints the table and the run time.
"""
import numpy as np
import openmm as mm
import openmm.unit as unit

from openmmselm.physics.constants import BOLTZMANN
from openmmselm.physics.mobility import SteadyProbe, batchMean, centroidMobility, rigidBodyResponse
from openmmselm.physics.models import WATER_VISCOSITY, ShellParameters, addShell, channelSystem, waterIntegrator

from figure_common import ExampleOutput, optionParser, plt

MU = WATER_VISCOSITY
RADIUS = 5.0
EFFECTIVE_RADIUS = 5.557
CENTRE_SPEED = 0.05  # nm/ps
TEMPERATURE = 298.15
FULL = dict(level=4, period=48, width=32, heights=[16.0, 10.0, 7.5], diffusionHeights=[16.0, 10.0], steps=6000, lag=10, dt=0.05)
QUICK = dict(level=3, period=32, width=24, heights=[12.0, 9.0, 7.5], diffusionHeights=[12.0], steps=1000, lag=10, dt=0.05)


def bodyForce(width):
    """f giving the centre speed CENTRE_SPEED: f H^2/(8 mu) (the discrete profile adds f h^2/(8 mu))."""
    return 8 * MU * CENTRE_SPEED / width**2


def flowProfile(z, width, h=1.0):
    """The discrete steady Poiseuille profile, as a function of height (nm/ps)."""
    return bodyForce(width) * (z * (width - z) + h**2 / 4) / (2 * MU)


def faxen(z, width, a=EFFECTIVE_RADIUS):
    """Faxen's velocity of a free sphere of radius a at height z in the profile: u(z) + (a^2/6) u''(z)."""
    return flowProfile(z, width) - a**2 * bodyForce(width) / (6 * MU)


def shellScene(height, level, period, width, scheme, temperature, dt=0.05):
    """The shell at (period/2, period/2, height) in a period x period x width channel with the Poiseuille flow."""
    params = ShellParameters(level=level)
    grid = (period, period, width)
    system = channelSystem(grid)
    shell = addShell(system, (period / 2, period / 2, height), radius=RADIUS, params=params)
    integrator = waterIntegrator(grid, dt, params.drag, temperature=temperature)
    integrator.setFluidScheme(scheme)
    integrator.setFluidBodyForce((bodyForce(width), 0, 0))
    return system, shell, integrator


def driftPoint(height, level, period, width, platform='Reference'):
    """One scan point (openmmselm.sweep): the rigid shell's steady motion in the flow at this height."""
    system, shell, quasiSteady = shellScene(height, level, period, width, 'steady-stokes', 0.0)
    context = mm.Context(system, quasiSteady, mm.Platform.getPlatformByName(platform))
    context.setPositions(shell.positions)
    quasiSteady.step(1)  # the bonds at rest: the nodes move with the flow interpolated at them
    ambient = quasiSteady.getStepAveragedVelocities()[shell.indices]
    del context
    system, shell, integrator = shellScene(height, level, period, width, 'crank-nicolson', 0.0)
    probe = SteadyProbe(system, shell.positions, integrator, platform)
    response = rigidBodyResponse(probe, [shell.indices], np.zeros((1, 6)), ambient=ambient)
    U = response.velocity[0]
    result = dict(height=height, gap=height - EFFECTIVE_RADIUS, flow=float(flowProfile(height, width)), faxen=float(faxen(height, width)),
                drift_x=float(U[0]), drift_z=float(U[2]), spin_y=float(U[4]), half_vorticity=float(0.5 * bodyForce(width) * (width - 2 * height) / (2 * MU)),
                node_flow_mean=float(ambient[:, 0].mean()), ratio=float(U[0] / faxen(height, width)), probes=probe.calls)
    result['spin_ratio'] = result['spin_y'] / result['half_vorticity'] if result['half_vorticity'] else float('nan')
    return result


def diffusionPoint(height, level, period, width, steps, lag, dt, seed=2018, platform='Reference'):
    """One scan point (openmmselm.sweep): the bonded shell's Brownian motion in the flow (steady-stokes, 298 K),
    its cross-stream D_zz over windows of `lag` steps against kT M_zz (rigid and node cloud) at the start."""
    # The rigid shell's mobility with the default schemes' probe (M F + F/drag: the slip, 0.2% of it here, keeps the
    # constraint problem regular; the quasi-steady M F alone is singular on 642 nodes), the node cloud's with M F.
    system, shell, inertial = shellScene(height, level, period, width, 'crank-nicolson', 0.0)
    rigid = rigidBodyResponse(SteadyProbe(system, shell.positions, inertial, platform), [shell.indices], np.array([[0, 0, 1.0, 0, 0, 0]])).velocity[0, 2]
    system, shell, integrator = shellScene(height, level, period, width, 'steady-stokes', TEMPERATURE, dt)
    cloud = centroidMobility(SteadyProbe(system, shell.positions, integrator, platform), [shell.indices])[2, 2]
    integrator.setRandomNumberSeed(seed)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform), {'Threads': '1'} if platform == 'CPU' else {})
    context.setPositions(shell.positions)
    integrator.step(5 * lag)  # the shell's thermal deformation, which relaxes in well under a picosecond

    def centroid():
        return context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)[shell.indices].mean(axis=0)

    windows, start = steps // lag, centroid()
    displacements = []
    for window in range(windows):
        if steps >= 5000 and window % (windows // 10) == 0:
            print('  z0 = %g nm: step %d of %d' % (height, window * lag, steps), flush=True)
        integrator.step(lag)
        end = centroid()
        displacements.append(end - start)
        start = end
    displacements = np.array(displacements)
    tau = lag * dt
    kT = BOLTZMANN * TEMPERATURE
    D = batchMean(displacements[:, 2]**2 / (2 * tau), batches=min(20, windows // 2))
    drift = batchMean(displacements[:, 0] / tau, batches=min(20, windows // 2))
    return dict(D_zz=D.value, D_zz_se=D.standardError, kT_Mzz_rigid=kT * rigid, kT_Mzz_cloud=kT * cloud, diffusion_drift_x=drift.value,
                diffusion_drift_x_se=drift.standardError, windows=windows, lag_ps=tau)


def report(output, drifts, diffusions, width):
    """Table, CSV and PNG from the scan points: drifts {height: driftPoint}, diffusions {height: diffusionPoint}."""
    rows = []
    for height in sorted(drifts, reverse=True):
        row = dict(drifts[height])
        row.update({k: float('nan') for k in ('D_zz', 'D_zz_se', 'kT_Mzz_rigid', 'kT_Mzz_cloud', 'D_over_kTM', 'z_vs_kTM')})
        if height in diffusions:
            d = diffusions[height]
            row.update({k: d[k] for k in ('D_zz', 'D_zz_se', 'kT_Mzz_rigid', 'kT_Mzz_cloud')})
            row['D_over_kTM'] = d['D_zz'] / d['kT_Mzz_rigid']
            row['z_vs_kTM'] = (d['D_zz'] - d['kT_Mzz_rigid']) / d['D_zz_se']
            row['diffusion_drift_x'], row['diffusion_drift_x_se'] = d['diffusion_drift_x'], d['diffusion_drift_x_se']
        rows.append(row)
    print('\nShell sphere (a = %.3f nm) in Poiseuille flow, H = %d nm, centre speed %.3f nm/ps (f = %.4g kJ/mol/nm^4)'
          % (EFFECTIVE_RADIUS, width, CENTRE_SPEED, bodyForce(width)))
    print('%7s %6s | %9s %9s %9s %7s | %9s %9s | %10s %10s %7s' % ('z0', 'gap', 'u(z0)', 'Faxen', 'drift', 'ratio', 'spin_y', 'vort/2',
                                                                  'D_zz', 'kT M_zz', 'z'))
    for r in rows:
        print('%7.2f %6.2f | %9.5f %9.5f %9.5f %7.4f | %9.2e %9.2e | %10.3e %10.3e %7.2f' % (
            r['height'], r['gap'], r['flow'], r['faxen'], r['drift_x'], r['ratio'], r['spin_y'], r['half_vorticity'], r['D_zz'],
            r['kT_Mzz_rigid'], r['z_vs_kTM']))
    csvPath = output.writeCsv('colloid_poiseuille.csv', rows)
    plot(rows, width, output)
    print('\nwrote %s and colloid_poiseuille.png' % csvPath)
    return rows


def plot(rows, width, output):
    z = np.linspace(0, width, 200)
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    left.plot(flowProfile(z, width), z, 'k-', label='flow u(z) (discrete profile)')
    zs = np.linspace(EFFECTIVE_RADIUS, width - EFFECTIVE_RADIUS, 100)
    left.plot(faxen(zs, width), zs, 'C0--', label='Faxen u + (a^2/6) u\'\'')
    left.plot([r['drift_x'] for r in rows], [r['height'] for r in rows], 'C3o', label='shell drift')
    left.set_xlabel('velocity along x (nm/ps)')
    left.set_ylabel('height z (nm)')
    left.set_ylim(0, width)
    left.legend(fontsize=8)
    left.set_title('drift in Poiseuille flow, a = %.2f nm' % EFFECTIVE_RADIUS)
    right.plot([r['gap'] for r in rows], [r['ratio'] for r in rows], 'C3o-', label='drift / Faxen')
    spinning = [r for r in rows if np.isfinite(r['spin_ratio'])]
    right.plot([r['gap'] for r in spinning], [r['spin_ratio'] for r in spinning], 'C1^', label='spin / half the vorticity')
    diffusion = [r for r in rows if np.isfinite(r['D_zz'])]
    right.errorbar([r['gap'] for r in diffusion], [r['D_over_kTM'] for r in diffusion],
                   yerr=[r['D_zz_se'] / r['kT_Mzz_rigid'] for r in diffusion], fmt='C2s', capsize=3, label='D_zz / (kT M_zz), with flow')
    right.axhline(1, color='k', lw=0.8)
    right.set_xlabel('gap to the lower wall, z0 - a (nm)')
    right.set_ylabel('ratio')
    right.legend(fontsize=8)
    right.set_title('the walls\' effect on the motion; cross-stream diffusion')
    output.savePlot(fig, 'colloid_poiseuille.png')


def options():
    parser = optionParser(__doc__, 'colloid_poiseuille_output', 'level-3 shell, 32 x 32 x 24 nm, 1000 Brownian steps')
    parser.add_argument('--seed', type=int, default=2018, help='seed of the Brownian run')
    args = parser.parse_args()
    args.protocol = QUICK if args.quick else FULL
    return args


def main():
    args = options()
    p = args.protocol
    output = ExampleOutput(args.output)
    drifts, diffusions = {}, {}
    for height in p['heights']:
        drifts[height] = driftPoint(height, p['level'], p['period'], p['width'], args.platform)
        print('z0 = %5.2f nm: drift %.5f nm/ps, Faxen %.5f  [%d probes, %.0f s]' % (height, drifts[height]['drift_x'], drifts[height]['faxen'],
                                                                               drifts[height]['probes'], output.seconds()), flush=True)
    for height in p['diffusionHeights']:
        diffusions[height] = diffusionPoint(height, p['level'], p['period'], p['width'], p['steps'], p['lag'], p['dt'], args.seed, args.platform)
        print('z0 = %5.2f nm: D_zz %.4e +- %.1e nm^2/ps, kT M_zz %.4e  [%.0f s]' % (height, diffusions[height]['D_zz'], diffusions[height]['D_zz_se'],
                                                                                diffusions[height]['kT_Mzz_rigid'], output.seconds()), flush=True)
    report(output, drifts, diffusions, p['width'])
    print('run time %.0f s' % output.seconds())


def sweepReport(table, output, width):
    """The figure from a sweep's table (examples/sweeps/colloid_poiseuille_*.toml): rows with what = drift or diffusion."""
    rows = [row for row in table if row['status'] == 'done']
    drifts = {row['height']: row['result'] for row in rows if row['what'] == 'drift'}
    diffusions = {row['height']: row['result'] for row in rows if row['what'] == 'diffusion'}
    report(ExampleOutput(output), drifts, diffusions, width)


if __name__ == '__main__':
    main()
