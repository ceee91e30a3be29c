"""The settings advisor: the cheapest model a scene requires for the accuracy asked.

    advice = openmmselm.advise.adviseSettings(system, positions, temperature=298.15, accuracy=0.01,
                                              quantity='mobility', particleRadius=1.25)
    advice.integrator          # a configured integrator (SELMChannelIntegrator where the fluid matters)
    advice.settings            # {setter name: value}
    advice.expectedError       # {quantity: relative error expected}
    advice.costPerNanosecond   # wall seconds per simulated ns here, from a short timing of the advice
    advice.report              # one line per choice, its reason and the measurement it rests on

    python3 -m openmmselm.advise system.xml state.xml --accuracy 1% --quantity mobility [--integrator-xml OUT.xml]

Quantities: 'equilibrium' (static averages over the configurations: they do not depend on the hydrodynamics, so
the advice is OpenMM's LangevinMiddleIntegrator, said so with the cost saved), 'mobility' (the steady response to
forces), 'diffusion' (the long-time diffusion, or over timeScale) and 'flow' (a flow the user adds to the channel:
its accuracy rests on the same resolution rules as the mobility's).

The advice models what the quantity requires and no more: the scheme (steady-stokes, without fluid or particle
inertia, where the particles' momentum relaxation m/drag and the fluid's viscous times are short against the time
asked and dropping the slip F/drag keeps the accuracy; the Crank-Nicolson fluid with the midpoint exchange
otherwise, the only inertial pair exact for equilibrium and steady drift at every step), the largest step the
fastest frequency, the displacement per step and the time asked allow, the grid spacing and kernel from the
particle size (blobs: the kernels' hydrodynamic radii; bodies of nodes: their measured surface blur, near a wall
too), the thermal forcing by grid size, the exchange tolerance from the accuracy, temperature 0 for a mobility.
Where a rule's constant is not enough it runs pilots on the scene: the configurational temperature of the advised
integrator (an exact equilibrium statistic), and a body's mobility at two resolutions (Richardson). Each rule and
the measurement it rests on: openmmselm._adviserules, docs/performance.md.

A scene the plugin cannot model at the accuracy asked (a particle as wide as the channel, a force no step
resolves, a grid finer than the memory or a body's nodes allow) raises AdviceRefused, saying why; bad input raises
SELMError naming the parameter, its value and the range.
"""
import argparse
import math
import sys
import time

import numpy as np
import openmm as mm
import openmm.unit as unit

from . import _adviserules as rules
from ._advisepilot import (ConfigurationalTemperature, bodyMobilities, configurationalTemperature, costPerNanosecond,
                           makeContext, positionsOf, secondsPerStep)
from ._advisescene import ForceProbe, describeForces, fastestFrequency, readScene
from ._errors import SELMError
from .physics.constants import WATER_DENSITY, WATER_VISCOSITY

__all__ = ['adviseSettings', 'Advice', 'AdviceRefused', 'QUANTITIES', 'main']

QUANTITIES = ('equilibrium', 'mobility', 'diffusion', 'flow')
ACCURACY_RANGE = (1e-4, 0.5)
#: A pilot's error counts as measured when it is this many standard errors from zero.
RESOLVED = 4.0
#: The shortest step the advisor gives: below it a frequency counts as one no stable step resolves.
SHORTEST_STEP = 1e-6
#: The Langevin run to a thermal configuration (where the fastest frequency is measured again and the pilots start):
#: THERMAL_TIME ps, at most THERMAL_STEPS steps.
THERMAL_TIME = 1000.0
THERMAL_STEPS = 2000


class AdviceRefused(SELMError):
    """The scene cannot be modelled at the accuracy asked; the message says why, and `report` holds what the
    advisor found up to the refusal."""
    report = ''



class Advice:
    """The advice for a scene: see the module's docstring. `choices` holds (setting, value, reason) in the order of
    the report; `scene` is what was read (openmmselm._advisescene.Scene); `adviceSeconds` how long advising took."""

    def __init__(self, integrator, settings, expectedError, costPerNanosecond, reportLines, quantity, accuracy, scene, adviceSeconds):
        self.integrator = integrator
        self.settings = settings
        self.expectedError = expectedError
        self.costPerNanosecond = costPerNanosecond
        self.reportLines = list(reportLines)
        self.quantity = quantity
        self.accuracy = accuracy
        self.scene = scene
        self.adviceSeconds = adviceSeconds

    @property
    def report(self):
        return '\n'.join(self.reportLines)

    def __repr__(self):
        return '<Advice %s at %g: %s, %.3g s/ns>' % (self.quantity, self.accuracy, type(self.integrator).__name__, self.costPerNanosecond)


# --- input ---------------------------------------------------------------------------------------------------------

def _number(name, value, quantityUnit, low=0.0, lowOpen=True, high=math.inf, allowNone=False, what=''):
    if value is None and allowNone:
        return None
    if unit.is_quantity(value):
        value = value.value_in_unit(quantityUnit)
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise SELMError('%s: %r is not a number (%s)' % (name, value, what)) from None
    inside = (number > low if lowOpen else number >= low) and number <= high
    if not (math.isfinite(number) and inside):
        raise SELMError('%s: %r; it must be %s %g%s (%s)' % (name, value, '>' if lowOpen else '>=', low,
                                                              '' if high == math.inf else ' and <= %g' % high, what))
    return number


def _platform(platform):
    if platform is None:
        platform = 'CPU'
    if isinstance(platform, mm.Platform):
        return platform
    names = [mm.Platform.getPlatform(i).getName() for i in range(mm.Platform.getNumPlatforms())]
    if platform not in names:
        raise SELMError('platform: %r is not an OpenMM platform here (there are %s)' % (platform, ', '.join(names)))
    return mm.Platform.getPlatformByName(platform)


def _niceStep(dt):
    """The largest of 1, 2, 2.5, 5 times a power of ten that is at most dt."""
    exponent = math.floor(math.log10(dt))
    for mantissa in (5, 2.5, 2, 1):
        candidate = mantissa * 10.0 ** exponent
        if candidate <= dt * (1 + 1e-12):
            return float('%.6g' % candidate)
    return float('%.6g' % 10.0 ** exponent)


def _percent(x):
    return '%.2g%%' % (100 * x) if x >= 1e-4 else '%.1e' % x


# --- the advisor ---------------------------------------------------------------------------------------------------

class _Advisor:
    """Turns one scene and one request into an Advice (one run of adviseSettings)."""

    def __init__(self, system, scene, quantity, accuracy, timeScale, platform, threads, seed, pilotSeconds):
        self.system = system
        self.scene = scene
        self.quantity = quantity
        self.accuracy = accuracy
        self.timeScale = timeScale
        self.platform = platform
        self.properties = {'Threads': str(threads)} if threads is not None and platform.getName() == 'CPU' else {}
        self.seed = seed
        self.pilotSeconds = pilotSeconds
        self.lines = []
        self.expected = {}
        self.probe = ForceProbe(system, 'CPU' if 'CPU' in [mm.Platform.getPlatform(i).getName() for i in range(mm.Platform.getNumPlatforms())]
                                else 'Reference')

    def say(self, line):
        self.lines.append(line)

    # -- the scene ------------------------------------------------------------------------------------------------

    def describeScene(self):
        s = self.scene
        channel = '%g x %g x %g nm' % (s.box[0], s.box[1], s.channelHeight)
        self.say('scene: %d particles, %d coupled (%d blobs, %d bodies of nodes), %d fixed; channel %s (box %g x %g x %g nm); '
                 'fluid rho %g Da/nm^3, mu %g Da/(nm ps); %g K; drag %s; forces: %s'
                 % (len(s.masses), len(s.coupled), len(s.blobs), len(s.bodies), len(s.masses) - len(s.coupled), channel,
                    s.box[0], s.box[1], s.box[2], s.fluidDensity, s.fluidViscosity, s.temperature,
                    'none given (no slip)' if s.drag is None else '%g Da/ps' % s.drag, describeForces(self.system)))
        if len(s.blobs):
            radius = 'unknown' if s.radius is None else '%.4g nm' % s.radius
            self.say('particle radius %s (%s); closest blob to a wall %.3g nm, closest pair %.3g nm'
                     % (radius, s.radiusSource, s.wallDistance, s.pairDistance))
        for n, body in enumerate(s.bodies[:3]):
            self.say('body %d: %d nodes, radius %.3g nm, node spacing %.3g nm, gap to the wall %.3g nm'
                     % (n, len(body.indices), body.radius, body.nodeSpacing, body.gap))

    def refuseImpossible(self):
        s = self.scene
        if len(s.coupled) == 0:
            raise AdviceRefused('no particle of the System moves (every mass is 0): there is nothing to advise for %r' % self.quantity)
        if s.temperature == 0 and self.quantity in ('equilibrium', 'diffusion'):
            raise AdviceRefused('temperature 0: there is no %s (no thermal motion); minimise the energy '
                                '(openmm.LocalEnergyMinimizer) or give a temperature' % self.quantity)
        if len(s.blobs) and s.radius is not None and 2 * s.radius >= s.channelHeight:
            raise AdviceRefused('a particle of radius %g nm is as wide as the channel (H = %g nm): its diameter must be less than H'
                                % (s.radius, s.channelHeight))
        for n, body in enumerate(s.bodies):
            extent = np.ptp(s.positions[body.indices, 2])
            if extent >= s.channelHeight:
                raise AdviceRefused('body %d spans %g nm across the channel, not less than its height H = %g nm' % (n, extent, s.channelHeight))

    def frequencies(self, thermal=True):
        """omega_max at the given positions and, at temperature > 0 where the advice samples thermal configurations
        (thermal), after THERMAL_STEPS Langevin steps; the larger."""
        s = self.scene
        forces = self.probe.forces(s.positions)
        if not np.all(np.isfinite(forces[s.coupled])):
            bad = int(s.coupled[np.argwhere(~np.isfinite(forces[s.coupled]))[0, 0]])
            raise AdviceRefused('the force on particle %d is not finite at the given positions: no step resolves it' % bad)
        try:
            omega, _ = fastestFrequency(self.probe, s.positions, s.masses, s.coupled, seed=self.seed)
        except FloatingPointError as error:
            raise AdviceRefused('%s: no step resolves it' % error) from None
        where = 'at the given positions'
        self.thermalPositions = s.positions
        if s.temperature > 0 and thermal:
            # The pilots start from a thermal configuration: THERMAL_TIME of Langevin at omega dt = OMEGA_STEP (at most
            # THERMAL_STEPS steps), cheap against any SELM step.
            dt = rules.OMEGA_STEP / omega if omega > 0 else 1.0
            steps = int(min(THERMAL_STEPS, max(1, THERMAL_TIME / dt)))
            integrator = mm.LangevinMiddleIntegrator(s.temperature, self.friction(), dt)
            integrator.setRandomNumberSeed(self.seed)
            context = makeContext(self.system, integrator, s.positions, self.probe.context.getPlatform(), self.probeProperties())
            context.setVelocitiesToTemperature(s.temperature, self.seed)
            integrator.step(steps)
            self.thermalPositions = positionsOf(context)
            del context
            try:
                thermal, _ = fastestFrequency(self.probe, self.thermalPositions, s.masses, s.coupled, seed=self.seed)
            except FloatingPointError:
                thermal = math.inf
            where = 'the larger of %.4g /ps at the given positions and %.4g /ps after %d Langevin steps (%.3g ps)' % (omega, thermal, steps, steps * dt)
            omega = max(omega, thermal)
        if not math.isfinite(omega) or (omega > 0 and rules.OMEGA_STEP / omega < SHORTEST_STEP):
            raise AdviceRefused('the fastest frequency of the forces, omega_max = %.3g /ps, needs a step under %g ps: no stable step '
                                'resolves it (a stiffer bond or contact than the plugin models)' % (omega, SHORTEST_STEP))
        self.omega = omega
        self.say('fastest frequency omega_max = %.4g /ps: top eigenvalue of the mass-weighted Hessian of the System\'s forces '
                 '(Lanczos on central differences), %s' % (omega, where))

    def probeProperties(self):
        return {'Threads': '1'} if self.probe.context.getPlatform().getName() == 'CPU' else {}

    def friction(self):
        """A Langevin friction (1/ps): the particles' Stokes friction 6 pi mu a / m where a radius is known, else 1/ps."""
        s = self.scene
        mass = float(np.median(s.masses[s.coupled]))
        if s.radius is not None:
            return 6 * math.pi * s.fluidViscosity * s.radius / mass
        return 1.0

    # -- equilibrium: OpenMM's Langevin ---------------------------------------------------------------------------

    def stepFromFrequency(self, budget):
        """The step omega_max dt <= OMEGA_STEP sqrt(budget / STEP_BIAS) (the configurational error is O(dt^2),
        measured at omega dt = OMEGA_STEP), at most OMEGA_STEP / omega_max, and within the time asked."""
        limits = {}
        if self.omega > 0:
            # A steady response (budget 0) asks only for stability.
            factor = min(1.0, math.sqrt(budget / rules.STEP_BIAS)) if budget > 0 else 1.0
            limits['omega_max dt <= %.3g' % (rules.OMEGA_STEP * factor)] = rules.OMEGA_STEP * factor / self.omega
        if self.timeScale is not None:
            limits['%g steps per time asked (%g ps)' % (rules.TIME_RESOLUTION, self.timeScale)] = self.timeScale / rules.TIME_RESOLUTION
        return limits

    def adviseLangevin(self):
        s = self.scene
        budget = self.accuracy
        limits = self.stepFromFrequency(budget)
        if not limits:
            # Free particles: their equilibrium is uniform at any step.
            limits['no force limits it: the longest step measured for SELM (bench/results/speed_accuracy.md)'] = rules.LONGEST_STEP
        reason, dt = min(limits.items(), key=lambda item: item[1])
        dt = _niceStep(dt)
        friction = self.friction()
        for attempt in range(3):
            integrator = mm.LangevinMiddleIntegrator(s.temperature, friction, dt)
            integrator.setRandomNumberSeed(self.seed)
            context = makeContext(self.system, integrator, self.thermalPositions, self.platform, self.properties)
            context.setVelocitiesToTemperature(s.temperature, self.seed)
            estimate = self.pilotTemperature(context, integrator, dt)
            if not abs(estimate.error) - RESOLVED * estimate.standardError > budget or attempt == 2:
                break
            self.say('pilot: at dt = %g ps the configurational temperature is off by %+.2g%% +- %.2g%%, beyond %s: halved'
                     % (dt, 100 * estimate.error, 100 * estimate.standardError, _percent(budget)))
            dt /= 2
        cost = costPerNanosecond(secondsPerStep(integrator, seconds=self.timingSeconds()), dt)
        self.say('integrator: LangevinMiddleIntegrator (OpenMM): static equilibrium averages do not depend on the hydrodynamics, '
                 'so the fluid is not modelled; its positions sample Gibbs-Boltzmann exactly in a harmonic well at any stable step')
        self.say('friction %.4g /ps: %s (static averages do not depend on it)' % (
            friction, 'the particles\' Stokes friction 6 pi mu a/m' if s.radius is not None else 'no particle radius known: 1/ps'))
        self.say('step %g ps: %s (%s)' % (dt, reason, self.stepBasis()))
        bias = self.ruleBias(dt)
        self.reportPilot(estimate, dt, bias)
        self.expected['equilibrium'] = max(bias, abs(estimate.error) if abs(estimate.error) > RESOLVED * estimate.standardError else 0.0)
        saved = self.selmCostForEquilibrium(dt)
        if saved is not None:
            selmCost, description = saved
            self.say('cost saved: %.3g s/ns here against %.3g s/ns for SELMChannelIntegrator (%s) at the same step: %.3gx cheaper'
                     % (cost, selmCost, description, selmCost / cost))
        settings = {'setTemperature': s.temperature, 'setFriction': friction, 'setStepSize': dt, 'setRandomNumberSeed': self.seed}
        del context
        return mm.XmlSerializer.clone(integrator), settings, cost

    def stepBasis(self):
        return ('the configurational error of BAOAB-layout steps is O(dt^2); measured at most %s at omega_max dt = %g, '
                'bench/results/advisor_rules.md, \'steps\'' % (_percent(rules.STEP_BIAS), rules.OMEGA_STEP))

    def ruleBias(self, dt):
        return rules.STEP_BIAS * min(1.0, (self.omega * dt / rules.OMEGA_STEP) ** 2) if self.omega > 0 else 0.0

    def reportPilot(self, estimate, dt, bias):
        self.say('pilot: configurational temperature <|grad U|^2>/<lap U> against kT at dt = %g ps: %+.2g%% +- %.2g%% (%d samples); '
                 'the rule\'s estimate %s' % (dt, 100 * estimate.error, 100 * estimate.standardError, estimate.samples, _percent(bias)))

    def pilotTemperature(self, context, integrator, dt):
        s = self.scene
        estimator = ConfigurationalTemperature(self.probe, s.coupled, seed=self.seed)
        stride = max(1, int(round(rules.PILOT_STRIDE / max(dt * max(self.omega, 1e-12), 1e-12)))) if self.omega > 0 else 1
        stride = min(stride, 50)
        estimate, _ = configurationalTemperature(context, integrator, estimator, s.kT, stride=stride, samples=4000,
                                                 seconds=self.pilotSeconds, equilibration=rules.PILOT_EQUILIBRATION,
                                                 targetError=self.accuracy / 8)
        return estimate

    def timingSeconds(self):
        return min(2.0, max(0.3, 0.1 * self.pilotSeconds))

    def selmCostForEquilibrium(self, dt):
        """What SELM would cost for the same equilibrium: its exact equilibrium schemes at the same step, on the grid
        the particles' size asks (or the fitting spacing nearest 1 nm)."""
        s = self.scene
        try:
            candidate = self.chooseGrid(self.accuracy, quiet=True)[0]
        except AdviceRefused:
            found = rules.fittingSpacings(s.box, s.channelHeight, 0.5, 2.0)
            if not found:
                return None
            h, grid = min(found, key=lambda item: abs(item[0] - 1.0))
            candidate = dict(kernel='peskin4', h=h, grid=grid)
        drag = s.drag if s.drag is not None else 6 * math.pi * s.fluidViscosity * (s.radius or candidate['h'])
        integrator = self.selmIntegrator(candidate, 'crank-nicolson', dt, drag, s.temperature, rules.exchangeTolerance(self.accuracy))
        try:
            context = makeContext(self.system, integrator, self.thermalPositions, self.platform, self.properties)
            context.setVelocitiesToTemperature(s.temperature, self.seed)
            seconds = secondsPerStep(integrator, minSteps=3, seconds=self.timingSeconds())
        except mm.OpenMMException:
            return None
        return costPerNanosecond(seconds, dt), '%s, h = %g nm, crank-nicolson + midpoint' % (candidate['kernel'], candidate['h'])

    # -- the grid ------------------------------------------------------------------------------------------------

    def chooseGrid(self, budget, quiet=False):
        """The cheapest (kernel, h) whose resolution errors fit the budget; AdviceRefused with the best one's errors."""
        s = self.scene
        if len(s.blobs) and s.radius is None:
            raise AdviceRefused('the particles\' hydrodynamic radius is not known (%s): give particleRadius' % s.radiusSource)
        memory = _availableMemory()
        maxCells = int(memory / rules.BYTES_PER_CELL) if memory else None
        targets = []
        if len(s.blobs):
            targets += [s.radius / rules.KERNEL_RADIUS[k] for k in rules.KERNEL_RADIUS]
        for body in s.bodies:
            targets += [rules.finestSpacingForNodes(body), body.radius]
        low, high = 0.4 * min(targets), 2.5 * max(targets)
        kernels = list(rules.KERNEL_RADIUS) if not s.bodies else [rules.REFERENCE_KERNEL]
        candidates, rejected = [], []
        for h, grid in rules.fittingSpacings(s.box, s.channelHeight, low, high):
            cells = grid[0] * grid[1] * grid[2]
            for kernel in kernels:
                errors = {}
                if len(s.blobs):
                    errors.update(rules.blobErrors(kernel, h, s.radius, s.wallDistance, s.pairDistance))
                for n, body in enumerate(s.bodies):
                    if h < rules.finestSpacingForNodes(body) * (1 - 1e-9):
                        errors['body %d nodes' % n] = math.inf
                    else:
                        errors['body %d blur' % n] = rules.bodyError(h, body)
                total = sum(errors.values())
                entry = dict(kernel=kernel, h=h, grid=grid, cells=cells, errors=errors, total=total,
                             cost=rules.relativeCost(kernel, cells, len(s.coupled)))
                if min(grid[:2]) < rules.KERNEL_SUPPORT[kernel] or grid[2] < 2:
                    entry['why'] = 'a grid of %s cells is smaller than the kernel' % (grid,)
                elif maxCells is not None and cells > maxCells:
                    entry['why'] = 'a grid of %d cells needs %.3g GB, more than the %.3g GB here' % (
                        cells, cells * rules.BYTES_PER_CELL / 1e9, memory / 1e9)
                elif total > budget:
                    entry['why'] = 'its errors add up to %s > %s' % (_percent(total) if math.isfinite(total) else 'more than the nodes allow', _percent(budget))
                if 'why' in entry:
                    rejected.append(entry)
                else:
                    candidates.append(entry)
        if not candidates:
            best = min(rejected, key=lambda e: (e['total'], e['cost'])) if rejected else None
            if best is None:
                raise AdviceRefused('the box %g x %g nm and the channel height %g nm admit no grid spacing between %.3g and %.3g nm '
                                    '(Lx, Ly and H must be whole multiples of h)' % (s.box[0], s.box[1], s.channelHeight, low, high))
            why = ''
            for n, body in enumerate(s.bodies):
                # The spacing the blur rule asks for, by bisection (the error grows with h).
                low_, high_ = 1e-6, body.radius
                for _ in range(60):
                    middle = 0.5 * (low_ + high_)
                    low_, high_ = (middle, high_) if rules.bodyError(middle, body) <= budget else (low_, middle)
                why += ('; body %d needs h <= %.3g nm, and its nodes (spacing %.3g nm) allow h >= %.3g nm: refine its nodes to a '
                        'spacing of %.3g nm' % (n, low_, body.nodeSpacing, rules.finestSpacingForNodes(body),
                                                rules.SHELL_NODE_SPACING * low_))
            raise AdviceRefused('no grid models this scene to %s: the most accurate one the box allows, %s at h = %.4g nm (%s cells), '
                                'gives %s (%s)%s' % (_percent(budget), best['kernel'], best['h'], 'x'.join(map(str, best['grid'])),
                                                     self.describeErrors(best['errors']), best.get('why', ''), why))
        candidates.sort(key=lambda e: (e['cost'], e['kernel'] != rules.REFERENCE_KERNEL))
        chosen = candidates[0]
        if not quiet:
            others = sorted({(e['kernel'], round(e['h'], 6)): e for e in candidates + rejected if e is not chosen}.values(),
                            key=lambda e: e['cost'])[:3]
            self.say('grid: %s kernel, h = %.4g nm, %s cells: %s; the cheapest of the candidates whose resolution errors fit %s '
                     '(bench/results/advisor_rules.md \'kernels\', \'walls\', \'pairs\'; bodies: examples/results/convergence_h)'
                     % (chosen['kernel'], chosen['h'], 'x'.join(map(str, chosen['grid'])), self.describeErrors(chosen['errors']),
                        _percent(budget)))
            for e in others:
                self.say('  not chosen: %s at h = %.4g nm (%s, relative cost %.2g): %s' % (
                    e['kernel'], e['h'], self.describeErrors(e['errors']), e['cost'] / chosen['cost'],
                    e.get('why', 'costlier')))
        return chosen, candidates

    @staticmethod
    def describeErrors(errors):
        return ', '.join('%s %s' % (k, _percent(v) if math.isfinite(v) else 'too sparse') for k, v in errors.items() if v or k == 'radius')

    def richardson(self, candidate):
        """For bodies: their mobility across the walls at the chosen h and at a coarser fitting h' near 1.5 h (one steady
        solve each), extrapolated to h -> 0 with the measured form of the blur: the error at h is
        |M(h) - M(h')| / M(h) times delta(h) / (delta(h') - delta(h)) (Richardson with the rule's order, its size
        measured on this body)."""
        s = self.scene
        coarser = rules.fittingSpacings(s.box, s.channelHeight, candidate['h'] * 1.25, candidate['h'] * 2.5)
        if not coarser:
            return None
        hc, gridc = min(coarser, key=lambda item: abs(item[0] / candidate['h'] - 1.5))
        values = []
        for h, grid in ((candidate['h'], candidate['grid']), (hc, gridc)):
            integrator = self.selmIntegrator(dict(candidate, h=h, grid=grid), 'steady-stokes', 0.01, 1e30, 0.0, 1e-8)
            context = makeContext(self.system, integrator, s.positions, self.platform, self.properties)
            values.append(bodyMobilities(integrator, context, s.bodies, axis=2))
            del context
        error = 0.0
        for n, body in enumerate(s.bodies):
            blur, coarse = rules.shellBlur(candidate['h'], body.radius), rules.shellBlur(hc, body.radius)
            error = max(error, abs(values[0][n] - values[1][n]) / abs(values[0][n]) * blur / (coarse - blur))
        self.say('pilot: the bodies\' mobility across the walls at h = %.4g and %.4g nm, extrapolated with the blur\'s measured form '
                 '(Richardson): the error at h is %s, the rule\'s %s' % (candidate['h'], hc, _percent(error), _percent(candidate['total'])))
        return error

    # -- SELM -----------------------------------------------------------------------------------------------------

    def selmIntegrator(self, candidate, scheme, dt, drag, temperature, tolerance):
        from . import SELMChannelIntegrator
        s = self.scene
        integrator = SELMChannelIntegrator(dt, temperature, tuple(candidate['grid']), candidate['h'], s.fluidDensity,
                                           s.fluidViscosity, drag)
        integrator.setKernel(candidate['kernel'])
        integrator.setFluidScheme(scheme)
        integrator.setExchangeScheme('midpoint')
        integrator.setThermalForcing(rules.thermalForcing(int(np.prod(candidate['grid']))))
        integrator.setExchangeTolerance(tolerance)
        integrator.setRandomNumberSeed(self.seed)
        integrator.setDeterministicTransforms(True)
        return integrator

    def particleMobility(self, h):
        """A typical particle's self-mobility (ps/Da): a blob's Stokes 1/(6 pi mu a), or a body's node under its share."""
        s = self.scene
        if len(s.blobs):
            return 1 / (6 * math.pi * s.fluidViscosity * s.radius)
        body = s.bodies[0]
        return 1 / (6 * math.pi * s.fluidViscosity * body.radius)

    def slipShare(self, drag):
        """The slip F/drag's share of a particle's mobility: the part steady-stokes drops."""
        s = self.scene
        shares = []
        if len(s.blobs):
            shares.append((1 / drag) / (1 / drag + 1 / (6 * math.pi * s.fluidViscosity * s.radius)))
        for body in s.bodies:
            # A body's load is spread over its nodes: each carries F/N and slips by F/(N drag).
            nodes = len(body.indices)
            shares.append((1 / (nodes * drag)) / (1 / (nodes * drag) + 1 / (6 * math.pi * s.fluidViscosity * body.radius)))
        return max(shares)

    def steadyAllowed(self, candidate, slipBudget):
        """Whether steady-stokes keeps the accuracy: the slip it drops within slipBudget, and m/drag, h^2/nu and the
        channel's relaxation short against the time asked. Returns (allowed, reason)."""
        s = self.scene
        times = {'h^2/nu': candidate['h'] ** 2 / s.kinematicViscosity, 'the channel\'s (1 + M_p/M_f) H^2/(pi^2 nu)': rules.channelRelaxation(s)}
        if s.drag is not None:
            times['m/drag'] = float(np.max(s.masses[s.coupled])) / s.drag
            share = self.slipShare(s.drag)
            if share > slipBudget:
                return False, 'it drops the slip F/drag, %s of a particle\'s mobility here (> %s)' % (_percent(share), _percent(slipBudget))
        if self.timeScale is not None:
            longest = max(times.items(), key=lambda item: item[1])
            if longest[1] * rules.TIME_RESOLUTION > self.timeScale:
                return False, 'the time asked, %g ps, is not long against %s = %.3g ps' % (self.timeScale, longest[0], longest[1])
        return True, 'the relaxation times (%s) are short against the time asked (%s)' % (
            ', '.join('%s %.3g ps' % kv for kv in times.items()), 'steady' if self.timeScale is None else '%g ps' % self.timeScale)

    def overdampedRate(self, candidate):
        """lambda_max(M H), the fastest relaxation rate of the forces under the steady mobility (power iteration on
        the steady solve and the Hessian products), at the thermal positions."""
        s = self.scene
        integrator = self.selmIntegrator(candidate, 'steady-stokes', 0.01, 1e30, 0.0, 1e-8)
        context = makeContext(self.system, integrator, self.thermalPositions, self.platform, self.properties)
        vector = np.zeros((len(s.masses), 3))
        vector[s.coupled] = np.random.default_rng(self.seed).standard_normal((len(s.coupled), 3))
        rate = 0.0
        for _ in range(rules.POWER_ITERATIONS):
            vector /= np.linalg.norm(vector)
            force = -self.probe.hessianProduct(self.thermalPositions, vector, s.coupled)
            moved = -integrator.computeSteadyVelocities(force)
            moved[np.setdiff1d(np.arange(len(s.masses)), s.coupled)] = 0
            rate = float(np.linalg.norm(moved))
            if rate == 0:
                break
            vector = moved
        del context
        return rate

    def selmStep(self, candidate, scheme, temperature, budget):
        """The step of a scheme: the largest its limits allow. Returns (dt, reason)."""
        s = self.scene
        h = candidate['h']
        limits = {}
        drift = self.driftSpeed(candidate)
        if scheme == 'steady-stokes':
            rate = self.overdampedRate(candidate)
            if rate > 0:
                # A steady response (budget 0) or temperature 0 asks only for stability.
                factor = 1.0 if temperature == 0 or budget == 0 else min(1.0, 2 * budget)
                limits['lambda_max(M H) dt <= %.3g (lambda_max = %.3g /ps; Euler-Maruyama of Brownian dynamics: a mode of rate '
                       'lambda is sampled too wide by lambda dt/2)' % (factor, rate)] = factor / rate
            if temperature > 0:
                mobility = self.particleMobility(h)
                limits['diffusive displacement sqrt(2 kT M dt) <= %g h' % rules.DISPLACEMENT_STEP] = (
                    (rules.DISPLACEMENT_STEP * h) ** 2 / (2 * s.kT * mobility))
        else:
            limits.update(self.stepFromFrequency(budget))
            if temperature > 0:
                # A particle's velocity variance is kT times the Jacobi diagonal of W, 1/m + (2/3) sum w^2/(rho h^3);
                # sum w^2 is at most (1/2)^3, the 3-point kernel's.
                speed = math.sqrt(s.kT / float(np.min(s.masses[s.coupled])) + s.kT / (12 * s.fluidDensity * h ** 3))
                limits['thermal displacement sqrt(kT/m + kT/(12 rho h^3)) dt <= %g h' % rules.DISPLACEMENT_STEP] = rules.DISPLACEMENT_STEP * h / speed
        if drift > 0:
            limits['drift |M F| dt <= %g h (|M F| = %.3g nm/ps at the given positions)' % (rules.DISPLACEMENT_STEP, drift)] = \
                rules.DISPLACEMENT_STEP * h / drift
        if self.timeScale is not None:
            limits['%g steps per time asked (%g ps)' % (rules.TIME_RESOLUTION, self.timeScale)] = self.timeScale / rules.TIME_RESOLUTION
        limits['the longest step measured (bench/results/speed_accuracy.md)'] = rules.LONGEST_STEP
        reason, dt = min(limits.items(), key=lambda item: item[1])
        return _niceStep(dt), reason

    def driftSpeed(self, candidate):
        """The fastest steady drift |M F| of a particle under the System's forces at the given positions."""
        s = self.scene
        if not hasattr(self, '_drift'):
            integrator = self.selmIntegrator(candidate, 'crank-nicolson', 0.01, s.drag or 1e30, 0.0, 1e-8)
            # The solve needs the integrator bound to a Context.
            context = makeContext(self.system, integrator, s.positions, self.platform, self.properties)  # noqa: F841
            forces = self.probe.forces(s.positions)
            forces[np.setdiff1d(np.arange(len(s.masses)), s.coupled)] = 0
            velocities = integrator.computeSteadyVelocities(forces)
            self._drift = float(np.max(np.linalg.norm(velocities[s.coupled], axis=1)))
            del context
        return self._drift

    def adviseSELM(self):
        s = self.scene
        eps = self.accuracy
        tolerance = rules.exchangeTolerance(eps)
        if s.constraints or s.virtualSites:
            raise AdviceRefused('the System has %d constraints and %d virtual sites: SELMChannelIntegrator models neither '
                                '(%s depends on the fluid)' % (s.constraints, s.virtualSites, self.quantity))
        steadyQuantity = self.quantity in ('mobility', 'flow')
        resolutionBudget = (eps if steadyQuantity else eps / 2) - tolerance
        stepBudget = 0.0 if steadyQuantity else eps / 2
        self.say('accuracy %s for %r: %s to the resolution, %s to the step, %s to the exchange tolerance%s' % (
            _percent(eps), self.quantity, _percent(resolutionBudget), _percent(stepBudget) if stepBudget else 'nothing (the steady '
            'response of steady-stokes and of the midpoint exchange does not depend on the step: bench/results/speed_accuracy.md, '
            'stepped mobility within 2e-6)', _percent(tolerance),
            '; the flow rests on the mobility\'s resolution rules' if self.quantity == 'flow' else ''))
        candidate = self.resolvedGrid(resolutionBudget)
        # The frequencies after the grid: a scene no grid resolves is refused without the Langevin run. A mobility is
        # the steady response at the given configuration, advised at temperature 0: no thermal configuration.
        self.frequencies(thermal=self.quantity != 'mobility')
        temperature = 0.0 if self.quantity == 'mobility' else s.temperature
        if self.quantity == 'mobility' and s.temperature > 0:
            self.say('temperature 0 (asked %g K): a mobility is the deterministic steady response; without noise it needs no averaging '
                     'and the step draws no random numbers' % s.temperature)
        drag = s.drag
        slipBudget = eps / 4
        if drag is None:
            # No slip asked: an inertial scheme needs a finite drag; one whose slip is a quarter of the budget.
            drag = (4 / slipBudget) * 6 * math.pi * s.fluidViscosity * (s.radius if len(s.blobs) else min(b.radius for b in s.bodies))
        allowed, why = self.steadyAllowed(candidate, slipBudget)
        schemes = (['steady-stokes'] if allowed else []) + ['crank-nicolson']
        self.say('schemes considered: %s; steady-stokes %s' % (' and '.join(schemes), ('allowed: ' if allowed else 'not: ') + why))
        options = []
        for scheme in schemes:
            dt, reason = self.selmStep(candidate, scheme, temperature, stepBudget)
            integrator = self.selmIntegrator(candidate, scheme, dt, drag, temperature, tolerance)
            integrator, context, dt, seconds = self.runnable(integrator, dt, temperature)
            options.append(dict(scheme=scheme, dt=dt, reason=reason, integrator=integrator, context=context,
                                cost=costPerNanosecond(seconds, dt)))
        chosen = min(options, key=lambda o: o['cost'])
        for o in options:
            if o is not chosen:
                self.say('  not chosen: %s at dt = %g ps, %.3g s/ns here' % (o['scheme'], o['dt'], o['cost']))
                del o['context']
        integrator, context, dt, scheme = chosen['integrator'], chosen['context'], chosen['dt'], chosen['scheme']
        self.say('scheme %s: %s' % ('steady-stokes' if scheme == 'steady-stokes' else 'crank-nicolson + midpoint',
                                    'the quasi-steady Stokes response, no fluid or particle inertia' if scheme == 'steady-stokes' else
                                    'the inertial pair exact for equilibrium and steady drift at every step; the explicit schemes need '
                                    '30x smaller steps and backward-euler biases the drift (bench/results/speed_accuracy.md)'))
        self.say('step %g ps: %s' % (dt, chosen['reason']))
        if scheme == 'steady-stokes':
            slip = self.slipShare(s.drag) if s.drag is not None else 0.0
            if slip:
                self.say('slip: steady-stokes drops the slip F/drag, %s of a particle\'s mobility' % _percent(slip))
        else:
            slip = self.slipShare(drag) if s.drag is None else 0.0
            if s.drag is None:
                self.say('drag %.4g Da/ps: none was given (no slip); this one\'s slip F/drag is %s of a particle\'s mobility'
                         % (drag, _percent(slip)))
        stepError = 0.0
        if temperature > 0 and not steadyQuantity:
            estimate = self.pilotTemperature(context, integrator, dt)
            bias = self.ruleBias(dt) if scheme != 'steady-stokes' else 0.0
            self.reportPilot(estimate, dt, bias)
            resolved = abs(estimate.error) > RESOLVED * estimate.standardError
            stepError = max(bias, abs(estimate.error) if resolved else 0.0)
            if stepBudget and abs(estimate.error) - RESOLVED * estimate.standardError > stepBudget:
                raise AdviceRefused('the pilot at dt = %g ps samples the configurations off by %+.2g%% +- %.2g%%, beyond the %s the '
                                    'step may cost: the rules do not hold for this scene' % (
                                        dt, 100 * estimate.error, 100 * estimate.standardError, _percent(stepBudget)))
            self.expected['equilibrium'] = stepError
        del context
        self.say('exchange tolerance %g: the accuracy over %g; the impulse\'s error is at most the tolerance times the step\'s impulse '
                 '(ExchangeSolve.ImpulseErrorIsAtMostToleranceTimesTheRightHandSide; iterations: bench/results/advisor_rules.md '
                 '\'tolerance\')' % (tolerance, rules.TOLERANCE_FACTOR))
        self.say('thermal forcing %s: the cheaper exact forcing for %d cells (bench/results/advisor_rules.md \'forcing\')'
                 % (integrator.getThermalForcing(), candidate['cells']))
        resolution = candidate['total']
        self.expected['mobility'] = resolution + tolerance + slip
        if self.quantity == 'flow':
            self.expected['flow'] = resolution + tolerance + slip
        if self.quantity == 'diffusion':
            self.expected['diffusion'] = resolution + stepError + tolerance + slip
        integrator = mm.XmlSerializer.clone(integrator)
        return integrator, self.selmSettings(integrator), chosen['cost']

    def resolvedGrid(self, budget):
        """The grid: the cheapest candidate within the budget; with bodies, the first (cheapest first, three at
        most) whose Richardson estimate confirms the rule."""
        chosen, candidates = self.chooseGrid(budget)
        if not self.scene.bodies:
            return chosen
        for candidate in candidates[:3]:
            estimate = self.richardson(candidate)
            if estimate is None or estimate <= budget:
                if candidate is not chosen:
                    self.say('grid: h = %.4g nm instead, the cheapest whose Richardson estimate fits %s' % (candidate['h'], _percent(budget)))
                if estimate is not None:
                    candidate['total'] = max(candidate['total'], estimate)
                return candidate
        raise AdviceRefused('the bodies\' mobility changes between resolutions by more than the rule allows (Richardson estimate '
                            'above %s at the three cheapest grids): refine the body\'s nodes or model it finer' % _percent(budget))

    def runnable(self, integrator, dt, temperature):
        """Steps the integrator on the scene to time it; a refused step halves dt (three times at most), so that the
        advice is one the integrator runs. Returns (integrator, its Context, dt, seconds per step)."""
        for attempt in range(4):
            try:
                context = makeContext(self.system, integrator, self.thermalPositions, self.platform, self.properties)
                if temperature > 0 and integrator.getFluidScheme() != 'steady-stokes':
                    context.setVelocitiesToTemperature(temperature, self.seed)
                seconds = secondsPerStep(integrator, minSteps=3, seconds=self.timingSeconds())
                return integrator, context, dt, seconds
            except mm.OpenMMException as error:
                if attempt == 3:
                    raise AdviceRefused('the integrator refuses every step down to %g ps: %s' % (dt, str(error).strip())) from None
                self.say('dt = %g ps refused by the integrator (%s): halved' % (dt, str(error).strip().split('\n')[0][:160]))
                dt = _niceStep(dt / 2)
                integrator = mm.XmlSerializer.clone(integrator)
                integrator.setStepSize(dt)
        raise AssertionError('unreachable')

    @staticmethod
    def selmSettings(integrator):
        return {'setStepSize': integrator.getStepSize().value_in_unit(unit.picosecond),
                'setTemperature': integrator.getTemperature().value_in_unit(unit.kelvin),
                'setGridSize': tuple(integrator.getGridSize()),
                'setGridSpacing': integrator.getGridSpacing().value_in_unit(unit.nanometer),
                'setFluidDensity': integrator.getFluidDensity().value_in_unit(unit.dalton / unit.nanometer ** 3),
                'setFluidViscosity': integrator.getFluidViscosity().value_in_unit(unit.dalton / (unit.nanometer * unit.picosecond)),
                'setDrag': integrator.getDrag().value_in_unit(unit.dalton / unit.picosecond),
                'setFluidScheme': integrator.getFluidScheme(), 'setExchangeScheme': integrator.getExchangeScheme(),
                'setKernel': integrator.getKernel(), 'setThermalForcing': integrator.getThermalForcing(),
                'setExchangeTolerance': integrator.getExchangeTolerance(), 'setRandomNumberSeed': integrator.getRandomNumberSeed()}


def _availableMemory():
    """Bytes of physical memory (or the cgroup's limit where lower); None where unknown."""
    limits = []
    try:
        import os
        limits.append(os.sysconf('SC_PAGE_SIZE') * os.sysconf('SC_PHYS_PAGES'))
    except (ValueError, OSError, AttributeError):
        pass
    for path in ('/sys/fs/cgroup/memory.max', '/sys/fs/cgroup/memory/memory.limit_in_bytes'):
        try:
            with open(path) as f:
                text = f.read().strip()
            if text.isdigit():
                limits.append(int(text))
        except OSError:
            pass
    return min(limits) if limits else None


def adviseSettings(system, positions, temperature, accuracy=0.01, quantity='equilibrium', particleRadius=None, timeScale=None,
                   platform=None, fluidDensity=WATER_DENSITY, fluidViscosity=WATER_VISCOSITY, drag=None, channelHeight=None,
                   threads=None, seed=1, pilotSeconds=10.0):
    """The cheapest settings that model the scene to the accuracy asked for the quantity: an Advice.

    system, positions: the scene (positions: nm, an (N, 3) array, a list of Vec3, a Quantity or an openmm.State)
    temperature:       K (a number or a Quantity)
    accuracy:          the relative error allowed, in [1e-4, 0.5] (0.01 is 1%)
    quantity:          'equilibrium', 'mobility', 'diffusion' or 'flow'
    particleRadius:    the hydrodynamic radius (nm) of the particles that are one blob each; None: inferred from the
                       nonbonded repulsion where it can be (half the distance at which two particles repel by kT)
    timeScale:         the shortest time (ps) the user will resolve; None: steady or long-time quantities
    platform:          where the pilots and the timing run (name or Platform; default CPU); threads: its Threads
    fluidDensity, fluidViscosity: the fluid (Da/nm^3, Da/(nm ps); water by default)
    drag:              the particles' Stokes drag (Da/ps), part of the model: their slip F/drag; None: no slip
    channelHeight:     H (nm), the walls at z = 0 and H; None: the box's height
    seed:              the advised integrator's random number seed (the pilots use it too)
    pilotSeconds:      the wall time a pilot may take
    AdviceRefused where the scene cannot be modelled at the accuracy; SELMError for bad input.
    """
    began = time.time()
    if quantity not in QUANTITIES:
        raise SELMError('quantity: %r; it must be one of %s' % (quantity, ', '.join(QUANTITIES)))
    accuracy = _number('accuracy', accuracy, unit.dimensionless, ACCURACY_RANGE[0], False, ACCURACY_RANGE[1],
                       what='a relative error: 0.01 is 1%')
    temperature = _number('temperature', temperature, unit.kelvin, 0.0, False, what='K')
    particleRadius = _number('particleRadius', particleRadius, unit.nanometer, allowNone=True, what='nm')
    timeScale = _number('timeScale', timeScale, unit.picosecond, allowNone=True, what='ps')
    fluidDensity = _number('fluidDensity', fluidDensity, unit.dalton / unit.nanometer ** 3, what='Da/nm^3')
    fluidViscosity = _number('fluidViscosity', fluidViscosity, unit.dalton / (unit.nanometer * unit.picosecond), what='Da/(nm ps)')
    drag = _number('drag', drag, unit.dalton / unit.picosecond, allowNone=True, what='Da/ps')
    channelHeight = _number('channelHeight', channelHeight, unit.nanometer, allowNone=True, what='nm')
    pilotSeconds = _number('pilotSeconds', pilotSeconds, unit.second, what='s')
    if threads is not None and (int(threads) != threads or threads < 1):
        raise SELMError('threads: %r; it must be a whole number >= 1' % (threads,))
    if int(seed) != seed or not 0 < seed < 2 ** 31:
        raise SELMError('seed: %r; it must be a whole number in [1, 2^31 - 1]' % (seed,))
    platform = _platform(platform)
    try:
        scene = readScene(system, positions, temperature, channelHeight, fluidDensity, fluidViscosity, drag, particleRadius)
    except ValueError as error:
        raise SELMError(str(error)) from None
    advisor = _Advisor(system, scene, quantity, accuracy, timeScale, platform, threads, int(seed), pilotSeconds)
    try:
        advisor.describeScene()
        advisor.refuseImpossible()
        if quantity == 'equilibrium':
            advisor.frequencies()
            integrator, settings, cost = advisor.adviseLangevin()
        else:
            integrator, settings, cost = advisor.adviseSELM()
    except AdviceRefused as error:
        error.report = '\n'.join(advisor.lines + ['refused: %s' % error])
        raise
    advisor.say('cost %.3g wall seconds per simulated ns here (%s platform%s), timed on the advice' % (
        cost, platform.getName(), ', %s threads' % advisor.properties['Threads'] if 'Threads' in advisor.properties else ''))
    expected = dict(advisor.expected)
    advisor.say('expected error: %s' % ', '.join('%s %s' % (k, _percent(v)) for k, v in expected.items()))
    seconds = time.time() - began
    advisor.say('advised in %.1f s' % seconds)
    return Advice(integrator, settings, expected, cost, advisor.lines, quantity, accuracy, scene, seconds)


# --- the command ---------------------------------------------------------------------------------------------------

def _accuracy(text):
    text = text.strip()
    try:
        return float(text[:-1]) / 100 if text.endswith('%') else float(text)
    except ValueError:
        raise argparse.ArgumentTypeError('%r is not an accuracy (1%% or 0.01)' % text) from None


def main(argv=None):
    parser = argparse.ArgumentParser(prog='python3 -m openmmselm.advise', description=__doc__.split('\n')[0])
    parser.add_argument('system', help='the System (XML)')
    parser.add_argument('state', help='a State with the positions (XML)')
    parser.add_argument('--accuracy', type=_accuracy, default=0.01, help='relative error allowed: 1%% or 0.01 (default 1%%)')
    parser.add_argument('--quantity', choices=QUANTITIES, default='equilibrium')
    parser.add_argument('--temperature', type=float, default=298.15, help='K (default 298.15)')
    parser.add_argument('--particle-radius', dest='particleRadius', type=float, help='nm; default: inferred from the repulsion')
    parser.add_argument('--time-scale', dest='timeScale', type=float, help='the shortest time resolved, ps')
    parser.add_argument('--channel-height', dest='channelHeight', type=float, help='nm; default: the box height')
    parser.add_argument('--drag', type=float, help='Da/ps; default: no slip')
    parser.add_argument('--fluid-density', dest='fluidDensity', type=float, default=WATER_DENSITY)
    parser.add_argument('--fluid-viscosity', dest='fluidViscosity', type=float, default=WATER_VISCOSITY)
    parser.add_argument('--platform', default='CPU')
    parser.add_argument('--threads', type=int)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--integrator-xml', dest='integratorXml', help='write the advised integrator here')
    args = parser.parse_args(argv)
    from . import loadPlugins
    loadPlugins()  # XmlSerializer must know SELMChannelIntegrator to read an integrator in the inputs
    from .tools.xmlinput import InputError, readXml
    try:
        system = readXml(args.system, 'System')
        state = readXml(args.state, 'State')
    except InputError as error:
        print(str(error), file=sys.stderr)
        return 2
    try:
        advice = adviseSettings(system, state, args.temperature, args.accuracy, args.quantity, args.particleRadius, args.timeScale,
                                args.platform, args.fluidDensity, args.fluidViscosity, args.drag, args.channelHeight, args.threads,
                                args.seed)
    except AdviceRefused as error:
        print('refused: %s' % error, file=sys.stderr)
        return 3
    except SELMError as error:
        print(str(error), file=sys.stderr)
        return 2
    print(advice.report)
    print('settings: %s' % ', '.join('%s(%r)' % kv for kv in advice.settings.items()))
    if args.integratorXml:
        with open(args.integratorXml, 'w') as f:
            f.write(mm.XmlSerializer.serialize(advice.integrator))
        print('wrote %s' % args.integratorXml)
    return 0


if __name__ == '__main__':
    sys.exit(main())
