"""The paper's Fig. 3: Brownian motion of one particle in a harmonic trap, coupled to the fluctuating fluid.

Sec. 4.2 of Wang, Lei & Atzberger (2018): K = kT per nm^2, m = 19 200 Da, T = 298.15 K, a 30 nm cube with
walls in z, h = 1 nm, and Table 1's fluid and drag read literally (see docs/paper-notes.md):
rho = 602.2 Da/nm^3, mu = 602.2 Da/(nm ns) = 0.6022 Da/(nm ps) (so nu = 1 nm^2/ns), Upsilon = 5.676e7 Da/ns
= 56 760 Da/ps. At the paper's step dt = 0.15 ns, drag*dt/m = 443: far past the paper's explicit exchange,
which is why the stable midpoint exchange (the default) runs this demo.

The integrator keeps the velocity after the drag exchange (LangevinMiddleIntegrator's layout). For a
harmonic trap that velocity and the position are both Gibbs-Boltzmann distributed exactly at any step with
omega0 dt < 2, so the paper's own step, omega0 dt = 1.70 (3.7 steps per period), is used. The demo also
shows what the paper's step gives for the usual full-step velocity of BAOAB, v + dt/2 F/m, whose variance is
kT/m (1 - omega0^2 dt^2 / 4): only 53% of the right standard deviation.

    PYTHONPATH=build/python /usr/bin/python3 examples/harmonic_trap.py            # about 3 minutes on 2 cores
    PYTHONPATH=build/python /usr/bin/python3 examples/harmonic_trap.py --quick    # 600 steps, what the tests run

Prints the measured standard deviations with standard errors next to the theory (1 nm, 0.01136 nm/ps),
writes harmonic_trap.png (histograms over the Gibbs-Boltzmann and Maxwell curves) and harmonic_trap.csv.

What the fluid does is in the dynamics, not in the distribution: the position autocorrelation C(s dt)/C(0) over
s = 1 to 4 steps is printed with its standard error (tests/python/test_examples.py compares the quick run's with
the committed full run's). The particle moves with the fluid around it (drag dt/m = 443): it swings through the
trap in about 3.7 steps: C(dt) = +0.230, C(2 dt) = -0.442 (examples/results/harmonic_trap). Without the fluid,
the bead's drag Upsilon alone (overdamped) would relax it at K/Upsilon: C(150 ps) = 0.9935.
"""
import argparse
import os
import sys
import time

import numpy as np
import openmm as mm
import openmm.app as app
import openmm.unit as unit

import openmmselm
from openmmselm.physics.constants import BOLTZMANN

BOLTZ = BOLTZMANN


class TrapSampler:
    """An OpenMM reporter that records the particle's position and velocity after every step."""

    def __init__(self, interval=1):
        self.interval = interval
        self.positions, self.velocities = [], []

    def describeNextReport(self, simulation):
        steps = self.interval - simulation.currentStep % self.interval
        return (steps, True, True, False, False)

    def report(self, simulation, state):
        self.positions.append(state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)[0])
        self.velocities.append(state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)[0])


def trapSystem(n, h, mass, K, centre):
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(n * h, 0, 0), mm.Vec3(0, n * h, 0), mm.Vec3(0, 0, n * h))
    system.addParticle(mass)
    trap = mm.CustomExternalForce('0.5*K*((x-{0})^2+(y-{0})^2+(z-{0})^2)'.format(centre))
    trap.addGlobalParameter('K', K)
    trap.addParticle(0, [])
    system.addForce(trap)
    return system


def standardDeviation(samples, batches=50):
    """sigma = sqrt(<x^2>) over all samples and components, with its standard error from batch means in time."""
    squares = (samples**2).mean(axis=1)
    usable = len(squares) // batches * batches
    batchMeans = squares[:usable].reshape(batches, -1).mean(axis=1)
    variance = squares.mean()
    varianceError = batchMeans.std(ddof=1) / np.sqrt(batches)
    sigma = np.sqrt(variance)
    return sigma, varianceError / (2 * sigma)


def positionAutocorrelation(x, lags, batches=50):
    """C(s)/C(0) = <x_{n+s}.x_n>/<x_n.x_n> over the components, and its standard error from the spread of the same
    ratio within batches of consecutive samples."""
    usable = len(x) // batches * batches
    size = usable // batches
    values, errors = [], []
    for s in lags:
        ratios = [np.sum(x[b * size + s:(b + 1) * size] * x[b * size:(b + 1) * size - s]) /
                  np.sum(x[b * size:(b + 1) * size - s] ** 2) for b in range(batches)]
        values.append(np.sum(x[s:usable] * x[:usable - s]) / np.sum(x[:usable - s] ** 2))
        errors.append(np.std(ratios, ddof=1) / np.sqrt(batches))
    return np.array(values), np.array(errors)


def plotHistograms(path, x, v, vFull, sigmaX, sigmaV):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    grid = np.linspace(-4.5, 4.5, 400)
    gauss = np.exp(-grid**2 / 2) / np.sqrt(2 * np.pi)
    axes[0].hist(x.ravel() / sigmaX, bins=60, range=(-4.5, 4.5), density=True, alpha=0.6, label='SELM, x, y, z')
    axes[0].plot(grid, gauss, 'k', label='Gibbs-Boltzmann')
    axes[0].set_xlabel('position / sqrt(kT/K)   (sqrt(kT/K) = %.3g nm)' % sigmaX)
    axes[0].set_ylabel('probability density')
    axes[1].hist(v.ravel() / sigmaV, bins=60, range=(-4.5, 4.5), density=True, alpha=0.6, label='SELM (kept velocity)')
    axes[1].hist(vFull.ravel() / sigmaV, bins=60, range=(-4.5, 4.5), density=True, histtype='step', color='tab:red',
                 label='full-step velocity v + dt F/(2m)')
    axes[1].plot(grid, gauss, 'k', label='Maxwell')
    axes[1].set_xlabel('velocity / sqrt(kT/m)   (sqrt(kT/m) = %.4g nm/ps)' % sigmaV)
    for ax in axes:
        ax.legend(fontsize=8)
    fig.suptitle('Particle in a harmonic trap coupled to the fluctuating fluid (paper Fig. 3)')
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--step', type=float, default=150.0, help='time step in ps (default: the paper\'s 0.15 ns)')
    parser.add_argument('--steps', type=int, default=30000, help='production steps (default 30000)')
    parser.add_argument('--equilibration', type=int, default=500, help='steps discarded first')
    parser.add_argument('--platform', default='CPU')
    parser.add_argument('--seed', type=int, default=2018)
    parser.add_argument('--quick', action='store_true', help='600 steps after 100, 20 batches (what the tests run)')
    parser.add_argument('--batches', type=int, default=50, help='batch means for the standard errors (default 50)')
    parser.add_argument('--output', default='.', help='directory for harmonic_trap.png and harmonic_trap.csv')
    args = parser.parse_args()
    if args.quick:
        args.steps, args.equilibration, args.batches = 600, 100, 20

    n, h, mass, temperature = 30, 1.0, 19200.0, 298.15
    kT = BOLTZ * temperature
    K = kT / 1.0  # kT per nm^2
    rho, mu, drag = 602.2, 0.6022, 56760.0  # Table 1 read literally: mu = 602.2 Da/(nm ns), Upsilon = 5.676e7 Da/ns
    sigmaX, sigmaV = np.sqrt(kT / K), np.sqrt(kT / mass)
    omegaDt = np.sqrt(K / mass) * args.step
    print('Harmonic trap (paper Sec. 4.2, Table 1 read literally): m = %g Da, K = kT/nm^2, T = %g K, %d^3 grid, h = %g nm' % (mass, temperature, n, h))
    print('dt = %g ps: omega0 dt = %.3f, drag dt/m = %.0f, nu dt/h^2 = %.3f; %d steps on %s' % (
        args.step, omegaDt, drag * args.step / mass, mu / rho * args.step / h**2, args.steps, args.platform))

    system = trapSystem(n, h, mass, K, n * h / 2)
    integrator = openmmselm.SELMChannelIntegrator(stepSize=args.step, temperature=temperature, gridSize=(n, n, n), gridSpacing=h,
                                                  fluidDensity=rho, fluidViscosity=mu, drag=drag)
    integrator.setRandomNumberSeed(args.seed)
    topology = app.Topology()
    topology.addAtom('P', app.element.carbon, topology.addResidue('TRP', topology.addChain()))
    simulation = app.Simulation(topology, system, integrator, mm.Platform.getPlatformByName(args.platform))
    simulation.context.setPositions([mm.Vec3(n * h / 2, n * h / 2, n * h / 2)])
    simulation.context.setVelocitiesToTemperature(temperature, args.seed)
    simulation.step(args.equilibration)

    sampler = TrapSampler()
    simulation.reporters.append(sampler)
    simulation.reporters.append(app.StateDataReporter(sys.stdout, max(args.steps // 20, 1), step=True, progress=True, speed=True,
                                                      remainingTime=True, elapsedTime=True, totalSteps=args.equilibration + args.steps))
    start = time.time()
    simulation.step(args.steps)
    elapsed = time.time() - start

    x = np.array(sampler.positions) - n * h / 2
    v = np.array(sampler.velocities)
    vFull = v - 0.5 * args.step * (K / mass) * x  # BAOAB's full-step velocity v + dt/2 F(X^{n+1})/m
    measuredX, errorX = standardDeviation(x, args.batches)
    measuredV, errorV = standardDeviation(v, args.batches)
    measuredFull, errorFull = standardDeviation(vFull, args.batches)
    fullTheory = sigmaV * np.sqrt(max(1 - omegaDt**2 / 4, 0.0))

    print('\n%d steps in %.0f s (%.1f ms per step)' % (args.steps, elapsed, 1e3 * elapsed / args.steps))
    print('%-34s %12s %12s %10s %12s' % ('', 'measured', 'std. error', 'theory', 'deviation/SE'))
    for name, value, error, theory in (('position std (nm)', measuredX, errorX, sigmaX), ('velocity std (nm/ps)', measuredV, errorV, sigmaV),
                                       ('full-step velocity std (nm/ps)', measuredFull, errorFull, fullTheory)):
        print('%-34s %12.5g %12.2g %10.5g %12.1f' % (name, value, error, theory, (value - theory) / error))
    print('\nWhat the paper\'s step dt = 150 ps (omega0 dt = 1.70) gives with other choices:')
    print('  - the full-step velocity of BAOAB, v + dt F/(2m): std = sqrt(kT/m (1 - omega0^2 dt^2/4)) = %.3f of Maxwell%s' % (
        np.sqrt(max(1 - 1.7044**2 / 4, 0)), ' (measured above)' if abs(args.step - 150) < 1e-9 else ''))
    print('  - ABOBA keeps <X^2> but <v^2> = kT/m / (1 - omega0^2 dt^2/4): velocity std %.2f of Maxwell' % (1 / np.sqrt(1 - 1.7044**2 / 4)))
    print('  - OBABO keeps <v^2> but <X^2> = kT/K / (1 - omega0^2 dt^2/4): position std %.2f of Gibbs-Boltzmann' % (1 / np.sqrt(1 - 1.7044**2 / 4)))
    explicit = openmmselm.SELMChannelIntegrator(150.0, temperature, (n, n, n), h, rho, mu, drag)
    explicit.setExchangeScheme('explicit')
    try:
        mm.Context(trapSystem(n, h, mass, K, n * h / 2), explicit, mm.Platform.getPlatformByName('Reference'))
    except mm.OpenMMException as error:
        print('  - the paper\'s explicit exchange is refused:\n      %s' % str(error).split(': ', 1)[1])

    lags = tuple(s for s in (1, 2, 3, 4) if s < len(x) // args.batches)  # a lag within a batch (short runs: fewer)
    measuredC, errorC = positionAutocorrelation(x, lags, args.batches)
    noFluid = np.exp(-K * args.step * np.array(lags) / drag)
    print('\nPosition autocorrelation C(s dt)/C(0) (x, y, z pooled; batch means), and what the bead\'s drag alone would '
          'give without the fluid (overdamped, exp(-K s dt/Upsilon)):')
    print('%6s %12s %12s %12s' % ('lag', 'measured', 'std. error', 'no fluid'))
    for s, value, error, theory in zip(lags, measuredC, errorC, noFluid):
        print('%6d %12.4f %12.4f %12.4f' % (s, value, error, theory))

    os.makedirs(args.output, exist_ok=True)
    png = os.path.join(args.output, 'harmonic_trap.png')
    plotHistograms(png, x, v, vFull, sigmaX, sigmaV)
    csv = os.path.join(args.output, 'harmonic_trap.csv')
    with open(csv, 'w') as f:
        f.write('quantity,measured,standard_error,theory\n')
        f.write('position_std_nm,%.8g,%.3g,%.8g\n' % (measuredX, errorX, sigmaX))
        f.write('velocity_std_nm_per_ps,%.8g,%.3g,%.8g\n' % (measuredV, errorV, sigmaV))
        f.write('full_step_velocity_std_nm_per_ps,%.8g,%.3g,%.8g\n' % (measuredFull, errorFull, fullTheory))
        for s, value, error in zip(lags, measuredC, errorC):    # no closed-form theory: compared between runs
            f.write('position_autocorrelation_lag%d,%.8g,%.3g,\n' % (s, value, error))
    print('\nwrote %s and %s' % (png, csv))


if __name__ == '__main__':
    main()
