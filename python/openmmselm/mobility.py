"""The mobility protocol of Wang, Lei & Atzberger (2018), Appendix B.

(I)   Apply a constant force F_j to each control node j such that the total force sum_j F_j, or the
      total torque sum_j r_j x F_j about the nodes' centroid, is the load in the chosen direction.
(II)  Step at temperature 0 until every node velocity has settled: |v_j^{n+1} - v_j^n| / |v_j^n| < 1e-6
      (here: optionally over more than one step, see measureMobility). A node's velocity here is its
      displacement over one step divided by dt (SELMChannelIntegrator.getStepAveragedVelocities): the
      velocity the positions actually move with.
(III) Translational mobility: the mean node velocity per unit force. Rotational mobility: the nodes'
      angular velocity per unit torque.

Units: force kJ/mol/nm (= Da nm/ps^2), torque kJ/mol, velocity nm/ps, angular velocity rad/ps;
translational mobility ps/Da, rotational mobility ps/(Da nm^2).

At T = 0 the response is linear in the load as long as the configuration does not change, so the load
should be small enough that the nodes move much less than a mesh width while the fluid relaxes (the
paper reports displacements below 1e-2 h); MobilityMeasurement.maxDisplacement says how far they went.
Why displacements and not the State's velocities: SELMChannelIntegrator keeps the velocity after the drag
exchange, half a step ahead of the positions; with the default 'midpoint' exchange the step-averaged
velocity, which the positions integrate, is exactly the steady Stokes response M F + F/drag at steady state
(SELMChannelIntegrator.computeSteadyVelocities gives it directly), while the kept velocity exceeds it by
O(dt) and rings when drag dt / m >> 1. The load should still stand well above the
round-off of the bond forces (about 1e-16 K d per bond of stiffness K and length d), which puts a floor
under the relative velocity changes: about 4e-8 per step for the 42-node shell of Table 1's bonds under
a total force of 1e-3 kJ/mol/nm.
"""
import copy
from typing import NamedTuple

import numpy as np
import openmm as mm
import openmm.unit as unit

KINDS = ('translation', 'rotation')

# In the convergence test a node's velocity change is measured against its own speed, or against the
# root-mean-square speed of its group (loaded or response nodes) where that is larger: nodes on a rotation
# axis barely move, and their relative change measures the round-off of the bond forces, not the
# approach to steady state.


class MobilityMeasurement(NamedTuple):
    """The result of measureMobility.

    mobility:        response . direction: the mobility in the loaded direction (ps/Da for translation,
                     ps/(Da nm^2) for rotation)
    response:        (3,) mean velocity (nm/ps) or angular velocity (rad/ps) of the response nodes per unit
                     load: a column of the mobility tensor
    kind:            'translation' or 'rotation'
    steps:           time steps taken to reach the steady state
    relativeChange:  the convergence measure at the end: max_j |v_j^{n+k} - v_j^n| / |v_j^n|, k the interval
    maxDisplacement: the largest node displacement (nm) during the relaxation
    positions:       (n, 3) positions of all particles (nm) at the end, where the response was measured
    """
    mobility: float
    response: np.ndarray
    kind: str
    steps: int
    relativeChange: float
    maxDisplacement: float
    positions: np.ndarray


def translationLoad(positions, direction, load=1.0):
    """Per-node forces (kJ/mol/nm), shape (N, 3), summing to load * direction: the same force on every node.

    positions: (N, 3) node positions (nm) (only their number is used); direction: 3 numbers, normalised here.
    """
    nodes = len(np.atleast_2d(positions))
    return np.tile(load * _unit(direction) / nodes, (nodes, 1))


def rotationLoad(positions, direction, load=1.0):
    """Per-node forces (kJ/mol/nm), shape (N, 3), with zero total force and torque load * direction (kJ/mol)
    about the nodes' centroid.

    The forces are those of a rigid rotation, F_j = w x r_j with r_j the node's position from the centroid
    and w = I^-1 tau, I = sum_j (|r_j|^2 1 - r_j r_j^T): the smallest forces (in sum_j |F_j|^2) that exert
    the torque tau. For a symmetric shell this is the paper's F_j proportional to tau x r_j. Raises
    ValueError for a torque the nodes cannot exert (about the axis of collinear nodes).
    """
    r = _fromCentroid(positions)
    torque = load * _unit(direction)
    w = np.linalg.pinv(_inertia(r)) @ torque
    forces = np.cross(w, r)
    if not np.allclose(np.cross(r, forces).sum(axis=0), torque, rtol=1e-9, atol=1e-12 * abs(load)):
        raise ValueError('rotationLoad: the nodes cannot exert a torque along %s (are they collinear?)' % (direction,))
    return forces


def angularVelocity(positions, velocities):
    """The rigid-body angular velocity (rad/ps) that best fits the node velocities (nm/ps), in least squares.

    Minimises sum_j |v_j - vbar - omega x r_j|^2 with r_j from the centroid and vbar the mean velocity:
    omega = I^-1 sum_j r_j x v_j, exact for a rigid motion. (The component along the axis of collinear
    nodes is undetermined and returned as 0.)
    """
    r = _fromCentroid(positions)
    velocities = np.asarray(velocities, dtype=float)
    moment = np.cross(r, velocities - velocities.mean(axis=0)).sum(axis=0)
    return np.linalg.pinv(_inertia(r)) @ moment


def measureMobility(system, positions, nodes, integrator, direction, kind='translation', load=1.0,
                    responseNodes=None, tolerance=1e-6, interval=1, maxSteps=100000, platform=None):
    """Measure a translational or rotational mobility by the protocol of Appendix B.

    system:        the OpenMM System with the particle model; not modified (a copy gets the load force)
    positions:     positions of all particles (nm): an (n, 3) array or a Quantity
    nodes:         indices of the nodes that carry the load (a shell's or trimer's indices)
    integrator:    a SELMChannelIntegrator giving the channel, fluid and step; a copy runs at temperature 0
    direction:     3 numbers, the direction of the force or torque (normalised here)
    kind:          'translation' (total force load * direction) or 'rotation' (torque load * direction
                   about the nodes' centroid)
    load:          magnitude of the total force (kJ/mol/nm) or torque (kJ/mol); the paper's is 1
    responseNodes: the nodes whose mean velocity or angular velocity is measured; default `nodes`. Other
                   nodes give a pair mobility (Section 5.4: the response of one particle to a load on another)
    tolerance:     the steady state is reached when, over `interval` steps, every node velocity of the
                   loaded and response nodes changes by less than tolerance relative to its magnitude
                   (or to the rms node speed, if larger: nodes on a rotation axis barely move)
    interval:      steps between the compared velocities; the paper's is 1 (successive steps)
    maxSteps:      raise RuntimeError if the steady state takes longer
    platform:      an openmm.Platform, a platform name, or None for OpenMM's choice
    Returns a MobilityMeasurement.

    The velocities approach their steady state as exp(-t / tau), tau the slowest viscous time (for a net
    force along the walls, Lz^2 / (pi^2 nu) with nu = mu / rho), so a measurement stops about
    tolerance tau / (interval dt) short of it: 1e-6 per step at dt = 0.035 ps in a 16 nm channel is
    7e-4 short. A longer interval makes the criterion stricter in time, and skips the per-step readback.
    Under a torque the node velocities also turn with the shell, by the angle omega interval dt, which the
    criterion sees: keep load * mobility * interval * dt well below tolerance.
    """
    if kind not in KINDS:
        raise ValueError('measureMobility: kind must be one of %s, not %r' % (KINDS, kind))
    if not 1 <= interval <= maxSteps // 2:
        raise ValueError('measureMobility: need 1 <= interval <= maxSteps / 2 (the test compares velocities '
                         'interval steps apart), not interval %r, maxSteps %r' % (interval, maxSteps))
    positions = _positionArray(positions)
    nodes = np.asarray(nodes, dtype=int).ravel()
    responseNodes = nodes if responseNodes is None else np.asarray(responseNodes, dtype=int).ravel()
    loadOf = translationLoad if kind == 'translation' else rotationLoad
    forces = loadOf(positions[nodes], direction, load)

    context = _loadedContext(system, positions, nodes, forces, integrator, tolerance, platform)
    stepper = context.getIntegrator()
    groups = [nodes, responseNodes]
    previous, change = None, np.inf
    for steps in range(interval, maxSteps + 1, interval):
        stepper.step(interval)
        state = context.getState(getPositions=True)
        velocities = stepper.getStepAveragedVelocities()
        if previous is not None:
            change = max(_relativeChange(previous[group], velocities[group]) for group in groups)
            if change < tolerance:
                break
        previous = velocities
    else:
        raise RuntimeError('measureMobility: no steady state after %d steps (relative velocity change %.3g, '
                           'tolerance %g)' % (maxSteps, change, tolerance))

    final = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    if kind == 'translation':
        response = velocities[responseNodes].mean(axis=0) / load
    else:
        response = angularVelocity(final[responseNodes], velocities[responseNodes]) / load
    moved = np.concatenate([nodes, responseNodes])
    return MobilityMeasurement(float(response @ _unit(direction)), response, kind, steps, change,
                               float(np.linalg.norm(final[moved] - positions[moved], axis=1).max()), final)


def _loadedContext(system, positions, nodes, forces, integrator, tolerance, platform):
    """A Context of a copy of `system` with the constant node forces, a temperature-0 copy of `integrator`,
    the particles at rest at `positions`."""
    system = copy.deepcopy(system)
    loadForce = mm.CustomExternalForce('-(fx*x + fy*y + fz*z)')
    for name in ('fx', 'fy', 'fz'):
        loadForce.addPerParticleParameter(name)
    for node, force in zip(nodes, forces):
        loadForce.addParticle(int(node), [float(f) for f in force])
    system.addForce(loadForce)

    integrator = mm.XmlSerializer.clone(integrator)
    integrator.setTemperature(0)
    # The steady-state test compares velocities to `tolerance`; the exchange solve must be well below it.
    integrator.setExchangeTolerance(min(integrator.getExchangeTolerance(), 1e-3 * tolerance))
    if isinstance(platform, str):
        platform = mm.Platform.getPlatformByName(platform)
    context = mm.Context(system, integrator) if platform is None else mm.Context(system, integrator, platform)
    context.setPositions(positions)
    context.setVelocities(np.zeros_like(positions))
    return context


def _relativeChange(before, after):
    """max_j |after_j - before_j| / |before_j|, the speeds floored at their root-mean-square."""
    speeds = np.linalg.norm(before, axis=1)
    floor = np.sqrt(np.mean(speeds ** 2))
    if floor == 0:
        return np.inf
    return float(np.max(np.linalg.norm(after - before, axis=1) / np.maximum(speeds, floor)))


def _positionArray(positions):
    if unit.is_quantity(positions):
        positions = positions.value_in_unit(unit.nanometer)
    positions = [p.value_in_unit(unit.nanometer) if unit.is_quantity(p) else p for p in positions]
    return np.array([[float(c) for c in p] for p in positions]).reshape(-1, 3)


def _fromCentroid(positions):
    positions = np.atleast_2d(np.asarray(positions, dtype=float))
    return positions - positions.mean(axis=0)


def _inertia(r):
    """The unit-mass inertia tensor sum_j (|r_j|^2 1 - r_j r_j^T) (nm^2)."""
    return np.eye(3) * np.sum(r * r) - r.T @ r


def _unit(direction):
    direction = np.asarray(direction, dtype=float).reshape(3)
    length = np.linalg.norm(direction)
    if length == 0:
        raise ValueError('the direction is the zero vector')
    return direction / length
