"""Short runs the settings advisor (openmmselm.advise) makes on the scene itself: the configurational temperature
of a run (an equilibrium statistic whose exact value is known, kT, for any forces), the mobility of the scene's
bodies from one steady solve at two resolutions (for Richardson's estimate of the resolution error), and the cost
of a step.

The configurational temperature is kT_conf = <|grad U|^2> / <lap U> (Rugh; integration by parts of the Boltzmann
weight): it equals kT exactly at equilibrium, and a step that samples the configurations at the wrong temperature,
or from a distorted distribution, moves it. The Laplacian is Hutchinson's estimate xi . H xi with a Rademacher xi
over the coupled particles' coordinates, H xi from central differences of the System's forces.
"""
import time

import numpy as np
import openmm as mm
import openmm.unit as unit



def makeContext(system, integrator, positions, platform, properties=None):
    """A Context of the integrator on the platform (name or object) at the positions."""
    if isinstance(platform, str):
        platform = mm.Platform.getPlatformByName(platform)
    context = mm.Context(system, integrator, platform, properties or {})
    context.setPositions(positions)
    return context


def positionsOf(context):
    return context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)


class ConfigurationalTemperature:
    """Samples of |grad U|^2 and of Hutchinson's lap U at given configurations (a ForceProbe does the forces)."""

    def __init__(self, probe, coupled, seed=7):
        self.probe = probe
        self.coupled = np.asarray(coupled, dtype=int)
        self.random = np.random.default_rng(seed)

    def sample(self, positions):
        forces = self.probe.forces(positions)
        xi = np.zeros_like(positions)
        xi[self.coupled] = self.random.choice((-1.0, 1.0), size=(len(self.coupled), 3))
        laplacian = float(np.sum(xi * self.probe.hessianProduct(positions, xi, self.coupled)))
        return float(np.sum(forces[self.coupled] ** 2)), laplacian


class TemperatureEstimate:
    """kT_conf / kT - 1 with its standard error (batch means of the ratio), from `samples` configurations."""

    def __init__(self, squares, laplacians, kT, batches=10):
        squares, laplacians = np.asarray(squares), np.asarray(laplacians)
        self.samples = len(squares)
        batches = max(2, min(batches, self.samples // 2))
        usable = self.samples // batches * batches
        a = squares[:usable].reshape(batches, -1).mean(axis=1)
        b = laplacians[:usable].reshape(batches, -1).mean(axis=1)
        self.error = float(squares.mean() / (kT * laplacians.mean()) - 1)
        self.standardError = float(np.std(a / (kT * b), ddof=1) / np.sqrt(batches))

    def bound(self):
        """|error| + 2 standard errors: what the run rules out at about 95%."""
        return abs(self.error) + 2 * self.standardError


def configurationalTemperature(context, integrator, estimator, kT, stride, samples, seconds, equilibration=0, targetError=0.0):
    """Step the Context (equilibration steps, or a quarter of `seconds`, then `samples` samples `stride` steps apart,
    stopping early, with at least 20, after `seconds` of wall time or once the standard error is below targetError):
    a TemperatureEstimate and the steps taken."""
    began = time.time()
    steps = 0
    while steps < equilibration and time.time() - began < seconds / 4:
        block = min(equilibration - steps, 10)
        integrator.step(block)
        steps += block
    squares, laplacians = [], []
    began = time.time()
    for n in range(samples):
        integrator.step(stride)
        steps += stride
        square, laplacian = estimator.sample(positionsOf(context))
        squares.append(square)
        laplacians.append(laplacian)
        if n >= 19 and (time.time() - began > seconds or
                        n % 20 == 19 and TemperatureEstimate(squares, laplacians, kT).standardError < targetError):
            break
    return TemperatureEstimate(squares, laplacians, kT), steps


def secondsPerStep(integrator, minSteps=5, seconds=1.0, warmUp=2):
    """Wall seconds per step of an integrator bound to a Context: warm-up steps, then blocks of steps until
    `seconds` have passed (at least minSteps)."""
    integrator.step(warmUp)
    began = time.time()
    steps = 0
    block = max(1, minSteps)
    while True:
        integrator.step(block)
        steps += block
        elapsed = time.time() - began
        if elapsed >= seconds and steps >= minSteps:
            return elapsed / steps
        block = max(1, int(block * 2)) if elapsed < seconds / 4 else block


def costPerNanosecond(secondsPerStepValue, stepSize):
    """Wall seconds per simulated ns at a step (ps)."""
    return secondsPerStepValue * 1000.0 / stepSize


def bodyMobilities(integrator, context, bodies, axis=0):
    """The mobility (ps/Da) of each body under a unit total force along `axis` split equally over its nodes: the
    mean node velocity per unit force (Appendix B's estimator), from one steady solve per body."""
    numParticles = context.getSystem().getNumParticles()
    values = []
    for body in bodies:
        forces = np.zeros((numParticles, 3))
        forces[body.indices, axis] = 1.0 / len(body.indices)
        values.append(float(integrator.computeSteadyVelocities(forces)[body.indices, axis].mean()))
    return np.array(values)


__all__ = ['makeContext', 'positionsOf', 'ConfigurationalTemperature', 'TemperatureEstimate', 'configurationalTemperature',
           'secondsPerStep', 'costPerNanosecond', 'bodyMobilities']
